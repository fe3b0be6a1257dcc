//! The scheme as the paper's 3-row integer matrix: row 1 module types,
//! row 2 attachment places, row 3 orientations; one column per module.

use crate::codes::Code;
use std::fmt;

use super::{ModuleRef, Scheme};

/// Where and why a matrix text could not be read.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{message}")]
pub struct MatrixError {
    pub code: Code,
    pub message: String,
    /// 1-based line of the offending text (0 = the whole text).
    pub line: usize,
    /// 1-based column (character) in that line.
    pub col: usize,
    /// Byte range in the text, for carets.
    pub span: std::ops::Range<usize>,
    pub help: String,
}

/// The three rows of a scheme.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Matrix {
    pub columns: Vec<ModuleRef>,
}

/// Where each entry of a parsed matrix stands in its text: per column, the
/// byte ranges of its type, place and orientation.
pub type EntrySpans = Vec<[std::ops::Range<usize>; 3]>;

impl Matrix {
    pub fn of(scheme: &Scheme) -> Matrix {
        Matrix { columns: scheme.modules.clone() }
    }

    /// [`Matrix::parse`], with where each entry stands.
    pub fn parse_located(text: &str) -> Result<(Matrix, EntrySpans), Vec<MatrixError>> {
        let m = Matrix::parse(text)?;
        // Parsed: three content rows of one entry per column.
        let mut rows: Vec<Vec<std::ops::Range<usize>>> = Vec::new();
        let mut offset = 0;
        for raw in text.split_inclusive('\n') {
            let content = raw.split('#').next().unwrap_or("").trim_end_matches(['\n', '\r']);
            if !content.trim().is_empty() {
                rows.push(tokens(content).map(|(start, tok)| offset + start..offset + start + tok.len()).collect());
            }
            offset += raw.len();
        }
        let spans =
            (0..m.columns.len()).map(|c| [rows[0][c].clone(), rows[1][c].clone(), rows[2][c].clone()]).collect();
        Ok((m, spans))
    }

    pub fn rows(&self) -> [Vec<u8>; 3] {
        [
            self.columns.iter().map(|c| c.kind).collect(),
            self.columns.iter().map(|c| c.place).collect(),
            self.columns.iter().map(|c| c.orientation).collect(),
        ]
    }

    /// Reads three lines of space-separated integers. Blank lines and `#`
    /// comments are skipped. Every problem is reported, not only the first.
    pub fn parse(text: &str) -> Result<Matrix, Vec<MatrixError>> {
        let mut errors = Vec::new();
        let mut rows: Vec<(usize, Vec<u8>)> = Vec::new();
        let mut offset = 0;
        let mut last_line = (1, 0..0);
        for (i, raw) in text.split_inclusive('\n').enumerate() {
            let line_start = offset;
            offset += raw.len();
            let content = raw.split('#').next().unwrap_or("").trim_end_matches(['\n', '\r']);
            last_line = (i + 1, line_start..line_start + content.len());
            if content.trim().is_empty() {
                continue;
            }
            let mut row = Vec::new();
            for (start, tok) in tokens(content) {
                let span = line_start + start..line_start + start + tok.len();
                let col = content[..start].chars().count() + 1;
                match tok.parse::<u8>() {
                    Ok(v) => row.push(v),
                    Err(_) => errors.push(MatrixError {
                        code: Code::E0201,
                        message: format!("`{tok}` is not a module number"),
                        line: i + 1,
                        col,
                        span,
                        help: "matrix entries are small non-negative integers, e.g. `1 1 2`".into(),
                    }),
                }
            }
            rows.push((i + 1, row));
        }
        if rows.len() != 3 {
            let (line, span) = match rows.get(3) {
                Some((l, _)) => (*l, line_span(text, *l)),
                None => last_line,
            };
            errors.push(MatrixError {
                code: Code::E0202,
                message: format!("a scheme matrix has 3 rows, found {}", rows.len()),
                line,
                col: 1,
                span,
                help: "write row 1 (module types), row 2 (places) and row 3 (orientations), one per line".into(),
            });
        } else {
            let n = rows[0].1.len();
            for (line, row) in &rows[1..] {
                if row.len() != n && errors.is_empty() {
                    errors.push(MatrixError {
                        code: Code::E0203,
                        message: format!("row {line} has {} entries, row 1 has {n}", row.len()),
                        line: *line,
                        col: 1,
                        span: line_span(text, *line),
                        help: "every row has one entry per module".into(),
                    });
                }
            }
            if n == 0 && errors.is_empty() {
                errors.push(MatrixError {
                    code: Code::E0204,
                    message: "the matrix has no modules".into(),
                    line: rows[0].0,
                    col: 1,
                    span: line_span(text, rows[0].0),
                    help: "a scheme has at least one module".into(),
                });
            }
        }
        if !errors.is_empty() {
            return Err(errors);
        }
        let columns = (0..rows[0].1.len())
            .map(|c| ModuleRef { kind: rows[0].1[c], place: rows[1].1[c], orientation: rows[2].1[c] })
            .collect();
        Ok(Matrix { columns })
    }
}

impl fmt::Display for Matrix {
    /// Three lines of space-separated integers.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for row in self.rows() {
            let line: Vec<String> = row.iter().map(u8::to_string).collect();
            writeln!(f, "{}", line.join(" "))?;
        }
        Ok(())
    }
}

fn tokens(line: &str) -> impl Iterator<Item = (usize, &str)> {
    let mut out = Vec::new();
    let mut start = None;
    for (i, ch) in line.char_indices() {
        let sep = ch.is_whitespace() || ch == ',';
        match (sep, start) {
            (false, None) => start = Some(i),
            (true, Some(s)) => {
                out.push((s, &line[s..i]));
                start = None;
            }
            _ => {}
        }
    }
    if let Some(s) = start {
        out.push((s, &line[s..]));
    }
    out.into_iter()
}

fn line_span(text: &str, line: usize) -> std::ops::Range<usize> {
    let mut offset = 0;
    for (i, raw) in text.split_inclusive('\n').enumerate() {
        if i + 1 == line {
            return offset..offset + raw.trim_end().len();
        }
        offset += raw.len();
    }
    text.len()..text.len()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_three_rows() {
        let m = Matrix::parse("1 1 2\n1 2 1\n1 1 3\n").unwrap();
        assert_eq!(m.columns.len(), 3);
        assert_eq!(m.columns[2], ModuleRef { kind: 2, place: 1, orientation: 3 });
        assert_eq!(m.to_string(), "1 1 2\n1 2 1\n1 1 3\n");
    }

    #[test]
    fn reports_every_bad_entry_with_its_column() {
        let errs = Matrix::parse("1 x 2\n1 2 -1\n1 1 3\n").unwrap_err();
        assert_eq!(errs.len(), 2);
        assert_eq!((errs[0].line, errs[0].col, errs[0].code), (1, 3, Code::E0201));
        assert_eq!((errs[1].line, errs[1].col), (2, 5));
    }

    #[test]
    fn wrong_row_count_and_ragged_rows() {
        assert_eq!(Matrix::parse("1 1\n1 1\n").unwrap_err()[0].code, Code::E0202);
        assert_eq!(Matrix::parse("1 1\n1\n1 1\n").unwrap_err()[0].code, Code::E0203);
    }
}
