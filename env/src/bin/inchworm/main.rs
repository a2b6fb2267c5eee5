//! `inchworm`: the command-line tool of the inchworm model and crawl simulator.
//!
//! ```text
//! inchworm shape --voltages 300,258,-1292,258,300 --json
//! inchworm crawl --voltages 520,520,-1500,520,520 --cycles 10 --roof scenarios/roofs/paper_step.toml
//! ```
//!
//! Diagnostics of the solvers go to stderr as `tracing` events, filtered by `INCHWORM_LOG`
//! (`tracing_subscriber::EnvFilter` syntax; default `warn`): `INCHWORM_LOG=inchworm::beam=debug`
//! traces every step of the small-slope solver's structure search, `inchworm::elastica=debug`
//! the elastica's failed starts and frozen active sets, `inchworm::elastica=trace` each of its
//! Newton iterations (as `INCHWORM_ELASTICA_TRACE=1` did, which still works).

/// Prints a line to stdout; a closed pipe (`inchworm … | head`) ends the program quietly.
macro_rules! outln {
    ($($arg:tt)*) => {{
        use std::io::Write;
        if let Err(e) = writeln!(std::io::stdout(), $($arg)*) {
            if e.kind() == std::io::ErrorKind::BrokenPipe {
                std::process::exit(0);
            }
        }
    }};
}

mod crawl_cmd;
mod diagnose_cmd;
mod log2csv_cmd;
mod replay_cmd;
mod shape_cmd;
mod synth_cmd;

use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

/// Where the model, the files the commands read and write and the effects are described.
const DOCS: &str = "The model, its parameters and reference numbers, the robot, roof and gait files, the \
measurement CSV, the diagnosis JSON and the effects are described in the repository's docs/ \
(docs/README.md).";

/// The inchworm soft robot: quasi-static shape model and crawl simulator.
#[derive(Parser)]
#[command(name = "inchworm", version, about, long_about = None, after_help = DOCS)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Solve the robot's shape at five voltages: peak, contraction, contacts, reactions.
    Shape(shape_cmd::ShapeArgs),
    /// Run a gait for some cycles: displacement per cycle, anchoring, roof clearance.
    Crawl(crawl_cmd::CrawlArgs),
    /// Write synthetic measurements (train.csv, test.csv) of the model with chosen effects.
    Synth(synth_cmd::SynthArgs),
    /// Compare the model with measurements: where it fails, which physical effect is missing.
    Diagnose(diagnose_cmd::DiagnoseArgs),
    /// Replay the model-based controller on a robot (the twin, a log), safely, logged to MCAP.
    Replay(replay_cmd::ReplayArgs),
    /// Convert a session log (MCAP) into train.csv and test.csv for `inchworm diagnose`.
    #[command(name = "log2csv")]
    Log2csv(log2csv_cmd::Log2CsvArgs),
}

/// Options shared by the subcommands.
#[derive(clap::Args, Clone, Debug)]
pub struct Common {
    /// Robot file (TOML, docs/files.md); default: the embedded default robot (docs/model.md).
    #[arg(long, value_name = "FILE")]
    pub robot: Option<PathBuf>,
    /// Print one JSON object to stdout instead of the text report.
    #[arg(long)]
    pub json: bool,
    /// Write a CSV table to this file.
    #[arg(long, value_name = "OUT")]
    pub csv: Option<PathBuf>,
    /// Write an SVG picture to this file.
    #[arg(long, value_name = "OUT")]
    pub svg: Option<PathBuf>,
}

impl Common {
    /// The robot of `--robot`, or the default one.
    pub fn robot(&self) -> inchworm::Result<inchworm::robot::Robot> {
        robot_of(self.robot.as_deref())
    }
}

/// The robot of a `--robot` file, or the default one.
pub fn robot_of(path: Option<&std::path::Path>) -> inchworm::Result<inchworm::robot::Robot> {
    match path {
        Some(p) => inchworm::robot::Robot::from_file(p),
        None => Ok(inchworm::robot::Robot::default_robot()),
    }
}

/// A comma-separated voltage list as given on the command line.
#[derive(Clone, Debug)]
pub struct VoltageList(pub Vec<f64>);

