//! Field paths such as `modules[2].place`: how a rule names the value it is
//! about (scheme, catalogue and home-pose rules), and what the span tree
//! (`ron_tree`) resolves to text. Its own module so that the reader below
//! needs nothing from the formats above it.

/// One step of a path into a RON tree.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Seg {
    Field(&'static str),
    Index(usize),
}

/// A field path such as `modules[2].place`.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct FieldPath(pub Vec<Seg>);

impl FieldPath {
    pub fn field(name: &'static str) -> FieldPath {
        FieldPath(vec![Seg::Field(name)])
    }

    pub fn f(mut self, name: &'static str) -> FieldPath {
        self.0.push(Seg::Field(name));
        self
    }

    pub fn i(mut self, index: usize) -> FieldPath {
        self.0.push(Seg::Index(index));
        self
    }
}

impl std::fmt::Display for FieldPath {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        for (k, s) in self.0.iter().enumerate() {
            match s {
                Seg::Field(n) if k == 0 => write!(f, "{n}")?,
                Seg::Field(n) => write!(f, ".{n}")?,
                Seg::Index(i) => write!(f, "[{i}]")?,
            }
        }
        Ok(())
    }
}
