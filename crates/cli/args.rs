//! The command line (clap derive).

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand};

/// Workspace analysis and offline programming for the Pioneer Arm.
///
/// Exit codes: 0 success, 1 no valid solution (the output says why, with numbers),
/// 2 bad input.
#[derive(Debug, Parser)]
#[command(name = "pioneer-arm", version, about, long_about = None)]
pub(crate) struct Cli {
    /// Arm description (TOML, see `pioneer-arm describe`); default: the nominal arm.
    #[arg(long, global = true, value_name = "FILE")]
    pub arm: Option<PathBuf>,

    /// Print JSON (angles in radians, points in metres) instead of tables.
    #[arg(long, global = true)]
    pub json: bool,

    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub(crate) enum Command {
    /// Print the arm description as commented TOML (save, edit, pass back with --arm).
    Describe,
    /// Forward kinematics: joint frames and the tool frame of one configuration.
    Fk(FkArgs),
    /// Closed-form inverse kinematics for a tool point and a pitch or approach direction.
    Ik(IkArgs),
    /// Plan a pick-and-place task (TOML) into a servo program (CSV).
    PickPlace(PickPlaceArgs),
    /// Sample a program through the arm model: tool path, constraint checks, charts.
    /// Exits 1 when the program breaks a constraint its labels ask for.
    Simulate(SimulateArgs),
    /// Replay a program on the arm over a serial port (or --dry-run without one).
    /// Exits 1 when a fault stopped the arm (the log says where to resume).
    ///
    /// Every way out stops the arm, and the log's `stop` row says which bytes the port
    /// accepted (a dead link accepts none, and the row says the stop could not be sent):
    ///
    /// - ARCOS, interrupted (Ctrl-C, SIGTERM, SIGHUP): ARM_STOP all, ARM_POWER 0, CLOSE.
    /// - ARCOS, any other fault once connected (no status, the arm strays from the program,
    ///   a failed write or read, no ARMINFO, slow replies): ARM_STOP all, CLOSE.
    /// - ARCOS, the end of the program: ARM_STOP all, ARM_PARK (not with --no-park), CLOSE.
    /// - SSC, interrupted or a failed write: servo power off (255 12 0), after the last
    ///   position sent; the end of the program: nothing (the servos hold the last keyframe,
    ///   powered).
    /// - A program or value refused: nothing is sent, and an existing log is left as it was.
    ///
    /// SSC has no read-back: dropped bytes, a silent or unplugged controller and servos
    /// that do not follow go undetected over SSC. Exit code 1 after every fault, including
    /// an interrupt.
    #[command(verbatim_doc_comment)]
    Run(RunArgs),
    /// Calibrate the arm description: from the arm's own ARMINFO (--port), by fitting
    /// it to measured poses (--fit), or plan the poses to measure (--plan).
    Calibrate(CalibrateArgs),
    /// Run a simulated arm controller on a pseudo-terminal (prints the path to connect to).
    Emulate(EmulateArgs),
    /// Map reachability and orientation limits over the arm's plane; charts and a report.
    Workspace(WorkspaceArgs),
    /// Answer from a map whether a point (and approach) is reachable.
    /// Exits 0 reachable, 1 not reachable, 2 bad input.
    Reach(ReachArgs),
    /// What-if analysis of changed joint limits: volume, index, sensitivity, job checks.
    Limits(LimitsArgs),
    /// Render a program as a 3D animation of the arm (GIF) and a PNG strip of key frames.
    Animate(AnimateArgs),
    /// Export the arm as URDF (ROS, RViz, MoveIt) with the toolkit's frames and limits.
    Urdf(UrdfArgs),
    /// Plan a weld along a seam (TOML job) into a servo program (CSV), with charts.
    /// Exits 1 when a seam point cannot be welded (nothing is written).
    Weld(WeldArgs),
    /// One self-contained HTML page for a task, weld job or program: summary numbers,
    /// charts and the animation.
    Report(ReportArgs),
    /// The paper's cases end to end: stacking, welding a line and an arc, the workspace,
    /// simulation and animation of every program, the SO-101's workspace, and one HTML
    /// page linking them.
    Demo(DemoArgs),
    /// Make an arm description from a URDF (a serial chain with a pitch–roll wrist, such
    /// as the SO-101), for --arm. Refuses a chain of another structure, naming the joint.
    ImportUrdf(ImportUrdfArgs),
    /// Print a shell completion script (bash, zsh, fish, elvish, powershell), generated
    /// from these definitions.
    Completions(CompletionsArgs),
    /// Print the manual page (roff), or write one page per command into --out DIR.
    Man(ManArgs),
}

/// What `limits --safe` keeps the most of.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub(crate) enum SafeObjective {
    /// The reachable volume.
    Volume,
    /// The volume weighted by the reachability index.
    Weighted,
}

