//! Located diagnostics shared by every input format (catalogue, scheme,
//! matrix, program): a stable code, a place, what was expected.
//! Rendered like rustc through miette, or as JSON for scripts.
//!
//! Reporting costs time linear in the number of diagnostics: line:col comes
//! from a line index built once per source, and each snippet is rendered
//! from a small window of the text (its lines, clipped around the caret on
//! long lines, which also keeps miette's column arithmetic in range).

use std::ops::Range;
use std::sync::{Arc, OnceLock};

use miette::{
    GraphicalReportHandler, GraphicalTheme, LabeledSpan, MietteDiagnostic, MietteError, MietteSpanContents, SourceCode,
    SourceSpan, SpanContents,
};
use serde::Serialize;

use crate::codes::Code;

/// A byte range of a text: `Range<usize>`, or the `Range<u32>` spans of a
/// program's syntax tree.
pub trait ToRange {
    fn to_range(self) -> Range<usize>;
}

impl ToRange for Range<usize> {
    fn to_range(self) -> Range<usize> {
        self
    }
}

impl ToRange for Range<u32> {
    fn to_range(self) -> Range<usize> {
        self.start as usize..self.end as usize
    }
}

/// A named text the diagnostics point into.
#[derive(Debug, Clone)]
pub struct Source {
    pub name: String,
    pub text: Arc<str>,
    /// Built on first use, shared by clones.
    index: Arc<OnceLock<LineIndex>>,
}

impl Source {
    pub fn new(name: impl Into<String>, text: impl Into<Arc<str>>) -> Source {
        Source { name: name.into(), text: text.into(), index: Arc::default() }
    }

    /// A source from raw bytes: text if they are UTF-8, else a report
    /// locating the first bad byte (line:col counted over the valid text
    /// before it).
    pub fn from_bytes(name: impl Into<String>, bytes: Vec<u8>) -> Result<Source, Box<Report>> {
        match String::from_utf8(bytes) {
            Ok(text) => Ok(Source::new(name, text)),
            Err(e) => {
                let at = e.utf8_error().valid_up_to();
                let byte = e.as_bytes()[at];
                // The lossy text keeps every byte before `at` in place, and
                // puts U+FFFD (3 bytes) where the bad sequence starts.
                let text = String::from_utf8_lossy(e.as_bytes()).into_owned();
                let source = Source::new(name, text);
                let d = Diagnostic::error(Code::E0100, format!("not UTF-8 text: byte 0x{byte:02X} at offset {at}"))
                    .at(at..at + '\u{FFFD}'.len_utf8())
                    .label("not UTF-8")
                    .help("save the file as UTF-8 text");
                Err(Box::new(Report::new(source, vec![d])))
            }
        }
    }

    fn index(&self) -> &LineIndex {
        self.index.get_or_init(|| LineIndex::new(&self.text))
    }

    /// 1-based line and column (in characters) of byte `offset`.
    pub fn line_col(&self, offset: usize) -> (usize, usize) {
        let offset = floor_char(&self.text, offset.min(self.text.len()));
        let ix = self.index();
        let line = ix.line_of(offset);
        (line + 1, ix.chars(&self.text, ix.starts[line], offset) + 1)
    }

    /// Byte offset of 1-based `line` and `col` (characters), clamped.
    pub fn offset(&self, line: usize, col: usize) -> usize {
        let ix = self.index();
        let Some(&start) = ix.starts.get(line.max(1) - 1) else { return self.text.len() };
        let end = ix.line_end(&self.text, line.max(1) - 1);
        ix.byte_at(&self.text, start, end, col.saturating_sub(1))
    }
}

fn floor_char(s: &str, mut i: usize) -> usize {
    while !s.is_char_boundary(i) {
        i -= 1;
    }
    i
}

/// Bytes per block of the continuation-byte counts.
const BLOCK: usize = 256;

/// Line starts, and the number of UTF-8 continuation bytes before each
/// block of `BLOCK` bytes: line and character column of any offset in
/// O(log n + BLOCK), however long the line.
#[derive(Debug)]
struct LineIndex {
    starts: Vec<usize>,
    cont: Vec<usize>,
}

fn is_cont(b: u8) -> bool {
    b & 0xC0 == 0x80
}

