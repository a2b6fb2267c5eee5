//! Helpers of the server tests: real `inchworm-serve` processes on free loopback ports,
//! clients, raw Zenoh sessions for hand-made payloads.

#![allow(dead_code)] // each test file uses a part

use inchworm_wire::{Header, MakeRequest};
use inchworm_zenoh::{Client, ClientOptions, NetworkSettings, Side};
use std::io::{BufRead, BufReader};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};
use zenoh::Wait;

/// The server binary under test.
pub const SERVE: &str = env!("CARGO_BIN_EXE_inchworm-serve");
/// The client CLI.
pub const REMOTE: &str = env!("CARGO_BIN_EXE_inchworm-remote");

/// A loopback port nobody listens on now.
pub fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port()
}

/// A running server process, killed when dropped.
pub struct ServerProcess {
    /// The process.
    pub child: Child,
    /// Its endpoint.
    pub endpoint: String,
    /// Its id.
    pub id: String,
}

impl ServerProcess {
    /// Starts `inchworm-serve --listen tcp/127.0.0.1:<free port> --id <id>` plus `extra`,
    /// and waits for its `ready` line.
    pub fn start(id: &str, extra: &[&str]) -> ServerProcess {
        Self::start_on(&format!("tcp/127.0.0.1:{}", free_port()), id, extra)
    }

    /// Starts a server on `endpoint`.
    pub fn start_on(endpoint: &str, id: &str, extra: &[&str]) -> ServerProcess {
        let mut cmd = Command::new(SERVE);
        cmd.args(["--listen", endpoint, "--id", id]).args(extra);
        Self::spawn(cmd, endpoint, id)
    }

    /// Spawns `cmd` (an `inchworm-serve` command line) and waits for `ready`.
    pub fn spawn(cmd: Command, endpoint: &str, id: &str) -> ServerProcess {
        // INCHWORM_TEST_LOG_DIR=dir keeps every server's log (dir/<id>-<pid>.log) for debugging.
        let log = match std::env::var_os("INCHWORM_TEST_LOG_DIR") {
            Some(dir) => Stdio::from(
                std::fs::File::create(std::path::Path::new(&dir).join(format!("{id}-{}.log", std::process::id())))
                    .unwrap(),
            ),
            None => Stdio::null(),
        };
        Self::spawn_logging(cmd, endpoint, id, log)
    }

    /// Starts a server like [`ServerProcess::start`] whose log (stderr) goes to `log`.
    pub fn start_logging(id: &str, extra: &[&str], log: &std::path::Path) -> ServerProcess {
        let endpoint = format!("tcp/127.0.0.1:{}", free_port());
        let mut cmd = Command::new(SERVE);
        cmd.args(["--listen", &endpoint, "--id", id]).args(extra);
        Self::spawn_logging(cmd, &endpoint, id, Stdio::from(std::fs::File::create(log).unwrap()))
    }

    /// Spawns `cmd` with its stderr to `log` and waits for `ready`.
    fn spawn_logging(mut cmd: Command, endpoint: &str, id: &str, log: Stdio) -> ServerProcess {
        for var in ["INCHWORM_LISTEN", "INCHWORM_CONNECT", "INCHWORM_MODE", "INCHWORM_CONFIG", "INCHWORM_SERVER_ID"] {
            cmd.env_remove(var);
        }
        let mut child = cmd.stdout(Stdio::piped()).stderr(log).spawn().expect("inchworm-serve starts");
        let line = read_line(&mut child, Duration::from_secs(60));
        assert_eq!(line.trim(), format!("ready {endpoint}"), "the server's first line");
        ServerProcess { child, endpoint: endpoint.to_string(), id: id.to_string() }
    }

    /// Sends `signal` and waits (up to `limit`) for the exit status.
    pub fn signal_and_wait(&mut self, signal: i32, limit: Duration) -> Option<std::process::ExitStatus> {
        unsafe_kill(self.child.id(), signal);
        wait_exit(&mut self.child, limit)
    }
}

impl Drop for ServerProcess {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// Reads one stdout line of `child` within `limit` (panics on timeout or end of output).
pub fn read_line(child: &mut Child, limit: Duration) -> String {
    lines(child).recv_timeout(limit).expect("a line of output in time")
}

/// The stdout lines of `child`, as they come (read by a thread).
pub fn lines(child: &mut Child) -> std::sync::mpsc::Receiver<String> {
    let stdout = child.stdout.take().expect("piped stdout");
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let mut reader = BufReader::new(stdout);
        loop {
            let mut line = String::new();
            match reader.read_line(&mut line) {
                Ok(0) | Err(_) => break,
                Ok(_) => {
                    if tx.send(line).is_err() {
                        break;
                    }
                }
            }
        }
    });
    rx
}

/// A child process killed when dropped (so a failing test leaves no orphan).
pub struct Killed(pub Child);

impl Drop for Killed {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// Waits for `child` to exit.
pub fn wait_exit(child: &mut Child, limit: Duration) -> Option<std::process::ExitStatus> {
    let deadline = Instant::now() + limit;
    while Instant::now() < deadline {
        if let Ok(Some(status)) = child.try_wait() {
            return Some(status);
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    None
}

/// Sends a signal with the `kill` command (no libc dependency).
pub fn unsafe_kill(pid: u32, signal: i32) {
    let status = Command::new("kill").arg(format!("-{signal}")).arg(pid.to_string()).status().expect("kill runs");
    assert!(status.success());
}

/// Client options for `endpoint` with `timeout`.
pub fn options(endpoint: &str, timeout: Duration) -> ClientOptions {
    ClientOptions { timeout, connect_timeout: Duration::from_secs(20), ..ClientOptions::endpoint(endpoint) }
}

/// A client of `endpoint`.
pub fn client(endpoint: &str) -> Client {
    Client::connect(&options(endpoint, Duration::from_secs(20))).expect("the client connects")
}

/// A make request for `n` fast environments of `task`.
pub fn make_request(task: &str, n: u32, mode: &str, seed: Option<u64>) -> MakeRequest {
    let options = match task {
        "TargetShape" => serde_json::json!({"targets": "paper"}),
        _ => serde_json::json!({"substeps": 2}),
    };
    MakeRequest {
        task: task.into(),
        num_envs: n,
        options,
        autoreset_mode: mode.into(),
        max_episode_steps: Some(6),
        seed,
    }
}

/// A raw Zenoh session connected to `endpoint` (for hand-made payloads).
pub fn raw_session(endpoint: &str) -> zenoh::Session {
    let settings = NetworkSettings { connect: Some(vec![endpoint.to_string()]), ..NetworkSettings::default() };
    let session = zenoh::open(settings.zenoh_config(Side::Client).unwrap()).wait().unwrap();
    // Let the declarations of the server reach the session.
    std::thread::sleep(Duration::from_millis(500));
    session
}

/// Sends `payload` to `key` and returns the raw reply bytes and whether it was an error reply.
pub fn raw_query(session: &zenoh::Session, key: &str, payload: Vec<u8>) -> Option<(bool, Vec<u8>)> {
    let replies = session.get(key).payload(payload).timeout(Duration::from_secs(20)).wait().unwrap();
    let reply = replies.recv().ok()?;
    Some(match reply.result() {
        Ok(s) => (false, s.payload().to_bytes().into_owned()),
        Err(e) => (true, e.payload().to_bytes().into_owned()),
    })
}

/// A request header.
pub fn header(kind: inchworm_wire::Kind, request_id: u64, group: u64, client: u64, n: u32) -> Header {
    Header::request(kind as u8, request_id, group, client, n)
}
