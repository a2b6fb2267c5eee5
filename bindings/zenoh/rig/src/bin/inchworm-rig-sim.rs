//! `inchworm-rig-sim`: the hardware twin as its own process behind the rig protocol.
//!
//! ```text
//! inchworm-rig-sim --listen tcp/127.0.0.1:7448 --id bench --seed 3 --twin-effect hysteresis:width_v=250,weight=0.15
//! ready tcp/127.0.0.1:7448
//! ```
//! Ramps to 0 V on its own when its controller goes (`--controller-timeout-s`), see
//! `inchworm_rig::controller`. Stops on SIGINT or SIGTERM (the liveliness token goes first, so clients see it leave).

use clap::Parser;
use inchworm::hardware::{SimulatedRobot, TwinConfig, TwinOptions};
use inchworm::sim::CrawlOptions;
use inchworm_rig::RigSim;
use inchworm_zenoh::NetworkSettings;
use std::io::Write;
use std::path::PathBuf;

/// Runs the inchworm hardware twin (the crawl simulator with a rig's effects, camera and
/// converters) as a rig speaking the Zenoh rig protocol under inchworm/v1/robot/<id>/.
/// Listens on loopback only by default, multicast scouting off. Logs go to stderr; stdout
/// gets one line, `ready <endpoint>`, once the rig answers.
#[derive(Parser, Debug)]
#[command(name = "inchworm-rig-sim", version)]
struct Args {
    /// Endpoint to listen on (repeatable)
    #[arg(long, default_value = "tcp/127.0.0.1:7448")]
    listen: Vec<String>,
    /// The rig's id in key expressions
    #[arg(long, default_value = "sim")]
    id: String,
    /// Network settings (JSON5, the keys of inchworm-serve's `network` object)
    #[arg(long, value_name = "FILE")]
    network: Option<PathBuf>,
    /// Seed of the twin's camera noise and losses
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// A hidden effect of the twin, `NAME:param=value[,param=value]` (repeatable)
    #[arg(long = "twin-effect", value_name = "NAME:PARAM=VALUE")]
    twin_effects: Vec<String>,
    /// Camera noise per point and of the position (mm, standard deviation)
    #[arg(long, default_value_t = 0.0, value_name = "MM")]
    camera_noise_mm: f64,
    /// Camera latency (ms)
    #[arg(long, default_value_t = 0.0, value_name = "MS")]
    latency_ms: f64,
    /// The share of camera frames that never arrive
    #[arg(long, default_value_t = 0.0)]
    drop_frames: f64,
    /// The converters' slew limit (V/s); none by default
    #[arg(long, value_name = "V_PER_S")]
    converter_slew: Option<f64>,
    /// Samples after which the DAQ stops acknowledging commands (a stuck DAQ)
    #[arg(long)]
    stuck_after: Option<u64>,
    /// Samples of a ramp that leaves them to the rig (the environments' sub-steps)
    #[arg(long, default_value_t = 8)]
    substeps: usize,
    /// Silence of the controller after a ramp beyond which the rig ramps to 0 V on its own
    /// (s); its liveliness token's loss stops the rig at once
    #[arg(long, default_value_t = inchworm_rig::controller::DEFAULT_CONTROLLER_TIMEOUT.as_secs_f64(), value_name = "S")]
    controller_timeout_s: f64,
    /// Robot file (TOML); default: the embedded robot of MODEL.md
    #[arg(long, value_name = "FILE")]
    robot_file: Option<PathBuf>,
}

fn twin(a: &Args) -> inchworm::Result<SimulatedRobot> {
    let config = TwinConfig {
        seed: a.seed,
        effects: a.twin_effects.clone(),
        camera_noise_mm: a.camera_noise_mm,
        position_noise_mm: a.camera_noise_mm,
        latency_ms: a.latency_ms,
        drop_frames: a.drop_frames,
        converter_slew_v_per_s: a.converter_slew,
        stuck_after: a.stuck_after,
        ..TwinConfig::default()
    };
    let robot = match &a.robot_file {
        Some(p) => inchworm::robot::Robot::from_file(p)?,
        None => inchworm::robot::Robot::default_robot(),
    };
    let options =
        TwinOptions { crawl: CrawlOptions { substeps: a.substeps, ..CrawlOptions::default() }, ..config.options()? };
    SimulatedRobot::new(robot, options, 0.0)
}

fn run(a: &Args) -> Result<(), String> {
    let mut network = match &a.network {
        Some(p) => inchworm_zenoh::settings::read_json5::<NetworkSettings>(p).map_err(|e| e.to_string())?,
        None => NetworkSettings::default(),
    };
    network.listen = Some(a.listen.clone());
    let twin = twin(a).map_err(|e| e.to_string())?;
    let mut signals = signal_hook::iterator::Signals::new([signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM])
        .map_err(|e| format!("cannot install the signal handlers: {e}"))?;
    let substeps = u32::try_from(a.substeps).map_err(|_| "--substeps is too large".to_string())?;
    let timeout = a.controller_timeout_s;
    if !(timeout.is_finite() && timeout > 0.0 && timeout < 3600.0) {
        return Err(format!("--controller-timeout-s {timeout} must be a positive number of seconds"));
    }
    let timeout = std::time::Duration::from_secs_f64(timeout);
    let rig = RigSim::start(&a.id, &network, twin, substeps, timeout).map_err(|e| e.to_string())?;
    let mut out = std::io::stdout().lock();
    let _ = writeln!(out, "ready {}", rig.endpoints().first().map_or("", String::as_str));
    let _ = out.flush();
    drop(out);
    let signal = signals.forever().next();
    tracing::info!(?signal, "signal received");
    rig.shutdown();
    Ok(())
}

fn main() {
    let args = Args::parse();
    let filter = std::env::var("RUST_LOG").unwrap_or_else(|_| "info".into());
    let filter =
        tracing_subscriber::EnvFilter::try_new(&filter).unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("info"));
    tracing_subscriber::fmt().with_env_filter(filter).with_writer(std::io::stderr).with_ansi(false).init();
    if let Err(e) = run(&args) {
        tracing::error!("{e}");
        eprintln!("inchworm-rig-sim: {e}");
        std::process::exit(1);
    }
}
