//! The program front end never panics, whatever it is fed, and every span
//! it reports lies inside the text.

use modarm::program::{compile, CheckEnv, Positions};
use proptest::prelude::*;

fn spans_ok(text: &str) {
    let positions = Positions::default();
    for env in [CheckEnv::default(), CheckEnv { dof: Some(6), positions: Some(&positions) }] {
        let (_, diags) = compile(text, env);
        for d in diags {
            if let Some(s) = d.span {
                assert!(s.start <= s.end && s.end <= text.len(), "{s:?} outside {} bytes", text.len());
                assert!(text.is_char_boundary(s.start) && text.is_char_boundary(s.end));
            }
        }
    }
}

/// Fragments of real programs, so the generator reaches deep into the parser.
fn fragment() -> impl Strategy<Value = String> {
    prop::sample::select(vec![
        "MOVEJ ",
        "MOVEL ",
        "MOVE JOINT J2 ",
        "MOVE WORLD DX ",
        "APPRO ",
        "DEPARTS ",
        "HOME",
        "SPEED ",
        "1/4",
        "3/4",
        "FOR i = 1 TO 3",
        "LOOP 2",
        "IF IN 1 ON THEN",
        "ELSE",
        "END",
        "SUB s",
        "CALL s",
        "COORD P[3]",
        "POINT p = J(",
        "W(",
        ")",
        "(",
        "[",
        "]",
        "P[i+1]",
        ",",
        "-",
        "+",
        "*",
        "/",
        "\"txt\"",
        "\"",
        "; c",
        "\n",
        " ",
        "12",
        ".5",
        "é",
        "@",
        "WAIT IN 2 OFF TIMEOUT ",
        "GRIP OPEN",
        "PRINT ",
        "DELAY ",
        "STOP",
        "USES \"x.ron\"",
        "p",
        "i",
        "J9",
    ])
    .prop_map(str::to_string)
}

proptest! {
    #![proptest_config(crate::common::props(512))]

    #[test]
    fn arbitrary_strings_never_panic(text in "\\PC{0,200}") {
        spans_ok(&text);
    }

    #[test]
    fn arbitrary_bytes_never_panic(bytes in prop::collection::vec(any::<u8>(), 0..300)) {
        spans_ok(&String::from_utf8_lossy(&bytes));
    }

    #[test]
    fn program_like_text_never_panics(parts in prop::collection::vec(fragment(), 0..60)) {
        spans_ok(&parts.concat());
    }
}

#[test]
fn deep_nesting_is_an_error_not_a_stack_overflow() {
    let text = format!("DELAY {}1{}\nDELAY {}1\n", "(".repeat(100_000), ")".repeat(100_000), "-".repeat(100_000));
    let (_, diags) = compile(&text, CheckEnv::default());
    assert!(diags.iter().any(|d| d.message.contains("nested too deeply")));
    let blocks = "LOOP 1\n".repeat(20_000);
    let (_, diags) = compile(&blocks, CheckEnv::default());
    assert_eq!(diags.len(), 20_000);
}

#[test]
fn long_operator_chains_are_an_error_not_a_stack_overflow() {
    // A left-deep tree as deep as the chain is long: 100,000 terms.
    for op in ["+", "*", "-", "/"] {
        let text = format!(
            "DELAY 1{}\nFOR i = 1 TO 2\n DELAY i{}\nEND\n",
            format!("{op}1").repeat(100_000),
            "+i".repeat(100_000)
        );
        let (_, diags) = compile(&text, CheckEnv::default());
        assert!(diags.iter().any(|d| d.message == "expression too long"), "{op}");
        assert!(diags.iter().all(|d| d.span.is_some()));
    }
    // At the bound: parsed and evaluated.
    let text = format!("DELAY 0{}\n", "+0".repeat(256));
    let (_, diags) = compile(&text, CheckEnv::default());
    assert!(diags.is_empty(), "{diags:?}");
}
