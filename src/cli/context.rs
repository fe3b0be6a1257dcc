//! What every subcommand needs: the catalogue in force, the output format,
//! file reading with exit-code-aware failures, and diagnostic printing.

use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};

use crate::catalog::{self, Catalog};
use crate::cell::{Cell, CellError};
use crate::diag::{Report, Source};
use crate::exit;
use crate::job::{Job, JobError};
use crate::kinematics::Chain;
use crate::scheme::Scheme;

use super::args::{Cli, Color, Format};

/// Why a command stopped early, mapped onto the documented exit codes.
#[derive(Debug)]
pub enum Failure {
    /// Usage error or unreadable file (exit 2).
    Usage(String),
    /// Input found wrong, with located diagnostics (exit 1).
    Invalid(Box<Report>),
    /// Input found wrong, plain message (exit 1).
    Wrong(String),
    /// A file named in an input cannot be read: usage error (exit 2) with
    /// a located diagnostic at the place that names it.
    UnreadableAt(Box<Report>),
    /// A file named on the command line cannot be read (exit 2): its JSON
    /// record names the file.
    Unreadable { file: String, message: String },
}

impl Failure {
    /// `file` cannot be read for `e`.
    pub fn unreadable(file: &str, e: impl std::fmt::Display) -> Failure {
        Failure::Unreadable { file: file.to_string(), message: format!("cannot read {file}: {e}") }
    }
}

pub struct Context {
    pub format: Format,
    pub color: bool,
    catalog_path: Option<PathBuf>,
}

impl Context {
    pub fn new(cli: &Cli, format: Format) -> Context {
        let color = match cli.color {
            Color::Always => true,
            Color::Never => false,
            Color::Auto => std::env::var_os("NO_COLOR").is_none() && std::io::stderr().is_terminal(),
        };
        Context { format, color, catalog_path: cli.catalog.clone() }
    }

    pub fn json(&self) -> bool {
        self.format == Format::Json
    }

    /// Reads a file (or stdin for `-`) as UTF-8 text; a byte that is not
    /// is a located error.
    pub fn read(&self, path: &Path) -> Result<Source, Failure> {
        let name = path.display().to_string();
        if name == "-" {
            let mut bytes = Vec::new();
            std::io::Read::read_to_end(&mut std::io::stdin(), &mut bytes)
                .map_err(|e| Failure::unreadable("<stdin>", e))?;
            return Source::from_bytes("<stdin>", bytes).map_err(Failure::Invalid);
        }
        let bytes = std::fs::read(path).map_err(|e| Failure::unreadable(&name, e))?;
        Source::from_bytes(name, bytes).map_err(Failure::Invalid)
    }

    /// The catalogue in force.
    pub fn catalog(&self) -> Result<Catalog, Failure> {
        match &self.catalog_path {
            None => Ok(catalog::default_catalog()),
            Some(p) => catalog::load(&self.read(p)?).map_err(|r| Failure::Invalid(Box::new(r))),
        }
    }

    /// Loads a scheme into a cell: validated (home pose included),
    /// compiled, its collision geometry built once.
    pub fn cell(&self, path: &Path) -> Result<Cell, Failure> {
        let catalog = self.catalog()?;
        let source = self.read(path)?;
        Cell::load(&source, catalog).map_err(|e| cell_failure(&source, e))
    }

    /// Loads and validates a scheme, and compiles it into a chain (a
    /// cell's parts, for commands that need no collision checks).
    pub fn scheme(&self, path: &Path) -> Result<(Catalog, Scheme, Chain), Failure> {
        let cell = self.cell(path)?;
        Ok((cell.catalog, cell.scheme, cell.chain))
    }