#[derive(Debug, Args)]
pub(crate) struct CompletionsArgs {
    /// The shell to complete for.
    #[arg(value_enum, value_name = "SHELL")]
    pub shell: clap_complete::Shell,
}

#[derive(Debug, Args)]
pub(crate) struct ManArgs {
    /// Write pioneer-arm.1 and pioneer-arm-COMMAND.1 for every command into this
    /// directory (default: print pioneer-arm.1 to standard output).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
}

#[derive(Debug, Clone, Args)]
pub(crate) struct MapArgs {
    /// Cell size in r and z (`5mm`, `0.5cm`, `0.005` = metres) [default: 5mm].
    #[arg(long, allow_hyphen_values = true)]
    pub resolution: Option<String>,

    /// Approach directions per cell (a Fibonacci sphere).
    #[arg(long, default_value_t = 500)]
    pub directions: usize,

    /// Step of the roll-0 pitch sweep [deg].
    #[arg(long, allow_negative_numbers = true, default_value_t = 2.0)]
    pub pitch_step: f64,

    /// A scene file (TOML): `mounting_plane = true|false` and `[[box]]` tables with
    /// `min = [x, y, z]`, `max = [x, y, z]` in metres (e.g. the Pioneer 3-AT's deck).
    #[arg(long, value_name = "FILE")]
    pub scene: Option<PathBuf>,

    /// A box obstacle (the robot's deck): x0,y0,z0,x1,y1,z1 in metres.
    #[arg(long, value_name = "X0,Y0,Z0,X1,Y1,Z1", allow_hyphen_values = true)]
    pub deck: Option<String>,

    /// Let links go below the mounting plane (it is an obstacle by default).
    #[arg(long)]
    pub no_mounting_plane: bool,

    /// Run a map estimated (from its cells, directions and boxes) to take more than ten
    /// minutes; without it such a map is refused before it starts, with the estimate.
    #[arg(long)]
    pub no_work_limit: bool,
}

#[derive(Debug, Args)]
pub(crate) struct WorkspaceArgs {
    #[command(flatten)]
    pub map: MapArgs,

    /// Heights of the top views [m], comma separated.
    #[arg(long, default_value = "0.02,0.1,0.2", allow_hyphen_values = true)]
    pub heights: String,

    /// Pitch tolerance of the "programmable accuracy" layer [deg, 0 to 45]: how far the
    /// gripper may tilt from straight down.
    #[arg(
        long,
        value_name = "DEG",
        default_value_t = 0.0,
        allow_hyphen_values = true
    )]
    pub pitch_tolerance: f64,

    /// Where the map, the charts and index.html go.
    #[arg(short, long, value_name = "DIR", default_value = "reports/workspace")]
    pub out: PathBuf,

    /// The page above the report, `(text, relative path)`, when it is part of another
    /// (the demo's index).
    #[arg(skip)]
    pub up: Option<(String, PathBuf)>,
}

#[derive(Debug, Args)]
pub(crate) struct ReachArgs {
    /// The map file (written by `pioneer-arm workspace`); needed for the Pioneer Arm, not
    /// taken for a chain arm (whose answer is solved without one).
    #[arg(long, value_name = "FILE")]
    pub map: Option<PathBuf>,

    /// The tool point in the base frame [m].
    #[arg(long, value_name = "X,Y,Z", allow_hyphen_values = true)]
    pub point: String,

    /// The approach direction z_T (normalised; must not be zero).
    #[arg(long, value_name = "AX,AY,AZ", allow_hyphen_values = true)]
    pub approach: Option<String>,
}

#[derive(Debug, Args)]
pub(crate) struct UrdfArgs {
    /// Where to write the URDF (the main file); default: standard output.
    #[arg(short, long, value_name = "FILE")]
    pub output: Option<PathBuf>,
}

impl Command {
    /// The subcommand as typed.
    pub(crate) fn name(&self) -> &'static str {
        match self {
            Command::Describe => "describe",
            Command::Fk(_) => "fk",
            Command::Ik(_) => "ik",
            Command::PickPlace(_) => "pick-place",
            Command::Simulate(_) => "simulate",
            Command::Run(_) => "run",
            Command::Calibrate(_) => "calibrate",
            Command::Emulate(_) => "emulate",
            Command::Workspace(_) => "workspace",
            Command::Reach(_) => "reach",
            Command::Limits(_) => "limits",
            Command::Animate(_) => "animate",
            Command::Urdf(_) => "urdf",
            Command::Weld(_) => "weld",
            Command::Report(_) => "report",
            Command::Demo(_) => "demo",
            Command::ImportUrdf(_) => "import-urdf",
            Command::Completions(_) => "completions",
            Command::Man(_) => "man",
        }
    }
}

#[derive(Debug, Args)]
pub(crate) struct ImportUrdfArgs {
    /// The URDF file.
    #[arg(value_name = "FILE")]
    pub urdf: PathBuf,