impl LineIndex {
    fn new(text: &str) -> LineIndex {
        // Counted first: a grown vector keeps up to twice the lines.
        let mut starts = Vec::with_capacity(text.bytes().filter(|b| *b == b'\n').count() + 1);
        starts.push(0);
        starts.extend(text.bytes().enumerate().filter(|(_, b)| *b == b'\n').map(|(i, _)| i + 1));
        let mut cont = Vec::with_capacity(text.len() / BLOCK + 1);
        let mut n = 0;
        for chunk in text.as_bytes().chunks(BLOCK) {
            cont.push(n);
            n += chunk.iter().filter(|b| is_cont(**b)).count();
        }
        cont.push(n);
        LineIndex { starts, cont }
    }

    /// 0-based line of byte `offset`.
    fn line_of(&self, offset: usize) -> usize {
        self.starts.partition_point(|s| *s <= offset).max(1) - 1
    }

    /// End of 0-based line `line`, before its `\n`.
    fn line_end(&self, text: &str, line: usize) -> usize {
        self.starts.get(line + 1).map_or(text.len(), |s| s - 1)
    }

    /// Characters before byte `i` (a char boundary) in the whole text.
    fn chars_before(&self, text: &str, i: usize) -> usize {
        let k = i / BLOCK;
        i - self.cont[k] - text.as_bytes()[k * BLOCK..i].iter().filter(|b| is_cont(**b)).count()
    }

    /// Characters between char boundaries `a <= b`.
    fn chars(&self, text: &str, a: usize, b: usize) -> usize {
        // A short span (a column on its line, mostly) is counted itself:
        // fewer bytes than the two block prefixes.
        if b - a <= BLOCK {
            return b - a - text.as_bytes()[a..b].iter().filter(|c| is_cont(**c)).count();
        }
        self.chars_before(text, b) - self.chars_before(text, a)
    }

    /// Byte offset of character `n` after `start`, at most `end`.
    fn byte_at(&self, text: &str, start: usize, end: usize, n: usize) -> usize {
        let target = self.chars_before(text, start) + n;
        // The last block that starts at or before the target character
        // (characters before a block start grow with the block number).
        let (mut lo, mut hi) = (0, self.cont.len() - 1);
        while lo < hi {
            let mid = (lo + hi).div_ceil(2);
            if mid * BLOCK - self.cont[mid] <= target {
                lo = mid;
            } else {
                hi = mid - 1;
            }
        }
        let p = floor_char(text, (lo * BLOCK).clamp(start, end));
        let skip = target.saturating_sub(self.chars_before(text, p));
        text[p..end].char_indices().nth(skip).map_or(end, |(j, _)| p + j)
    }
}

/// Defined beside the registry, whose problem kinds carry one.
pub use crate::codes::Severity;

