//! The job: a motion program made ready for its dry run on a cell, the one
//! setup behind `check`, `render --program`, `run` and `teach`. It reads
//! the positions file (`--positions`, else the program's `USES`), checks the
//! program statically against the cell, its positions and the dry-run
//! limits, and runs the dry run with a planner on the cell's shared
//! collision geometry. A broken positions file is the same located
//! diagnostic in every command.

use std::path::Path;

use crate::cell::Cell;
use crate::codes::Code;
use crate::diag::{Diagnostic, Report, Severity, Source};
use crate::program::ast::Program;
use crate::program::inputs::Inputs;
use crate::program::interp::{Machine, RunSetup, Sink, Summary};
use crate::program::positions::LoadError;
use crate::program::token::Span;
use crate::program::{CheckEnv, Limits, Positions};

/// Why a job could not be set up.
#[derive(Debug)]
pub enum JobError {
    /// A file the job reads is wrong: located diagnostics (exit 1).
    Invalid(Box<Report>),
    /// The positions file the program's `USES` names cannot be read: a
    /// diagnostic (E0523) at that line (exit 2, an unreadable file).
    UnreadableAt(Box<Report>),
    /// A file named on the command line cannot be read (exit 2): the file
    /// and the message.
    Unreadable { file: String, message: String },
}

/// A program on a cell, with everything its dry run reads. See the module
/// notes.
pub struct Job<'c> {
    pub cell: &'c Cell,
    /// The program text (spans point into it).
    pub source: Source,
    pub program: Program,
    pub positions: Positions,
    /// False when the positions were taught on another scheme (their world
    /// poses are used, and a warning says so).
    pub same_scheme: bool,
    pub inputs: Inputs,
    pub limits: Limits,
    /// The static findings (syntax, checks, limits, positions taught on
    /// another scheme), in text order.
    pub diagnostics: Vec<Diagnostic>,
}

impl<'c> Job<'c> {
    /// Sets up `source` (the program read from `program_path`) on `cell`:
    /// positions from `positions` or the program's `USES`, simulated
    /// `inputs`, within `limits`. Static errors are kept in
    /// [`Job::diagnostics`] (see [`Job::has_errors`]), not returned.
    pub fn new(
        cell: &'c Cell,
        source: Source,
        program_path: &Path,
        positions: Option<&Path>,
        inputs: Inputs,
        limits: Limits,
    ) -> Result<Job<'c>, JobError> {
        let (program, diagnostics) = crate::program::parse(&source.text);
        let from_uses = positions.is_none();
        let positions = program_positions(cell, positions, &source, program_path, program.uses.as_ref())?;
        Ok(Job::assemble(cell, source, (program, diagnostics), (positions, from_uses), inputs, limits))
    }

    /// As [`Job::new`] with `positions` given (a library caller's or a
    /// test's own), whatever the program's `USES` names.
    pub fn with_positions(
        cell: &'c Cell,
        source: Source,
        positions: Positions,
        inputs: Inputs,
        limits: Limits,
    ) -> Job<'c> {
        let parsed = crate::program::parse(&source.text);
        Job::assemble(cell, source, parsed, (positions, false), inputs, limits)
    }

    /// The static checks of a parsed program with its positions (and
    /// whether they are the file its `USES` names, where a warning about
    /// them points).
    fn assemble(
        cell: &'c Cell,
        source: Source,
        (program, mut diagnostics): (Program, Vec<Diagnostic>),
        (positions, from_uses): (Positions, bool),
        inputs: Inputs,
        limits: Limits,
    ) -> Job<'c> {
        let same_scheme = positions.matches(&cell.scheme);
        if !same_scheme {
            diagnostics.push(other_scheme(cell, &positions, program.uses.as_ref().filter(|_| from_uses)));
        }
        let env = CheckEnv { dof: Some(cell.chain.dof()), positions: Some(&positions) };
        diagnostics.extend(crate::program::check(&program, env));
        diagnostics.extend(crate::program::limits::check(&program, &limits));
        diagnostics.sort_by_key(|d| d.span.as_ref().map_or(0, |s| s.start));
        Job { cell, source, program, positions, same_scheme, inputs, limits, diagnostics }
    }

    /// Whether a static error stops the dry run before it starts.
    pub fn has_errors(&self) -> bool {
        self.diagnostics.iter().any(|d| d.severity == Severity::Error)
    }

    /// The static findings as a report on the program text.
    pub fn report(&self) -> Report {
        Report::new(self.source.clone(), self.diagnostics.clone())
    }

    /// The dry run, its events to `sink`: IK and straight lines on the
    /// cell's chain, swept checks on its shared geometry.
    pub fn run(&self, sink: &mut dyn Sink) -> Summary {
        self.run_from(None, sink)
    }

    /// As [`Job::run`], starting at joints `start` (internal units) when
    /// given instead of the home pose.
    pub fn run_from(&self, start: Option<&[f64]>, sink: &mut dyn Sink) -> Summary {
        let setup = RunSetup {
            chain: &self.cell.chain,
            text: &self.source.text,
            positions: Some(&self.positions),
            same_scheme: self.same_scheme,
            planner: crate::sim::planner(&self.cell.chain, &self.cell.geometry),
            inputs: &self.inputs,
            limits: self.limits,
        };
        let machine = Machine::new(&self.program, setup).sharing(&self.source);
        let machine = match start {
            Some(q) => machine.starting_at(q),
            None => machine,
        };
        machine.run(&self.program, sink)
    }
}