    /// Where to write the description; default: standard output.
    #[arg(short, long, value_name = "ARM.toml")]
    pub output: Option<PathBuf>,

    /// The link that is the tool frame (`fk`'s frame "tool"); default:
    /// gripper_frame_link.
    #[arg(long, value_name = "LINK")]
    pub tool_link: Option<String>,

    /// The arm's name; default: the URDF's robot name.
    #[arg(long, value_name = "NAME")]
    pub name: Option<String>,
}

#[derive(Debug, Args)]
pub(crate) struct LimitsArgs {
    #[command(flatten)]
    pub map: MapArgs,

    /// A changed limit, `JOINT.min=VALUE` or `JOINT.max=VALUE` (joints: base, shoulder,
    /// elbow, wrist_roll, wrist_pitch): the servo's bound in ticks, or with --deg the
    /// model's bound in degrees (rounded inward to a tick). Repeatable.
    #[arg(
        long = "set",
        value_name = "JOINT.BOUND=VALUE",
        allow_hyphen_values = true
    )]
    pub set: Vec<String>,

    /// The --set values are model angles in degrees, and min/max the model's (for a
    /// servo of sign −1, the model's min is the servo's max tick).
    #[arg(long)]
    pub deg: bool,

    /// Relax each limit by this many ticks from the changed limits to measure the volume
    /// it costs, read off the limit curves (0 skips, unless --curves).
    #[arg(long, default_value_t = 5)]
    pub sensitivity_step: u8,

    /// Draw each joint's limit curves (volume against each bound over the servo's whole
    /// range, the other bounds at their changed values) and give them in --json.
    #[arg(long)]
    pub curves: bool,

    /// Pick-and-place tasks or weld jobs to check against the new limits. Repeatable.
    #[arg(long, value_name = "TASK_OR_JOB.toml")]
    pub check: Vec<PathBuf>,

    /// A chain arm's top views (the gripper down) at these heights [m], comma-separated
    /// [default: 0.02,0.05]; the Pioneer's map has none.
    #[arg(long, value_name = "Z,...", allow_hyphen_values = true)]
    pub heights: Option<String>,

    /// Where the charts and index.html go; with --safe, the description to write
    /// (SAFE.toml) [default: reports/limits].
    #[arg(short, long, value_name = "DIR|SAFE.toml")]
    pub out: Option<PathBuf>,

    /// Find safe limits among the --scene's boxes: the box of limits, inside the current
    /// ones, that keeps the most volume with no configuration in it putting a link, the
    /// gripper or a carried block into a box (proved, not sampled); -o names the
    /// description to write.
    #[arg(long, requires = "scene")]
    pub safe: bool,

    /// With --safe: a program (CSV), pick-and-place task or weld job (TOML) whose
    /// keyframes the safe limits must keep. Repeatable.
    #[arg(long, value_name = "PROGRAM|TASK|JOB", requires = "safe")]
    pub keep: Vec<PathBuf>,

    /// With --safe: how far every solid keeps from the scene's boxes [mm] (0: no contact).
    #[arg(long, default_value_t = 0.0, requires = "safe")]
    pub margin: f64,

    /// With --safe: what each cut keeps the most of: `volume`, or `weighted` (volume ×
    /// mean reachability index: a cut that pins a wrist costs the directions it loses).
    #[arg(long, value_enum, default_value = "volume", requires = "safe")]
    pub objective: SafeObjective,

    /// With --safe: the most configurations one proof measures before it counts the part
    /// of the box it has not cleared as a strike (smaller: faster, more conservative
    /// limits; never an unproved "safe").
    #[arg(long, default_value_t = planning::limits::PROOF_BUDGET, requires = "safe")]
    pub proof_budget: usize,

    /// With --safe: where the page goes.
    #[arg(
        long,
        value_name = "DIR",
        default_value = "reports/limits-safe",
        requires = "safe"
    )]
    pub report: PathBuf,
}

#[derive(Debug, Args)]
pub(crate) struct EmulateArgs {
    /// The controller to emulate (feetech: six STS3215 bus servos of a chain arm's
    /// description, --arm).
    #[arg(long, value_enum, default_value_t = ProtocolArg::Arcos)]
    pub protocol: ProtocolArg,

    /// The line speed it paces bytes at [baud; ARCOS and SSC 300–115200, default 9600;
    /// feetech one of the STS3215's, default 1000000].
    #[arg(long, value_parser = baud)]
    pub baud: Option<u32>,

    /// Stop after this many seconds [0–1e6] (default: at Ctrl-C, SIGTERM or SIGHUP).
    #[arg(long, value_name = "S", value_parser = emulator_seconds)]
    pub seconds: Option<f64>,

    /// Fault: probability of dropping each received byte [0–1].
    #[arg(long, value_name = "P", default_value_t = 0.0, value_parser = probability)]
    pub drop_rate: f64,

