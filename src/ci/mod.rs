//! The CI report formats of `check` and `scheme validate`: SARIF 2.1.0
//! ([`sarif`]), JUnit XML ([`junit`]) and GitHub Actions workflow commands
//! ([`github`]). All three render one [`Invocation`]: per input file its
//! findings (static diagnostics and the dry run's problems) and the
//! summary the human output ends with, so they carry what it reports.

pub mod github;
pub mod junit;
pub mod sarif;

use crate::codes::Code;
use crate::diag::{Report, Severity};
use crate::program::interp::Problem;

/// One error or warning of a file, in the shape every format needs.
#[derive(Debug, Clone, PartialEq)]
pub struct Finding {
    /// The stable code (`E0503`), or the problem kind (`collision`) when
    /// it has none: the `code` of the JSON records.
    pub code: String,
    pub severity: Severity,
    pub message: String,
    pub file: String,
    /// 1-based; None when the finding has no place in the text.
    pub line: Option<usize>,
    pub col: Option<usize>,
    /// A named place that is not a line (`--positions`).
    pub place: Option<String>,
    /// What would be valid.
    pub help: Option<String>,
}

impl Finding {
    /// Every diagnostic of a report.
    pub fn from_report(report: &Report) -> Vec<Finding> {
        report
            .to_json()
            .into_iter()
            .map(|d| Finding {
                code: d.code.as_str().to_string(),
                severity: d.severity,
                message: d.message,
                file: d.file,
                line: d.line,
                col: d.col,
                place: d.place,
                help: d.help,
            })
            .collect()
    }

    /// A problem of the dry run of `file`, its message as the human line
    /// words it ([`problem_text`]).
    pub fn from_problem(p: &Problem, file: &str) -> Finding {
        Finding {
            code: p.code.map_or_else(|| p.kind.as_str().to_string(), |c| c.as_str().to_string()),
            severity: p.severity,
            message: problem_text(p),
            file: file.to_string(),
            line: Some(p.line),
            col: Some(p.col),
            place: None,
            help: None,
        }
    }

    /// An error of a file that is not a place in its text (unreadable,
    /// wrong at run time).
    pub fn error(code: Code, message: impl Into<String>, file: impl Into<String>) -> Finding {
        Finding {
            code: code.as_str().to_string(),
            severity: Severity::Error,
            message: message.into(),
            file: file.into(),
            line: None,
            col: None,
            place: None,
            help: None,
        }
    }

    /// The message with its named place and help, as one text.
    pub fn text(&self) -> String {
        let mut s = match &self.place {
            Some(place) if self.line.is_none() => format!("{place}: {}", self.message),
            _ => self.message.clone(),
        };
        if let Some(h) = &self.help {
            s.push_str("\nhelp: ");
            s.push_str(h);
        }
        s
    }

    /// `file:line:col`, or the file alone.
    pub fn location(&self) -> String {
        match (self.line, self.col) {
            (Some(l), Some(c)) => format!("{}:{l}:{c}", self.file),
            (Some(l), None) => format!("{}:{l}", self.file),
            _ => self.file.clone(),
        }
    }

    /// The greppable headline of the human output:
    /// `error[CODE]: file:line:col: message`.
    pub fn headline(&self) -> String {
        format!("{}[{}]: {}: {}", severity_name(self.severity), self.code, self.location(), self.message)
    }
}

/// What a dry-run problem line says after its place: the command, the
/// message, when and how far into the move.
pub fn problem_text(p: &Problem) -> String {
    format!("`{}`: {} (t={:.2} s, {:.0}% of the move)", p.command, p.message, p.time, p.fraction * 100.0)
}

pub fn severity_name(s: Severity) -> &'static str {
    match s {
        Severity::Error => "error",
        Severity::Warning => "warning",
    }
}

/// The outcome of one input file.
#[derive(Debug, Clone, PartialEq)]
pub struct FileResult {
    pub file: String,
    pub findings: Vec<Finding>,
    /// The human output's closing lines for the file (`summary: ...`,
    /// `ok schemes/arm6.ron (...)`).
    pub summary: String,
}

impl FileResult {
    pub fn errors(&self) -> impl Iterator<Item = &Finding> {
        self.findings.iter().filter(|f| f.severity == Severity::Error)
    }

    pub fn warnings(&self) -> impl Iterator<Item = &Finding> {
        self.findings.iter().filter(|f| f.severity == Severity::Warning)
    }

    pub fn ok(&self) -> bool {
        self.errors().next().is_none()
    }
}

/// One run of a command over its files, in input order.
#[derive(Debug, Clone, Copy)]
pub struct Invocation<'a> {
    /// The command, e.g. `check` or `scheme validate`.
    pub command: &'a str,
    pub files: &'a [FileResult],
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_finding_reads_as_the_human_headline() {
        let mut f = Finding::error(Code::E0503, "unknown command `MOVJ`", "p.prg");
        assert_eq!(f.headline(), "error[E0503]: p.prg: unknown command `MOVJ`");
        (f.line, f.col, f.help) = (Some(2), Some(1), Some("did you mean `MOVEJ`?".into()));
        assert_eq!(f.headline(), "error[E0503]: p.prg:2:1: unknown command `MOVJ`");
        assert_eq!(f.text(), "unknown command `MOVJ`\nhelp: did you mean `MOVEJ`?");
        let placed = Finding { place: Some("--positions".into()), line: None, help: None, ..f };
        assert_eq!(placed.text(), "--positions: unknown command `MOVJ`");
        let r = FileResult { file: "p.prg".into(), findings: vec![placed], summary: String::new() };
        assert!(!r.ok());
    }
}
