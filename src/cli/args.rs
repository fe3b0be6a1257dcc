//! The flag table: one definition drives parsing, help, man pages and
//! shell completions.

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand, ValueEnum};

use crate::bus::executor::{Settings, MIN_SPEED};
use crate::diag::Num;
use crate::program::Limits;

#[derive(Debug, Parser)]
#[command(
    name = "modarm",
    version,
    about = "Toolchain for manipulators assembled from identical modules: schemes, kinematics, \
collisions, dry runs of programs, pictures, teaching, running on TMCL drives",
    long_about = "modarm makes a manipulator assembled from identical rotation modules, extension links \
and a linear base module usable the moment it is bolted together: validate, encode, decode and show \
schemes (the 3-row matrix) and export them as URDF; compute forward and inverse kinematics; check \
collisions of a pose or a motion; dry-run motion programs without motors (`check`); draw the arm \
(PNG pictures, assembly sheets, GIFs of a program); teach positions with a pendant; run programs on \
TMCL stepper drives over a serial bus, watched live, with a drive emulator to try it without \
hardware; and generate its man pages and shell completions.\n\nUnits everywhere: mm, degrees, seconds.\n\n\
Exit codes: 0 ok; 1 the input was read and found wrong (invalid scheme, out-of-limit joints, \
collisions, unreachable targets); 2 usage error or unreadable file; 3 hardware or bus fault; \
4 stopped for safety."
)]
pub struct Cli {
    /// Module catalogue (RON) to use instead of the embedded default.
    #[arg(long, global = true, value_name = "FILE")]
    pub catalog: Option<PathBuf>,

    /// Output format for the subcommands that print data (human text by
    /// default, or JSON; `check` and `scheme validate` also speak sarif,
    /// junit and github); also accepted after the subcommand.
    #[arg(long, value_enum, value_name = "FORMAT")]
    pub format: Option<Format>,

    /// When to colour diagnostics (NO_COLOR is honoured by `auto`).
    #[arg(long, global = true, value_enum, default_value_t = Color::Auto)]
    pub color: Color,

    #[command(subcommand)]
    pub command: Command,
}

