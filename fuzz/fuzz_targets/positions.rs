//! Arbitrary text as a positions file: rejected with line:col, or read,
//! saved and read back, and used by the static checks of a program.
//! Run: `RUSTC_BOOTSTRAP=1 cargo fuzz run positions` from fuzz/.
#![no_main]

use libfuzzer_sys::fuzz_target;
use modarm::program::{compile, CheckEnv, Positions};

const PROGRAM: &str = include_str!("../../programs/pick_place.prg");

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    match Positions::parse(text) {
        Err(e) => {
            let mut it = e.splitn(3, ':');
            let line: usize = it.next().and_then(|l| l.parse().ok()).expect("error starts with line:");
            assert!(line >= 1 && line <= text.split('\n').count(), "line {line} outside: {e}");
        }
        Ok(p) => {
            Positions::parse(&p.to_ron()).expect("saved positions read back");
            let (_, diags) = compile(PROGRAM, CheckEnv { dof: Some(6), positions: Some(&p) });
            for d in diags {
                if let Some(s) = d.span {
                    assert!(s.end <= PROGRAM.len());
                }
            }
        }
    }
});
