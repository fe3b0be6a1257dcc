//! JUnit XML (the test-report format CI servers show): one test suite per
//! invocation, one test case per input file, a `<failure>` per error; the
//! file's summary and warnings in its `<system-out>`.

use std::fmt::Write;

use super::{FileResult, Invocation};

/// The JUnit XML document of an invocation, ending in a newline.
pub fn render(inv: &Invocation) -> String {
    let suite = format!("modarm {}", inv.command);
    let tests = inv.files.len();
    let failures = inv.files.iter().filter(|f| !f.ok()).count();
    let counts = format!("tests=\"{tests}\" failures=\"{failures}\" errors=\"0\"");
    let mut x = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    let _ = writeln!(x, "<testsuites name=\"{}\" {counts}>", attr(&suite));
    let _ = writeln!(x, "  <testsuite name=\"{}\" {counts} skipped=\"0\">", attr(&suite));
    for f in inv.files {
        case(&mut x, &suite, f);
    }
    x.push_str("  </testsuite>\n</testsuites>\n");
    x
}

fn case(x: &mut String, suite: &str, f: &FileResult) {
    let _ = writeln!(
        x,
        "    <testcase name=\"{}\" classname=\"{}\" file=\"{}\">",
        attr(&f.file),
        attr(suite),
        attr(&f.file)
    );
    for e in f.errors() {
        let _ = writeln!(
            x,
            "      <failure type=\"{}\" message=\"{}\">{}</failure>",
            attr(&e.code),
            attr(&format!("{}: {}", e.location(), e.message)),
            text(&format!("{}{}", e.headline(), e.help.as_ref().map_or(String::new(), |h| format!("\nhelp: {h}"))))
        );
    }
    let mut out: Vec<String> = f.warnings().map(|w| w.headline()).collect();
    out.push(f.summary.clone());
    let _ = writeln!(x, "      <system-out>{}</system-out>", text(&out.join("\n")));
    x.push_str("    </testcase>\n");
}

/// Character data: the markup characters escaped, and the characters XML
/// 1.0 cannot hold at all replaced by U+FFFD.
fn text(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '\t' | '\n' | '\r' => o.push(c),
            c if (c as u32) < 0x20 || c == '\u{FFFE}' || c == '\u{FFFF}' => o.push('\u{FFFD}'),
            c => o.push(c),
        }
    }
    o
}

/// An attribute value in double quotes (line breaks kept as references,
/// which attribute normalisation would otherwise turn into spaces).
fn attr(s: &str) -> String {
    text(s).replace('"', "&quot;").replace('\n', "&#10;").replace('\r', "&#13;").replace('\t', "&#9;")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn markup_and_control_characters_are_escaped() {
        assert_eq!(text("a<b & c>\u{1}"), "a&lt;b &amp; c&gt;\u{FFFD}");
        assert_eq!(attr("say \"x\"\nnext"), "say &quot;x&quot;&#10;next");
    }
}
