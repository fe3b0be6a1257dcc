//! Reading RON files into typed data with located diagnostics: syntax
//! errors, unknown fields and wrong types all get file:line:col and a code.

use crate::codes::Code;
use serde::de::DeserializeOwned;

use crate::diag::{Diagnostic, Report, Source};

/// Parses `source` as a `T`; any failure is a located diagnostic.
pub fn parse<T: DeserializeOwned>(source: &Source) -> Result<T, Report> {
    ron::Options::default()
        .with_default_extension(ron::extensions::Extensions::IMPLICIT_SOME)
        .from_str::<T>(&source.text)
        .map_err(|e| Report::new(source.clone(), vec![diagnostic(source, &e)]))
}

/// Turns ron's error into a diagnostic with a stable code and a caret.
fn diagnostic(source: &Source, e: &ron::error::SpannedError) -> Diagnostic {
    use ron::Error as E;
    let offset = source.offset(e.position.line, e.position.col);
    let end = token_end(&source.text, offset);
    let (code, message, help): (Code, String, Option<String>) = match &e.code {
        E::NoSuchStructField { expected, found, .. } => {
            (Code::E0102, format!("unknown field `{found}`"), Some(format!("expected one of {}", list(expected))))
        }
        E::MissingStructField { field, outer } => (
            Code::E0103,
            format!("missing field `{field}`{}", outer.as_ref().map(|o| format!(" in `{o}`")).unwrap_or_default()),
            Some(format!("add `{field}: ...`")),
        ),
        E::DuplicateStructField { field, .. } => {
            (Code::E0104, format!("field `{field}` is given twice"), Some("keep one of them".into()))
        }
        E::NoSuchEnumVariant { expected, found, .. } => {
            (Code::E0105, format!("unknown variant `{found}`"), Some(format!("expected one of {}", list(expected))))
        }
        E::InvalidValueForType { expected, found } => {
            (Code::E0106, format!("expected {expected}, found {found}"), None)
        }
        E::ExpectedDifferentLength { expected, found } => {
            (Code::E0106, format!("expected {expected}, found {found} elements"), None)
        }
        E::Message(m) => (Code::E0106, m.clone(), None),
        E::Eof => (Code::E0101, "unexpected end of file".into(), Some("a bracket or parenthesis is not closed".into())),
        other => {
            let text = other.to_string();
            // ron says "Expected integer" etc. for a value of the wrong type.
            let typed = ["integer", "float", "boolean", "string", "char", "option", "unit", "array", "map"]
                .iter()
                .any(|t| text.to_ascii_lowercase().starts_with(&format!("expected {t}")));
            if typed {
                (Code::E0106, format!("wrong type: {}", lower_first(&text)), None)
            } else {
                (Code::E0101, format!("syntax error: {}", lower_first(&text)), None)
            }
        }
    };
    // ron points just past an unknown field's name: point at the name itself.
    let (offset, end) = match &e.code {
        E::NoSuchStructField { found, .. } => {
            match source.text[..offset.min(source.text.len())].rfind(found.as_str()) {
                Some(i) => (i, i + found.len()),
                None => (offset, end),
            }
        }
        _ => (offset, end),
    };
    let mut d = Diagnostic::error(code, message).at(offset..end).label("here");
    if let Some(h) = help {
        d = d.help(h);
    }
    d
}

fn list(names: &[&str]) -> String {
    names.iter().map(|n| format!("`{n}`")).collect::<Vec<_>>().join(", ")
}

/// End of the identifier or number starting at `offset` (at least 1 byte).
fn token_end(text: &str, offset: usize) -> usize {
    let rest = &text[offset.min(text.len())..];
    let n = rest
        .char_indices()
        .find(|(_, c)| !(c.is_alphanumeric() || *c == '_' || *c == '.' || *c == '-'))
        .map_or(rest.len(), |(i, _)| i);
    offset + n.max(1).min(rest.len())
}

fn lower_first(s: &str) -> String {
    let mut c = s.chars();
    match c.next() {
        Some(f) => f.to_lowercase().chain(c).collect(),
        None => String::new(),
    }
}
