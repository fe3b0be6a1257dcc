//! The dry run of a generated program with 10,000 motion commands on the
//! 8-DOF example, swept collision checks on. Target (issue 5): <= 2 s.

use criterion::{criterion_group, criterion_main, Criterion};
use modarm::catalog::default_catalog;
use modarm::diag::Source;
use modarm::kinematics::Chain;
use modarm::program::interp::{Command, Outcome, Problem, Sink};
use modarm::program::{dry_run, inputs::Inputs, Limits, Positions};

/// Counts events, keeps nothing (as a CI consumer streaming JSON would).
#[derive(Default)]
struct Count {
    commands: u64,
    problems: u64,
}

impl Sink for Count {
    fn done(&mut self, _c: &Command, _o: &Outcome) {
        self.commands += 1;
    }
    fn problem(&mut self, _p: &Problem) {
        self.problems += 1;
    }
}

/// 10,000 joint moves around home, in loops and a subroutine.
fn program() -> String {
    let mut s = String::from("SPEED 1\n");
    for i in 0..5000 {
        let a = 2 + i % 7;
        let b = 1 + i % 5;
        let j = 3 + i % 6;
        s.push_str(&format!("MOVE JOINT J{j} +{a} J2 -{b} J1 +{}\n", 1 + i % 9));
        s.push_str(&format!("MOVE JOINT J{j} -{a} J2 +{b} J1 -{}\n", 1 + i % 9));
    }
    s
}

fn check(c: &mut Criterion) {
    let catalog = default_catalog();
    let path = format!("{}/schemes/arm8.ron", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).expect("arm8");
    let scheme = modarm::scheme::load(&Source::new(path, text), &catalog).expect("valid");
    let chain = Chain::build(&catalog, &scheme).expect("chain");
    let positions = Positions::for_scheme(&scheme);
    let inputs = Inputs::default();
    let prog = program();
    // Sanity: the program is clean and really has 10,000 motions.
    let mut sink = Count::default();
    let s =
        dry_run(&prog, &catalog, &chain, &scheme, &positions, &inputs, Limits::default(), &mut sink).expect("compiles");
    assert_eq!(s.motions, 10_000);
    assert_eq!(s.problems, 0, "the generated program must be clean");
    let mut g = c.benchmark_group("check");
    g.sample_size(10);
    g.bench_function("arm8 10000 motions, swept", |b| {
        b.iter(|| {
            let mut sink = Count::default();
            dry_run(&prog, &catalog, &chain, &scheme, &positions, &inputs, Limits::default(), &mut sink).expect("runs")
        })
    });
    g.finish();
}

criterion_group!(benches, check);
criterion_main!(benches);
