//! The flag table: one definition drives parsing, help, man pages and
//! shell completions.

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand, ValueEnum};

use crate::program::Limits;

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
    ///
    /// A --catalog FILE gets the checks every command applies, each refusal
    /// located: coordinates and sizes within ±10000 mm, joint limits within
    /// ±3600 deg / ±10000 mm, max_speed 0.1..=100000 deg/s (mm/s), max_accel
    /// 0.1..=1000000 deg/s² (mm/s²), counts_per_unit 1..=1000000, mass
    /// 0..=1000 kg.
    Catalog,
    /// Validate, encode, decode, show and export schemes.
    #[command(subcommand)]
    Scheme(SchemeCommand),
    /// Forward kinematics: the tool pose for given joint values.
    Fk(FkArgs),
    /// Generate man pages or shell completions.
    #[command(subcommand)]
    Generate(GenerateCommand),
    /// Collision check of a pose, or of a motion with --to: module centres
    /// (the paper's check), module shapes, the floor and the obstacles.
    /// Exit 1 on collision.
    Collide(CollideArgs),
    /// Inverse kinematics: joint values that put the tool at a pose.
    Ik(IkArgs),
    /// The TMCL drive bus: scan, status, move, and a drive emulator.
    #[command(subcommand)]
    Bus(super::bus::BusCommand),
    /// Run a motion program on the drives, only after a clean dry run;
    /// watched live (collisions, path, stalls, bus); emergency stop on
    /// danger, Ctrl-C or a bus fault (exit 3 bus fault, 4 safety stop).
    Run(super::run::RunArgs),
    /// Draw the arm: a shaded PNG of a pose, a sheet of views, the assembly
    /// sheet, or every scheme of a batch into a directory.
    Render(RenderArgs),
    /// Dry-run a motion program without motors: every command shown as it
    /// executes, then a summary; exit 0 clean, 1 any problem, 2 unreadable.
    Check(CheckArgs),
    /// The teach pendant: jog in JOINT, WORLD or TOOL axes and HOLD
    /// positions into the program's COORD arrays (full screen on a
    /// terminal; line commands otherwise or with --line).
    Teach(super::teach::TeachArgs),
}

