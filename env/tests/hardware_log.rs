//! The session log: lossless (a SIGKILLed replay keeps every acknowledged record), readable
//! without the project's code (plain MCAP + JSON), replayable (the file robot) and
//! convertible to measurements for the diagnosis.

use inchworm::hardware::{log_to_measurements, read_log, ExportOptions, FileRobot, LogRecord, Logged, SessionLog};
use inchworm::plant::{Plant, Ramp, ScriptedPlant};
use inchworm::sim::Gait;
use std::io::BufRead;
use std::path::PathBuf;
use std::process::{Command, Stdio};

fn tempdir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("inchworm-log-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A few forward cycles of the scripted robot, logged.
fn logged_session(path: &std::path::Path, cycles: usize) -> Vec<f64> {
    let log = SessionLog::create(path).unwrap();
    let mut plant = Logged::new(ScriptedPlant::default_robot(), log.clone()).unwrap();
    let gait = Gait::forward(&[300.0, 258.0, -1292.0, 258.0, 300.0]).unwrap();
    let mut positions = Vec::new();
    for _ in 0..cycles {
        for k in 0..gait.phases() {
            plant.ramp(Ramp::to(gait.phase(k).1).phase(k), &mut |_| {}).unwrap();
        }
        positions.push(plant.back_x());
    }
    log.close().unwrap();
    positions
}

#[test]
fn a_closed_log_reads_back_and_replays_through_the_file_robot() {
    let path = tempdir("closed").join("session.mcap");
    let positions = logged_session(&path, 3);
    let log = read_log(&path).unwrap();
    assert!(!log.truncated);
    assert_eq!(log.sequences, (0..log.records.len() as u32).collect::<Vec<_>>(), "no gaps");
    let commands: Vec<_> =
        log.records.iter().filter_map(|r| if let LogRecord::Command(c) = r { Some(c) } else { None }).collect();
    assert_eq!(commands.len(), 3 * 5 * 4, "3 cycles × 5 phases × 4 samples");
    assert_eq!(commands[7].voltages, vec![300.0, 258.0, -1292.0, 258.0, 0.0]);
    // The recorded session, played back, gives the same positions; another command diverges.
    let mut robot = FileRobot::open(&path).unwrap();
    let gait = Gait::forward(&[300.0, 258.0, -1292.0, 258.0, 300.0]).unwrap();
    for want in &positions {
        for k in 0..gait.phases() {
            robot.ramp(Ramp::to(gait.phase(k).1).phase(k), &mut |_| {}).unwrap();
        }
        assert!((robot.back_x() - want).abs() < 1e-9, "{} vs {want}", robot.back_x());
    }
    assert_eq!(robot.remaining(), 0);
    let mut again = FileRobot::open(&path).unwrap();
    let e = again.ramp(Ramp::to(&[1.0, 0.0, 0.0, 0.0, 0.0]), &mut |_| {}).unwrap_err().to_string();
    assert!(e.contains("ramp 1") && e.contains("the session commanded"), "{e}");
}

#[test]
fn the_log_converts_to_measurements_the_diagnosis_reads() {
    let dir = tempdir("csv");
    let path = dir.join("session.mcap");
    logged_session(&path, 4);
    let (train, test) = log_to_measurements(&read_log(&path).unwrap(), &ExportOptions::default()).unwrap();
    // 20 ramp ends, half and half; the test block is later.
    assert_eq!((train.shot_count(), test.shot_count()), (10, 10));
    let last_train = train.sessions[0].shots.last().unwrap().time_s;
    assert!(test.sessions[0].shots[0].time_s > last_train);
    assert_eq!(train.sessions[0].name, "session1");
    // SI units: the front end of the 0.5 m strip lies about 0.5 m from its back end.
    let front = train.sessions[0].shots[0].points.last().unwrap();
    assert!(front.x > 0.45 && front.x < 0.501 && front.y.abs() < 0.02, "{front:?}");
    let text = inchworm::measure::write_csv(&train);
    let parsed = inchworm::measure::parse_csv(&text, "train.csv").unwrap();
    assert_eq!(parsed.shot_count(), 10);
    assert_eq!(parsed.actuator_count(), 5);
}

#[test]
fn a_replay_killed_by_sigkill_loses_no_acknowledged_record() {
    let dir = tempdir("sigkill");
    let path = dir.join("killed.mcap");
    let mut child = Command::new(env!("CARGO_BIN_EXE_inchworm"))
        .args(["replay", "--controller", "model", "--robot", "sim", "--course", "paper_step", "--cycles", "500"])
        .arg("--log")
        .arg(&path)
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    // Each cycle line ends with the records acknowledged so far ("log N records").
    let mut lines = std::io::BufReader::new(child.stdout.take().unwrap()).lines();
    let mut acknowledged = 0u64;
    let mut cycles = 0;
    while cycles < 3 {
        let line = lines.next().expect("the replay printed its cycles").unwrap();
        if let Some(n) = line.split("log ").nth(1).and_then(|t| t.split_whitespace().next()) {
            acknowledged = n.parse().unwrap();
            cycles += 1;
        }
    }
    child.kill().unwrap(); // SIGKILL on Unix
    child.wait().unwrap();
    let log = read_log(&path).unwrap();
    assert!(acknowledged > 100, "{acknowledged}");
    assert!(log.records.len() as u64 >= acknowledged, "{} read back, {acknowledged} acknowledged", log.records.len());
    assert_eq!(log.sequences, (0..log.records.len() as u32).collect::<Vec<_>>(), "in order, no gaps");
    let commands = log.records.iter().filter(|r| matches!(r, LogRecord::Command(_))).count();
    assert!(commands >= 3 * 5 * 8, "{commands} commands");
}

#[test]
fn the_command_channel_is_plain_json_with_voltages_and_time() {
    let path = tempdir("json").join("session.mcap");
    logged_session(&path, 1);
    let bytes = std::fs::read(&path).unwrap();
    let mut found = 0;
    for message in mcap::MessageStream::new(&bytes).unwrap() {
        let message = message.unwrap();
        if message.channel.topic.ends_with("cmd") {
            assert_eq!(message.channel.message_encoding, "json");
            let value: serde_json::Value = serde_json::from_slice(&message.data).unwrap();
            assert_eq!(value["voltages"].as_array().unwrap().len(), 5);
            assert!(value["t_s"].as_f64().unwrap() > 0.0);
            found += 1;
        }
    }
    assert_eq!(found, 20);
}
