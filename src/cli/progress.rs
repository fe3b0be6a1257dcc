//! The running line and its command (the paper's display): an indicatif
//! bar on a terminal, plain lines on stderr when piped.

use std::io::IsTerminal;

use indicatif::{ProgressBar, ProgressStyle};

use crate::bus::executor::Segment;

pub(crate) struct Progress {
    bar: Option<ProgressBar>,
}

const SCALE: f64 = 1000.0;

impl Progress {
    /// A bar over `segments` motions when stderr is a terminal and `plain`
    /// is not asked for.
    pub(crate) fn new(segments: usize, plain: bool) -> Progress {
        if plain || !std::io::stderr().is_terminal() {
            return Progress { bar: None };
        }
        let bar = ProgressBar::new((segments.max(1) as f64 * SCALE) as u64);
        let style = ProgressStyle::with_template("{bar:30.cyan/blue} {percent:>3}% {elapsed_precise} {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar());
        bar.set_style(style);
        Progress { bar: Some(bar) }
    }

    pub(crate) fn segment(&self, s: &Segment) {
        let text = if s.line > 0 { format!("line {:>4}: {}", s.line, s.text) } else { s.text.clone() };
        match &self.bar {
            Some(b) => b.set_message(text),
            None => eprintln!("{text}"),
        }
    }

    pub(crate) fn at(&self, index: usize, fraction: f64) {
        if let Some(b) = &self.bar {
            b.set_position(((index as f64 + fraction.clamp(0.0, 1.0)) * SCALE) as u64);
        }
    }

    /// Clears the bar before the final report is printed.
    pub(crate) fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}