impl Command {
    /// Commands that may move drives. They keep SIGPIPE ignored so that a
    /// closed pipe can never cut short the stopping of the drives.
    pub fn drives_hardware(&self) -> bool {
        matches!(self, Command::Bus(_) | Command::Run(_) | Command::Teach(_))
    }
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

#[derive(Debug, Args)]
#[command(group(clap::ArgGroup::new("what").required(true).args(["pose", "batch", "bench"])))]
pub struct IkArgs {
    /// Scheme file (RON).
    #[arg(value_name = "SCHEME")]
    pub scheme: PathBuf,
    /// Target tool pose "x y z rx ry rz" (mm, deg; R = Rz Ry Rx).
    #[arg(long, short, allow_hyphen_values = true, value_name = "POSE")]
    pub pose: Option<String>,
    /// Solve one pose per line of FILE (`-` for stdin); one answer line per
    /// pose (JSON lines with --format json). Blank and `#` lines are skipped.
    #[arg(long, value_name = "FILE", conflicts_with = "pose")]
    pub batch: Option<PathBuf>,
    /// Measure the solver on N random reachable targets (FK of joints drawn
    /// within limits, fixed RNG seed, mid-range seed) and print solve rate,
    /// mean, median and p99.
    #[arg(long, value_name = "N", conflicts_with_all = ["pose", "batch"])]
    pub bench: Option<usize>,
    /// Start joints "j1 j2 ..." (deg / mm); default the home pose. The
    /// nearest solution to the seed wins.
    #[arg(long, short, allow_hyphen_values = true, value_name = "JOINTS")]
    pub seed: Option<String>,
    /// Match the position only (any orientation).
    #[arg(long, conflicts_with = "mask")]
    pub position_only: bool,
    /// Match only some components: six 0/1 flags "x y z rx ry rz".
    #[arg(long, value_name = "FLAGS")]
    pub mask: Option<String>,
    /// Axes of the mask's components: world, or the target's tool frame.
    #[arg(long, value_enum, default_value_t = MaskAxes::World, value_name = "AXES")]
    pub mask_axes: MaskAxes,
    /// Solver iterations per pose, restarts included: the default budget,
    /// so the answer is the same at any machine load; 1..=100000000.
    #[arg(long, value_name = "N", default_value_t = crate::kinematics::ik::DEFAULT_MAX_ITERATIONS,
          value_parser = max_iterations_arg)]
    pub max_iterations: usize,
    /// Also a wall-clock budget per pose, restarts included (ms): faster
    /// answers, but an unreachable target's closest joints then depend on
    /// the machine's load. `--bench` runs on 5 ms of thread CPU time.
    #[arg(long, value_name = "MS")]
    pub budget_ms: Option<f64>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum MaskAxes {
    World,
    Tool,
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
pub struct CollideArgs {
    /// Scheme file (RON).
    #[arg(value_name = "SCHEME")]
    pub scheme: PathBuf,
    /// Joint values "j1 j2 ..." (deg for rotation modules, mm for linear);
    /// default the scheme's home pose. With --to: where the motion starts.
    #[arg(long, short, allow_hyphen_values = true)]
    pub joints: Option<String>,
    /// Check the straight joint-space motion from --joints to these values.
    #[arg(long, allow_hyphen_values = true, value_name = "JOINTS")]
    pub to: Option<String>,
    /// Largest motion of any point between two checked poses of a motion (mm).
    #[arg(long, default_value_t = 2.0, value_name = "MM")]
    pub resolution: f64,
    /// List every checked pair with its distance, not only the collisions.
    #[arg(long)]
    pub all: bool,
}

#[derive(Debug, Args)]
#[command(after_help = "Views: iso, front (from -y), back, left, right or side (from +x), top, bottom.\n\
Exit codes: 0 written; 1 the scheme or joint values are wrong; 2 usage error, unreadable input or unwritable output.\n\
Nothing is left behind on failure: files are written to a temporary name and renamed.")]
pub struct RenderArgs {
    /// Scheme files (RON); several need --out-dir.
    #[arg(required = true, value_name = "SCHEME")]
    pub schemes: Vec<PathBuf>,
    /// Output file (.png).
    #[arg(short, long, value_name = "FILE", required_unless_present = "out_dir", conflicts_with = "out_dir")]
    pub output: Option<PathBuf>,
    /// Render every scheme at its home pose into DIR, one PNG per scheme.
    #[arg(long, value_name = "DIR")]
    pub out_dir: Option<PathBuf>,
    /// Joint values "j1 j2 ..." (deg for rotation modules, mm for linear);
    /// default the scheme's home pose.
    #[arg(long, short, allow_hyphen_values = true)]
    pub joints: Option<String>,
    /// Picture size in pixels (default 800x600; 1200x900 for sheets).
    #[arg(long, value_name = "WxH")]
    pub size: Option<String>,
    /// Viewpoint: azimuth and elevation in degrees (azimuth from +x towards
    /// +y), or a view name.
    #[arg(long, value_name = "AZ,EL", allow_hyphen_values = true, conflicts_with = "views")]
    pub view: Option<String>,
    /// Camera distance from the scene's centre, 10..=100000 mm; the picture
    /// is always framed to fit, so this sets the strength of the perspective.
    #[arg(long, value_name = "MM", value_parser = distance)]
    pub distance: Option<f64>,
    /// Orthographic projection instead of perspective.
    #[arg(long)]
    pub ortho: bool,
    /// Several viewpoints in one sheet, e.g. `iso,front,side,top` (the
    /// default when given without a value).
    #[arg(long, value_name = "NAMES", num_args = 0..=1, default_missing_value = "iso,front,side,top")]
    pub views: Option<String>,
    /// The assembly sheet: the scheme built up module by module.
    #[arg(long, conflicts_with_all = ["views", "joints"])]
    pub assembly: bool,
    /// Leave out module numbers.
    #[arg(long)]
    pub no_labels: bool,
    /// Animate the dry run of this motion program as a GIF (`-o run.gif`),
    /// the current line in the caption, collisions in red.
    #[arg(long, value_name = "PROGRAM", conflicts_with_all = ["assembly", "out_dir", "joints"])]
    pub program: Option<PathBuf>,
    /// With --program: frames per second of the GIF (1..=50).
    #[arg(long, value_name = "N", default_value_t = 10, requires = "program")]
    pub fps: u32,
    /// With --program: a PNG of the pose at the end of program line N
    /// instead of the animation.
    #[arg(long, value_name = "N", requires = "program")]
    pub line: Option<usize>,
    /// With --program: taught positions (default: the file the program's
    /// USE names, beside the program).
    #[arg(long, value_name = "FILE", requires = "program")]
    pub positions: Option<PathBuf>,
    #[command(flatten)]
    pub limits: LimitArgs,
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
    #[command(flatten)]
    pub limits: LimitArgs,
}

/// The bounds of a dry run, for every command that dry-runs a program
/// (`check`, `run`, `render --program`). Each has a hard range.
#[derive(Debug, Clone, Args)]
pub struct LimitArgs {
    /// Dry run: most commands executed (each loop iteration's commands
    /// count), 1..=1000000000; hitting it is an error at that line.
    #[arg(long, value_name = "N", default_value_t = Limits::default().commands, value_parser = commands)]
    pub max_commands: u64,
    /// Dry run: most simulated time in seconds, 1..=31536000 (default 24 h);
    /// passing it is an error at that line.
    #[arg(long, value_name = "S", default_value_t = Limits::default().time, value_parser = time)]
    pub max_time: f64,
    /// Dry run: most problems shown, 1..=1000000; the rest are counted in
    /// one line.
    #[arg(long, value_name = "N", default_value_t = Limits::default().problems, value_parser = problems)]
    pub max_problems: u64,
}

impl LimitArgs {
    pub fn limits(&self) -> Limits {
        Limits { commands: self.max_commands, time: self.max_time, problems: self.max_problems }
    }
}

fn whole(s: &str) -> Result<u64, String> {
    s.trim().parse::<u64>().map_err(|_| format!("`{s}` is not a whole number"))
}

fn commands(s: &str) -> Result<u64, String> {
    crate::program::limits::check_commands(whole(s)?)
}

fn time(s: &str) -> Result<f64, String> {
    let v = s.trim().parse::<f64>().map_err(|_| format!("`{s}` is not a number of seconds"))?;
    crate::program::limits::check_time(v)
}

fn problems(s: &str) -> Result<u64, String> {
    crate::program::limits::check_problems(whole(s)?)
}

/// `render --distance` range, mm: nearer is inside any scene, farther the
/// perspective is gone and the scene shrinks to nothing.
const DISTANCE: std::ops::RangeInclusive<f64> = 10.0..=100_000.0;

fn distance(s: &str) -> Result<f64, String> {
    let valid = format!("give a camera distance in {}..={} mm", DISTANCE.start(), DISTANCE.end());
    match s.trim().parse::<f64>() {
        Ok(v) if DISTANCE.contains(&v) => Ok(v),
        Ok(v) => Err(format!("{} is out of range: {valid}", crate::diag::Num(v))),
        Err(_) => Err(format!("`{s}` is not a number: {valid}")),
    }
}

/// `--max-iterations`: 1..=100000000.
fn max_iterations_arg(s: &str) -> Result<usize, String> {
    match s.trim().parse::<usize>() {
        Ok(n) if (1..=100_000_000).contains(&n) => Ok(n),
        _ => Err(format!("`{s}` is not a whole number in 1..=100000000")),
    }
}
