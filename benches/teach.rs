//! The pendant's jogs: a 10 mm WORLD jog (10 increments, each with its
//! differential steps and swept check) and a 5° joint jog on arm6, the
//! work behind one key press (the TUI's continuous jog runs at 20 Hz).

use criterion::{criterion_group, criterion_main, Criterion};
use modarm::catalog::default_catalog;
use modarm::diag::Source;
use modarm::kinematics::Chain;
use modarm::teach::{JogAxis, Mode, Pendant};

fn pendant() -> Pendant {
    let catalog = default_catalog();
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/schemes/arm6.ron")).expect("arm6.ron");
    let scheme = modarm::scheme::load(&Source::new("arm6.ron", text), &catalog).expect("arm6");
    let chain = Chain::build(&catalog, &scheme).expect("chain");
    let mut p = Pendant::new(catalog, scheme, chain, vec![], None).expect("pendant");
    let q = p.chain.from_user(&[20.0, 40.0, 80.0, 60.0, 50.0, 30.0]);
    p.set_q(q).expect("start pose");
    p
}

fn jogs(c: &mut Criterion) {
    let mut p = pendant();
    p.set_mode(Mode::World);
    let mut dir = 1.0;
    c.bench_function("teach world jog x 10 mm (arm6)", |b| {
        b.iter(|| {
            dir = -dir;
            p.jog(JogAxis::Move(0), 10.0 * dir).expect("jog")
        })
    });
    let mut p = pendant();
    c.bench_function("teach joint jog j2 5 deg (arm6)", |b| {
        b.iter(|| {
            dir = -dir;
            p.jog(JogAxis::Joint(1), 5.0 * dir).expect("jog")
        })
    });
    let mut p = pendant();
    c.bench_function("teach state with warnings (arm6)", |b| b.iter(|| p.state()));
}

criterion_group!(benches, jogs);
criterion_main!(benches);
