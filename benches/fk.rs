//! FK of the tool pose and of every module frame for the example schemes.
//! Targets (issue 2): tool pose <= 200 ns for 8 modules, all frames <= 300 ns.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use modarm::catalog::default_catalog;
use modarm::diag::Source;
use modarm::kinematics::{Chain, Frames};

fn chain(file: &str) -> Chain {
    let catalog = default_catalog();
    let path = format!("{}/schemes/{file}", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).expect("example scheme");
    let scheme = modarm::scheme::load(&Source::new(path, text), &catalog).expect("valid scheme");
    Chain::build(&catalog, &scheme).expect("compiles")
}

fn fk(c: &mut Criterion) {
    for file in ["arm6.ron", "arm8.ron"] {
        let chain = chain(file);
        let q: Vec<f64> =
            chain.joints.iter().enumerate().map(|(i, j)| j.min + (j.max - j.min) * (0.3 + 0.05 * i as f64)).collect();
        let name = file.trim_end_matches(".ron");
        c.bench_function(&format!("fk_tool/{name} ({} modules)", chain.module_count() - 1), |b| {
            b.iter(|| black_box(chain.fk_tool(black_box(&q))))
        });
        let mut frames = Frames::new(&chain);
        c.bench_function(&format!("fk_all/{name} ({} modules)", chain.module_count() - 1), |b| {
            b.iter(|| {
                chain.fk_all(black_box(&q), &mut frames);
                black_box(&frames.tool);
            })
        });
    }
}

criterion_group!(benches, fk);
criterion_main!(benches);
