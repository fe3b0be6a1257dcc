//! The registry of codes and problem kinds (src/codes.rs) is the only
//! place they are spelled, and GRAMMAR.md's tables are the registry.
//! `MODARM_UPDATE_DOCS=1 cargo test codes_table` rewrites the tables.

use std::path::{Path, PathBuf};

use modarm::codes::{Code, ProblemKind};

use crate::common::root;

const BEGIN: &str = "<!-- codes:begin -->\n";
const END: &str = "<!-- codes:end -->";

#[test]
fn the_codes_table_in_grammar_md_is_the_registry() {
    let path = root().join("GRAMMAR.md");
    let text = std::fs::read_to_string(&path).unwrap();
    let a = text.find(BEGIN).expect("GRAMMAR.md has the codes:begin marker") + BEGIN.len();
    let b = a + text[a..].find(END).expect("GRAMMAR.md has the codes:end marker");
    let want = modarm::codes::markdown();
    if std::env::var_os("MODARM_UPDATE_DOCS").is_some_and(|v| v == "1") {
        std::fs::write(&path, format!("{}{want}{}", &text[..a], &text[b..])).unwrap();
        return;
    }
    assert!(
        text[a..b] == want,
        "GRAMMAR.md's codes table differs from src/codes.rs: rewrite it with \
         MODARM_UPDATE_DOCS=1 cargo test codes_table\n--- GRAMMAR.md\n{}\n--- registry\n{want}",
        &text[a..b]
    );
    // Every code and every kind has its row.
    for c in Code::ALL {
        assert!(want.contains(&format!("| {c} | ")), "{c}");
    }
    for k in ProblemKind::ALL {
        assert!(want.contains(&format!("| `{k}` | ")), "{k}");
    }
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// Every `E0ddd` in `text`.
fn codes_in(text: &str) -> Vec<&str> {
    let b = text.as_bytes();
    (0..b.len().saturating_sub(4))
        .filter(|&i| {
            b[i] == b'E'
                && b[i + 1] == b'0'
                && b[i + 2..i + 5].iter().all(u8::is_ascii_digit)
                && b.get(i + 5).is_none_or(|c| !c.is_ascii_alphanumeric())
                && (i == 0 || !b[i - 1].is_ascii_alphanumeric())
        })
        .map(|i| &text[i..i + 5])
        .collect()
}

/// The code spells a code only as a registry entry (`Code::E0301`): no
/// `"E0..."` string literal anywhere else in src/.
#[test]
fn no_code_literal_outside_the_registry() {
    let mut files = Vec::new();
    rust_files(&root().join("src"), &mut files);
    let registry = root().join("src/codes.rs");
    let mut found = Vec::new();
    for f in files.iter().filter(|f| **f != registry) {
        let text = std::fs::read_to_string(f).unwrap();
        for (n, line) in text.lines().enumerate() {
            if line.contains("\"E0") {
                found.push(format!("{}:{}: {}", f.display(), n + 1, line.trim()));
            }
        }
    }
    assert!(found.is_empty(), "code literals outside src/codes.rs (use `Code::E0...`):\n{}", found.join("\n"));
}

/// Every registered code is given somewhere, and every code the
/// documentation names is registered.
#[test]
fn every_code_is_used_and_every_documented_code_exists() {
    let mut files = Vec::new();
    rust_files(&root().join("src"), &mut files);
    let registry = root().join("src/codes.rs");
    let src: String = files.iter().filter(|f| **f != registry).map(|f| std::fs::read_to_string(f).unwrap()).collect();
    let unused: Vec<_> = Code::ALL.iter().filter(|c| !src.contains(&format!("Code::{c}"))).collect();
    assert!(unused.is_empty(), "registered but never given: {unused:?}");
    for doc in ["README.md", "GRAMMAR.md", "ARCHITECTURE.md"] {
        let text = std::fs::read_to_string(root().join(doc)).unwrap();
        let unknown: Vec<_> = codes_in(&text).into_iter().filter(|s| !Code::ALL.iter().any(|c| c == s)).collect();
        assert!(unknown.is_empty(), "{doc} names codes the registry does not have: {unknown:?}");
    }
}