impl Cli {
    /// The output format in force. A global flag given to a subcommand it
    /// does not apply to is refused, not ignored: a script asking for JSON
    /// must not get text, nor one naming a catalogue think it was used.
    pub fn output_format(&self) -> Result<Format, String> {
        if let Some((name, after)) = self.command.loads_no_catalog() {
            if after || self.catalog.is_some() {
                return Err(format!(
                    "--catalog does not apply to `modarm {name}`: it loads no catalogue; leave the flag out"
                ));
            }
        }
        let (after, takes_none) = self.command.format();
        let asked = after.or(self.format);
        match (takes_none, asked) {
            (Some(name), Some(_)) => {
                Err(format!("--format does not apply to `modarm {name}`: it has no JSON output; leave the flag out"))
            }
            (None, Some(f)) if f.is_ci() && !self.command.reports_files() => Err(format!(
                "--format {} applies to `modarm check` and `modarm scheme validate` only; here: human or json",
                f.to_possible_value().map_or_else(String::new, |v| v.get_name().to_string())
            )),
            _ => Ok(asked.unwrap_or(Format::Human)),
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Format {
    Human,
    Json,
    /// SARIF 2.1.0, for code scanning.
    Sarif,
    /// A JUnit XML test report.
    Junit,
    /// GitHub Actions annotations (workflow commands).
    Github,
}

impl Format {
    /// The formats for CI that only `check` and `scheme validate` speak.
    pub fn is_ci(self) -> bool {
        matches!(self, Format::Sarif | Format::Junit | Format::Github)
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Color {
    Auto,
    Always,
    Never,
}

/// The subcommands in the order of the work (help lists them so): describe
/// the arm (scheme, the catalogue its modules come from), compute with it
/// (fk, ik, collide, torque), program and check it (check), see it (render), teach
/// it, run it on the drives (run, bus), then the tooling (generate).
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Validate, encode, decode, show and export schemes; their canonical form; every scheme of N modules.
    #[command(subcommand)]
    Scheme(SchemeCommand),
    /// Print the module catalogue in force (RON, or JSON with --format json).
    ///
    /// A --catalog FILE gets the checks every command applies, each refusal
    /// located: coordinates and sizes within ±10000 mm, joint limits within
    /// ±3600 deg / ±10000 mm, max_speed 0.1..=100000 deg/s (mm/s), max_accel
    /// 0.1..=1000000 deg/s² (mm/s²), counts_per_unit 1..=1000000, mass
    /// 0..=1000 kg.
    Catalog(FormatArg),
    /// Forward kinematics: the tool pose for given joint values.
    Fk(FkArgs),
    /// Inverse kinematics: joint values that put the tool at a pose.
    Ik(IkArgs),
    /// Collision check of a pose, or of a motion with --to: module centres
    /// (the paper's check), module shapes, the floor and the obstacles.
    /// Exit 1 on collision.
    Collide(CollideArgs),
    /// Joint loads: the torque (N·m) or force (N) every joint needs at a
    /// pose, speed and acceleration, against its rated and maximum; with
    /// --worst, each joint's worst static load over the joint ranges
    /// (collision-free poses) and the pose causing it. Exit 1 when a joint
    /// is over its maximum.
    Torque(TorqueArgs),
    /// Dry-run motion programs without motors: every command shown as it
    /// executes, then a summary; exit 0 clean, 1 any problem, 2 unreadable
    /// (several programs: the worst).
    Check(CheckArgs),
    /// The reachable workspace as a voxel map: maximum reach, the working
    /// radius at every azimuth, the volume; -o draws top and side heat maps.
    Reach(ReachArgs),
    /// Search the scheme space for the arms with the fewest modules that
    /// reach every target pose, hold the payload there within every
    /// joint's rated torque and are free of collisions (self, floor) at
    /// the solutions; ties go to the lowest torque utilisation, then the
    /// shortest cycle (synchronised joint moves from home through the
    /// targets in order, at full speed, as the dry run times a PTP move).
    /// Exit 1 when no arm of up to --max-modules does.
    Design(DesignArgs),
    /// Draw the arm: a shaded PNG of a pose, a sheet of views, the assembly
    /// sheet, or every scheme of a batch into a directory.
    Render(RenderArgs),
    /// The teach pendant: jog in JOINT, WORLD or TOOL axes and HOLD
    /// positions into the program's COORD arrays (full screen on a
    /// terminal; line commands otherwise or with --line).
    Teach(TeachArgs),
    /// Run a motion program on the drives, only after a clean dry run;
    /// watched live (collisions, path, stalls, bus); emergency stop on
    /// danger, Ctrl-C or a bus fault (exit 3 bus fault, 4 safety stop).
    Run(RunArgs),
    /// The TMCL drive bus: scan, status, zero, reference, move, and a drive
    /// emulator.
    #[command(subcommand)]
    Bus(BusCommand),
    /// Generate man pages or shell completions.
    #[command(subcommand)]
    Generate(GenerateCommand),
}

/// `--format` on the commands that print data for scripts.
#[derive(Debug, Clone, Copy, Default, Args)]
pub struct FormatArg {
    /// Output format: human-readable text (the default) or JSON for
    /// scripts.
    #[arg(long, value_name = "FORMAT", value_parser = data_format())]
    pub format: Option<Format>,
}

/// The formats of the commands that print data: human or json (the CI
/// formats are not offered there).
fn data_format() -> impl clap::builder::TypedValueParser<Value = Format> {
    use clap::builder::TypedValueParser;
    clap::builder::PossibleValuesParser::new(["human", "json"]).map(|s| {
        if s == "json" {
            Format::Json
        } else {
            Format::Human
        }
    })
}

/// `--format` on the commands that check files and report for CI
/// (`check`, `scheme validate`).
#[derive(Debug, Clone, Copy, Default, Args)]
pub struct ReportFormatArg {
    /// Output format: human-readable text (the default), JSON lines for
    /// scripts, or for CI: SARIF 2.1.0 (code scanning), JUnit XML (test
    /// reports) or GitHub Actions annotations.
    #[arg(long, value_enum, value_name = "FORMAT")]
    pub format: Option<Format>,
}

/// `--format` on the commands without JSON output (`scheme urdf`,
/// `generate`): not shown in their help, and refused with a
/// clear message rather than ignored.
#[derive(Debug, Clone, Copy, Default, Args)]
pub struct NoFormatArg {
    #[arg(long, value_enum, hide = true)]
    pub format: Option<Format>,
}

/// `--catalog` on the commands that load no catalogue (`bus emulate`,
/// `generate`): hidden, so the global flag is not offered there, and
/// refused like [`NoFormatArg`].
#[derive(Debug, Clone, Default, Args)]
pub struct NoCatalogArg {
    #[arg(long, hide = true, value_name = "FILE")]
    pub catalog: Option<PathBuf>,
}

impl Command {
    /// Commands that may move drives. They keep SIGPIPE ignored so that a
    /// closed pipe can never cut short the stopping of the drives.
    pub fn drives_hardware(&self) -> bool {
        matches!(self, Command::Bus(_) | Command::Run(_) | Command::Teach(_))
    }

    /// The name of a subcommand that loads no catalogue (then any
    /// `--catalog` is refused), and whether it was given after it.
    pub fn loads_no_catalog(&self) -> Option<(&'static str, bool)> {
        match self {
            Command::Bus(BusCommand::Emulate { cat, .. }) => Some(("bus emulate", cat.catalog.is_some())),
            Command::Generate(GenerateCommand::Man { cat, .. }) => Some(("generate man", cat.catalog.is_some())),
            Command::Generate(GenerateCommand::Completions { cat, .. }) => {
                Some(("generate completions", cat.catalog.is_some()))
            }
            _ => None,
        }
    }

    /// Whether the command checks files and so speaks the CI formats.
    pub fn reports_files(&self) -> bool {
        matches!(self, Command::Check(_) | Command::Scheme(SchemeCommand::Validate { .. }))
    }

    /// The `--format` given after the subcommand, and the subcommand's
    /// name when it has no JSON output (then any `--format` is refused).
    pub fn format(&self) -> (Option<Format>, Option<&'static str>) {
        match self {
            Command::Scheme(SchemeCommand::Urdf { out, .. }) => (out.format, Some("scheme urdf")),
            Command::Scheme(SchemeCommand::Gltf { out, .. }) => (out.format, Some("scheme gltf")),
            Command::Bus(BusCommand::Emulate { out, .. }) => (out.format, None),
            Command::Generate(GenerateCommand::Man { out, .. }) => (out.format, Some("generate man")),
            Command::Generate(GenerateCommand::Completions { out, .. }) => (out.format, Some("generate completions")),
            Command::Scheme(SchemeCommand::Validate { out, .. }) => (out.format, None),
            Command::Scheme(
                SchemeCommand::Encode { out, .. }
                | SchemeCommand::Decode { out, .. }
                | SchemeCommand::Show { out, .. }
                | SchemeCommand::Canon { out, .. },
            ) => (out.format, None),
            Command::Scheme(SchemeCommand::Enumerate(a)) => {
                (a.format.filter(|f| *f == SchemeFormat::Json).map(|_| Format::Json), None)
            }
            Command::Catalog(out) => (out.format, None),
            Command::Fk(a) => (a.out.format, None),
            Command::Reach(a) => (a.format.filter(|f| *f == ReachFormat::Json).map(|_| Format::Json), None),
            Command::Design(a) => (a.out.format, None),
            Command::Ik(a) => (a.out.format, None),
            Command::Collide(a) => (a.out.format, None),
            Command::Torque(a) => (a.out.format, None),
            Command::Check(a) => (a.out.format, None),
            Command::Render(a) => (a.out.format, None),
            Command::Teach(a) => (a.out.format, None),
            Command::Run(a) => (a.out.format, None),
            Command::Bus(BusCommand::Scan { out, .. } | BusCommand::Status { out, .. }) => (out.format, None),
            Command::Bus(BusCommand::Move(a)) => (a.out.format, None),
            Command::Bus(BusCommand::Zero(a)) => (a.out.format, None),
            Command::Bus(BusCommand::Reference(a)) => (a.out.format, None),
        }
    }
}

#[derive(Debug, Subcommand)]
pub enum SchemeCommand {
    /// Check that schemes are realisable; reports every violation with its place.
    Validate {
        /// Scheme files (RON).
        #[arg(required = true, value_name = "FILE")]
        files: Vec<PathBuf>,
        #[command(flatten)]
        out: ReportFormatArg,
    },
    /// Print a scheme's 3-row matrix (types, places, orientations).
    Encode {
        #[arg(value_name = "FILE")]
        file: PathBuf,
        #[command(flatten)]
        out: FormatArg,
    },
    /// Read a 3-row matrix and print the scheme as RON.
    Decode {
        /// Matrix text file, or `-` (default) for stdin.
        #[arg(value_name = "FILE", default_value = "-")]
        file: PathBuf,
        /// Name of the decoded scheme.
        #[arg(long, default_value = "decoded")]
        name: String,
        /// The base's pedestal height (mm), which the matrix cannot hold
        /// (`scheme encode` warns that it leaves it out).
        #[arg(long, value_name = "MM")]
        base_height: Option<f64>,
        #[command(flatten)]
        out: FormatArg,
    },
    /// A readable table of the modules, joints, limits, addresses and matrix.
    Show {
        #[arg(value_name = "FILE")]
        file: PathBuf,
        #[command(flatten)]
        out: FormatArg,
    },
    /// Write the scheme as URDF (SI units) to stdout or a file.
    Urdf {
        #[arg(value_name = "FILE")]
        file: PathBuf,
        /// Output file (default stdout).
        #[arg(short, long, value_name = "OUT")]
        output: Option<PathBuf>,
        #[command(flatten)]
        out: NoFormatArg,
    },
    /// Write the arm, its obstacles and the floor as binary glTF 2.0
    /// (metres, +Y up), one node per body in a hierarchy that follows the
    /// joints, for any glTF viewer or Blender.
    Gltf {
        #[arg(value_name = "FILE")]
        file: PathBuf,
        /// Output file (.glb).
        #[arg(short, long, value_name = "OUT")]
        output: PathBuf,
        /// Joint values "j1 j2 ..." (deg for rotation modules, mm for
        /// linear); default the scheme's home pose.
        #[arg(long, short, allow_hyphen_values = true)]
        joints: Option<String>,
        #[command(flatten)]
        out: NoFormatArg,
    },
    /// Print a scheme's canonical matrix: the same for two schemes exactly
    /// when they are the same arm (same bodies, same tool pose at every
    /// joint vector).
    Canon {
        /// Scheme file (RON) or a bare 3-row matrix, or `-` (default) for stdin.
        #[arg(value_name = "FILE", default_value = "-")]
        file: PathBuf,
        /// Also identify arms that differ only in a joint's sign or zero.
        #[arg(long, value_enum, value_name = "LEVEL")]
        up_to: Option<UpTo>,
        /// The base's pedestal height (mm) of a bare matrix, which the
        /// matrix cannot hold (part of the arm: printed as `# base height`).
        #[arg(long, value_name = "MM")]
        base_height: Option<f64>,
        #[command(flatten)]
        out: FormatArg,
    },
    /// Stream every realisable scheme of N modules (rules in force, home
    /// free of collisions), each arm once, as its canonical matrix.
    Enumerate(EnumerateArgs),
}

/// `scheme canon --up-to`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum UpTo {
    /// Arms that differ only in a joint's sign or zero are one.
    JointDirection,
}

/// What `scheme enumerate` prints per scheme.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum SchemeFormat {
    /// The 3-row matrix, a blank line after each (`scheme decode` reads one).
    Matrix,
    /// One JSON record per scheme.
    Json,
    /// The scheme as RON, a blank line after each.
    Ron,
}

#[derive(Debug, Args)]
pub struct EnumerateArgs {
    /// Number of modules (the base not counted).
    #[arg(long, value_name = "N")]
    pub modules: usize,
    /// Module types to build from, e.g. `1,2` (default every type of the
    /// catalogue).
    #[arg(long, value_name = "TYPES", value_delimiter = ',')]
    pub types: Option<Vec<u8>>,
    /// Joint count MIN..MAX (or one number).
    #[arg(long, value_name = "MIN..MAX")]
    pub joints: Option<String>,
    /// Take shard K of N (1-based): N processes with K = 1..N cover the
    /// space exactly once; their outputs concatenate.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<String>,
    /// Output: matrix (default), json or ron.
    #[arg(long, value_enum, value_name = "FORMAT")]
    pub format: Option<SchemeFormat>,
    /// Print only the number of schemes.
    #[arg(long)]
    pub count: bool,
}

/// What `reach` prints.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ReachFormat {
    /// A summary (the default).
    Human,
    /// One JSON record.
    Json,
    /// The reachable voxel centres, one `x,y,z` line each (mm).
    Csv,
}

#[derive(Debug, Args)]
pub struct ReachArgs {
    /// Scheme file (RON).
    #[arg(value_name = "SCHEME")]
    pub scheme: PathBuf,
    /// Tool orientation: `any` (default), `down` (tool z along world -z)
    /// or "rx ry rz" (deg, R = Rz Ry Rx); fixed ones are decided by IK.
    #[arg(long, allow_hyphen_values = true, value_name = "ORIENTATION", default_value = "any")]
    pub orientation: String,
    /// Voxel edge (mm).
    #[arg(long, value_name = "MM", default_value_t = 10.0, allow_hyphen_values = true)]
    pub resolution: f64,
    /// Joint vectors drawn (default 4,000,000: arm6 at 10 mm in about 3.5 s
    /// on 2 cores, release).
    #[arg(long, value_name = "N")]
    pub samples: Option<usize>,
    /// Write the top and side heat maps to this PNG.
    #[arg(short, long, value_name = "PNG")]
    pub output: Option<PathBuf>,
    /// Payload at the tool (kg): a voxel counts only where its pose holds
    /// it within every joint's rated torque (force), gravity only.
    #[arg(long, value_name = "KG", allow_hyphen_values = true)]
    pub payload: Option<f64>,
    /// Output: human (default), json, or csv (the voxel centres).
    #[arg(long, value_enum, value_name = "FORMAT")]
    pub format: Option<ReachFormat>,
}

#[derive(Debug, Args)]
pub struct DesignArgs {
    /// Targets file: one pose a line, `x y z rx ry rz` (mm, deg; R = Rz Ry
    /// Rx) of the tool place of the last module (no tool offset), `#`
    /// comments.
    #[arg(long, value_name = "FILE", required_unless_present = "merge")]
    pub targets: Option<PathBuf>,
    /// Targets are `x y z` positions: any orientation will do.
    #[arg(long)]
    pub position_only: bool,
    /// Payload at the tool (kg), held at every target within every joint's
    /// rated torque (force).
    #[arg(long, value_name = "KG", allow_hyphen_values = true)]
    pub payload: Option<f64>,
    /// Search arms of 1..=N modules (the base not counted).
    #[arg(long, value_name = "N", default_value_t = 8)]
    pub max_modules: usize,
    /// Module types to build from, e.g. `1,2` (default every type of the
    /// catalogue).
    #[arg(long, value_name = "TYPES")]
    pub types: Option<String>,
    /// Joint count MIN..MAX (or one number); a full pose in general needs
    /// 6 joints, so `--joints 6..8` skips the arms that cannot.
    #[arg(long, value_name = "MIN..MAX")]
    pub joints: Option<String>,
    /// Keep the best K arms (and with -o write K scheme files).
    #[arg(long, value_name = "K", default_value_t = 3)]
    pub top: usize,
    /// Take shard K of N (1-based); `--merge` joins the shards' JSON
    /// outputs into the unsharded result.
    #[arg(long, value_name = "K/N", conflicts_with = "merge")]
    pub shard: Option<String>,
    /// Stop after this many seconds with the best arms seen so far (then
    /// not proved the fewest; the output depends on the machine's speed).
    #[arg(long, value_name = "SECONDS", allow_hyphen_values = true, conflicts_with_all = ["merge", "shard"])]
    pub time_limit: Option<f64>,
    /// Merge the JSON outputs of shards (`--format json`) instead of
    /// searching.
    #[arg(long, value_name = "FILES", num_args = 1.., conflicts_with = "targets")]
    pub merge: Option<Vec<PathBuf>>,
    /// Write each arm as a RON scheme file and its assembly sheet (PNG)
    /// into this directory.
    #[arg(short, long, value_name = "DIR")]
    pub output: Option<PathBuf>,
    #[command(flatten)]
    pub out: FormatArg,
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
    #[command(flatten)]
    pub out: FormatArg,
}

#[derive(Debug, Args)]
pub struct TorqueArgs {
    /// Scheme file (RON).
    #[arg(value_name = "SCHEME")]
    pub scheme: PathBuf,
    /// Joint values "j1 j2 ..." (deg, mm for the linear module); default
    /// the scheme's home pose.
    #[arg(long, short, allow_hyphen_values = true, value_name = "Q")]
    pub joints: Option<String>,
    /// Joint speeds "v1 v2 ..." (deg/s, mm/s), each within its joint's
    /// max_speed; default at rest.
    #[arg(long, allow_hyphen_values = true, value_name = "QD", conflicts_with = "worst")]
    pub speeds: Option<String>,
    /// Joint accelerations "a1 a2 ..." (deg/s², mm/s²), each within its
    /// joint's max_accel; default none.
    #[arg(long, allow_hyphen_values = true, value_name = "QDD", conflicts_with = "worst")]
    pub accels: Option<String>,
    /// The payload at the tool (kg, 0..=1000), replacing the scheme's mass
    /// (at the scheme's payload centre, else the tool point).
    #[arg(long, value_name = "KG", allow_hyphen_values = true)]
    pub payload: Option<f64>,
    /// Search each joint's worst static load over the joint ranges
    /// (within the limits, no self-collision) and print it with its pose.
    #[arg(long, conflicts_with = "joints")]
    pub worst: bool,
    #[command(flatten)]
    pub out: FormatArg,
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
    #[command(flatten)]
    pub out: FormatArg,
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
        #[command(flatten)]
        out: NoFormatArg,
        #[command(flatten)]
        cat: NoCatalogArg,
    },
    /// Print a shell completion script.
    Completions {
        #[arg(value_enum)]
        shell: clap_complete::Shell,
        #[command(flatten)]
        out: NoFormatArg,
        #[command(flatten)]
        cat: NoCatalogArg,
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
    #[command(flatten)]
    pub out: FormatArg,
}

#[derive(Debug, Args)]
#[command(after_help = "Views: iso, front (from -y), back, left, right or side (from +x), top, bottom.\n\
Exit codes: 0 written; 1 the scheme or joint values are wrong; 2 usage error, unreadable input or unwritable output.\n\
Nothing is left behind on failure: files are written to a temporary name and renamed.")]
pub struct RenderArgs {
    /// Scheme files (RON); several need --out-dir.
    #[arg(required = true, value_name = "SCHEME")]
    pub schemes: Vec<PathBuf>,
    /// Output file: .png, or .glb for a glTF scene (with --program, .gif or
    /// .glb for the animated dry run).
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
    /// With --program: frames per second of the GIF, or key frames per
    /// second of the glTF animation (1..=50).
    #[arg(long, value_name = "N", default_value_t = 10, requires = "program")]
    pub fps: u32,
    /// With --program: a PNG of the pose at the end of program line N
    /// instead of the animation.
    #[arg(long, value_name = "N", requires = "program", value_parser = clap::value_parser!(u32).range(1..))]
    pub line: Option<u32>,
    /// With --line: which run of that line to draw when it runs more than
    /// once (in a loop or a subroutine); 1 = the first (default).
    #[arg(long, value_name = "K", requires = "line", value_parser = clap::value_parser!(u32).range(1..))]
    pub pass: Option<u32>,
    /// With --program: taught positions (default: the file the program's
    /// USES names, beside the program).
    #[arg(long, value_name = "FILE", requires = "program")]
    pub positions: Option<PathBuf>,
    #[command(flatten)]
    pub out: FormatArg,
    #[command(flatten)]
    pub limits: LimitArgs,
}

#[derive(Debug, Args)]
pub struct CheckArgs {
    /// Scheme file (RON).
    #[arg(value_name = "SCHEME")]
    pub scheme: PathBuf,
    /// Motion programs (see GRAMMAR.md): each is checked on the one cell,
    /// reported in the order given; the exit code is the worst.
    #[arg(value_name = "PROGRAM", required = true)]
    pub programs: Vec<PathBuf>,
    /// Positions file (RON) with the taught arrays, for every program;
    /// default each program's `USES "file"` (relative to the program).
    #[arg(long, value_name = "FILE")]
    pub positions: Option<PathBuf>,
    /// Wait for Enter before each command (the paper's STEP); `q` aborts.
    /// One program only.
    #[arg(long)]
    pub step: bool,
    /// Programs checked at once, 1..=1024 (default: one per core, or
    /// RAYON_NUM_THREADS); the output is the same whatever the number.
    #[arg(long, short = 'j', value_name = "N", value_parser = clap::value_parser!(u16).range(1..=1024))]
    pub jobs: Option<u16>,
    /// Input script: lines `TIME IN N ON|OFF` (default: every awaited
    /// input arrives at once, `IF IN` reads OFF).
    #[arg(long, value_name = "FILE")]
    pub inputs: Option<PathBuf>,
    /// Also write an HTML report of the dry run to FILE: one
    /// self-contained page (summary, plots over time, pictures of the arm,
    /// the listing). One PROGRAM only.
    #[arg(long, value_name = "FILE")]
    pub report: Option<PathBuf>,
    #[command(flatten)]
    pub limits: LimitArgs,
    #[command(flatten)]
    pub out: ReportFormatArg,
}

#[derive(Debug, Args)]
pub struct RunArgs {
    /// Scheme file (RON).
    #[arg(value_name = "SCHEME")]
    pub scheme: PathBuf,
    /// Motion program (see GRAMMAR.md).
    #[arg(value_name = "PROGRAM")]
    pub program: PathBuf,
    /// Positions file; default the program's `USES "file"`.
    #[arg(long, value_name = "FILE")]
    pub positions: Option<PathBuf>,
    /// Input script the dry run assumes, as for `modarm check --inputs`;
    /// on the drives every `IF IN` must find the state it assumed.
    #[arg(long, value_name = "FILE")]
    pub inputs: Option<PathBuf>,
    /// Wait for Enter before each motion; `q` stops.
    #[arg(long)]
    pub step: bool,
    /// Largest allowed deviation from the planned path, 0.01..=10 deg / mm
    /// (the start pose is checked to 0.1 deg / mm whatever this is).
    #[arg(long, default_value_t = 1.0, value_parser = tolerance_arg)]
    pub tolerance: f64,
    #[command(flatten)]
    pub unreferenced: UnreferencedArg,
    #[command(flatten)]
    pub port: PortArgs,
    #[command(flatten)]
    pub limits: LimitArgs,
    #[command(flatten)]
    pub out: FormatArg,
}

#[derive(Debug, Args)]
#[command(after_help = "Line commands (stdin not a terminal, or --line): mode joint|world|tool, \
speed 1/4|1/2|3/4|1, jog AXIS ±AMOUNT (j1..jN, x, y, z in mm, rx, ry, rz in deg; at most 360 deg or 1000 mm), \
coord NAME, hold [N], goto NAME[i] (or a pose expression over the arrays, e.g. goto SHIFT(P[1] BY 0, 0, 30)), list, show, save, snap FILE.png, quit.\n\
With --program, a program with static errors (as `modarm check` finds them) is refused before the pendant opens.\n\
The positions file is rewritten atomically after every HOLD.\n\
Exit codes: 0 ok; 1 a command was wrong or the input invalid; 2 usage error or unreadable file; 3 bus fault; \
4 with --port, drives not zeroed or referenced since power-up (`modarm bus zero`, `modarm bus reference`).")]
pub struct TeachArgs {
    /// Scheme file (RON).
    #[arg(value_name = "SCHEME")]
    pub scheme: PathBuf,
    /// Motion program whose COORD arrays are offered (and whose `USES`
    /// names the positions file).
    #[arg(long, value_name = "PROGRAM")]
    pub program: Option<PathBuf>,
    /// Positions file to teach into (loaded when it exists); default the
    /// program's `USES` file, else PROGRAM.positions.ron, else
    /// SCHEME.positions.ron in the current directory.
    #[arg(long, value_name = "FILE")]
    pub positions: Option<PathBuf>,
    /// Serial device of the bus (real drives or `modarm bus emulate`);
    /// without it the pendant runs on the kinematic model alone.
    #[arg(long, value_name = "PORT")]
    pub port: Option<String>,
    /// Baud rate of the bus, 9600..=1000000.
    #[arg(long, default_value_t = 115_200, requires = "port",
          value_parser = clap::value_parser!(u32).range(9_600..=1_000_000))]
    pub baud: u32,
    /// Reply timeout on the bus, 5..=120 ms (as for `modarm run`).
    #[arg(long, default_value_t = 50, value_name = "MS", requires = "port",
          value_parser = clap::value_parser!(u64).range(crate::bus::driver::TIMEOUT_MS_RANGE))]
    pub timeout: u64,
    /// Retries after a timeout or damaged reply, 0..=50; a drive is lost
    /// at most 250 ms after its first unanswered frame.
    #[arg(long, default_value_t = 3, requires = "port", value_parser = clap::value_parser!(u32).range(0..=50))]
    pub retries: u32,
    /// With --port: jog drives not zeroed or referenced since they powered
    /// up (a bench test); warns loudly.
    #[arg(long, requires = "port")]
    pub unreferenced_ok: bool,
    /// Start pose "j1 j2 ..." (deg / mm) on the model (default home);
    /// on the bus the drives' actual positions are used.
    #[arg(long, short, allow_hyphen_values = true, conflicts_with = "port")]
    pub joints: Option<String>,
    /// Line mode even on a terminal.
    #[arg(long)]
    pub line: bool,
    #[command(flatten)]
    pub out: FormatArg,
}