    /// A program's job on `cell`: the program read from `program`, its
    /// positions (`--positions` or its `USES`), the `--inputs` script.
    pub fn job<'c>(
        &self,
        cell: &'c Cell,
        program: &Path,
        positions: Option<&Path>,
        inputs: Option<&Path>,
        limits: crate::program::Limits,
    ) -> Result<Job<'c>, Failure> {
        let source = self.read(program)?;
        let inputs = read_inputs(inputs)?;
        Job::new(cell, source, program, positions, inputs, limits).map_err(job_failure)
    }

    /// Prints diagnostics to stderr (human) or as `diagnostic` records
    /// (stdout, one a line).
    pub fn print_report(&self, report: &Report) {
        self.write_report(report, &mut std::io::stdout(), &mut std::io::stderr());
    }

    fn write_report(&self, report: &Report, out: &mut dyn Write, err: &mut dyn Write) {
        if self.json() {
            for v in crate::json::diagnostics(report) {
                let _ = writeln!(out, "{v}");
            }
        } else {
            let _ = write!(err, "{}", report.render(self.color));
        }
    }

    /// Prints a failure and returns its exit code.
    pub fn report_failure(&self, f: Failure) -> u8 {
        self.write_failure(f, None, &mut std::io::stdout(), &mut std::io::stderr())
    }

    /// Writes a failure to `out` (records) and `err` (messages) and returns
    /// its exit code; `file` names the input it is about in the records
    /// (one of several programs of `check`).
    pub fn write_failure(&self, f: Failure, file: Option<&str>, out: &mut dyn Write, err: &mut dyn Write) -> u8 {
        fn record<'a>(code: crate::codes::Code, m: &'a str, file: Option<&'a str>) -> crate::json::Error<'a> {
            crate::json::Error { file, ..crate::json::Error::new(code, m) }
        }
        match f {
            Failure::Usage(m) => {
                if self.json() {
                    let _ = writeln!(out, "{}", record(crate::codes::Code::E0601, &m, file).record());
                }
                let _ = out.flush();
                let _ = writeln!(err, "error: {m}");
                exit::USAGE
            }
            // A usage error that names its own file.
            Failure::Unreadable { file, message } => self.write_failure(Failure::Usage(message), Some(&file), out, err),
            Failure::Invalid(r) => {
                self.write_report(&r, out, err);
                exit::INVALID
            }
            Failure::UnreadableAt(r) => {
                self.write_report(&r, out, err);
                exit::USAGE
            }
            Failure::Wrong(m) => {
                if self.json() {
                    let _ = writeln!(out, "{}", record(crate::codes::Code::E0602, &m, file).record());
                }
                let _ = out.flush();
                let _ = writeln!(err, "error: {m}");
                exit::INVALID
            }
        }
    }

    /// Parses `--joints` (deg / mm) and checks it against the chain: count
    /// and limits. Returns internal values; no text means the home pose.
    pub fn joints(&self, chain: &Chain, text: Option<&str>) -> Result<Vec<f64>, Failure> {
        joint_values(chain, text, "--joints")
    }
}

/// Parses joint values given with `flag` (deg / mm) and checks them against
/// the chain: count and limits. Returns internal values; no text means the
/// home pose.
pub fn joint_values(chain: &Chain, text: Option<&str>, flag: &str) -> Result<Vec<f64>, Failure> {
    let Some(text) = text else {
        return Ok(chain.home());
    };
    let ranges = || -> String {
        let r: Vec<String> = chain
            .joints
            .iter()
            .enumerate()
            .map(|(i, j)| format!("J{} {}..{} {}", i + 1, j.to_user(j.min), j.to_user(j.max), j.unit()))
            .collect();
        r.join(", ")
    };
    let user = crate::kinematics::pose::parse_numbers(text)
        .map_err(|e| Failure::Usage(format!("{flag}: {e}; the joints' limits: {}", ranges())))?;
    // A wrong count is a malformed command-line value, as for `--pose`.
    if user.len() != chain.dof() {
        let units: Vec<String> =
            chain.joints.iter().enumerate().map(|(i, j)| format!("J{} {}", i + 1, j.unit())).collect();
        return Err(Failure::Usage(format!(
            "{flag} has {} values, the scheme has {} joints ({})",
            user.len(),
            chain.dof(),
            units.join(", ")
        )));
    }
    // Beyond any joint's travel is not a pose at all: a usage error.
    if let Some(i) = user.iter().position(|v| v.abs() > crate::rules::MAX_LENGTH) {
        return Err(Failure::Usage(format!(
            "{flag}: J{} = {} is out of range; the joints' limits: {}",
            i + 1,
            user[i],
            ranges()
        )));
    }
    let q = chain.from_user(&user);
    if let Some((i, _)) = chain.out_of_limits(&q) {
        let j = &chain.joints[i];
        return Err(Failure::Wrong(format!(
            "{flag}: joint J{} = {} {} is outside its limits {}..{} {}",
            i + 1,
            user[i],
            j.unit(),
            j.to_user(j.min),
            j.to_user(j.max),
            j.unit()
        )));
    }
    Ok(q)
}

/// A cell that could not be built, as a failure of the command.
pub fn cell_failure(source: &Source, e: CellError) -> Failure {
    match e {
        CellError::Invalid(r) => Failure::Invalid(r),
        CellError::Chain(e) => Failure::Wrong(format!("{}: {e}", source.name)),
    }
}

/// A job that could not be set up: located diagnostics (exit 1), an
/// unreadable positions file (exit 2, located at the `USES` naming it).
pub fn job_failure(e: JobError) -> Failure {
    match e {
        JobError::Invalid(r) => Failure::Invalid(r),
        JobError::UnreadableAt(r) => Failure::UnreadableAt(r),
        JobError::Unreadable { file, message } => Failure::Unreadable { file, message },
    }
}

/// Reads `--inputs`; without it every awaited input arrives at once.
pub fn read_inputs(path: Option<&Path>) -> Result<crate::program::inputs::Inputs, Failure> {
    let Some(p) = path else { return Ok(crate::program::inputs::Inputs::default()) };
    let bytes =
        std::fs::read(p).map_err(|e| Failure::Usage(format!("cannot read input script {}: {e}", p.display())))?;
    let source = Source::from_bytes(p.display().to_string(), bytes).map_err(Failure::Invalid)?;
    crate::program::inputs::Inputs::read(&source).map_err(|r| Failure::Invalid(Box::new(r)))
}
