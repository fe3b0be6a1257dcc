//! Rendering speed: a 1024x768 PNG of the 8-DOF example (render + encode,
//! target <= 50 ms) and a 100-frame 480x360 GIF (target <= 3 s).

use criterion::{criterion_group, criterion_main, Criterion};
use modarm::catalog::default_catalog;
use modarm::diag::Source;
use modarm::kinematics::Chain;
use modarm::render::{self, Arm, Options, Shot};

fn bench(c: &mut Criterion) {
    let catalog = default_catalog();
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/schemes/arm8.ron");
    let scheme = modarm::scheme::load(&Source::new(path, std::fs::read_to_string(path).unwrap()), &catalog).unwrap();
    let chain = Chain::build(&catalog, &scheme).unwrap();
    let arm = Arm { catalog: &catalog, scheme: &scheme, chain: &chain };

    let opts = Options { width: 1024, height: 768, ..Options::default() };
    let shot = Shot { q: chain.home(), ..Shot::default() };
    c.bench_function("png_1024x768_arm8", |b| {
        b.iter(|| {
            let pm = render::render_pose(arm, &shot, &opts).unwrap();
            render::png::encode(&pm).unwrap()
        })
    });

    let lo: Vec<f64> = chain.joints.iter().map(|j| 0.5 * j.min).collect();
    let hi: Vec<f64> = chain.joints.iter().map(|j| 0.5 * j.max).collect();
    let shots: Vec<Shot> =
        render::interpolate(&[chain.home(), lo, hi], 100).into_iter().map(|q| Shot { q, ..Shot::default() }).collect();
    let gif_opts = Options { width: 480, height: 360, ..Options::default() };
    let mut g = c.benchmark_group("gif");
    g.sample_size(10);
    g.bench_function("gif_100_frames_480x360_arm8", |b| {
        b.iter(|| {
            let frames = render::render_frames(arm, &shots, &gif_opts).unwrap();
            render::gif::encode(&frames, 25).unwrap()
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
