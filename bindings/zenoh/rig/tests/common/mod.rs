//! Helpers of the rig tests: real `inchworm-rig-sim` processes on free loopback ports and the
//! replay stack of the CLI (task, interlocks, log) over any robot.

#![allow(dead_code)] // each test file uses a part

use inchworm::control::{RoofPlannerOptions, RoofPolicy};
use inchworm::hardware::{replay, InterlockSettings, Interlocked, Logged, SessionLog, StepSummary};
use inchworm::plant::Plant;
use inchworm::rl::{tallest_arch, ActionMode, EnvConfig, RoofCrawl, Task};
use inchworm::robot::Robot;
use inchworm_rig::{RobotOptions, ZenohRobot};
use std::io::{BufRead, BufReader};
use std::process::{Child, Command, Stdio};
use std::time::Duration;

/// The simulated rig under test.
pub const RIG_SIM: &str = env!("CARGO_BIN_EXE_inchworm-rig-sim");
/// The replay helper under test.
pub const HELPER: &str = env!("CARGO_BIN_EXE_inchworm-robot-zenoh");

/// A loopback port nobody listens on now.
pub fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port()
}

/// A running `inchworm-rig-sim`, killed when dropped.
pub struct RigProcess {
    /// The process.
    pub child: Child,
    /// Its endpoint.
    pub endpoint: String,
    /// Its id.
    pub id: String,
}

impl RigProcess {
    /// Starts `inchworm-rig-sim --listen tcp/127.0.0.1:<free> --id <id>` plus `extra` and
    /// waits for its `ready` line.
    pub fn start(id: &str, extra: &[&str]) -> RigProcess {
        let endpoint = format!("tcp/127.0.0.1:{}", free_port());
        let mut child = Command::new(RIG_SIM)
            .args(["--listen", &endpoint, "--id", id])
            .args(extra)
            .env_remove("INCHWORM_CONNECT")
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .expect("inchworm-rig-sim starts");
        let mut line = String::new();
        BufReader::new(child.stdout.take().unwrap()).read_line(&mut line).unwrap();
        assert_eq!(line.trim(), format!("ready {endpoint}"), "the rig's first line");
        RigProcess { child, endpoint, id: id.to_string() }
    }

    /// A robot connected to it, with short timeouts.
    pub fn robot(&self) -> ZenohRobot {
        ZenohRobot::connect(&self.id, options(&self.endpoint)).expect("the robot connects")
    }
}

impl Drop for RigProcess {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// Robot options for `endpoint` with test timeouts.
pub fn options(endpoint: &str) -> RobotOptions {
    RobotOptions {
        connect_timeout: Duration::from_secs(10),
        ack_timeout: Duration::from_secs(2),
        frame_timeout: Duration::from_secs(2),
        ..RobotOptions::endpoint(endpoint)
    }
}

/// A session log file in the temporary directory.
pub fn log_path(name: &str) -> std::path::PathBuf {
    std::env::temp_dir().join(format!("inchworm-rig-{name}-{}.mcap", std::process::id()))
}

/// The CLI's replay (the roof planner on `paper_step` behind interlocks and the log) of
/// `cycles` cycles on `plant`: every step's summary, or the error that stopped it, and the
/// interlock's intervention counts.
pub fn replay_steps<P: Plant>(
    plant: P,
    cycles: usize,
    log: &str,
) -> (Vec<StepSummary>, Result<(), String>, Vec<String>) {
    let robot = Robot::default_robot();
    let log = SessionLog::create(&log_path(log)).unwrap();
    let logged = Logged::new(plant, log.clone()).unwrap();
    let safe = Interlocked::new(logged, InterlockSettings::default()).unwrap().with_observer(log.observer());
    let config = EnvConfig::from_json(r#"{"course": "paper_step"}"#).unwrap();
    let mut task = RoofCrawl::with_plant(&config, safe, tallest_arch(&robot).unwrap()).unwrap();
    let mut policy =
        RoofPolicy::new(&robot, RoofPlannerOptions::default(), task.observation_layout(), ActionMode::Voltage).unwrap();
    let mut steps = Vec::new();
    let result = replay(&mut task, &mut policy, (cycles, 0), &mut |s| steps.push(s.clone()));
    let counts = task.plant().counts().iter().map(|(k, n)| format!("{k:?} {n}")).collect();
    let _ = log.close();
    (steps, result.map(|_| ()).map_err(|e| e.to_string()), counts)
}
