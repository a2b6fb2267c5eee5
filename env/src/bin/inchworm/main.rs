//! `inchworm`: the command-line tool of the inchworm model and crawl simulator.
//!
//! ```text
//! inchworm shape --voltages 300,258,-1292,258,300 --json
//! inchworm crawl --voltages 520,520,-1500,520,520 --cycles 10 --roof scenarios/roofs/paper_step.toml
//! ```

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
mod shape_cmd;
mod synth_cmd;

use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

/// The inchworm soft robot: quasi-static shape model and crawl simulator.
#[derive(Parser)]
#[command(name = "inchworm", version, about, long_about = None)]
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
}

/// Options shared by the subcommands.
#[derive(clap::Args, Clone, Debug)]
pub struct Common {
    /// Robot file (TOML); default: the embedded robot of MODEL.md.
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
    std::fs::write(path, text).map_err(|e| inchworm::Error::file(path.display(), format!("cannot write: {e}")))
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Shape(a) => shape_cmd::run(a),
        Command::Crawl(a) => crawl_cmd::run(a),
        Command::Synth(a) => synth_cmd::run(a),
        Command::Diagnose(a) => diagnose_cmd::run(a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
