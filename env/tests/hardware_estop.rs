//! The CLI replay's e-stop key: Ctrl-C (SIGINT) in the middle of a replay ramps the robot to
//! 0 V behind the interlocks, logs it as an e-stop intervention, and ends the replay cleanly
//! (the log closed, the summary printed).

use inchworm::hardware::{read_log, InterventionKind, LogRecord};
use std::io::{BufRead, Read};
use std::process::{Command, Stdio};

#[test]
fn ctrl_c_ramps_the_robot_to_zero_and_logs_the_estop() {
    let dir = std::env::temp_dir().join(format!("inchworm-estop-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("stopped.mcap");
    let mut child = Command::new(env!("CARGO_BIN_EXE_inchworm"))
        .args(["replay", "--controller", "model", "--robot", "sim", "--course", "open", "--cycles", "100000"])
        .arg("--log")
        .arg(&path)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let mut out = std::io::BufReader::new(child.stdout.take().unwrap());
    // Three cycles printed: the robot is arched and crawling.
    let mut line = String::new();
    for _ in 0..3 {
        line.clear();
        out.read_line(&mut line).unwrap();
        assert!(line.starts_with("cycle"), "{line}");
    }
    let sent = Command::new("kill").args(["-INT", &child.id().to_string()]).status().unwrap();
    assert!(sent.success());
    let mut rest = String::new();
    out.read_to_string(&mut rest).unwrap();
    let status = child.wait().unwrap();
    assert!(status.success(), "the replay ends cleanly after the e-stop: {status:?}\n{rest}");
    assert!(rest.contains("the e-stop was pressed"), "{rest}");
    assert!(rest.contains("EStop"), "the summary counts the e-stop: {rest}");

    let log = read_log(&path).unwrap();
    let estops = log
        .records
        .iter()
        .filter(|r| matches!(r, LogRecord::Intervention(i) if i.kind == InterventionKind::EStop))
        .count();
    assert!(estops >= 1, "the e-stop is logged");
    let last = log
        .records
        .iter()
        .rev()
        .find_map(|r| match r {
            LogRecord::Command(c) => Some(c.voltages.clone()),
            _ => None,
        })
        .unwrap();
    assert!(last.iter().all(|v| v.abs() < 1e-9), "the last command is 0 V: {last:?}");
    std::fs::remove_dir_all(&dir).ok();
}
