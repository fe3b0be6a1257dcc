//! Motion programs: a HELP/VAL-style language (see GRAMMAR.md). Text is
//! lexed and parsed with spans, checked statically, then run by the
//! interpreter against the kinematic model (the dry run, `modarm check`).

pub mod ast;
pub mod checks;
pub mod inputs;
pub mod interp;

pub mod lexer;
pub mod limits;
pub mod numbers;
pub mod parser;
pub mod positions;
mod suggest;
pub mod token;

pub use checks::{check, CheckEnv};
pub use limits::Limits;
pub use parser::parse;
pub use positions::{Positions, Taught};

use crate::diag::Diagnostic;

/// Parses and checks `text`: the tree and every diagnostic. Never panics.
pub fn compile(text: &str, env: CheckEnv) -> (ast::Program, Vec<Diagnostic>) {
    let (program, mut diags) = parse(text);
    diags.extend(check(&program, env));
    diags.sort_by_key(|d| d.span.as_ref().map_or(0, |s| s.start));
    (program, diags)
}

/// Compiles and dry-runs `text` on `chain` with the default planner of
/// [`crate::sim::planner`] within `limits`; events go to `sink`. Static
/// errors (a constant loop over a limit among them) stop it before any
/// motion (they are returned).
#[allow(clippy::too_many_arguments)] // the inputs of one run, each distinct
pub fn dry_run(
    text: &str,
    catalog: &crate::catalog::Catalog,
    chain: &crate::kinematics::Chain,
    scheme: &crate::scheme::Scheme,
    positions: &Positions,
    inputs: &inputs::Inputs,
    limits: Limits,
    sink: &mut dyn interp::Sink,
) -> Result<interp::Summary, Vec<Diagnostic>> {
    let env = CheckEnv { dof: Some(chain.dof()), positions: Some(positions) };
    let (program, mut diags) = compile(text, env);
    diags.extend(limits::check(&program, &limits));
    diags.sort_by_key(|d| d.span.as_ref().map_or(0, |s| s.start));
    if diags.iter().any(|d| d.severity == crate::diag::Severity::Error) {
        return Err(diags);
    }
    let setup = interp::RunSetup {
        chain,
        text,
        positions: Some(positions),
        same_scheme: positions.matches(scheme),
        planner: crate::sim::planner(catalog, chain, scheme),
        inputs,
        limits,
    };
    Ok(interp::Machine::new(&program, setup).run(&program, sink))
}