    /// Fault: probability of corrupting each received byte [0–1].
    #[arg(long, value_name = "P", default_value_t = 0.0, value_parser = probability)]
    pub corrupt_rate: f64,

    /// Fault: delay every reply by this much [ms, 0–60000].
    #[arg(
        long,
        value_name = "MS",
        default_value_t = 0,
        value_parser = clap::value_parser!(u64).range(..=MAX_REPLY_DELAY_MS)
    )]
    pub reply_delay_ms: u64,

    /// Fault: stop answering this long after OPEN (SSC: the first command) [s, 0–1e6].
    #[arg(long, value_name = "S", value_parser = emulator_seconds)]
    pub stop_answering_after: Option<f64>,

    /// Fault: hang up this long after OPEN (SSC: the first command) [s, 0–1e6].
    #[arg(long, value_name = "S", value_parser = emulator_seconds)]
    pub disconnect_after: Option<f64>,

    /// Seed of the fault injection.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,

    /// Fault (feetech): servo ID stops answering S seconds after the first packet.
    #[arg(long, value_name = "ID@S", value_parser = id_at_seconds)]
    pub silent_servo: Option<(u8, f64)>,

    /// Fault (feetech): servo ID stalls (stops moving, reports an overload) S seconds
    /// after the first packet.
    #[arg(long, value_name = "ID@S", value_parser = id_at_seconds)]
    pub stall_servo: Option<(u8, f64)>,

    /// Fault (feetech): servo ID answers with the ID OTHER in its status packets.
    #[arg(long, value_name = "ID:OTHER", value_parser = id_pair)]
    pub wrong_id: Option<(u8, u8)>,
}

/// The serial protocol.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub(crate) enum ProtocolArg {
    /// The arm on a Pioneer 3-AT, through the robot's arm servers.
    Arcos,
    /// The standalone arm's SSC controller.
    Ssc,
    /// A chain arm's Feetech STS3215 bus servos (the SO-101), with read-back.
    Feetech,
}

impl ProtocolArg {
    /// The line speed when --baud is not given \[baud\].
    pub(crate) fn default_baud(self) -> u32 {
        match self {
            ProtocolArg::Arcos | ProtocolArg::Ssc => executor::link::DEFAULT_BAUD,
            ProtocolArg::Feetech => executor::feetech::registers::DEFAULT_BAUD,
        }
    }

    /// `given`, or the default, checked against what this protocol's line runs at.
    pub(crate) fn baud(self, given: Option<u32>) -> Result<u32, crate::error::CliError> {
        let b = given.unwrap_or_else(|| self.default_baud());
        let ok = match self {
            ProtocolArg::Arcos | ProtocolArg::Ssc => executor::link::BAUD_RANGE.contains(&b),
            ProtocolArg::Feetech => executor::feetech::registers::BAUDS.contains(&b),
        };
        if ok {
            return Ok(b);
        }
        Err(crate::error::CliError::BadArgument {
            flag: "--baud",
            reason: match self {
                ProtocolArg::Feetech => format!(
                    "an STS3215 bus runs at one of {} baud, not {b}",
                    executor::feetech::registers::BAUDS
                        .map(|b| b.to_string())
                        .join(", ")
                ),
                _ => format!(
                    "ARCOS and SSC lines run at {}–{} baud, not {b}",
                    executor::link::BAUD_RANGE.start(),
                    executor::link::BAUD_RANGE.end()
                ),
            },
        })
    }
}

/// The ARMpac status byte layout.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub(crate) enum LayoutArg {
    /// ARIA's reading (the default).
    Aria,
    /// The manuals' and Player's reading.
    Manual,
}

#[derive(Debug, Args)]
pub(crate) struct RunArgs {
    /// The program (CSV).
    #[arg(value_name = "PROGRAM.csv")]
    pub program: PathBuf,

    /// The serial port (required unless --dry-run).
    #[arg(long, value_name = "PATH", required_unless_present = "dry_run")]
    pub port: Option<String>,

    /// The controller's protocol (feetech: a chain arm's bus servos, --arm).
    #[arg(long, value_enum, default_value_t = ProtocolArg::Arcos)]
    pub protocol: ProtocolArg,

    /// Line speed [baud; ARCOS and SSC 300–115200, default 9600; feetech one of the
    /// STS3215's, default 1000000].
    #[arg(long, value_parser = baud)]
    pub baud: Option<u32>,

    /// Everything but the port: timing, speeds and the bytes that would be sent.
    #[arg(long)]
    pub dry_run: bool,

    /// The execution log (CSV, the main file of a run); default:
    /// reports/<program name>/execution-log.csv under the current directory. It is
    /// created (or truncated) only once the port is open; a run that cannot start leaves an
    /// existing log as it was and creates no directory. Rows are flushed as they happen.
    #[arg(short = 'o', long, value_name = "FILE")]
    pub log: Option<PathBuf>,

