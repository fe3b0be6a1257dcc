//! Arbitrary bytes as a scheme file (and as a matrix for `scheme decode`):
//! a located rejection or a scheme that builds with finite kinematics.
//! Run: `RUSTC_BOOTSTRAP=1 cargo fuzz run scheme` from fuzz/ (see program.rs).
#![no_main]

use libfuzzer_sys::fuzz_target;
use modarm::diag::Source;

mod common;

fuzz_target!(|data: &[u8]| {
    let source = match Source::from_bytes("fuzz.ron", data.to_vec()) {
        Ok(s) => s,
        Err(r) => return common::located(&r),
    };
    let catalog = modarm::catalog::default_catalog();
    match modarm::scheme::load(&source, &catalog) {
        Err(r) => common::located(&r),
        Ok(s) => common::accepted(&catalog, &s),
    }
    if let Err(r) = modarm::scheme::decode(&source) {
        common::located(&r);
    }
});
