//! `inchworm-robot-zenoh <rig-id>`: the robot helper `inchworm replay --robot zenoh:<id>`
//! starts. It speaks the core's pipe protocol on stdin/stdout (see
//! `inchworm::hardware::PipeRobot`) and the rig protocol over Zenoh. Not meant to be run by
//! hand; logs go to stderr.

use clap::Parser;
use inchworm_rig::pipe::serve_pipe;
use inchworm_rig::RobotOptions;
use std::path::PathBuf;
use std::sync::{Arc, Mutex};

/// Bridges inchworm's robot pipe protocol (stdin/stdout) to a rig over Zenoh.
#[derive(Parser, Debug)]
#[command(name = "inchworm-robot-zenoh", version)]
struct Args {
    /// The rig's id (inchworm/v1/robot/<id>/…)
    id: String,
    /// The rig's endpoint (default: INCHWORM_CONNECT, else tcp/127.0.0.1:7448)
    #[arg(long)]
    connect: Option<String>,
    /// Network settings (JSON5: TLS, credentials; the keys of inchworm-serve's `network`)
    #[arg(long, value_name = "FILE")]
    network: Option<PathBuf>,
    /// Longest wait for a command's acknowledgement (s)
    #[arg(long, default_value_t = 3.0)]
    ack_timeout_s: f64,
    /// Longest wait between two frames (s)
    #[arg(long, default_value_t = 2.0)]
    frame_timeout_s: f64,
}

fn options(a: &Args) -> Result<RobotOptions, String> {
    let mut options = RobotOptions::endpoint(inchworm_rig::DEFAULT_RIG_ENDPOINT);
    if let Some(p) = &a.network {
        options.network = inchworm_zenoh::settings::read_json5(p).map_err(|e| e.to_string())?;
    }
    options.network.apply_env().map_err(|e| e.to_string())?;
    if options.network.connect.is_none() {
        options.network.connect = Some(vec![inchworm_rig::DEFAULT_RIG_ENDPOINT.to_string()]);
    }
    if let Some(c) = &a.connect {
        options.network.connect = Some(vec![c.clone()]);
    }
    for (name, v) in [("--ack-timeout-s", a.ack_timeout_s), ("--frame-timeout-s", a.frame_timeout_s)] {
        if !(v.is_finite() && v > 0.0 && v < 3600.0) {
            return Err(format!("{name} {v} must be a positive number of seconds"));
        }
    }
    options.ack_timeout = std::time::Duration::from_secs_f64(a.ack_timeout_s);
    options.frame_timeout = std::time::Duration::from_secs_f64(a.frame_timeout_s);
    Ok(options)
}

fn main() {
    let args = Args::parse();
    let filter = std::env::var("RUST_LOG").unwrap_or_else(|_| "warn".into());
    let filter =
        tracing_subscriber::EnvFilter::try_new(&filter).unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("warn"));
    tracing_subscriber::fmt().with_env_filter(filter).with_writer(std::io::stderr).with_ansi(false).init();
    let result = options(&args).and_then(|o| {
        let out: inchworm_rig::pipe::SharedOutput = Arc::new(Mutex::new(std::io::stdout()));
        serve_pipe(&args.id, o, &mut std::io::stdin().lock(), out)
    });
    if let Err(e) = result {
        eprintln!("inchworm-robot-zenoh: {e}");
        std::process::exit(1);
    }
}