#[derive(Debug, Subcommand)]
pub enum BusCommand {
    /// List the drives that answer (address, firmware); with --scheme,
    /// compare them with the scheme's bus addresses (missing drives: exit 3).
    Scan {
        #[command(flatten)]
        port: PortArgs,
        /// Scheme whose joints' bus addresses must all answer.
        #[arg(long, value_name = "FILE")]
        scheme: Option<PathBuf>,
        /// Highest address to try (from 1).
        #[arg(long, default_value_t = 8, value_parser = clap::value_parser!(u8).range(1..=255))]
        up_to: u8,
        #[command(flatten)]
        out: FormatArg,
    },
    /// Show each drive's actual and target position, speed and whether it
    /// reached its target.
    Status {
        #[command(flatten)]
        port: PortArgs,
        /// Scheme: show the scheme's drives, with joint values in deg / mm.
        #[arg(long, value_name = "FILE")]
        scheme: Option<PathBuf>,
        /// Without --scheme: addresses 1..N (the ones that answer).
        #[arg(long, default_value_t = 8, value_parser = clap::value_parser!(u8).range(1..=255))]
        up_to: u8,
        #[command(flatten)]
        out: FormatArg,
    },
    /// Set the drives' position counters to the joint values the arm
    /// stands at.
    ///
    /// The arm stands at known joint values (aligned to its marks, or at a
    /// stop); each drive's actual position (SAP 1) becomes their counts, is
    /// read back, and the drive is marked referenced until it powers off.
    /// Refused while any drive moves (exit 4); nothing moves.
    Zero(ZeroArgs),
    /// Find the joints' switches with the drives' own reference search.
    ///
    /// TMCL RFS, one joint at a time from the tool towards the base (or the
    /// scheme's `reference.order`), each search watched like `modarm run`
    /// (collisions, joint limits, stall, Ctrl-C: every drive stopped);
    /// after it each counter equals the joint value at its switch (the
    /// scheme's `reference` settings) and the drive is marked referenced.
    Reference(ReferenceArgs),
    /// Move the scheme's joints to given values over the bus, watched like
    /// `modarm run` (deviation, stall, bus faults, Ctrl-C: emergency stop).
    Move(MoveArgs),
    /// Emulate TMCL stepper drives on a pseudo-terminal, until Ctrl-C.
    ///
    /// Fault SPECs: drop:K (every K-th reply lost), corrupt:K (every K-th
    /// reply damaged), delay:MS[:K] (every K-th reply MS ms late),
    /// silent:ADDR:SECONDS (drive stops answering that long after its first
    /// frame), stall:ADDR (drive never moves), drift:ADDR:COUNTS_PER_S
    /// (actual position drifts from the commanded path while moving),
    /// reset:ADDR:SECONDS (drive power-cycled that long after its first
    /// frame: counter 0, parameters and user variables at power-up),
    /// slow:ADDR:FACTOR (drive reaches only FACTOR, in (0, 1], of any speed
    /// it is given), offset:ADDR:COUNTS (drive reports its position COUNTS
    /// off its counter). ADDR is a drive of this bus (1..=N), SECONDS >= 0.
    Emulate {
        /// Number of drives, at addresses 1..N.
        #[arg(long, default_value_t = 8, value_parser = clap::value_parser!(u8).range(1..=8))]
        drives: u8,
        /// Also create a symlink to the device at PATH (removed on exit).
        #[arg(long, value_name = "PATH")]
        link: Option<PathBuf>,
        /// Inject a fault (repeatable); see above for the syntax.
        #[arg(long = "fault", value_name = "SPEC")]
        faults: Vec<String>,
        /// Set a digital input (repeatable): ADDR:PORT:ON|OFF[:AFTER_S],
        /// from AFTER_S seconds after the drive's first frame; unset
        /// inputs read back the output of the same port.
        #[arg(long = "input", value_name = "SPEC")]
        inputs: Vec<String>,
        /// A reference switch (repeatable): ADDR:COUNTS[:-|+], pressed at
        /// COUNTS (motor position counted from power-up) and below (-, the
        /// default) or above (+); found by RFS.
        #[arg(long = "switch", value_name = "SPEC")]
        switches: Vec<String>,
        /// Start every drive referenced, as if `modarm bus zero` had run at
        /// the joints' zero (to try programs without referencing first).
        #[arg(long)]
        referenced: bool,
        #[command(flatten)]
        wire: WireArgs,
        /// Write each drive's velocity every 5 ms to FILE (`t_s address
        /// velocity slowest`, counts/s; `slowest` is the smallest |velocity|
        /// since the line before), written out when the emulator ends.
        #[arg(long, value_name = "FILE")]
        velocity_log: Option<PathBuf>,
        #[command(flatten)]
        out: FormatArg,
        #[command(flatten)]
        cat: NoCatalogArg,
    },
}

