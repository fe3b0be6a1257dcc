//! The flag table: one definition drives parsing, help, man pages and
//! shell completions.

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand, ValueEnum};

#[derive(Debug, Parser)]
#[command(
    name = "modarm",
    version,
    about = "Toolchain for manipulators assembled from identical modules",
    long_about = "modarm makes a manipulator assembled from identical rotation modules, extension links \
and a linear base module usable the moment it is bolted together: validate and encode schemes, \
compute forward kinematics, export URDF.\n\nUnits everywhere: mm, degrees, seconds.\n\n\
Exit codes: 0 ok; 1 the input was read and found wrong (invalid scheme, out-of-limit joints, \
collisions, unreachable targets); 2 usage error or unreadable file; 3 hardware or bus fault; \
4 stopped for safety."
)]
pub struct Cli {
    /// Module catalogue (RON) to use instead of the embedded default.
    #[arg(long, global = true, value_name = "FILE")]
    pub catalog: Option<PathBuf>,

    /// Output format: human-readable text or JSON for scripts.
    #[arg(long, global = true, value_enum, default_value_t = Format::Human)]
    pub format: Format,

    /// When to colour diagnostics (NO_COLOR is honoured by `auto`).
    #[arg(long, global = true, value_enum, default_value_t = Color::Auto)]
    pub color: Color,

    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Format {
    Human,
    Json,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Color {
    Auto,
    Always,
    Never,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Print the module catalogue in force (RON, or JSON with --format json).
    Catalog,
    /// Validate, encode, decode, show and export schemes.
    #[command(subcommand)]
    Scheme(SchemeCommand),
    /// Forward kinematics: the tool pose for given joint values.
    Fk(FkArgs),
    /// Generate man pages or shell completions.
    #[command(subcommand)]
    Generate(GenerateCommand),
    /// Dry-run a motion program without motors: every command shown as it
    /// executes, then a summary; exit 0 clean, 1 any problem, 2 unreadable.
    Check(CheckArgs),
}

#[derive(Debug, Subcommand)]
pub enum SchemeCommand {
    /// Check that schemes are realisable; reports every violation with its place.
    Validate {
        /// Scheme files (RON).
        #[arg(required = true, value_name = "FILE")]
        files: Vec<PathBuf>,
    },
    /// Print a scheme's 3-row matrix (types, places, orientations).
    Encode {
        #[arg(value_name = "FILE")]
        file: PathBuf,
    },
    /// Read a 3-row matrix and print the scheme as RON.
    Decode {
        /// Matrix text file, or `-` (default) for stdin.
        #[arg(value_name = "FILE", default_value = "-")]
        file: PathBuf,
        /// Name of the decoded scheme.
        #[arg(long, default_value = "decoded")]
        name: String,
    },
    /// A readable table of the modules, joints, limits, addresses and matrix.
    Show {
        #[arg(value_name = "FILE")]
        file: PathBuf,
    },
    /// Write the scheme as URDF (SI units) to stdout or a file.
    Urdf {
        #[arg(value_name = "FILE")]
        file: PathBuf,
        /// Output file (default stdout).
        #[arg(short, long, value_name = "OUT")]
        output: Option<PathBuf>,
    },
}

#[derive(Debug, Args)]
pub struct FkArgs {
    /// Scheme file (RON).
    #[arg(value_name = "SCHEME")]
    pub scheme: PathBuf,
    /// Joint values "j1 j2 ..." (deg for rotation modules, mm for linear);
    /// default the scheme's home pose.
    #[arg(long, short, allow_hyphen_values = true)]
    pub joints: Option<String>,
    /// Also print every module's frame and centre.
    #[arg(long)]
    pub all: bool,
}

#[derive(Debug, Subcommand)]
pub enum GenerateCommand {
    /// Write one man page per subcommand into DIR.
    Man {
        #[arg(value_name = "DIR")]
        dir: PathBuf,
    },
    /// Print a shell completion script.
    Completions {
        #[arg(value_enum)]
        shell: clap_complete::Shell,
    },
}

#[derive(Debug, Args)]
pub struct CheckArgs {
    /// Scheme file (RON).
    #[arg(value_name = "SCHEME")]
    pub scheme: PathBuf,
    /// Motion program (see GRAMMAR.md).
    #[arg(value_name = "PROGRAM")]
    pub program: PathBuf,
    /// Positions file (RON) with the taught arrays; default the program's
    /// `USES "file"` (relative to the program).
    #[arg(long, value_name = "FILE")]
    pub positions: Option<PathBuf>,
    /// Wait for Enter before each command (the paper's STEP); `q` aborts.
    #[arg(long)]
    pub step: bool,
    /// Input script: lines `TIME IN N ON|OFF` (default: every awaited
    /// input arrives at once, `IF IN` reads OFF).
    #[arg(long, value_name = "FILE")]
    pub inputs: Option<PathBuf>,
}
