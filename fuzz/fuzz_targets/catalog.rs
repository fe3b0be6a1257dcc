//! Arbitrary bytes as a catalogue (`--catalog`): a located rejection, or a
//! catalogue that prints and on which arm6 builds (or is rejected, located).
//! Run: `RUSTC_BOOTSTRAP=1 cargo fuzz run catalog` from fuzz/.
#![no_main]

use libfuzzer_sys::fuzz_target;
use modarm::diag::Source;

mod common;

const ARM6: &str = include_str!("../../schemes/arm6.ron");

fuzz_target!(|data: &[u8]| {
    let source = match Source::from_bytes("fuzz.ron", data.to_vec()) {
        Ok(s) => s,
        Err(r) => return common::located(&r),
    };
    match modarm::catalog::load(&source) {
        Err(r) => common::located(&r),
        Ok(c) => {
            let _ = ron::ser::to_string(&c);
            match modarm::scheme::load(&Source::new("arm6.ron", ARM6), &c) {
                Err(r) => common::located(&r),
                Ok(s) => common::accepted(&c, &s),
            }
        }
    }
});