/// One problem found in a source.
#[derive(Debug, Clone, PartialEq)]
pub struct Diagnostic {
    pub code: Code,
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
    pub fn error(code: Code, message: impl Into<String>) -> Diagnostic {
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

    pub fn warning(code: Code, message: impl Into<String>) -> Diagnostic {
        Diagnostic { severity: Severity::Warning, ..Diagnostic::error(code, message) }
    }

    pub fn at(mut self, span: impl ToRange) -> Diagnostic {
        self.span = Some(span.to_range());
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
    pub code: Code,
    pub severity: Severity,
    pub message: String,
    pub file: String,
    pub line: Option<usize>,
    pub col: Option<usize>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub place: Option<String>,
    /// Always present (null without one), as in every error record.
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
        let mut out = String::new();
        for d in &self.items {
            let kind = match d.severity {
                Severity::Error => "error",
                Severity::Warning => "warning",
            };
            out.push_str(&format!("{kind}[{}]: {}: {}\n", d.code, self.location(d), d.message));
            if let Some(span) = &d.span {
                // The headline above says what miette's `× message` would.
                let mut m = MietteDiagnostic::new("").with_severity(match d.severity {
                    Severity::Error => miette::Severity::Error,
                    Severity::Warning => miette::Severity::Warning,
                });
                let window = Window::new(&self.source, span.clone());
                m = m.with_label(LabeledSpan::new(d.label.clone(), window.span.start, window.span.len()));
                if let Some(h) = &d.help {
                    m = m.with_help(h.clone());
                }
                let report = miette::Report::new(m).with_source_code(window);
                let mut snippet = String::new();
                let _ = handler.render_report(&mut snippet, report.as_ref());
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

/// Lines longer than this many characters are clipped around the caret.
const SNIPPET_COLS: usize = 120;
/// Characters kept before the caret on a clipped line.
const SNIPPET_BEFORE: usize = 40;
/// A span over more lines than this is shown on its first line.
const SNIPPET_LINES: usize = 8;

/// The few lines one snippet shows, clipped, as miette's source: it maps
/// line numbers and columns back to the whole text, so the snippet reads
/// as if miette had the file.
struct Window {
    name: String,
    text: String,
    /// 0-based line of the window's first line in the whole text.
    first_line: usize,
    /// Per window line: where it starts in `text`, how many characters
    /// were clipped from its start, and whether a `…` stands for them.
    shift: Vec<(usize, usize, bool)>,
    /// The label's span in `text`.
    span: Range<usize>,
}

impl Window {
    fn new(source: &Source, span: Range<usize>) -> Window {
        let text = &*source.text;
        let ix = source.index();
        let start = floor_char(text, span.start.min(text.len()));
        let mut end = floor_char(text, span.end.clamp(start, text.len()));
        let l0 = ix.line_of(start);
        let mut l1 = ix.line_of(end.saturating_sub(1).max(start));
        if l1 > l0 + SNIPPET_LINES {
            l1 = l0;
            end = ix.line_end(text, l0).max(start);
        }
        let first = l0.saturating_sub(1);
        let last = (l1 + 1).min(ix.starts.len() - 1);
        // One horizontal cut for every line, so the columns stay aligned.
        let caret = ix.chars(text, ix.starts[l0], start);
        let from = caret.saturating_sub(SNIPPET_BEFORE);
        let mut w = String::new();
        let mut shift = Vec::new();
        let mut span_w: (Option<usize>, Option<usize>) = (None, None);
        for line in first..=last {
            let (ls, le) = (ix.starts[line], ix.line_end(text, line));
            let len = ix.chars(text, ls, le);
            let (mut a, mut b, mut lead, mut tail) = (ls, le, false, false);
            if len > SNIPPET_COLS {
                a = ix.byte_at(text, ls, le, from);
                b = ix.byte_at(text, a, le, SNIPPET_COLS);
                lead = a > ls;
                tail = b < le;
            }
            let wline = w.len();
            if lead {
                w.push('…');
            }
            let base = w.len();
            // A lone `\r` would be a line break to miette but not to us.
            w.extend(text[a..b].chars().map(|c| if c == '\r' { ' ' } else { c }));
            let wend = w.len();
            if tail {
                w.push('…');
            }
            let clipped = if lead { ix.chars(text, ls, a) } else { 0 };
            shift.push((wline, clipped, lead));
            // The span's ends on the first line reaching them.
            for (at, slot) in [(start, &mut span_w.0), (end, &mut span_w.1)] {
                if slot.is_none() && (at <= le || line == last) {
                    *slot = Some(if at <= le { base + at.clamp(a, b) - a } else { wend });
                }
            }
            if line < last || le < text.len() {
                w.push('\n');
            }
        }
        let s = span_w.0.unwrap_or(w.len());
        let e = span_w.1.unwrap_or(w.len()).max(s);
        // At least one character under the caret (miette draws nothing for
        // an empty label), as far as the text goes.
        let len = (e - s).max(1).min(w.len().saturating_sub(s).max(1));
        Window { name: source.name.clone(), text: w, first_line: first, shift, span: s..s + len }
    }
}

impl SourceCode for Window {
    fn read_span<'a>(
        &'a self,
        span: &SourceSpan,
        before: usize,
        after: usize,
    ) -> Result<Box<dyn SpanContents<'a> + 'a>, MietteError> {
        let c = self.text.as_str().read_span(span, before, after)?;
        // miette counts bytes from the window's line start; the column is
        // in characters of the whole line, like the headline's.
        let (wline, clipped, lead) = self.shift.get(c.line()).copied().unwrap_or((0, 0, false));
        let at = c.span().offset().clamp(wline, self.text.len());
        let column =
            clipped + self.text.get(wline..at).map_or(0, |t| t.chars().count()).saturating_sub(usize::from(lead));
        Ok(Box::new(MietteSpanContents::new_named(
            self.name.clone(),
            c.data(),
            *c.span(),
            c.line() + self.first_line,
            column,
            c.line_count(),
        )))
    }
}

/// A number as a message shows it: huge and tiny ones in e-notation, so
/// `1e308` is not printed as 309 digits (whole numbers up to 16 digits as
/// written).
#[derive(Debug, Clone, Copy)]
pub struct Num(pub f64);

impl std::fmt::Display for Num {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let v = self.0;
        if v.is_finite() && v != 0.0 && !(1e-4..1e16).contains(&v.abs()) {
            write!(f, "{v:e}")
        } else {
            write!(f, "{v}")
        }
    }
}

/// A measured or computed quantity as a message shows it: at most 3
/// decimals, trailing zeros dropped, never `-0` (`0.6000000000000001` is
/// `0.6`, `1e-320` is `0`, `12.000000000000002` is `12`).
#[derive(Debug, Clone, Copy)]
pub struct Dec(pub f64);

impl std::fmt::Display for Dec {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if !self.0.is_finite() {
            return write!(f, "{}", self.0);
        }
        let s = format!("{:.3}", self.0);
        let s = s.trim_end_matches('0').trim_end_matches('.');
        f.write_str(if s == "-0" { "0" } else { s })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dec_is_short_and_never_negative_zero() {
        let show = |x: f64| Dec(x).to_string();
        assert_eq!(show(0.6000000000000001), "0.6");
        assert_eq!(show(1e-320), "0");
        assert_eq!(show(-0.0), "0");
        assert_eq!(show(-0.0001), "0");
        assert_eq!(show(12.000000000000002), "12");
        assert_eq!(show(61.0), "61");
        assert_eq!(show(0.0306), "0.031");
        assert_eq!(show(-1.25), "-1.25");
        assert_eq!(show(100.0), "100");
    }

    #[test]
    fn line_col_and_offset_agree() {
        let s = Source::new("f", "ab\ncdé f\n");
        assert_eq!(s.line_col(0), (1, 1));
        assert_eq!(s.line_col(3), (2, 1));
        let o = s.offset(2, 5);
        assert_eq!(&s.text[o..o + 1], "f");
        assert_eq!(s.line_col(o), (2, 5));
    }

    /// The index agrees with counting characters from the start, across
    /// block boundaries and multi-byte characters.
    #[test]
    fn line_index_matches_a_naive_count() {
        let mut text = String::new();
        for i in 0..3000 {
            text.push(match i % 7 {
                0 => 'é',
                1 => '\n',
                2 => '→',
                3 => '𝄞',
                _ => 'a',
            });
            if i % 500 == 0 {
                text.push_str(&"x".repeat(700));
            }
        }
        let s = Source::new("f", text.clone());
        for (o, _) in text.char_indices() {
            let before = &text[..o];
            let line = before.matches('\n').count() + 1;
            let col = before[before.rfind('\n').map_or(0, |i| i + 1)..].chars().count() + 1;
            assert_eq!(s.line_col(o), (line, col), "offset {o}");
            assert_eq!(s.offset(line, col), o, "line {line} col {col}");
        }
        // Past the end of a line: its end; past the last line: the end.
        assert_eq!(s.offset(1, 10_000), text.find('\n').unwrap());
        assert_eq!(s.offset(1_000_000, 1), text.len());
    }

    fn one(text: &str, span: Range<usize>) -> String {
        let d = Diagnostic::error(Code::E0101, "bad").at(span).label("here").help("fix it");
        Report::new(Source::new("f.txt", text), vec![d]).render(false)
    }

    /// miette panics on columns past 65,535: the snippet is clipped around
    /// the caret, the headline and the snippet header keep the true column.
    #[test]
    fn a_far_column_is_clipped_not_a_panic() {
        for col in [65_535usize, 65_536, 70_000, 1_000_000] {
            let text = format!("first\n{}BOGUS rest\nlast {}\n", "é".repeat(col - 1), " ".repeat(col + 50));
            let at = text.find("BOGUS").unwrap();
            let out = one(&text, at..at + 5);
            assert!(out.starts_with(&format!("error[E0101]: f.txt:2:{col}: bad\n")), "{}", &out[..80]);
            assert!(out.contains(&format!("╭─[f.txt:2:{col}]")), "{out}");
            assert!(out.contains("BOGUS rest"), "{out}");
            assert!(out.contains("╰── here"), "{out}");
            assert!(out.lines().all(|l| l.chars().count() < 200), "{out}");
        }
    }

    /// Short lines render exactly as miette renders the whole file.
    #[test]
    fn a_short_snippet_is_unchanged() {
        let out = one("one\ntwo three\nfour\n", 8..13);
        let want = "error[E0101]: f.txt:2:5: bad\n   ╭─[f.txt:2:5]\n 1 │ one\n 2 │ two three\n   ·     ──┬──\n   ·       ╰── here\n 3 │ four\n   ╰────\n  help: fix it\n\n";
        assert_eq!(out, want);
        // A span running over many lines is shown on its first line.
        let text = "a\n".repeat(100);
        let out = one(&text, 2..150);
        assert!(out.contains("╭─[f.txt:2:1]") && out.lines().count() < 12, "{out}");
        // At the end of the text.
        let out = one("abc", 3..3);
        assert!(out.contains("╭─[f.txt:1:4]"), "{out}");
    }

    /// The window renders what miette renders from the whole text, for
    /// short lines and spans of a few lines (miette's own reading is the
    /// reference here).
    #[test]
    fn the_window_matches_miette_on_the_whole_text() {
        let text = "ab\n\ncdé fgh\n  ijk\nl\n\n\nmnop qrs\ntuv";
        let source = Source::new("f", text);
        let handler = GraphicalReportHandler::new_themed(GraphicalTheme::unicode_nocolor()).with_context_lines(1);
        let bounds: Vec<usize> = (0..=text.len()).filter(|i| text.is_char_boundary(*i)).collect();
        for (n, &a) in bounds.iter().enumerate() {
            for &b in &bounds[n..(n + 12).min(bounds.len())] {
                // miette shows an extra line after a span ending in `\n`
                // (a quirk the window does not copy).
                if text[..b].ends_with('\n') || (a == b && text[a..].starts_with('\n')) {
                    continue;
                }
                let len = (b - a).max(1).min(text.len().saturating_sub(a).max(1));
                let label = || LabeledSpan::new(Some("here".into()), a, len);
                let full = miette::Report::new(MietteDiagnostic::new("").with_label(label()))
                    .with_source_code(miette::NamedSource::new("f", text.to_string()));
                let mut want = String::new();
                let _ = handler.render_report(&mut want, full.as_ref());
                let w = Window::new(&source, a..b);
                let mine = miette::Report::new(MietteDiagnostic::new("").with_label(LabeledSpan::new(
                    Some("here".into()),
                    w.span.start,
                    w.span.len(),
                )))
                .with_source_code(w);
                let mut got = String::new();
                let _ = handler.render_report(&mut got, mine.as_ref());
                // The header's column counts characters (miette's, bytes).
                let (l, c) = source.line_col(a);
                assert!(got.contains(&format!("╭─[f:{l}:{c}]")), "span {a}..{b}: {got}");
                let body = |s: &str| s.lines().filter(|l| !l.contains("╭─[")).collect::<Vec<_>>().join("\n");
                assert_eq!(body(&got), body(&want), "span {a}..{b}");
            }
        }
    }

    /// Reporting is linear: many diagnostics cost each about the same
    /// (it was quadratic: 32,000 took over a minute).
    #[test]
    fn many_diagnostics_render_in_linear_time() {
        let n = 50_000;
        let text = "MOVJ X\n".repeat(n);
        let items = (0..n).map(|i| Diagnostic::error(Code::E0503, "unknown").at(i * 7..i * 7 + 4).label("x")).collect();
        let report = Report::new(Source::new("f", text), items);
        let t = std::time::Instant::now();
        let out = report.render(false);
        let json = report.to_json();
        assert_eq!(json[n - 1].line, Some(n));
        assert!(out.contains(&format!("f:{n}:1")));
        // Generous against load and debug builds; quadratic took minutes.
        assert!(t.elapsed().as_secs_f64() < 20.0, "{:?}", t.elapsed());
    }

    #[test]
    fn non_utf8_bytes_are_located() {
        let mut bytes = b"MOVEJ A\nDELAY 1 ; caf".to_vec();
        bytes.extend([0xC3, 0x28, b'\n', 0xFF]);
        let r = Source::from_bytes("p.prg", bytes).unwrap_err();
        assert_eq!(r.items.len(), 1);
        assert_eq!(r.items[0].code, Code::E0100);
        assert_eq!(r.location(&r.items[0]), "p.prg:2:14");
        assert!(r.render(false).contains("byte 0xC3"));
        assert!(Source::from_bytes("ok", "é".as_bytes().to_vec()).is_ok());
    }
}
