//! A span-keeping reader of RON text: the tree of values with the byte
//! range each one covers. serde (through `ron`) does the typed reading;
//! this tree only answers "where in the file is `modules[2].place`?", so
//! validation problems point at the exact text.

use std::ops::Range;

use crate::field_path::{FieldPath, Seg};

#[derive(Debug, Clone)]
pub struct Node {
    pub span: Range<usize>,
    pub kind: Kind,
}

#[derive(Debug, Clone)]
pub enum Kind {
    /// `Name(a: .., b: ..)`, `(a: ..)` or a map `{k: v}`.
    Fields(Vec<(String, Range<usize>, Node)>),
    /// `[..]`, `(.., ..)`, `Some(..)`, `Variant(..)`.
    Seq(Vec<Node>),
    Atom,
}

/// One step down the tree: a field or map key by name (names that are
/// data, such as a positions file's array names, included), or an item.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Step<'a> {
    Key(&'a str),
    Index(usize),
}

impl Node {
    /// The node at `path`, or the deepest node on the way to it.
    pub fn locate(&self, path: &FieldPath) -> &Node {
        self.walk(path.0.iter().map(|seg| match seg {
            Seg::Field(name) => Step::Key(name),
            Seg::Index(i) => Step::Index(*i),
        }))
    }

    /// The node `steps` lead to, or the deepest node on the way to it.
    pub fn walk<'a>(&self, steps: impl IntoIterator<Item = Step<'a>>) -> &Node {
        let mut node = self;
        for step in steps {
            match node.child(step) {
                Some(n) => node = n,
                None => break,
            }
        }
        node
    }

    /// The span of a field's name (for "unknown field"-like messages).
    pub fn field_name_span(&self, name: &str) -> Option<Range<usize>> {
        match &self.kind {
            Kind::Fields(f) => f.iter().find(|(n, _, _)| n == name).map(|(_, s, _)| s.clone()),
            _ => None,
        }
    }

    /// The first name given twice among this node's own fields or map
    /// keys, with the span of its second occurrence. serde refuses a
    /// struct field given twice, but a map keeps the last value silently.
    pub fn repeated_key(&self) -> Option<(&str, Range<usize>)> {
        let Kind::Fields(f) = &self.kind else { return None };
        let mut seen = std::collections::HashSet::new();
        f.iter().find(|(name, _, _)| !seen.insert(name.as_str())).map(|(name, span, _)| (name.as_str(), span.clone()))
    }

    fn child(&self, step: Step) -> Option<&Node> {
        match (&self.kind, step) {
            (Kind::Fields(f), Step::Key(name)) => f.iter().find(|(n, _, _)| n == name).map(|(_, _, v)| v),
            (Kind::Seq(items), Step::Index(i)) => items.get(i),
            // `Some(x)` and one-element wrappers are transparent.
            (Kind::Seq(items), Step::Key(_)) if items.len() == 1 => items[0].child(step),
            _ => None,
        }
    }
}

/// Reads RON text into a span tree; `None` if the text is not RON (the
/// typed reader reports the syntax error with its place).
pub fn parse(text: &str) -> Option<Node> {
    let mut p = Parser { s: text.as_bytes(), i: 0 };
    p.skip_ws();
    // Optional `#![enable(...)]` extension attributes.
    while p.peek() == Some(b'#') {
        while let Some(c) = p.peek() {
            p.i += 1;
            if c == b']' {
                break;
            }
        }
        p.skip_ws();
    }
    let node = p.value(0)?;
    Some(node)
}

struct Parser<'a> {
    s: &'a [u8],
    i: usize,
}

const MAX_DEPTH: usize = 128;

