//! Schemes and random poses for the kinematics unit tests.

use rand::Rng;

use crate::scheme::{ModuleRef, Scheme};

use super::chain::Chain;

fn m(kind: u8, place: u8, orientation: u8) -> ModuleRef {
    ModuleRef { kind, place, orientation }
}

/// A 6-DOF arm, a 5-DOF arm, an 8-DOF arm on the linear base and a planar
/// 3-DOF arm, built from rotation modules, extension links and the linear
/// module with varied places and orientations.
pub fn test_schemes() -> Vec<Scheme> {
    let mut arm6 = Scheme::from_modules(
        "t-arm6",
        vec![m(1, 1, 2), m(1, 1, 1), m(2, 1, 1), m(1, 1, 1), m(2, 1, 1), m(1, 1, 2), m(1, 1, 1), m(1, 2, 2)],
    );
    arm6.tool.offset = [0.0, 0.0, 80.0];
    let arm5 =
        Scheme::from_modules("t-arm5", vec![m(1, 1, 2), m(1, 1, 1), m(2, 1, 1), m(1, 1, 1), m(2, 1, 1), m(1, 1, 1), m(1, 1, 2)]);
    let arm8 = Scheme::from_modules(
        "t-arm8",
        vec![
            m(3, 1, 1),
            m(1, 1, 2),
            m(1, 1, 1),
            m(2, 1, 1),
            m(1, 1, 1),
            m(1, 1, 2),
            m(1, 1, 1),
            m(1, 2, 2),
            m(1, 4, 3),
        ],
    );
    let planar = Scheme::from_modules("t-planar3", vec![m(1, 1, 1), m(1, 1, 1), m(2, 1, 1), m(1, 1, 1)]);
    vec![arm6, arm5, arm8, planar]
}

/// Joint values drawn uniformly within the limits.
pub fn random_q(chain: &Chain, rng: &mut impl Rng) -> Vec<f64> {
    chain.joints.iter().map(|j| rng.gen_range(j.min..=j.max)).collect()
}

#[test]
fn print_ranks() {
    use rand::SeedableRng;
    let catalog = crate::catalog::default_catalog();
    let mut rng = rand::rngs::SmallRng::seed_from_u64(1);
    for s in test_schemes() {
        let chain = Chain::build(&catalog, &s).unwrap();
        let q = random_q(&chain, &mut rng);
        let j = chain.jacobian(&q);
        let mut js = j.clone();
        for r in 0..3 { for c in 0..js.ncols() { js[(r,c)] /= 200.0; } }
        println!("{} sv {:?}", s.name, js.singular_values().as_slice());
    }
}
