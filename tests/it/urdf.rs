//! The URDF export loads in a standard URDF tool (the `k` crate, built on
//! urdf-rs) and gives the same FK as modarm.

use crate::common;
use modarm::kinematics::Chain;

fn random_q(chain: &Chain, k: usize) -> Vec<f64> {
    chain
        .joints
        .iter()
        .enumerate()
        .map(|(i, j)| j.min + (j.max - j.min) * (((k * 13 + i * 5) % 17) as f64 / 16.0))
        .collect()
}

#[test]
fn urdf_fk_matches_modarm_fk() {
    for path in common::example_schemes() {
        let name = path.file_name().expect("name").to_string_lossy().to_string();
        let (catalog, scheme, chain) = common::load_example(&name);
        let text = modarm::export::urdf::export(&catalog, &scheme, &chain);
        let dir = tempfile::tempdir().expect("tmp");
        let file = dir.path().join("arm.urdf");
        std::fs::write(&file, &text).expect("write");
        let robot = k::Chain::<f64>::from_urdf_file(&file).expect("loads as URDF");
        assert_eq!(robot.dof(), chain.dof(), "{name}");
        for k in 0..10 {
            let q = random_q(&chain, k);
            // URDF is SI: prismatic joints in metres.
            let si: Vec<f64> = chain
                .joints
                .iter()
                .zip(&q)
                .map(|(j, v)| if j.kind == modarm::catalog::JointKind::Prismatic { v / 1000.0 } else { *v })
                .collect();
            robot.set_joint_positions(&si).expect("within limits");
            robot.update_transforms();
            let t = robot.find_link("tool").expect("tool link").world_transform().expect("updated");
            let ours = chain.fk_tool(&q);
            let p = t.translation.vector * 1000.0;
            let d =
                (p.x - ours.translation.x).abs() + (p.y - ours.translation.y).abs() + (p.z - ours.translation.z).abs();
            assert!(d < 1e-6, "{name}: position differs by {d} mm");
            let r = t.rotation.to_rotation_matrix();
            let m = ours.rotation.matrix();
            for a in 0..3 {
                for b in 0..3 {
                    assert!((r[(a, b)] - m[(a, b)]).abs() < 1e-9, "{name}: rotation differs");
                }
            }
        }
    }
}
