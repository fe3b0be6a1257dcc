//! Forward kinematics against poses computed by hand.

use crate::common;
use modarm::catalog::default_catalog;
use modarm::kinematics::{Chain, Frames, Pose};
use modarm::scheme::{ModuleRef, Scheme};

fn close(a: [f64; 3], b: [f64; 3]) -> bool {
    (0..3).all(|i| (a[i] - b[i]).abs() < 1e-9)
}

fn tool(chain: &Chain, user: &[f64]) -> Pose {
    Pose::from_iso(&chain.fk_tool(&chain.from_user(user)))
}

/// One rotation module on the base top. Its axis is world x at z = 90
/// (base 60 + half the coupling); the output cube's top face is 30 above
/// the axis at x = 120, and the tool 50 further out along the face normal.
#[test]
fn single_module_by_hand() {
    let mut s = Scheme::from_modules("one", vec![ModuleRef { kind: 1, place: 1, orientation: 1 }]);
    s.tool.offset = [0.0, 0.0, 50.0];
    let chain = Chain::build(&default_catalog(), &s).expect("builds");
    let p = tool(&chain, &[0.0]);
    assert!(close(p.xyz, [120.0, 0.0, 170.0]), "{p}");
    // +90 deg about x turns the face normal from +z to -y.
    let p = tool(&chain, &[90.0]);
    assert!(close(p.xyz, [120.0, -80.0, 90.0]), "{p}");
    assert!(close(p.rpy, [90.0, 0.0, 0.0]), "{p}");
}

/// The planar example: three parallel axes along x, 30 + 150 + 30 = 210 mm
/// apart (axis to cube face, extension link, face to the next axis), each
/// module 120 mm further along x.
#[test]
fn planar_arm_by_hand() {
    let (_, _, chain) = common::load_example("planar3.ron");
    // Upright: axes at z = 90, 300, 510; tool = last cube top (540) + 50.
    let p = tool(&chain, &[0.0, 0.0, 0.0]);
    assert!(close(p.xyz, [360.0, 0.0, 590.0]), "{p}");
    // J1 = -90: the arm lies along +y at axis height 90, 500 mm out.
    let p = tool(&chain, &[-90.0, 0.0, 0.0]);
    assert!(close(p.xyz, [360.0, 500.0, 90.0]), "{p}");
    // J2 = 90 bends the remaining 290 mm towards -y at the second axis.
    let p = tool(&chain, &[0.0, 90.0, 0.0]);
    assert!(close(p.xyz, [360.0, -290.0, 300.0]), "{p}");
    assert!(close(p.rpy, [90.0, 0.0, 0.0]), "{p}");
}

/// The linear module slides the whole arm along its rail (world x).
#[test]
fn linear_base_translates_the_arm() {
    let (_, _, chain) = common::load_example("arm8.ron");
    let mut q = chain.home();
    let a = chain.fk_tool(&q);
    q[0] += 50.0;
    let b = chain.fk_tool(&q);
    let d = b.translation.vector - a.translation.vector;
    assert!((d - nalgebra::Vector3::new(50.0, 0.0, 0.0)).norm() < 1e-9);
    assert!((a.rotation.matrix() - b.rotation.matrix()).norm() < 1e-12);
}

/// The tool-only fast path and the all-frames path agree, including for a
/// catalogue whose joint axis is not along x (the general path).
#[test]
fn fast_and_full_paths_agree() {
    let mut catalog = default_catalog();
    for path in common::example_schemes() {
        let text = std::fs::read_to_string(&path).expect("read");
        let s = modarm::scheme::load(&modarm::diag::Source::new("x", text), &catalog).expect("valid");
        check_agree(&Chain::build(&catalog, &s).expect("builds"));
    }
    let rot = catalog.modules.iter_mut().find(|m| m.id == 1).expect("rotation");
    let j = rot.joint.as_mut().expect("joint");
    j.axis = [0.3, 1.0, 0.2];
    j.point = [10.0, 5.0, 30.0];
    let s = Scheme::from_modules(
        "skew",
        (1..=4).map(|o| ModuleRef { kind: 1, place: 1 + o % 4, orientation: o }).collect(),
    );
    check_agree(&Chain::build(&catalog, &s).expect("builds"));
}

fn check_agree(chain: &Chain) {
    let mut frames = Frames::new(chain);
    for k in 0..20 {
        let q: Vec<f64> = chain
            .joints
            .iter()
            .enumerate()
            .map(|(i, j)| j.min + (j.max - j.min) * (((k * 7 + i * 3) % 11) as f64 / 10.0))
            .collect();
        chain.fk_all(&q, &mut frames);
        let fast = chain.fk_tool(&q);
        assert!((fast.to_homogeneous() - frames.tool.to_homogeneous()).norm() < 1e-9);
        // Each module's fixed frame sits on its parent's moving frame.
        for (i, link) in chain.modules.iter().enumerate().skip(1) {
            let expect = frames.moving[i - 1] * link.mount;
            assert!((expect.to_homogeneous() - frames.fixed[i].to_homogeneous()).norm() < 1e-9);
        }
    }
}
