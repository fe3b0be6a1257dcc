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
    // As the commands load it: a cell, so the home-pose rules run too.
    let catalog = modarm::catalog::default_catalog();
    match modarm::cell::Cell::load(&source, catalog) {
        Err(modarm::cell::CellError::Invalid(r)) => common::located(&r),
        Err(modarm::cell::CellError::Chain(e)) => panic!("accepted, then the chain failed unlocated: {e}"),
        Ok(cell) => common::accepted(&cell.catalog, &cell.scheme),
    }
    if let Err(r) = modarm::scheme::decode(&source) {
        common::located(&r);
    }
});
