//! The `modarm` binary: parse the command line, run, exit with a code.

use std::process::ExitCode;

fn main() -> ExitCode {
    ExitCode::from(modarm::cli::main())
}
