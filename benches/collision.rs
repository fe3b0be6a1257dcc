//! Collision benches: the paper's centre check (with FK, and alone at
//! frames computed beforehand), the full self-collision check and the
//! early-exit query of the 8-DOF example at random poses (FK included), a
//! swept 90-degree motion of every joint, and single primitive distances.
//!
//! Measured in CPU time of the benchmark thread (from the kernel's
//! per-thread run time), not wall time: the build machine is shared, and
//! wall time there mostly measures the other jobs.

use criterion::{black_box, criterion_group, criterion_main, Criterion, SamplingMode};
use modarm::catalog::{default_catalog, Shape};
use modarm::collision::{distance, Checker, Posed};
use modarm::diag::Source;
use modarm::kinematics::Iso;
use nalgebra::{Rotation3, Translation3};
use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};

mod support;
use support::CpuTime;

fn model(file: &str) -> Checker {
    let path = format!("{}/schemes/{file}", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).expect("example scheme");
    let catalog = default_catalog();
    let scheme = modarm::scheme::load(&Source::new(path, text), &catalog).expect("valid example");
    Checker::build(&catalog, &scheme).expect("compiles")
}

fn user(m: &Checker, v: &[f64]) -> Vec<f64> {
    m.chain.from_user(v)
}

/// Poses at which the per-pose rows run: uniform within the joint limits,
/// fixed seed, cycled (a fixed pose flatters a check: mid-range angles
/// keep the arm stretched and every pair far).
const POSES: usize = 1024;

fn random_poses(m: &Checker, seed: u64) -> Vec<Vec<f64>> {
    let mut rng = SmallRng::seed_from_u64(seed);
    (0..POSES).map(|_| m.chain.joints.iter().map(|j| rng.gen_range(j.min..=j.max)).collect()).collect()
}

fn checks(c: &mut Criterion<CpuTime>) {
    let mut m = model("arm8.ron");
    let home = m.chain.home();
    let poses = random_poses(&m, 20);
    let colliding = poses.iter().filter(|q| !m.check(q).is_empty()).count();
    let centres = poses.iter().filter(|q| !m.centre_check(q).is_empty()).count();
    eprintln!(
        "arm8 random poses: {colliding} of {POSES} collide ({:.1} %), {centres} by centres",
        100.0 * colliding as f64 / POSES as f64
    );
    let mut c = c.benchmark_group("check");
    // Equal samples long enough for the kernel's run-time accounting.
    c.sampling_mode(SamplingMode::Flat);
    let mut k = 0;
    let mut next = move || {
        k = (k + 1) % POSES;
        k
    };
    c.bench_function("centre check, arm8 random poses, with FK", |b| {
        b.iter(|| black_box(m.centre_check(black_box(&poses[next()])).len()))
    });
    // The same poses' joint frames, computed outside the timed loop.
    let frames: Vec<Vec<Iso>> = poses.iter().map(|q| m.frames(q)).collect();
    c.bench_function("centre check, arm8 random poses, frames given", |b| {
        b.iter(|| black_box(m.centre_check_at(black_box(&frames[next()])).len()))
    });
    c.bench_function("full check, arm8 random poses, with FK", |b| {
        b.iter(|| black_box(m.check(black_box(&poses[next()])).len()))
    });
    c.bench_function("collides, arm8 random poses, with FK", |b| {
        b.iter(|| black_box(m.collides(black_box(&poses[next()]))))
    });
    let q1 = user(&m, &[190.0, 90.0, 110.0, 150.0, 90.0, 130.0, 90.0, 90.0]);
    let s = m.sweep(&home, &q1, 2.0);
    eprintln!("arm8 sweep: {} poses, collides {}", s.samples, s.collides());
    c.bench_function("swept check, arm8, every joint +90 (deg / mm)", |b| {
        b.iter(|| black_box(m.sweep(black_box(&home), black_box(&q1), 2.0).samples))
    });
    let mut f = model("folding.ron");
    let fold = user(&f, &[0.0, 170.0, 170.0, 0.0]);
    c.bench_function("full check, folding 170/170 (colliding)", |b| {
        b.iter(|| black_box(f.check(black_box(&fold)).len()))
    });
}

fn posed(shape: Shape, t: [f64; 3], rpy: [f64; 3]) -> Posed {
    let at = Iso::from_parts(Translation3::new(t[0], t[1], t[2]), Rotation3::from_euler_angles(rpy[0], rpy[1], rpy[2]));
    Posed::new(&shape, &at)
}

fn primitives(c: &mut Criterion<CpuTime>) {
    let cube = Shape::Box { center: [0.0; 3], size: [60.0; 3] };
    let cylinder = Shape::Cylinder { from: [-30.0, 0.0, 0.0], to: [40.0, 0.0, 0.0], radius: 26.0 };
    let capsule = Shape::Capsule { from: [-30.0, 0.0, 0.0], to: [40.0, 0.0, 0.0], radius: 20.0 };
    let sphere = Shape::Sphere { center: [0.0; 3], radius: 20.0 };
    let far = [90.0, 50.0, 40.0];
    let tilt = [0.3, 0.5, 0.7];
    let cases = [
        ("capsule-capsule", posed(capsule.clone(), [0.0; 3], [0.0; 3]), posed(capsule.clone(), far, tilt)),
        ("sphere-box", posed(sphere, [0.0; 3], [0.0; 3]), posed(cube.clone(), far, tilt)),
        ("box-box", posed(cube.clone(), [0.0; 3], [0.0; 3]), posed(cube.clone(), far, tilt)),
        ("cylinder-box", posed(cylinder.clone(), [0.0; 3], [0.0; 3]), posed(cube.clone(), far, tilt)),
        ("cylinder-cylinder", posed(cylinder.clone(), [0.0; 3], [0.0; 3]), posed(cylinder.clone(), far, tilt)),
        ("capsule-box", posed(capsule, [0.0; 3], [0.0; 3]), posed(cube.clone(), far, tilt)),
        ("box-box overlapping", posed(cube.clone(), [0.0; 3], [0.0; 3]), posed(cube, [40.0, 20.0, 10.0], tilt)),
    ];
    let mut c = c.benchmark_group("distance");
    c.sampling_mode(SamplingMode::Flat);
    for (name, a, b) in cases {
        c.bench_function(name, |bn| bn.iter(|| black_box(distance(black_box(&a), black_box(&b)))));
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().with_measurement(CpuTime).sample_size(20);
    targets = checks, primitives
}
criterion_main!(benches);