/// The emulator's wire timing.
#[derive(Debug, Args)]
pub struct WireArgs {
    /// Baud rate of the modelled wire: every frame takes 9 bytes x 10 bits
    /// / baud each way.
    #[arg(long, default_value_t = 115_200, value_parser = clap::value_parser!(u32).range(9_600..=1_000_000))]
    pub baud: u32,
    /// A drive's reply latency, ms (between the command's last byte and the
    /// reply's first), 0..=50.
    #[arg(long, default_value_t = crate::bus::emulator::DEFAULT_LATENCY_MS, value_name = "MS",
        value_parser = parse_latency)]
    pub latency_ms: f64,
    /// No wire time and no latency: replies at once (for tests where only
    /// the logic counts); not with --baud or --latency-ms.
    #[arg(long, conflicts_with_all = ["baud", "latency_ms"])]
    pub fast: bool,
}

fn parse_latency(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if (0.0..=50.0).contains(&v) => Ok(v),
        _ => Err(format!("`{s}` is not a latency in 0..=50 ms")),
    }
}

#[derive(Debug, Args)]
pub struct PortArgs {
    /// Serial device of the bus (e.g. /dev/ttyUSB0, or the emulator's).
    #[arg(long, value_name = "PORT")]
    pub port: String,
    /// Baud rate, 9600..=1000000.
    #[arg(long, default_value_t = 115_200, value_parser = clap::value_parser!(u32).range(9_600..=1_000_000))]
    pub baud: u32,
    /// Reply timeout, 5..=120 ms (at least both frames' wire time + 1 ms).
    #[arg(long, default_value_t = 50, value_name = "MS", value_parser = clap::value_parser!(u64).range(crate::bus::driver::TIMEOUT_MS_RANGE))]
    pub timeout: u64,
    /// Retries after a timeout or damaged reply, 0..=50; a drive is lost
    /// when they are used up or another attempt would end more than 250 ms
    /// after the first.
    #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u32).range(0..=50))]
    pub retries: u32,
    /// Write every frame sent and received to FILE.
    #[arg(long, value_name = "FILE")]
    pub trace: Option<PathBuf>,
}