    /// Continue an interrupted run at this keyframe (its label, when no other keyframe
    /// has it, or its number as the log shows it, 0 = the first row), after a slow, safe
    /// move to it.
    #[arg(long, value_name = "LABEL|ROW")]
    pub resume_from: Option<String>,

    /// The ARMpac status byte layout.
    #[arg(long, value_enum, default_value_t = LayoutArg::Aria)]
    pub layout: LayoutArg,

    /// Wait after powering the servos (ARCOS; the arm shakes for about 2 s) [s, 0–60].
    #[arg(long, value_name = "S", default_value_t = 2.0, value_parser = power_up_wait)]
    pub power_up_wait: f64,

    /// Keep the arm powered where the program ends, instead of parking it (ARCOS).
    #[arg(long)]
    pub no_park: bool,

    /// Feetech: at the end (once held), move to the description's rest pose, hold there,
    /// then switch torque off. Without it the arm is held where the program ends.
    #[arg(long, conflicts_with = "torque_off_at_end")]
    pub park: bool,

    /// Feetech: switch torque off where the program ends, once held. An SO-101 falls
    /// under gravity without torque: only for an arm that rests on something there.
    #[arg(long)]
    pub torque_off_at_end: bool,

    /// Feetech: the measurements template of the `calibrate --plan` that wrote this
    /// program; at each pose the servos' ticks are read back, and the template with the
    /// ticks the arm reached (its x, y, z kept) is written beside it as
    /// <stem>-read-back.csv, the file to measure into and fit.
    #[arg(long, value_name = "MEASUREMENTS.csv")]
    pub read_back: Option<PathBuf>,

    /// Feetech: how far a servo may stray from its commanded positions before the run
    /// stops [ticks, 1–1024].
    #[arg(long, value_name = "TICKS", default_value_t = 48.0, value_parser = tolerance_ticks)]
    pub tolerance: f64,

    /// Run a program written for another arm description than --arm as it is (refused
    /// otherwise, naming the values that differ): the same ticks put the other arm
    /// elsewhere. A calibrated arm should have its programs planned again instead.
    #[arg(long)]
    pub allow_other_arm: bool,
}

#[derive(Debug, Args)]
pub(crate) struct CalibrateArgs {
    /// The serial port of the robot (ARCOS): read the arm's own calibration (ARMINFO).
    #[arg(long, value_name = "PATH", required_unless_present_any = ["fit", "plan"], conflicts_with_all = ["fit", "plan"])]
    pub port: Option<String>,

    /// The protocol of the port (arcos: the Pioneer's ARMINFO; feetech: each bus
    /// servo's registers, for a chain arm's description).
    #[arg(long, value_enum, default_value_t = ProtocolArg::Arcos)]
    pub protocol: ProtocolArg,

    /// Line speed [baud; ARCOS 300–115200, default 9600; feetech one of the STS3215's,
    /// default 1000000].
    #[arg(long, value_parser = baud)]
    pub baud: Option<u32>,

    /// Fit the arm description (--arm, or the nominal arm) to measured poses (CSV, see
    /// docs/calibration.md): servo centres and ticks per 90°, with --geometry and --frame.
    #[arg(long, value_name = "MEASUREMENTS.csv", conflicts_with = "plan")]
    pub fit: Option<PathBuf>,

    /// Plan N calibration poses: a program for `run` (-o) and a measurement template.
    #[arg(long, value_name = "N")]
    pub plan: Option<usize>,

    #[command(flatten)]
    pub calibration: CalibrationArgs,

    /// Where to write the description (ARMINFO: default standard output; --fit: the
    /// fitted description, required) or the program (--plan, required).
    #[arg(short, long, value_name = "FILE")]
    pub output: Option<PathBuf>,
}

/// The options of `calibrate --fit` and `calibrate --plan`.
#[derive(Debug, Args)]
pub(crate) struct CalibrationArgs {
    /// Also fit (or plan for) the link lengths, the shoulder offset and its height.
    #[arg(long)]
    pub geometry: bool,

    /// Also fit (or plan for) the rigid transform from the measurement frame to the base
    /// frame (measurements in a frame of your own: a table corner, a camera).
    #[arg(long)]
    pub frame: bool,

    /// Robust loss of the fit: cauchy, huber or none (plain least squares).
    #[arg(long, default_value = "cauchy", value_name = "LOSS")]
    pub loss: String,