impl Parser<'_> {
    fn peek(&self) -> Option<u8> {
        self.s.get(self.i).copied()
    }

    fn skip_ws(&mut self) {
        loop {
            match self.peek() {
                Some(c) if c.is_ascii_whitespace() => self.i += 1,
                Some(b'/') if self.s.get(self.i + 1) == Some(&b'/') => {
                    while let Some(c) = self.peek() {
                        if c == b'\n' {
                            break;
                        }
                        self.i += 1;
                    }
                }
                Some(b'/') if self.s.get(self.i + 1) == Some(&b'*') => {
                    self.i += 2;
                    let mut depth = 1;
                    while depth > 0 && self.i < self.s.len() {
                        if self.s[self.i..].starts_with(b"*/") {
                            depth -= 1;
                            self.i += 2;
                        } else if self.s[self.i..].starts_with(b"/*") {
                            depth += 1;
                            self.i += 2;
                        } else {
                            self.i += 1;
                        }
                    }
                }
                _ => return,
            }
        }
    }

    fn ident(&mut self) -> Option<Range<usize>> {
        let start = self.i;
        if self.s[self.i..].starts_with(b"r#") {
            self.i += 2;
        }
        while let Some(c) = self.peek() {
            if c.is_ascii_alphanumeric() || c == b'_' {
                self.i += 1;
            } else {
                break;
            }
        }
        (self.i > start).then_some(start..self.i)
    }

    fn value(&mut self, depth: usize) -> Option<Node> {
        if depth > MAX_DEPTH {
            return None;
        }
        self.skip_ws();
        let start = self.i;
        match self.peek()? {
            b'[' => {
                self.i += 1;
                let items = self.items(b']', depth)?;
                Some(Node { span: start..self.i, kind: Kind::Seq(items) })
            }
            b'{' => {
                self.i += 1;
                let mut fields = Vec::new();
                loop {
                    self.skip_ws();
                    if self.peek()? == b'}' {
                        self.i += 1;
                        break;
                    }
                    let key = self.value(depth + 1)?;
                    self.skip_ws();
                    if self.peek()? != b':' {
                        return None;
                    }
                    self.i += 1;
                    let v = self.value(depth + 1)?;
                    let name = String::from_utf8_lossy(&self.s[key.span.clone()]).trim_matches('"').to_string();
                    fields.push((name, key.span, v));
                    self.comma();
                }
                Some(Node { span: start..self.i, kind: Kind::Fields(fields) })
            }
            b'(' => self.parens(start, depth),
            b'"' => {
                self.string()?;
                Some(Node { span: start..self.i, kind: Kind::Atom })
            }
            b'\'' => {
                self.i += 1;
                while let Some(c) = self.peek() {
                    self.i += 1;
                    if c == b'\\' {
                        self.i += 1;
                    } else if c == b'\'' {
                        break;
                    }
                }
                Some(Node { span: start..self.i, kind: Kind::Atom })
            }
            b'r' if matches!(self.s.get(self.i + 1), Some(b'"') | Some(b'#')) && self.raw_string() => {
                Some(Node { span: start..self.i, kind: Kind::Atom })
            }
            c if c.is_ascii_digit() || c == b'-' || c == b'+' || c == b'.' => {
                while let Some(c) = self.peek() {
                    if c.is_ascii_alphanumeric() || matches!(c, b'.' | b'-' | b'+' | b'_') {
                        self.i += 1;
                    } else {
                        break;
                    }
                }
                Some(Node { span: start..self.i, kind: Kind::Atom })
            }
            _ => {
                self.ident()?;
                self.skip_ws();
                if self.peek() == Some(b'(') {
                    let p = self.i;
                    let mut n = self.parens(p, depth)?;
                    n.span.start = start;
                    Some(n)
                } else {
                    Some(Node { span: start..self.i, kind: Kind::Atom })
                }
            }
        }
    }

    /// `( ... )`: named fields if it starts with `ident:`, else a sequence.
    fn parens(&mut self, start: usize, depth: usize) -> Option<Node> {
        self.i += 1;
        self.skip_ws();
        let save = self.i;
        let named = self.ident().is_some() && {
            self.skip_ws();
            self.peek() == Some(b':')
        };
        self.i = save;
        if !named {
            let items = self.items(b')', depth)?;
            return Some(Node { span: start..self.i, kind: Kind::Seq(items) });
        }
        let mut fields = Vec::new();
        loop {
            self.skip_ws();
            if self.peek()? == b')' {
                self.i += 1;
                break;
            }
            let name = self.ident()?;
            self.skip_ws();
            if self.peek()? != b':' {
                return None;
            }
            self.i += 1;
            let v = self.value(depth + 1)?;
            let text = String::from_utf8_lossy(&self.s[name.clone()]).trim_start_matches("r#").to_string();
            fields.push((text, name, v));
            self.comma();
        }
        Some(Node { span: start..self.i, kind: Kind::Fields(fields) })
    }

    fn items(&mut self, close: u8, depth: usize) -> Option<Vec<Node>> {
        let mut items = Vec::new();
        loop {
            self.skip_ws();
            if self.peek()? == close {
                self.i += 1;
                return Some(items);
            }
            items.push(self.value(depth + 1)?);
            self.comma();
        }
    }

    fn comma(&mut self) {
        self.skip_ws();
        if self.peek() == Some(b',') {
            self.i += 1;
        }
    }

    fn string(&mut self) -> Option<()> {
        self.i += 1;
        while let Some(c) = self.peek() {
            self.i += 1;
            match c {
                b'\\' => self.i += 1,
                b'"' => return Some(()),
                _ => {}
            }
        }
        None
    }

    fn raw_string(&mut self) -> bool {
        let mut j = self.i + 1;
        let mut hashes = 0;
        while self.s.get(j) == Some(&b'#') {
            hashes += 1;
            j += 1;
        }
        if self.s.get(j) != Some(&b'"') {
            return false;
        }
        j += 1;
        let mut close = vec![b'"'];
        close.extend(std::iter::repeat_n(b'#', hashes));
        while j < self.s.len() {
            if self.s[j..].starts_with(&close) {
                self.i = j + close.len();
                return true;
            }
            j += 1;
        }
        false
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn locates_nested_fields_and_indices() {
        let text = "Scheme(name: \"a\", // c\n modules: [(type: 1, place: 9, orientation: 1)], tool: (place: 2))";
        let tree = parse(text).unwrap();
        let p = FieldPath::field("modules").i(0).f("place");
        assert_eq!(&text[tree.locate(&p).span.clone()], "9");
        let p = FieldPath::field("tool").f("place");
        assert_eq!(&text[tree.locate(&p).span.clone()], "2");
        // A missing leaf falls back to its nearest parent.
        let p = FieldPath::field("tool").f("offset");
        assert_eq!(&text[tree.locate(&p).span.clone()], "(place: 2)");
    }

    #[test]
    fn never_panics_on_garbage() {
        for text in ["", "(", "[1, 2", "Some(", "r#\"x", "/* unclosed", "{1: }", "\"\\"] {
            let _ = parse(text);
        }
    }
}