/// `--unreferenced-ok` of the commands that move drives.
#[derive(Debug, Clone, Copy, Default, Args)]
pub struct UnreferencedArg {
    /// Move drives even though they were not zeroed or referenced since
    /// they powered up (a bench test: joint values and collision checks
    /// are then guesses); warns loudly.
    #[arg(long)]
    pub unreferenced_ok: bool,
}

#[derive(Debug, Args)]
pub struct ZeroArgs {
    /// Scheme file (RON).
    #[arg(value_name = "SCHEME")]
    pub scheme: PathBuf,
    /// The joint values "j1 j2 ..." (deg / mm) the arm stands at now.
    #[arg(long, short, allow_hyphen_values = true)]
    pub joints: String,
    #[command(flatten)]
    pub port: PortArgs,
    #[command(flatten)]
    pub out: FormatArg,
}

#[derive(Debug, Args)]
pub struct ReferenceArgs {
    /// Scheme file (RON) with `reference` settings.
    #[arg(value_name = "SCHEME")]
    pub scheme: PathBuf,
    /// Only these joints, e.g. 1,3 (default every joint with settings).
    #[arg(long, short, value_name = "J1,J2", value_delimiter = ',', value_parser = clap::value_parser!(u8).range(1..=8))]
    pub joints: Option<Vec<u8>>,
    #[command(flatten)]
    pub port: PortArgs,
    #[command(flatten)]
    pub out: FormatArg,
}