    /// The largest RMS residual per coordinate a fit may leave [mm]: when the fit's own
    /// RMS is larger, the model cannot explain the measurements (another frame? try
    /// --frame), and nothing is written (exit 1); the held-out RMS is judged against it
    /// in the verdict (the fit is written, and the verdict says whether it is within).
    #[arg(
        long,
        default_value_t = 5.0,
        value_name = "MM",
        allow_hyphen_values = true
    )]
    pub max_rms: f64,

    /// Run a plan (candidates × poses) or a fit (measured rows × folds) estimated to take
    /// more than ten minutes; without it such work is refused before it starts, with the
    /// estimate.
    #[arg(long)]
    pub no_work_limit: bool,

    /// Folds of the held-out (cross-validation) error of the fit; 0 for none.
    #[arg(long, default_value_t = 5)]
    pub folds: usize,

    /// Where the fit's HTML report and charts go; default reports/<measurements name>/
    /// beside the fitted description (-o).
    #[arg(long = "out", visible_alias = "report", value_name = "DIR")]
    pub report: Option<PathBuf>,

    /// The measurement template of a plan; default <program stem>-measurements.csv.
    #[arg(long, value_name = "FILE")]
    pub template: Option<PathBuf>,

    /// Dwell at each planned pose for the measurement [s].
    #[arg(long, default_value_t = 5.0, allow_hyphen_values = true)]
    pub dwell: f64,

    /// Seed of the plan's random candidate poses (the same seed, the same plan).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,

    /// Random candidate poses the plan chooses from.
    #[arg(long, default_value_t = 3000)]
    pub candidates: usize,

    /// Lowest height of the elbow, wrist and tool point in a planned pose [m] (for a chain
    /// arm, of every point that moves: its joints, tool point and links' boxes).
    #[arg(long, default_value_t = 0.03, allow_hyphen_values = true)]
    pub clearance: f64,

    /// A scene file (TOML, as for `workspace`) the planned poses must stay clear of.
    #[arg(long, value_name = "FILE")]
    pub scene: Option<PathBuf>,

    /// A box obstacle (the robot's deck): x0,y0,z0,x1,y1,z1 in metres.
    #[arg(long, value_name = "X0,Y0,Z0,X1,Y1,Z1", allow_hyphen_values = true)]
    pub deck: Option<String>,
}

#[derive(Debug, Args)]
pub(crate) struct SimulateArgs {
    /// The program (CSV).
    #[arg(value_name = "PROGRAM.csv")]
    pub program: PathBuf,

    /// Sampling rate [Hz].
    #[arg(long, allow_negative_numbers = true, default_value_t = 100.0)]
    pub rate: f64,

    /// Where the charts go; default: reports/<program name>/.
    #[arg(short, long, value_name = "DIR")]
    pub out: Option<PathBuf>,
}

/// The camera of an animation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub(crate) enum ViewArg {
    /// From the front right, above.
    Iso,
    /// From the robot's right side: x to the right, z up.
    Side,
    /// From above: x to the right, y up.
    Top,
}

/// What the camera of an animation frames.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub(crate) enum FrameArg {
    /// The work: the arm between the first and the last move, the objects, their targets,
    /// the seam (the parked pose at the ends may be cut at the top).
    Work,
    /// Everything, the parked pose included.
    All,
    /// A close-up of the weld seam, the wire tip and its trace (needs --weld).
    Seam,
}

#[derive(Debug, Args)]
pub(crate) struct AnimateArgs {
    /// The program (CSV).
    #[arg(value_name = "PROGRAM.csv")]
    pub program: PathBuf,

    /// The camera.
    #[arg(long, value_enum, default_value_t = ViewArg::Iso)]
    pub view: ViewArg,

    /// What the camera frames; default: seam with --weld, else work.
    #[arg(long, value_enum)]
    pub frame: Option<FrameArg>,

    /// Frames per second of playback (GIF delays are whole 1/100 s: the delay used is
    /// round(100/fps) cs); at most 50.
    #[arg(long, allow_negative_numbers = true, default_value_t = 25.0)]
    pub fps: f64,

    /// Playback speed: program seconds per second of playback.
    #[arg(long, allow_negative_numbers = true, default_value_t = 1.0)]
    pub speed: f64,

    /// The GIF to write; default: reports/<program name>/animation.gif.
    #[arg(short, long, value_name = "FILE")]
    pub output: Option<PathBuf>,

    /// The PNG strip of key frames; default: next to the GIF, <GIF name>-keyframes.png.
    #[arg(long, value_name = "FILE")]
    pub strip: Option<PathBuf>,

    /// A pick-and-place task (see programs/stacking.toml) whose objects are drawn at their
    /// pick points and carried by the gripper.
    #[arg(long, value_name = "TASK.toml", conflicts_with = "weld")]
    pub task: Option<PathBuf>,

    /// A weld job (see programs/weld-line.toml) whose seam is drawn, with the wire in the
    /// gripper and the trace of its tip.
    #[arg(long, value_name = "JOB.toml")]
    pub weld: Option<PathBuf>,

    /// A scene file (TOML, as for `workspace`) whose boxes are drawn.
    #[arg(long, value_name = "FILE")]
    pub scene: Option<PathBuf>,

