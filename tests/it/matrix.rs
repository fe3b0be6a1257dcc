//! The 3-row matrix: decode(encode(s)) == s over generated schemes.

use crate::common;
use modarm::catalog::default_catalog;
use modarm::kinematics::Chain;
use modarm::scheme::matrix::Matrix;
use modarm::scheme::{ModuleRef, Scheme};
use proptest::prelude::*;

/// Realisable module columns: an optional linear base, then rotation
/// modules and extension links on places their parent has.
fn columns() -> impl Strategy<Value = Vec<ModuleRef>> {
    (any::<bool>(), prop::collection::vec((any::<bool>(), 1u8..=4, 1u8..=4), 1..10)).prop_map(|(linear, rest)| {
        let mut out = Vec::new();
        let mut parent_places = 5u8; // the base
        if linear {
            out.push(ModuleRef { kind: 3, place: 1, orientation: 1 });
            parent_places = 4;
        }
        for (ext, place, orientation) in rest {
            let kind = if ext { 2 } else { 1 };
            let place = 1 + (place - 1) % parent_places;
            out.push(ModuleRef { kind, place, orientation });
            parent_places = if kind == 2 { 1 } else { 4 };
        }
        out
    })
}

proptest! {
    #![proptest_config(crate::common::props(256))]

    #[test]
    fn decode_of_encode_is_identity(cols in columns()) {
        let scheme = Scheme::from_modules("p", cols);
        let text = Matrix::of(&scheme).to_string();
        let decoded = Scheme::from_modules("p", Matrix::parse(&text).expect("parses").columns);
        prop_assert_eq!(&decoded, &scheme);
        // The RON that `decode` prints reads back as the same scheme.
        let ron = modarm::scheme::to_ron(&decoded);
        let back = modarm::scheme::parse(&modarm::diag::Source::new("d.ron", ron)).expect("reads back");
        prop_assert_eq!(&back, &scheme);
        // And it compiles into a chain.
        prop_assert!(Chain::build(&default_catalog(), &scheme).is_ok());
    }

    #[test]
    fn matrix_parser_never_panics(text in ".{0,200}") {
        let _ = Matrix::parse(&text);
    }
}

#[test]
fn every_example_round_trips() {
    for path in common::example_schemes() {
        let text = std::fs::read_to_string(&path).expect("read");
        let s = modarm::scheme::parse(&modarm::diag::Source::new("x", text)).expect("parses");
        let m = Matrix::parse(&Matrix::of(&s).to_string()).expect("matrix");
        assert_eq!(m.columns, s.modules, "{}", path.display());
    }
}