#[derive(Debug, Args)]
pub struct MoveArgs {
    /// Scheme file (RON).
    #[arg(value_name = "SCHEME")]
    pub scheme: PathBuf,
    /// Target joint values "j1 j2 ..." (deg / mm).
    #[arg(long, short, allow_hyphen_values = true)]
    pub joints: String,
    /// Fraction of every joint's max speed, 0.01..=1.
    #[arg(long, default_value_t = 1.0, value_parser = speed_arg)]
    pub speed: f64,
    /// Largest allowed deviation from the planned path, 0.01..=10 deg / mm.
    #[arg(long, default_value_t = 1.0, value_parser = tolerance_arg)]
    pub tolerance: f64,
    #[command(flatten)]
    pub unreferenced: UnreferencedArg,
    #[command(flatten)]
    pub port: PortArgs,
    #[command(flatten)]
    pub out: FormatArg,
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
        Ok(v) => Err(format!("{} is out of range: {valid}", Num(v))),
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

/// `--tolerance`: a number within [`Settings::TOLERANCE`].
fn tolerance_arg(s: &str) -> Result<f64, String> {
    let t: f64 = s.trim().parse().map_err(|_| format!("`{s}` is not a number"))?;
    Settings::default().with_tolerance(t).map(|v| v.tolerance()).map_err(|e| e.to_string())
}

/// `--speed`: a fraction of the joints' max speed in [`MIN_SPEED`]..=1.
fn speed_arg(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(v) if (MIN_SPEED..=1.0).contains(&v) => Ok(v),
        Ok(v) => Err(format!("{} is out of range: give a fraction of the max speed in {MIN_SPEED}..=1", Num(v))),
        Err(_) => Err(format!("`{s}` is not a number: give a fraction of the max speed in {MIN_SPEED}..=1")),
    }
}
