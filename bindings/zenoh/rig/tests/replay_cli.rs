//! `inchworm replay --robot zenoh:<id>`: the core CLI (which links no Zenoh) starts the
//! `inchworm-robot-zenoh` helper beside it, which drives `inchworm-rig-sim`: three processes.
//! bindings/zenoh/ci.sh builds the `inchworm` binary into the same target directory first.

mod common;

use common::*;
use std::path::PathBuf;
use std::process::{Command, Output};

/// The core CLI, beside the helper in the target directory.
fn cli() -> PathBuf {
    let path = std::path::Path::new(HELPER).with_file_name("inchworm");
    assert!(
        path.is_file(),
        "{} is missing: build the core CLI into the same profile first (bindings/zenoh/ci.sh does)",
        path.display()
    );
    path
}

fn replay(cli: &std::path::Path, robot: &str, log: &str) -> Output {
    Command::new(cli)
        .args(["replay", "--robot", robot, "--course", "paper_step", "--cycles", "60", "--log"])
        .arg(log_path(log))
        .env_remove("INCHWORM_CONNECT")
        .output()
        .expect("inchworm runs")
}

/// The per-cycle lines of a replay's output.
fn cycles(out: &Output) -> Vec<String> {
    String::from_utf8_lossy(&out.stdout).lines().filter(|l| l.starts_with("cycle")).map(String::from).collect()
}

#[test]
fn replay_with_robot_zenoh_equals_replay_on_the_in_process_twin() {
    let cli = cli();
    let rig = RigProcess::start("bench", &[]);
    let remote = replay(&cli, &format!("zenoh:bench@{}", rig.endpoint), "cli-remote");
    assert!(remote.status.success(), "{}", String::from_utf8_lossy(&remote.stderr));
    let local = replay(&cli, "sim", "cli-local");
    assert!(local.status.success(), "{}", String::from_utf8_lossy(&local.stderr));
    let (r, l) = (cycles(&remote), cycles(&local));
    assert_eq!(r.len(), 60, "{}", String::from_utf8_lossy(&remote.stdout));
    assert_eq!(r, l);
}

#[test]
fn a_missing_rig_and_a_missing_helper_are_clear_errors() {
    let cli = cli();
    let nobody = replay(&cli, &format!("zenoh:nobody@tcp/127.0.0.1:{}", free_port()), "cli-nobody");
    assert!(!nobody.status.success());
    let e = String::from_utf8_lossy(&nobody.stderr);
    assert!(e.contains("rig nobody"), "{e}");
    // The CLI alone, with no helper beside it nor on PATH.
    let dir = std::env::temp_dir().join(format!("inchworm-alone-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let alone = dir.join("inchworm");
    std::fs::copy(&cli, &alone).unwrap();
    let out = Command::new(&alone)
        .args(["replay", "--robot", "zenoh:bench", "--cycles", "1", "--log"])
        .arg(log_path("cli-alone"))
        .env("PATH", "")
        .output()
        .unwrap();
    assert!(!out.status.success());
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(e.contains("inchworm-robot-zenoh") && e.contains("PATH"), "{e}");
    std::fs::remove_dir_all(dir).ok();
    let bad = replay(&cli, "zenoh:", "cli-bad");
    assert!(String::from_utf8_lossy(&bad.stderr).contains("zenoh:<id>"));
}

/// A rig killed (SIGKILL) in the middle of a replay: its frames stop, so the rig's clock (what
/// the watchdog reads) stops too, but the helper sees the rig's liveliness token go at once
/// (and its ack and frame timeouts bound a rig that hangs instead): the next ramp fails, the
/// interlock latches a fault, logs it and tries the ramp to 0 V, and the CLI exits with an
/// error naming the rig, the log closed.
#[test]
fn a_rig_killed_mid_replay_latches_a_logged_fault_in_bounded_time() {
    use inchworm::hardware::{read_log, InterventionKind, LogRecord};
    use std::io::BufRead;
    use std::time::{Duration, Instant};
    let cli = cli();
    let mut rig = RigProcess::start("dying", &[]);
    let log = log_path("cli-dying");
    let mut replay = Command::new(&cli)
        .args(["replay", "--robot", &format!("zenoh:dying@{}", rig.endpoint), "--cycles", "400", "--log"])
        .arg(&log)
        .env_remove("INCHWORM_CONNECT")
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("inchworm runs");
    let mut lines = std::io::BufReader::new(replay.stdout.take().unwrap()).lines();
    let third = lines.by_ref().map_while(Result::ok).find(|l| l.starts_with("cycle    3"));
    assert!(third.is_some(), "the replay ran three cycles on the rig");
    rig.child.kill().unwrap();
    rig.child.wait().unwrap();
    let killed = Instant::now();
    let status = loop {
        if let Some(status) = replay.try_wait().unwrap() {
            break status;
        }
        assert!(killed.elapsed() < Duration::from_secs(30), "the replay still runs 30 s after the rig died");
        std::thread::sleep(Duration::from_millis(20));
    };
    let waited = killed.elapsed();
    let rest: Vec<String> = lines.map_while(Result::ok).collect();
    let mut stderr = String::new();
    std::io::Read::read_to_string(&mut replay.stderr.take().unwrap(), &mut stderr).unwrap();
    assert!(!status.success(), "{rest:?}");
    assert!(stderr.contains("rig dying") && stderr.contains("fault"), "{stderr}");
    // The liveliness token's loss ends the helper's wait at once; its ack (3 s) and frame
    // (2 s) timeouts are the bound for a rig that hangs rather than dies.
    assert!(waited < Duration::from_secs(6), "stopped {:.2} s after the kill", waited.as_secs_f64());
    let records = read_log(&log).expect("the log was closed and reads back").records;
    let faults: Vec<_> = records
        .iter()
        .filter_map(|r| match r {
            LogRecord::Intervention(i) if i.kind == InterventionKind::Fault => Some(i.detail.clone()),
            _ => None,
        })
        .collect();
    assert!(faults.len() == 1 && faults[0].contains("rig dying"), "{faults:?}");
    eprintln!("the replay stopped {:.3} s after the kill: {}", waited.as_secs_f64(), stderr.trim());
}
