//! Reliability across process boundaries: a killed client's groups are reaped, idle groups
//! too; limits hold; 32 clients step at once and lose nothing; a restarted server gives its
//! clients a clear error and serves them again; timeouts on both sides; a graceful shutdown.

mod common;

use common::*;
use inchworm::rl::{AutoresetMode, Batch, EnvConfig, TaskKind, VecEnv};
use inchworm_wire::{ErrorCode, Kind, Request};
use inchworm_zenoh::keys::group_key;
use inchworm_zenoh::{Client, RemoteError};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};
use zenoh::Wait;

/// The error code a stranger (not the owner) gets stepping `group`: `NotOwner` while it
/// exists, `UnknownGroup` once it is gone.
fn probe(raw: &zenoh::Session, server: &str, group: u64, n: u32) -> ErrorCode {
    let request = Request::Step { actions: vec![0.0; n as usize * 5], action_len: 5, want_outcomes: false };
    let payload = request.encode(&header(Kind::Step, 1, group, 0xdead, n));
    let (_, bytes) = raw_query(raw, &group_key(server, group, Kind::Step), payload).expect("a reply");
    match inchworm_wire::decode_reply(&bytes, Kind::Step, 1, inchworm_wire::DEFAULT_MAX_FRAME) {
        Ok(Err(e)) => e.code,
        other => panic!("expected an error, got {other:?}"),
    }
}

