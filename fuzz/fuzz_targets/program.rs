//! Feeds arbitrary bytes to the program lexer, parser and static checks:
//! they must never panic and every span must lie inside the text.
//! Run: `cargo +nightly fuzz run program` from the repository root (or,
//! with a stable toolchain, `RUSTC_BOOTSTRAP=1 cargo fuzz run program`).
#![no_main]

use libfuzzer_sys::fuzz_target;
use modarm::program::{compile, CheckEnv, Positions};

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    let positions = Positions::default();
    for env in [CheckEnv::default(), CheckEnv { dof: Some(6), positions: Some(&positions) }] {
        let (_, diags) = compile(&text, env);
        for d in diags {
            if let Some(s) = d.span {
                assert!(s.start <= s.end && s.end <= text.len());
            }
        }
    }
});
