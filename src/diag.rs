//! Located diagnostics shared by every input format (catalogue, scheme,
//! matrix, program): a stable code, a place, what was expected.
//! Rendered like rustc through miette, or as JSON for scripts.

use std::ops::Range;
use std::sync::Arc;

use miette::{GraphicalReportHandler, GraphicalTheme, LabeledSpan, MietteDiagnostic, NamedSource};
use serde::Serialize;

/// A named text the diagnostics point into.
#[derive(Debug, Clone)]
pub struct Source {
    pub name: String,
    pub text: Arc<str>,
}

impl Source {
    pub fn new(name: impl Into<String>, text: impl Into<Arc<str>>) -> Source {
        Source { name: name.into(), text: text.into() }
    }

    /// 1-based line and column (in characters) of byte `offset`.
    pub fn line_col(&self, offset: usize) -> (usize, usize) {
        let offset = offset.min(self.text.len());
        let before = &self.text[..floor_char(&self.text, offset)];
        let line = before.matches('\n').count() + 1;
        let line_start = before.rfind('\n').map_or(0, |i| i + 1);
        (line, before[line_start..].chars().count() + 1)
    }

    /// Byte offset of 1-based `line` and `col` (characters), clamped.
    pub fn offset(&self, line: usize, col: usize) -> usize {
        let mut start = 0;
        for _ in 1..line {
            match self.text[start..].find('\n') {
                Some(i) => start += i + 1,
                None => return self.text.len(),
            }
        }
        let rest = &self.text[start..];
        let end = rest.find('\n').unwrap_or(rest.len());
        start + rest[..end].char_indices().nth(col.saturating_sub(1)).map_or(end, |(i, _)| i)
    }
}

fn floor_char(s: &str, mut i: usize) -> usize {
    while !s.is_char_boundary(i) {
        i -= 1;
    }
    i
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Severity {
    Error,
    Warning,
}

/// One problem found in a source.
#[derive(Debug, Clone, PartialEq)]
pub struct Diagnostic {
    pub code: &'static str,
    pub severity: Severity,
    pub message: String,
    /// Byte range of the offending text, when it has one.
    pub span: Option<Range<usize>>,
    /// Text under the caret.
    pub label: Option<String>,
    /// What would be valid.
    pub help: Option<String>,
    /// A place that is not a span, e.g. "matrix column 3".
    pub place: Option<String>,
}

impl Diagnostic {
    pub fn error(code: &'static str, message: impl Into<String>) -> Diagnostic {
        Diagnostic {
            code,
            severity: Severity::Error,
            message: message.into(),
            span: None,
            label: None,
            help: None,
            place: None,
        }
    }

    pub fn warning(code: &'static str, message: impl Into<String>) -> Diagnostic {
        Diagnostic { severity: Severity::Warning, ..Diagnostic::error(code, message) }
    }

    pub fn at(mut self, span: Range<usize>) -> Diagnostic {
        self.span = Some(span);
        self
    }

    pub fn label(mut self, label: impl Into<String>) -> Diagnostic {
        self.label = Some(label.into());
        self
    }

    pub fn help(mut self, help: impl Into<String>) -> Diagnostic {
        self.help = Some(help.into());
        self
    }

    pub fn place(mut self, place: impl Into<String>) -> Diagnostic {
        self.place = Some(place.into());
        self
    }
}

/// Every diagnostic of one source.
#[derive(Debug, Clone)]
pub struct Report {
    pub source: Source,
    pub items: Vec<Diagnostic>,
}

/// The JSON shape of a diagnostic (stable for scripts).
#[derive(Debug, Clone, Serialize)]
pub struct DiagnosticJson {
    pub code: &'static str,
    pub severity: Severity,
    pub message: String,
    pub file: String,
    pub line: Option<usize>,
    pub col: Option<usize>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub place: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub help: Option<String>,
}

impl Report {
    pub fn new(source: Source, items: Vec<Diagnostic>) -> Report {
        Report { source, items }
    }

    pub fn has_errors(&self) -> bool {
        self.items.iter().any(|d| d.severity == Severity::Error)
    }

    /// `file:line:col` (or `file: place`) of a diagnostic.
    pub fn location(&self, d: &Diagnostic) -> String {
        match (&d.span, &d.place) {
            (Some(span), _) => {
                let (l, c) = self.source.line_col(span.start);
                format!("{}:{l}:{c}", self.source.name)
            }
            (None, Some(place)) => format!("{}: {place}", self.source.name),
            (None, None) => self.source.name.clone(),
        }
    }

    pub fn to_json(&self) -> Vec<DiagnosticJson> {
        self.items
            .iter()
            .map(|d| {
                let lc = d.span.as_ref().map(|s| self.source.line_col(s.start));
                DiagnosticJson {
                    code: d.code,
                    severity: d.severity,
                    message: d.message.clone(),
                    file: self.source.name.clone(),
                    line: lc.map(|x| x.0),
                    col: lc.map(|x| x.1),
                    place: d.place.clone(),
                    help: d.help.clone(),
                }
            })
            .collect()
    }

    /// Human rendering: a `error[CODE]: file:line:col: message` headline
    /// (greppable), then the source snippet with a caret and the help.
    pub fn render(&self, color: bool) -> String {
        let theme = if color { GraphicalTheme::unicode() } else { GraphicalTheme::unicode_nocolor() };
        let handler = GraphicalReportHandler::new_themed(theme).with_context_lines(1);
        let named = NamedSource::new(self.source.name.clone(), self.source.text.to_string());
        let mut out = String::new();
        for d in &self.items {
            let kind = match d.severity {
                Severity::Error => "error",
                Severity::Warning => "warning",
            };
            out.push_str(&format!("{kind}[{}]: {}: {}\n", d.code, self.location(d), d.message));
            let mut m = MietteDiagnostic::new(d.message.clone()).with_severity(match d.severity {
                Severity::Error => miette::Severity::Error,
                Severity::Warning => miette::Severity::Warning,
            });
            if let Some(span) = &d.span {
                let len = span
                    .end
                    .saturating_sub(span.start)
                    .max(1)
                    .min(self.source.text.len().saturating_sub(span.start).max(1));
                m = m.with_label(LabeledSpan::new(d.label.clone(), span.start, len));
            }
            if let Some(h) = &d.help {
                m = m.with_help(h.clone());
            }
            if d.span.is_some() {
                let report = miette::Report::new(m).with_source_code(named.clone());
                let mut snippet = String::new();
                let _ = handler.render_report(&mut snippet, report.as_ref());
                // The headline above already says what miette's `× message` says.
                let start = snippet.find("╭─[").map_or(0, |i| snippet[..i].rfind('\n').map_or(0, |n| n + 1));
                out.push_str(&snippet[start..]);
            } else if let Some(h) = &d.help {
                out.push_str(&format!("  help: {h}\n"));
            }
            out.push('\n');
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_col_and_offset_agree() {
        let s = Source::new("f", "ab\ncdé f\n");
        assert_eq!(s.line_col(0), (1, 1));
        assert_eq!(s.line_col(3), (2, 1));
        let o = s.offset(2, 5);
        assert_eq!(&s.text[o..o + 1], "f");
        assert_eq!(s.line_col(o), (2, 5));
    }
}
