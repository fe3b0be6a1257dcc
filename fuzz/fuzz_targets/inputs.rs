//! Arbitrary text as an input script (`--inputs`): rejected naming a line
//! of the script, or read.
//! Run: `RUSTC_BOOTSTRAP=1 cargo fuzz run inputs` from fuzz/.
#![no_main]

use libfuzzer_sys::fuzz_target;
use modarm::program::inputs::Inputs;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    if let Err(e) = Inputs::parse(text) {
        let n: usize = e
            .strip_prefix("line ")
            .and_then(|r| r.split(':').next())
            .and_then(|n| n.parse().ok())
            .expect("error starts with `line N:`");
        assert!(n >= 1 && n <= text.split('\n').count(), "line {n} outside: {e}");
    }
});