    /// A box obstacle (the robot's deck) to draw: x0,y0,z0,x1,y1,z1 in metres.
    #[arg(long, value_name = "X0,Y0,Z0,X1,Y1,Z1", allow_hyphen_values = true)]
    pub deck: Option<String>,
}

#[derive(Debug, Args)]
pub(crate) struct DemoArgs {
    #[command(flatten)]
    pub map: MapArgs,

    /// Where everything goes.
    #[arg(short, long, value_name = "DIR", default_value = "reports/demo")]
    pub out: PathBuf,

    /// Playback speed of the animations (2 = twice as fast as the programs).
    #[arg(long, allow_negative_numbers = true, default_value_t = 1.0)]
    pub speed: f64,
}

#[derive(Debug, Args)]
pub(crate) struct ReportArgs {
    /// A pick-and-place task to plan and report.
    #[arg(long, value_name = "TASK.toml")]
    pub task: Option<PathBuf>,

    /// A weld job to plan and report.
    #[arg(long, value_name = "JOB.toml")]
    pub weld: Option<PathBuf>,

    /// A program to report as it is.
    #[arg(long, value_name = "PROGRAM.csv")]
    pub program: Option<PathBuf>,

    /// The report's directory; default: reports/<name>/.
    #[arg(short, long, value_name = "DIR")]
    pub out: Option<PathBuf>,

    /// Playback speed of the animation (2 = twice as fast as the program).
    #[arg(long, allow_negative_numbers = true, default_value_t = 1.0)]
    pub speed: f64,

    /// A scene file (TOML, as for `workspace`): the mounting plane and `[[box]]` obstacles
    /// the arm and the carried objects must stay clear of
    /// (with --task), drawn in the animation.
    #[arg(long, value_name = "FILE")]
    pub scene: Option<PathBuf>,

    /// A box obstacle (the robot's deck): x0,y0,z0,x1,y1,z1 in metres.
    #[arg(long, value_name = "X0,Y0,Z0,X1,Y1,Z1", allow_hyphen_values = true)]
    pub deck: Option<String>,
}

#[derive(Debug, Args)]
pub(crate) struct WeldArgs {
    /// The weld job (see programs/weld-line.toml).
    #[arg(value_name = "JOB.toml")]
    pub job: PathBuf,

    /// The program to write; default: the job file with the extension .csv.
    #[arg(short, long, value_name = "FILE")]
    pub output: Option<PathBuf>,

    /// Where the charts and points.csv go; default: reports/<job name>/ beside the
    /// program.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,

    /// Weld what can be reached and leave out the rest (each gap: retreat, approach).
    #[arg(long)]
    pub skip_unreachable: bool,

    /// Print the table of every seam point.
    #[arg(long)]
    pub points: bool,

    /// The seam point of the l*_CL1(theta) chart (the paper's Fig. 11); default: the middle.
    #[arg(long, value_name = "N")]
    pub fig11_point: Option<usize>,

    /// Write no charts.
    #[arg(long)]
    pub no_charts: bool,
}

#[derive(Debug, Args)]
pub(crate) struct PickPlaceArgs {
    /// The task file (see programs/stacking.toml).
    #[arg(value_name = "TASK.toml")]
    pub task: PathBuf,

    /// The program to write; default: the task file with the extension .csv.
    #[arg(short, long, value_name = "FILE")]
    pub output: Option<PathBuf>,

    /// A scene file (TOML, as for `workspace`): the mounting plane and `[[box]]` obstacles
    /// the arm and the carried objects must stay clear of.
    #[arg(long, value_name = "FILE")]
    pub scene: Option<PathBuf>,

    /// A box obstacle (the robot's deck): x0,y0,z0,x1,y1,z1 in metres.
    #[arg(long, value_name = "X0,Y0,Z0,X1,Y1,Z1", allow_hyphen_values = true)]
    pub deck: Option<String>,

    /// The order the objects are moved in: as the task file lists them, or the shortest
    /// feasible order the stack allows (proved up to 8 objects, a heuristic beyond).
    #[arg(long, value_enum, default_value_t = OrderArg::File)]
    pub order: OrderArg,
}

/// The order of a pick-and-place task's objects.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub(crate) enum OrderArg {
    /// As the task file lists them.
    File,
    /// The shortest feasible order (proved up to 8 objects, a heuristic beyond).
    Auto,
}

#[derive(Debug, Args)]
pub(crate) struct FkArgs {
    /// Five joint values q1..q5 (base, shoulder, elbow, wrist roll, wrist pitch), comma
    /// separated: model angles in radians, or degrees with --deg, or servo ticks with --ticks.
    #[arg(long, value_name = "Q1,Q2,Q3,Q4,Q5", allow_hyphen_values = true)]
    pub joints: String,

    /// The joint values are degrees.
    #[arg(long, conflicts_with = "ticks")]
    pub deg: bool,

