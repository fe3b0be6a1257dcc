//! `modarm generate`: man pages and shell completions from the clap
//! definitions, so they never drift from the flags.

use std::path::Path;

use clap::CommandFactory;

use super::args::{Cli, GenerateCommand};
use super::Failure;

pub fn run(cmd: &GenerateCommand) -> Result<u8, Failure> {
    match cmd {
        GenerateCommand::Man { dir } => {
            write_man_pages(dir)
                .map_err(|e| Failure::Usage(format!("cannot write man pages to {}: {e}", dir.display())))?;
        }
        GenerateCommand::Completions { shell } => {
            let mut cmd = Cli::command();
            clap_complete::generate(*shell, &mut cmd, "modarm", &mut std::io::stdout());
        }
    }
    Ok(crate::exit::OK)
}

/// Every man page: `modarm.1` and one `modarm-SUB[-SUB].1` per subcommand.
pub fn man_pages() -> Vec<(String, Vec<u8>)> {
    let mut out = Vec::new();
    let mut cmd = Cli::command();
    cmd.build();
    collect(&cmd, "modarm", &mut out);
    out
}

fn collect(cmd: &clap::Command, name: &str, out: &mut Vec<(String, Vec<u8>)>) {
    let mut buf = Vec::new();
    let page = cmd.clone().name(name.to_string());
    clap_mangen::Man::new(page).render(&mut buf).expect("rendering to memory cannot fail");
    out.push((format!("{name}.1"), buf));
    for sub in cmd.get_subcommands() {
        if sub.get_name() == "help" {
            continue;
        }
        collect(sub, &format!("{name}-{}", sub.get_name()), out);
    }
}

fn write_man_pages(dir: &Path) -> std::io::Result<()> {
    std::fs::create_dir_all(dir)?;
    for (name, bytes) in man_pages() {
        std::fs::write(dir.join(name), bytes)?;
    }
    Ok(())
}
