//! Feeds arbitrary bytes to the program lexer, parser and static checks:
//! they must never panic, every span must lie inside the text, and the
//! diagnostics must render (human and JSON).
//! Run: `cargo +nightly fuzz run program` from fuzz/ (or, with a stable
//! toolchain, `RUSTC_BOOTSTRAP=1 cargo fuzz run program`).
#![no_main]

use libfuzzer_sys::fuzz_target;
use modarm::diag::{Report, Source};
use modarm::program::{compile, CheckEnv, Positions};

mod common;

fuzz_target!(|data: &[u8]| {
    let source = match Source::from_bytes("fuzz.prg", data.to_vec()) {
        Ok(s) => s,
        Err(r) => return common::located(&r),
    };
    let positions = Positions::default();
    for env in [CheckEnv::default(), CheckEnv { dof: Some(6), positions: Some(&positions) }] {
        let (_, diags) = compile(&source.text, env);
        common::located(&Report::new(source.clone(), diags));
    }
});