    /// The joint values are servo ticks (integers 0..255; up to 0..4095 for an arm whose
    /// servos count more).
    #[arg(long)]
    pub ticks: bool,
}

#[derive(Debug, Args)]
#[command(group(clap::ArgGroup::new("orientation").required(true).args(["pitch", "approach"])))]
pub(crate) struct IkArgs {
    /// Tool point in the base frame [m].
    #[arg(long, value_name = "X,Y,Z", allow_hyphen_values = true)]
    pub target: String,

    /// Tool pitch φ0 [deg] with wrist roll 0 (the paper's section 6): 0 = gripper straight
    /// down, 90 = horizontal pointing away from the yaw axis, -90 = toward it.
    #[arg(long, value_name = "DEG", allow_hyphen_values = true)]
    pub pitch: Option<String>,

    /// Approach direction z_T in the base frame (normalised; must not be zero).
    #[arg(long, value_name = "AX,AY,AZ", allow_hyphen_values = true)]
    pub approach: Option<String>,

    /// The wrist roll joint's angle [deg], for an arm whose roll comes last (pitch–roll,
    /// such as the SO-101); default 0. The Pioneer's pitch problem holds its roll at 0.
    #[arg(long, value_name = "DEG", allow_hyphen_values = true)]
    pub roll: Option<String>,

    /// Pitch–roll arms: refuse an --approach farther than this from the arm's vertical
    /// plane [deg] (by default it is projected onto the plane and the angle reported).
    #[arg(long, value_name = "DEG")]
    pub in_plane_tol: Option<String>,

    /// Show every branch, also those that break a joint limit.
    #[arg(long)]
    pub all: bool,
}

/// The longest reply delay the emulator injects \[ms\]: far beyond any timeout of the
/// runner already.
const MAX_REPLY_DELAY_MS: u64 = 60_000;

/// The longest time the emulator accepts \[s\] (about 11.6 days).
const MAX_EMULATOR_S: f64 = 1e6;

/// A number in `[lo, hi]`; NaN, the infinities and anything outside are refused (−0 is 0).
fn number_in(s: &str, lo: f64, hi: f64, unit: &str) -> Result<f64, String> {
    let v: f64 = s
        .trim()
        .parse()
        .map_err(|_| format!("not a number{unit}"))?;
    if (lo..=hi).contains(&v) {
        Ok(v + 0.0)
    } else {
        Err(format!("must lie in [{lo}, {hi}]{unit}"))
    }
}

/// `--power-up-wait`: seconds in `[0, executor::run::MAX_POWER_UP_WAIT_S]`.
fn power_up_wait(s: &str) -> Result<f64, String> {
    number_in(s, 0.0, executor::run::MAX_POWER_UP_WAIT_S, " s")
}

/// The emulator's times: seconds in `[0, MAX_EMULATOR_S]`.
fn emulator_seconds(s: &str) -> Result<f64, String> {
    number_in(s, 0.0, MAX_EMULATOR_S, " s")
}

/// A probability in `[0, 1]`.
fn probability(s: &str) -> Result<f64, String> {
    number_in(s, 0.0, 1.0, "")
}

/// A line speed any protocol may run at (each protocol then checks its own, with
/// [`ProtocolArg::baud`]).
fn baud(s: &str) -> Result<u32, String> {
    let range = *executor::link::BAUD_RANGE.start()..=executor::feetech::registers::DEFAULT_BAUD;
    s.trim()
        .parse::<u32>()
        .ok()
        .filter(|b| range.contains(b))
        .ok_or_else(|| {
            format!(
                "must be a whole number of baud in [{}, {}]",
                range.start(),
                range.end()
            )
        })
}

/// A bus servo's tolerance \[ticks\].
fn tolerance_ticks(s: &str) -> Result<f64, String> {
    number_in(s, 1.0, 1024.0, " ticks")
}

/// A bus ID (1–253).
fn bus_id(s: &str) -> Result<u8, String> {
    s.trim()
        .parse::<u8>()
        .ok()
        .filter(|id| (1..=253).contains(id))
        .ok_or_else(|| format!("{s:?} is not a bus ID (1–253)"))
}

/// `ID@S`: a servo and a time \[s, 0–1e6\].
fn id_at_seconds(s: &str) -> Result<(u8, f64), String> {
    let (id, t) = s
        .split_once('@')
        .ok_or_else(|| "must be ID@SECONDS, e.g. 3@2.5".to_string())?;
    Ok((bus_id(id)?, emulator_seconds(t)?))
}

/// `ID:OTHER`: a servo and the ID it answers as.
fn id_pair(s: &str) -> Result<(u8, u8), String> {
    let (a, b) = s
        .split_once(':')
        .ok_or_else(|| "must be ID:OTHER, e.g. 3:7".to_string())?;
    Ok((bus_id(a)?, bus_id(b)?))
}