/// Parses `--voltages V1,…,Vn` (negative values allowed).
pub fn parse_voltages(text: &str) -> Result<VoltageList, String> {
    text.split(',')
        .enumerate()
        .map(|(i, v)| {
            v.trim().parse::<f64>().map_err(|_| {
                format!("V{}: `{}` is not a number (expected e.g. 300,258,-1292,258,300)", i + 1, v.trim())
            })
        })
        .collect::<Result<Vec<f64>, String>>()
        .map(VoltageList)
}

/// Warns on stderr about voltages outside the robot's command limits.
pub fn warn_limits(robot: &inchworm::robot::Robot, v: &[f64]) {
    for i in robot.outside_limits(v) {
        eprintln!(
            "warning: V{} = {} V is outside the robot's command limits [{}, {}] V (solved anyway)",
            i + 1,
            v[i],
            robot.limits.min,
            robot.limits.max
        );
    }
}

/// Rejects a non-finite numeric option.
pub fn warn_if_nonfinite(value: f64, what: &str) -> inchworm::Result<()> {
    inchworm::error::finite(what, value).map(|_| ())
}

/// Writes `text` to `path`, naming the file in the error.
pub fn write_file(path: &std::path::Path, text: &str) -> inchworm::Result<()> {
    inchworm::error::write_file(path, text)
}

/// The environment variable of the log filter.
const LOG_VARIABLE: &str = "INCHWORM_LOG";

/// Sends the library's `tracing` events to stderr, filtered by `INCHWORM_LOG` (default: warnings
/// only). The older `INCHWORM_ELASTICA_TRACE` (set to anything) adds the elastica's iterations.
fn init_logging() {
    let text = std::env::var(LOG_VARIABLE).ok();
    let (filter, warning) = log_filter(text.as_deref(), std::env::var_os("INCHWORM_ELASTICA_TRACE").is_some());
    if let Some(w) = warning {
        eprintln!("warning: {w}");
    }
    let colour = std::io::IsTerminal::is_terminal(&std::io::stderr());
    tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .with_ansi(colour)
        .without_time()
        .init();
}

/// The log filter of `INCHWORM_LOG`'s value `text` (warnings only when unset or not a filter,
/// with a warning saying so), plus the elastica's iterations with `elastica_trace`.
fn log_filter(text: Option<&str>, elastica_trace: bool) -> (tracing_subscriber::EnvFilter, Option<String>) {
    use tracing_subscriber::EnvFilter;
    let (mut filter, warning) = match text.map(EnvFilter::try_new) {
        Some(Ok(filter)) => (filter, None),
        Some(Err(e)) => {
            let text = text.unwrap_or_default();
            (
                EnvFilter::new("warn"),
                Some(format!("{LOG_VARIABLE}={text:?} is not a log filter ({e}); logging warnings only")),
            )
        }
        None => (EnvFilter::new("warn"), None),
    };
    if elastica_trace {
        filter = filter.add_directive("inchworm::elastica=trace".parse().expect("a valid directive"));
    }
    (filter, warning)
}

/// Solver settings of the subcommands: the defaults, tracing the structure search when the
/// log filter shows the solver's debug events.
pub fn solver_options() -> inchworm::beam::SolverOptions {
    let trace = tracing::enabled!(target: "inchworm::beam::solver", tracing::Level::DEBUG);
    inchworm::beam::SolverOptions { trace, ..Default::default() }
}

fn main() -> ExitCode {
    init_logging();
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Shape(a) => shape_cmd::run(a),
        Command::Crawl(a) => crawl_cmd::run(a),
        Command::Synth(a) => synth_cmd::run(a),
        Command::Diagnose(a) => diagnose_cmd::run(a),
        Command::Replay(a) => replay_cmd::run(a),
        Command::Log2csv(a) => log2csv_cmd::run(a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

#[cfg(test)]
mod tests {
    use super::log_filter;

    #[test]
    fn the_log_filter_reads_the_variable_and_falls_back_to_warnings() {
        let (filter, warning) = log_filter(Some("inchworm::beam=debug"), false);
        assert_eq!(filter.to_string(), "inchworm::beam=debug");
        assert!(warning.is_none());
        let (filter, warning) = log_filter(Some("inchworm::beam=[[bad"), false);
        assert_eq!(filter.to_string(), "warn");
        assert!(warning.is_some_and(|w| w.contains("INCHWORM_LOG")));
        assert_eq!(log_filter(None, false).0.to_string(), "warn");
        assert!(log_filter(None, true).0.to_string().contains("inchworm::elastica=trace"));
    }
}
