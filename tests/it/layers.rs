//! The library's layers point down only: every `crate::` path in a module
//! of src/ names a module on a lower line of the layer list in
//! ARCHITECTURE.md ("## Layers"), so the documented order cannot drift from
//! the code. The few imports still pointing up are named in that section
//! (`a -> b`) and tolerated until they move.

use crate::common;
use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

/// The section's layer block (top layer first, one line each) and the
/// tolerated upward imports.
fn layers() -> (BTreeMap<String, usize>, BTreeSet<(String, String)>) {
    let doc = std::fs::read_to_string(common::root().join("ARCHITECTURE.md")).expect("ARCHITECTURE.md");
    let section = doc.split("\n## Layers\n").nth(1).expect("ARCHITECTURE.md has a `## Layers` section");
    let section = section.split("\n## ").next().unwrap_or(section);
    let block = section.split("```").nth(1).expect("the layer list is a fenced block");
    let lines: Vec<&str> = block.lines().skip(1).filter(|l| !l.trim().is_empty()).collect();
    let mut rank = BTreeMap::new();
    for (k, line) in lines.iter().enumerate() {
        for m in line.split_whitespace() {
            // The top line is highest: rank by distance from the bottom.
            assert!(rank.insert(m.to_string(), lines.len() - k).is_none(), "{m} is listed twice");
        }
    }
    let mut tolerated = BTreeSet::new();
    for quoted in section.split('`').skip(1).step_by(2) {
        if let Some((a, b)) = quoted.split_once(" -> ") {
            tolerated.insert((a.trim().to_string(), b.trim().to_string()));
        }
    }
    (rank, tolerated)
}

/// The top-level modules of src/ (files and folders, not lib.rs/main.rs),
/// each once even when it is both `NAME.rs` and `NAME/`.
fn modules() -> Vec<String> {
    let mut out = BTreeSet::new();
    for e in std::fs::read_dir(common::root().join("src")).expect("src/") {
        let p = e.expect("entry").path();
        let name = p.file_stem().unwrap().to_string_lossy().to_string();
        if p.is_dir() || (p.extension().is_some_and(|x| x == "rs") && name != "lib" && name != "main") {
            out.insert(name);
        }
    }
    out.into_iter().collect()
}

/// Every source file of module `m`: `src/m.rs` and everything under `src/m/`.
fn module_files(src: &Path, m: &str) -> Vec<std::path::PathBuf> {
    let mut files = Vec::new();
    let file = src.join(format!("{m}.rs"));
    if file.is_file() {
        files.push(file);
    }
    let dir = src.join(m);
    if dir.is_dir() {
        rust_files(&dir, &mut files);
    }
    files
}

fn rust_files(p: &Path, out: &mut Vec<std::path::PathBuf>) {
    if p.is_dir() {
        for e in std::fs::read_dir(p).expect("dir") {
            rust_files(&e.expect("entry").path(), out);
        }
    } else if p.extension().is_some_and(|x| x == "rs") {
        out.push(p.to_path_buf());
    }
}

/// The top-level modules named by `crate::NAME` in `text` (comments left
/// out), with the line of each; a `crate::{..}` group may span lines and
/// nest (`crate::{a::{X, Y}, b}` names `a` and `b`).
fn crate_paths(text: &str) -> Vec<(usize, String)> {
    // Comments blanked out, offsets kept, so a line number is a count of
    // newlines.
    let code: String = text
        .lines()
        .map(|l| match l.find("//") {
            Some(c) => format!("{}{}", &l[..c], " ".repeat(l.len() - c)),
            None => l.to_string(),
        })
        .collect::<Vec<_>>()
        .join("\n");
    let line_of = |at: usize| code[..at].matches('\n').count() + 1;
    let ident =
        |s: &str| -> String { s.trim_start().chars().take_while(|c| c.is_alphanumeric() || *c == '_').collect() };
    let mut out = Vec::new();
    for (i, _) in code.match_indices("crate::") {
        if code[..i].ends_with(|c: char| c.is_alphanumeric() || c == '_') {
            continue; // `modarm_crate::` and the like
        }
        let start = i + "crate::".len();
        let rest = &code[start..];
        let Some(group) = rest.strip_prefix('{') else {
            let name = ident(rest);
            if !name.is_empty() {
                out.push((line_of(i), name));
            }
            continue;
        };
        // The names at depth 1 of the group, each at its own line.
        let (mut depth, mut item) = (1, start + 1);
        for (k, c) in group.char_indices() {
            let at = start + 1 + k;
            match c {
                '{' => depth += 1,
                '}' | ',' if depth == 1 => {
                    let name = ident(&code[item..at]);
                    if !name.is_empty() {
                        let lead = code[item..at].len() - code[item..at].trim_start().len();
                        out.push((line_of(item + lead), name));
                    }
                    item = at + 1;
                    if c == '}' {
                        break;
                    }
                }
                '}' => depth -= 1,
                _ => {}
            }
        }
    }
    out
}

#[test]
fn every_module_has_a_layer() {
    let (rank, _) = layers();
    let missing: Vec<String> = modules().into_iter().filter(|m| !rank.contains_key(m)).collect();
    assert!(missing.is_empty(), "src/ modules missing from ARCHITECTURE.md's layer list: {missing:?}");
}

#[test]
fn imports_point_down_only() {
    let (rank, tolerated) = layers();
    let src = common::root().join("src");
    let mut wrong = Vec::new();
    for m in modules() {
        let Some(&own) = rank.get(&m) else { continue };
        for f in module_files(&src, &m) {
            let text = std::fs::read_to_string(&f).expect("source");
            for (line, to) in crate_paths(&text) {
                if to == m || tolerated.contains(&(m.clone(), to.clone())) {
                    continue;
                }
                match rank.get(&to) {
                    Some(&r) if r < own => {}
                    _ => wrong.push(format!(
                        "{}:{line}: {m} imports {to}",
                        f.strip_prefix(common::root()).unwrap_or(&f).display()
                    )),
                }
            }
        }
    }
    assert!(wrong.is_empty(), "imports that do not point down the layers of ARCHITECTURE.md:\n{}", wrong.join("\n"));
}

#[test]
fn the_path_scanner_reads_groups_and_skips_comments() {
    let text = "use crate::kinematics::Chain;\n// crate::cli is a comment\nuse crate::{diag::Num, exit};\nlet x = modarm_crate::y;\n";
    let names: Vec<String> = crate_paths(text).into_iter().map(|(_, n)| n).collect();
    assert_eq!(names, ["kinematics", "diag", "exit"]);
    // A group over several lines, nested, with a comment inside.
    let text = "use crate::{\n    codes::{Code, Severity},\n    // cli::Nothing,\n    job::Job,\n};\n";
    assert_eq!(crate_paths(text), [(2, "codes".to_string()), (4, "job".to_string())]);
}