/// The positions of a program: `explicit` when given, else the file its
/// `USES` names (relative to the program), else empty ones for the cell.
fn program_positions(
    cell: &Cell,
    explicit: Option<&Path>,
    program: &Source,
    program_path: &Path,
    uses: Option<&(String, Span)>,
) -> Result<Positions, JobError> {
    let Some(path) = Positions::path_for(explicit, program_path, uses.map(|(f, _)| f.as_str())) else {
        return Ok(Positions::for_scheme(&cell.scheme));
    };
    let named_at = uses.filter(|_| explicit.is_none()).map(|(_, span)| (program, span.clone()));
    load_positions(cell, &path, named_at)
}

/// Loads and checks the positions file at `path` for `cell`, as every
/// command does: content errors located in the file; an unreadable file
/// located at `named_at` (the program text and span that name it) when
/// given. The pendant loads the file it teaches into with this too.
pub fn load_positions(cell: &Cell, path: &Path, named_at: Option<(&Source, Span)>) -> Result<Positions, JobError> {
    Positions::load_for(path, Some((&cell.scheme, &cell.chain))).map_err(|e| match (e, named_at) {
        (LoadError::Invalid(r), _) => JobError::Invalid(r),
        (LoadError::Unreadable(m), Some((program, span))) => {
            let d = Diagnostic::error(Code::E0523, m)
                .at(span)
                .label("named here")
                .help("check the file name (relative to the program's directory), or give --positions FILE");
            JobError::UnreadableAt(Box::new(Report::new(program.clone(), vec![d])))
        }
        (LoadError::Unreadable(m), None) => JobError::Unreadable { file: path.display().to_string(), message: m },
    })
}

/// The warning for positions taught on a scheme with another matrix.
fn other_scheme(cell: &Cell, positions: &Positions, uses: Option<&(String, Span)>) -> Diagnostic {
    let scheme = &cell.scheme;
    let d = Diagnostic::warning(
        Code::E0520,
        format!("the positions were taught on scheme `{}` with another matrix", positions.scheme),
    )
    .help(format!(
        "taught joint values are ignored; their world poses are used on `{}` (matrix {:?}). Re-teach to be sure",
        scheme.name,
        crate::scheme::matrix::Matrix::of(scheme).rows()
    ));
    match uses {
        Some((_, span)) => d.at(span.clone()).label("taught on another scheme"),
        None => d.place("--positions"),
    }
}
