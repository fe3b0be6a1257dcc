//! GitHub Actions workflow commands: `::error file=F,line=L,col=C,title=CODE::message`
//! per error (`::warning` per warning), which the runner turns into
//! annotations on the lines; each file's summary as a plain log line.
//! Values are escaped by the runner's rules: `%`, CR and LF in the
//! message, and also `:` and `,` in the properties.

use std::fmt::Write;

use super::{severity_name, Finding, Invocation};

/// The workflow commands of an invocation, one a line.
pub fn render(inv: &Invocation) -> String {
    let mut out = String::new();
    for f in inv.files {
        for d in &f.findings {
            out.push_str(&command(d));
            out.push('\n');
        }
        for line in f.summary.lines() {
            // A plain log line: it starts with the file, never with `::`.
            let _ = writeln!(out, "{}: {line}", f.file);
        }
    }
    out
}

/// One finding as a workflow command.
pub fn command(f: &Finding) -> String {
    let mut props = vec![format!("file={}", property(&f.file))];
    if let Some(l) = f.line {
        props.push(format!("line={l}"));
        if let Some(c) = f.col {
            props.push(format!("col={c}"));
        }
    }
    props.push(format!("title={}", property(&f.code)));
    format!("::{} {}::{}", severity_name(f.severity), props.join(","), data(&f.text()))
}

/// A message: `%`, CR and LF escaped.
pub fn data(s: &str) -> String {
    s.replace('%', "%25").replace('\r', "%0D").replace('\n', "%0A")
}

/// A property value: as [`data`], and `:` and `,` too.
pub fn property(s: &str) -> String {
    data(s).replace(':', "%3A").replace(',', "%2C")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_are_escaped_by_the_runner_rules() {
        assert_eq!(data("50% done\r\nnext: a, b"), "50%25 done%0D%0Anext: a, b");
        assert_eq!(property("dir,x/a:b.prg"), "dir%2Cx/a%3Ab.prg");
    }
}
