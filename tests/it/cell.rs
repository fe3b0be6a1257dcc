//! The cell every command loads: the home-pose rules (E0315, E0316) run
//! when a cell is built, so `scheme validate` and the commands that work
//! on a scheme report a home in collision the same, located.

use crate::common::{modarm, root};

#[test]
fn a_home_in_collision_is_the_same_located_error_in_validate_and_the_commands() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(root().join("schemes/folding.ron"))
        .unwrap()
        .replace("home: [0, 0, 0, 0]", "home: [0, 170, 170, 0]");
    let file = dir.path().join("folded.ron");
    std::fs::write(&file, &text).unwrap();
    let file = file.display().to_string();
    let line = text[..text.find("modules").unwrap()].matches('\n').count() + 1;
    let mut headlines = Vec::new();
    for args in [vec!["scheme", "validate", &file], vec!["collide", &file], vec!["fk", &file]] {
        let o = modarm().args(&args).output().unwrap();
        assert_eq!(o.status.code(), Some(1), "{args:?}");
        let err = String::from_utf8_lossy(&o.stderr).into_owned();
        let first = err.lines().find(|l| l.starts_with("error[E0315]: ")).unwrap_or_else(|| panic!("{args:?}: {err}"));
        assert!(first.starts_with(&format!("error[E0315]: {file}:")), "{first}");
        let at: usize = first[format!("error[E0315]: {file}:").len()..].split(':').next().unwrap().parse().unwrap();
        assert!(at > line, "{first}: at a module entry after `modules` (line {line})");
        headlines.push(err.lines().filter(|l| l.starts_with("error[")).map(String::from).collect::<Vec<_>>());
    }
    assert!(headlines.windows(2).all(|w| w[0] == w[1]), "{headlines:?}");
}