#[test]
fn the_groups_of_a_killed_client_are_reaped_within_seconds() {
    let server = ServerProcess::start("reap", &[]);
    let mut victim = Killed(
        Command::new(REMOTE)
            .args([
                "--connect",
                &server.endpoint,
                "run",
                "--server",
                "reap",
                "--task",
                "TargetShape",
                "--num-envs",
                "2",
            ])
            .args(["--steps", "3", "--options", r#"{"targets": "paper"}"#, "--hold"])
            .stdout(Stdio::piped())
            .spawn()
            .unwrap(),
    );
    let output = lines(&mut victim.0);
    let deadline = Instant::now() + Duration::from_secs(60);
    let group = loop {
        let line = output.recv_timeout(Duration::from_secs(60)).expect("the client's output");
        if let Some(id) = line.trim().strip_prefix("holding group ") {
            break id.parse::<u64>().unwrap();
        }
        assert!(Instant::now() < deadline, "the client never held its group");
    };
    let raw = raw_session(&server.endpoint);
    assert_eq!(probe(&raw, "reap", group, 2), ErrorCode::NotOwner, "the group exists while its owner lives");
    victim.0.kill().unwrap(); // SIGKILL
    victim.0.wait().unwrap();
    let killed = Instant::now();
    while probe(&raw, "reap", group, 2) != ErrorCode::UnknownGroup {
        assert!(killed.elapsed() < Duration::from_secs(8), "the group outlived its owner by 8 s");
        std::thread::sleep(Duration::from_millis(100));
    }
    eprintln!("reaped {:.2} s after kill -9", killed.elapsed().as_secs_f64());
}

#[test]
fn idle_groups_are_reaped_and_limits_hold() {
    let server =
        ServerProcess::start("limits", &["--idle-timeout-s", "1.5", "--max-groups-per-client", "2", "--max-envs", "5"]);
    let c = client(&server.endpoint);
    let a = c.make("limits", &make_request("TargetShape", 2, "NextStep", Some(1))).unwrap();
    let b = c.make("limits", &make_request("TargetShape", 2, "NextStep", Some(1))).unwrap();
    let e = c.make("limits", &make_request("TargetShape", 1, "NextStep", None)).err().unwrap();
    assert_eq!((e.code(), e.to_string().contains("holds 2 groups")), (Some(ErrorCode::LimitExceeded), true), "{e}");
    let other = client(&server.endpoint);
    let e = other.make("limits", &make_request("TargetShape", 2, "NextStep", None)).err().unwrap();
    assert_eq!(e.code(), Some(ErrorCode::LimitExceeded), "the server's 5 environments: {e}");
    let small = other.make("limits", &make_request("TargetShape", 1, "NextStep", Some(1))).unwrap();
    // Keep `a` busy; `b` idles past the timeout and is closed.
    let start = Instant::now();
    while start.elapsed() < Duration::from_secs(4) {
        a.reset(None, None).unwrap();
        small.reset(None, None).unwrap();
        std::thread::sleep(Duration::from_millis(200));
    }
    let e = b.reset(None, None).unwrap_err();
    assert_eq!(e.code(), Some(ErrorCode::UnknownGroup), "{e}");
    assert!(e.group_lost());
}

/// Steps one seeded TargetShape environment in process (what every client must see).
fn expected_rewards(seed: u64, steps: usize) -> Vec<u64> {
    let config = EnvConfig::from_json(r#"{"targets": "paper"}"#).unwrap();
    let mut v = VecEnv::new(TaskKind::TargetShape, &config, 1, AutoresetMode::NextStep, Some(6), Some(1)).unwrap();
    let mut obs = vec![0.0; v.obs_len()];
    v.reset(Some(&[Some(seed)]), None, &mut obs).unwrap();
    let (mut r, mut t, mut u) = ([0.0], [false], [false]);
    (0..steps)
        .map(|k| {
            let act = vec![0.1 * (k % 5) as f32; v.action_len()];
            v.step(&act, Batch { obs: &mut obs, rewards: &mut r, terminated: &mut t, truncated: &mut u }).unwrap();
            r[0].to_bits()
        })
        .collect()
}

#[test]
fn thirty_two_clients_step_at_once_and_lose_no_request() {
    let server = ServerProcess::start("crowd", &[]);
    let steps = 25;
    let barrier = std::sync::Arc::new(std::sync::Barrier::new(32));
    let threads: Vec<_> = (0..32u64)
        .map(|k| {
            let (endpoint, barrier) = (server.endpoint.clone(), barrier.clone());
            std::thread::spawn(move || -> Result<Vec<u64>, RemoteError> {
                let c = Client::connect(&options(&endpoint, Duration::from_secs(60)))?;
                let g = c.make("crowd", &make_request("TargetShape", 1, "NextStep", Some(1000 + k)))?;
                g.reset(None, None)?;
                barrier.wait();
                let mut rewards = Vec::new();
                for s in 0..steps {
                    let act = vec![0.1 * (s % 5) as f32; g.action_len()];
                    rewards.push(g.step(&act, false)?.rewards[0].to_bits());
                }
                g.close()?;
                Ok(rewards)
            })
        })
        .collect();
    for (k, t) in threads.into_iter().enumerate() {
        let got = t.join().unwrap().unwrap_or_else(|e| panic!("client {k}: {e}"));
        assert_eq!(got, expected_rewards(1000 + k as u64, steps), "client {k} saw another rollout");
    }
}

#[test]
fn a_restarted_server_gives_a_clear_error_then_serves_again() {
    let endpoint = format!("tcp/127.0.0.1:{}", free_port());
    let mut server = ServerProcess::start_on(&endpoint, "phoenix", &[]);
    let c = Client::connect(&options(&endpoint, Duration::from_secs(5))).unwrap();
    let g = c.make("phoenix", &make_request("TargetShape", 2, "NextStep", Some(1))).unwrap();
    g.reset(None, None).unwrap();
    server.child.kill().unwrap();
    server.child.wait().unwrap();
    let t = Instant::now();
    let e = g.step(&[0.0; 10], false).unwrap_err();
    assert!(t.elapsed() < Duration::from_secs(5), "the client hung {:?}: {e}", t.elapsed());
    assert!(e.group_lost(), "a dead server is a lost group: {e}");
    let _server = ServerProcess::start_on(&endpoint, "phoenix", &[]);
    // The session reconnects by itself; the old group is gone, a new one works.
    let deadline = Instant::now() + Duration::from_secs(20);
    let e = loop {
        match g.step(&[0.0; 10], false) {
            Err(e) if e.code() == Some(ErrorCode::UnknownGroup) => break e,
            Err(_) if Instant::now() < deadline => std::thread::sleep(Duration::from_millis(200)),
            other => panic!("expected unknown_group from the new server, got {:?}", other.map(|_| ())),
        }
    };
    assert!(e.to_string().contains("restarted"), "{e}");
    let fresh = c.make("phoenix", &make_request("TargetShape", 2, "NextStep", Some(1))).unwrap();
    fresh.reset(None, None).unwrap();
    fresh.step(&[0.0; 10], false).unwrap();
}

#[test]
fn requests_time_out_on_both_sides() {
    // Client side: a queryable that never answers.
    let endpoint = format!("tcp/127.0.0.1:{}", free_port());
    let settings = inchworm_zenoh::NetworkSettings { listen: Some(vec![endpoint.clone()]), ..Default::default() };
    let session = zenoh::open(settings.zenoh_config(inchworm_zenoh::Side::Server).unwrap()).wait().unwrap();
    let held = std::sync::Arc::new(std::sync::Mutex::new(Vec::new()));
    let keep = held.clone();
    let _q = session
        .declare_queryable("inchworm/v1/mute/**")
        .callback(move |q| keep.lock().unwrap().push(q))
        .wait()
        .unwrap();
    // It looks alive (the token clients wait for before their first request), but never answers.
    let _alive = session.liveliness().declare_token(inchworm_zenoh::keys::server_token("mute")).wait().unwrap();
    let c = Client::connect(&options(&endpoint, Duration::from_millis(700))).unwrap();
    std::thread::sleep(Duration::from_millis(500));
    let t = Instant::now();
    let e = c.spec("mute").unwrap_err();
    assert!(matches!(e, RemoteError::Timeout { .. }), "{e}");
    assert!(t.elapsed() < Duration::from_secs(3), "{:?}", t.elapsed());
    drop(held);
    // Server side: requests that queue behind slow ones past the request timeout are refused.
    // The timeout is far below one step (16 envs × 64 sub-steps of random arches take tens of
    // ms), so the requests queued behind the first one age past it however fast the machine.
    let server = ServerProcess::start("slow", &["--request-timeout-s", "0.002"]);
    let c = Client::connect(&options(&server.endpoint, Duration::from_secs(60))).unwrap();
    let mut request = make_request("RoofCrawl", 16, "NextStep", Some(1));
    request.options = serde_json::json!({"substeps": 64});
    let g = std::sync::Arc::new(c.make("slow", &request).unwrap());
    // The reset too waits for the group's thread, and on a loaded machine waking it can take
    // longer than the 2 ms: try again (the steps' timeouts are what this checks).
    let mut resets = 0;
    while let Err(e) = g.reset(None, None) {
        assert_eq!(e.code(), Some(ErrorCode::Timeout), "{e}");
        resets += 1;
        assert!(resets < 100, "100 resets timed out");
    }
    let threads: Vec<_> = (0..6)
        .map(|k| {
            let g = g.clone();
            std::thread::spawn(move || g.step(&[0.5 - 0.1 * k as f32; 80], false).err().and_then(|e| e.code()))
        })
        .collect();
    let codes: Vec<_> = threads.into_iter().map(|t| t.join().unwrap()).collect();
    assert!(codes.contains(&Some(ErrorCode::Timeout)), "no server-side timeout among {codes:?}");
    assert!(codes.iter().all(|c| matches!(c, None | Some(ErrorCode::Timeout | ErrorCode::Busy))), "{codes:?}");
}

#[test]
fn sigterm_and_sigint_shut_down_gracefully() {
    for signal in [15, 2] {
        let mut server = ServerProcess::start("grace", &[]);
        let c = Client::connect(&options(&server.endpoint, Duration::from_secs(10))).unwrap();
        let g = std::sync::Arc::new(c.make("grace", &make_request("RoofCrawl", 2, "NextStep", Some(1))).unwrap());
        g.reset(None, None).unwrap();
        let stepper = {
            let g = g.clone();
            std::thread::spawn(move || loop {
                let t = Instant::now();
                match g.step(&[0.2; 10], false) {
                    Ok(_) => continue,
                    Err(e) => return (e, t.elapsed()),
                }
            })
        };
        std::thread::sleep(Duration::from_millis(500));
        let status = server.signal_and_wait(signal, Duration::from_secs(15)).expect("the server exits in time");
        assert!(status.success(), "signal {signal}: exit status {status}");
        let (e, waited) = stepper.join().unwrap();
        assert!(waited < Duration::from_secs(5), "signal {signal}: the client waited {waited:?}");
        assert!(e.group_lost(), "signal {signal}: {e}");
    }
}
