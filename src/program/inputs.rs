//! Simulated digital inputs for the dry run. Without a script, `WAIT IN`
//! gets the awaited state at once and `IF IN` reads OFF. A script (text,
//! one change per line: `TIME IN N ON|OFF`, `;` or `#` comments) sets the
//! state of input N from TIME seconds into the run.

use crate::codes::Code;
use crate::diag::{Diagnostic, Report, Source};

/// Latest scripted change (s): 1,000,000 s, about 11.6 days, longer than
/// any dry run.
pub const MAX_TIME: f64 = 1_000_000.0;

/// Scripted input changes, sorted by time.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Inputs {
    changes: Vec<(f64, u32, bool)>,
}

impl Inputs {
    /// Parses a script; the error is the first problem as `line N: ...`.
    pub fn parse(text: &str) -> Result<Inputs, String> {
        Inputs::read(&Source::new("", text)).map_err(|r| {
            let d = &r.items[0];
            let (l, _) = r.source.line_col(d.span.as_ref().map_or(0, |s| s.start));
            format!("line {l}: [{}] {}", d.code, d.message)
        })
    }

    /// Parses a script with a located diagnostic for every bad line.
    pub fn read(source: &Source) -> Result<Inputs, Report> {
        let text = &*source.text;
        let mut changes = Vec::new();
        let mut items = Vec::new();
        let mut offset = 0;
        for raw in text.split_inclusive('\n') {
            let start = offset;
            offset += raw.len();
            let line = raw.split([';', '#']).next().unwrap_or("").trim_end();
            // Words with their byte ranges in the text.
            let mut words = Vec::new();
            let mut at = 0;
            for w in line.split_whitespace() {
                let i = at + line[at..].find(w).unwrap_or(0);
                words.push((w, start + i..start + i + w.len()));
                at = i + w.len();
            }
            if words.is_empty() {
                continue;
            }
            let whole = words[0].1.start..words[words.len() - 1].1.end;
            if words.len() != 4 || !words[1].0.eq_ignore_ascii_case("IN") {
                items.push(
                    Diagnostic::error(Code::E0410, format!("expected `TIME IN N ON|OFF`, found `{}`", line.trim()))
                        .at(whole)
                        .label("here")
                        .help("one change per line, e.g. `2.5 IN 3 ON` (seconds, input 1..64, ON or OFF)"),
                );
                continue;
            }
            let (tw, ts) = &words[0];
            let t = tw.parse::<f64>().ok().filter(|t| (0.0..=MAX_TIME).contains(t));
            if t.is_none() {
                items.push(
                    Diagnostic::error(Code::E0411, format!("`{tw}` is not a time in 0..{MAX_TIME} s"))
                        .at(ts.clone())
                        .label("time")
                        .help(format!("a time is a finite number of seconds from the start, 0..{MAX_TIME}")),
                );
            }
            let (nw, ns) = &words[2];
            let n = nw.parse::<u32>().ok().filter(|i| (1..=64).contains(i));
            if n.is_none() {
                items.push(
                    Diagnostic::error(Code::E0412, format!("`{nw}` is not an input number 1..64"))
                        .at(ns.clone())
                        .label("input")
                        .help("inputs are numbered 1..64, as in `WAIT IN n`"),
                );
            }
            let (lw, ls) = &words[3];
            let on = match lw.to_ascii_uppercase().as_str() {
                "ON" => Some(true),
                "OFF" => Some(false),
                _ => {
                    items.push(
                        Diagnostic::error(Code::E0410, format!("expected ON or OFF, found `{lw}`"))
                            .at(ls.clone())
                            .label("level")
                            .help("the new state of the input: ON or OFF"),
                    );
                    None
                }
            };
            if let (Some(t), Some(n), Some(on)) = (t, n, on) {
                changes.push((t, n, on));
            }
        }
        if !items.is_empty() {
            return Err(Report::new(source.clone(), items));
        }
        changes.sort_by(|a, b| a.0.total_cmp(&b.0));
        Ok(Inputs { changes })
    }

    /// True when input `n` is scripted at all.
    pub fn scripted(&self, n: u32) -> bool {
        self.changes.iter().any(|c| c.1 == n)
    }

    /// State of input `n` at time `t` (OFF before its first change).
    pub fn state(&self, n: u32, t: f64) -> bool {
        self.changes.iter().rev().find(|c| c.1 == n && c.0 <= t).is_some_and(|c| c.2)
    }

    /// Seconds from `t` until input `n` is `on` (0 if it is already);
    /// None if that never happens. Unscripted inputs arrive at once.
    pub fn wait(&self, n: u32, on: bool, t: f64) -> Option<f64> {
        if !self.scripted(n) || self.state(n, t) == on {
            return Some(0.0);
        }
        self.changes.iter().find(|c| c.1 == n && c.0 > t && c.2 == on).map(|c| c.0 - t)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scripted_waits() {
        let i = Inputs::parse("; part sensor\n2 IN 3 ON\n5 in 3 off\n").unwrap();
        assert_eq!(i.wait(3, true, 0.0), Some(2.0));
        assert_eq!(i.wait(3, false, 3.0), Some(2.0));
        assert_eq!(i.wait(3, true, 6.0), None);
        assert_eq!(i.wait(4, true, 0.0), Some(0.0));
        assert!(i.state(3, 2.5));
        assert!(Inputs::parse("2 OUT 3 ON").is_err());
    }

    #[test]
    fn every_bad_line_is_located() {
        let r =
            Inputs::read(&Source::new("in.txt", "1 IN 3 ON\nNaN IN 0 ON ; x\n1e300 IN 2 MAYBE\n2 IN 3\n")).unwrap_err();
        let got: Vec<_> = r
            .items
            .iter()
            .map(|d| {
                let (l, c) = r.source.line_col(d.span.clone().unwrap().start);
                (d.code, l, c)
            })
            .collect();
        assert_eq!(
            got,
            vec![
                (Code::E0411, 2, 1),
                (Code::E0412, 2, 8),
                (Code::E0411, 3, 1),
                (Code::E0410, 3, 12),
                (Code::E0410, 4, 1)
            ]
        );
        assert!(Inputs::parse("-1 IN 3 ON").is_err());
        assert!(Inputs::parse("inf IN 3 ON").is_err());
        assert!(Inputs::parse("1000000 IN 3 ON").is_ok());
    }
}
