//! The call graph of a program's SUBs, walked without recursion: the
//! static analyses that need each SUB's result before its callers (or
//! after them) take their order from here, so that a call chain of any
//! length neither overflows the stack nor goes quadratic.

use std::collections::{HashMap, HashSet};

use super::ast::*;
use super::checks::visit;

/// The SUB names `body` CALLs (defined or not), in order.
pub fn called(body: &[Stmt]) -> Vec<&str> {
    let mut v = Vec::new();
    visit(body, &mut |st| {
        if let StmtKind::Call(n) = &st.kind {
            v.push(n.key.as_str());
        }
    });
    v
}

/// Every SUB `program` defines, by key, with the SUBs its body calls.
pub fn graph(program: &Program) -> HashMap<&str, Vec<&str>> {
    program.subs.iter().map(|s| (s.name.key.as_str(), called(&s.body))).collect()
}

/// Every name reachable from `roots` through `calls`, each after the names
/// it calls (callees first); a cycle is cut where it closes. Names without
/// an entry in `calls` (undefined SUBs) are included as leaves.
pub fn post_order<'k>(roots: &[&'k str], calls: &HashMap<&'k str, Vec<&'k str>>) -> Vec<&'k str> {
    let mut seen = HashSet::new();
    let mut out = Vec::new();
    let mut stack: Vec<(&str, usize)> = Vec::new();
    for &root in roots {
        if !seen.insert(root) {
            continue;
        }
        stack.push((root, 0));
        while let Some((key, next)) = stack.last_mut() {
            let callee = calls.get(key).and_then(|c| c.get(*next)).copied();
            *next += 1;
            match callee {
                Some(c) if seen.insert(c) => stack.push((c, 0)),
                Some(_) => {}
                None => {
                    out.push(*key);
                    stack.pop();
                }
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn graph_of(edges: &[(&'static str, &[&'static str])]) -> HashMap<&'static str, Vec<&'static str>> {
        edges.iter().map(|(k, v)| (*k, v.to_vec())).collect()
    }

    #[test]
    fn callees_come_first_and_each_name_once() {
        let g = graph_of(&[("a", &["b", "c"]), ("b", &["c", "d"]), ("c", &[]), ("d", &["c"])]);
        let order = post_order(&["a"], &g);
        assert_eq!(order, ["c", "d", "b", "a"]);
    }

    #[test]
    fn a_cycle_is_cut_and_an_unknown_name_is_a_leaf() {
        let g = graph_of(&[("a", &["b"]), ("b", &["a", "x"])]);
        assert_eq!(post_order(&["a"], &g), ["x", "b", "a"]);
    }

    #[test]
    fn a_long_chain_is_linear_and_does_not_recurse() {
        // 200 000 SUBs each calling the next: a recursive walk would
        // overflow the stack, a quadratic one would take hours (no clock
        // here: a loaded machine must not fail a linear walk).
        let names: Vec<String> = (0..200_000).map(|i| format!("s{i}")).collect();
        let g: HashMap<&str, Vec<&str>> = names
            .iter()
            .enumerate()
            .map(|(i, n)| (n.as_str(), names.get(i + 1).map(|m| vec![m.as_str()]).unwrap_or_default()))
            .collect();
        let order = post_order(&["s0"], &g);
        assert_eq!(order.len(), names.len());
        assert_eq!((order[0], order[order.len() - 1]), ("s199999", "s0"));
    }
}
