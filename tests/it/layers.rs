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

/// The top-level modules of src/ (files and folders, not lib.rs/main.rs).
fn modules() -> Vec<String> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(common::root().join("src")).expect("src/") {
        let p = e.expect("entry").path();
        let name = p.file_stem().unwrap().to_string_lossy().to_string();
        if p.is_dir() || (p.extension().is_some_and(|x| x == "rs") && name != "lib" && name != "main") {
            out.push(name);
        }
    }
    out.sort();
    out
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
/// out), with the line of each.
fn crate_paths(text: &str) -> Vec<(usize, String)> {
    let mut out = Vec::new();
    for (n, line) in text.lines().enumerate() {
        if line.trim_start().starts_with("//") {
            continue;
        }
        for (i, _) in line.match_indices("crate::") {
            if line[..i].ends_with(|c: char| c.is_alphanumeric() || c == '_') {
                continue; // `modarm_crate::` and the like
            }
            let rest = &line[i + "crate::".len()..];
            let names: Vec<&str> = match rest.strip_prefix('{') {
                // `crate::{a::X, b}`
                Some(group) => group.split('}').next().unwrap_or("").split(',').collect(),
                None => vec![rest],
            };
            for name in names {
                let name: String = name.trim().chars().take_while(|c| c.is_alphanumeric() || *c == '_').collect();
                if !name.is_empty() {
                    out.push((n + 1, name));
                }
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
        let mut files = Vec::new();
        let dir = src.join(&m);
        rust_files(if dir.is_dir() { &dir } else { &src }, &mut files);
        if !dir.is_dir() {
            files.retain(|f| f.file_stem().is_some_and(|s| s.to_string_lossy() == m));
        }
        for f in files {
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
}
