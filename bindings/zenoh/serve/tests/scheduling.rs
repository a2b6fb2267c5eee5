//! Who runs a group's steps, seen from outside through the server's log ("group closed" with
//! its step counts): a cheap step of an idle group is answered inline in the network
//! callback, a budget of 0 hands every step to the group's thread, and concurrent requests to
//! one group, mixing both paths, are each answered exactly once, in either case with the same
//! results.

mod common;

use common::*;
use inchworm_wire::{decode_reply, ErrorCode, Kind, Request, DEFAULT_MAX_FRAME};
use inchworm_zenoh::keys::group_key;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// A fresh log file path of this test process.
fn log_path(name: &str) -> PathBuf {
    std::env::temp_dir().join(format!("inchworm-scheduling-{name}-{}.log", std::process::id()))
}

/// The `(steps, inline)` counts of `group`'s "group closed" line in the log at `path`, waiting
/// up to 10 s for it (the group's thread writes it as it ends, after the close reply).
fn closed_counts(path: &Path, group: u64) -> (u64, u64) {
    let deadline = Instant::now() + Duration::from_secs(10);
    loop {
        let log = std::fs::read_to_string(path).unwrap_or_default();
        let line = log.lines().find(|l| l.contains("group closed") && l.contains(&format!("group={group} ")));
        if let Some(line) = line {
            let count = |key: &str| -> u64 {
                let rest = line.split(&format!(" {key}=")).nth(1).unwrap_or_else(|| panic!("no {key} in {line}"));
                rest.split(' ').next().unwrap().parse().unwrap()
            };
            return (count("steps"), count("inline"));
        }
        assert!(Instant::now() < deadline, "no 'group closed' line for group {group} in:\n{log}");
        std::thread::sleep(Duration::from_millis(50));
    }
}

/// Steps one group of 2 environments 20 times with fixed actions on a server with the given
/// inline budget; returns the rewards' bits and the server's `(steps, inline)` counts.
fn run(name: &str, budget_ms: &str) -> (Vec<u64>, (u64, u64)) {
    let path = log_path(name);
    let server = ServerProcess::start_logging(name, &["--log", "info", "--inline-budget-ms", budget_ms], &path);
    let c = client(&server.endpoint);
    let mut request = make_request("RoofCrawl", 2, "NextStep", Some(3));
    request.max_episode_steps = Some(7); // episode ends and autoresets inside the 20 steps
    let g = c.make(name, &request).unwrap();
    g.reset(None, None).unwrap();
    let mut bits = Vec::new();
    for k in 0..20 {
        let r = g.step(&[0.1 * (k % 5) as f32 - 0.2; 10], false).unwrap();
        bits.extend(r.rewards.iter().map(|x| x.to_bits()));
    }
    let id = g.info().group_id;
    g.close().unwrap();
    let counts = closed_counts(&path, id);
    std::fs::remove_file(&path).ok();
    (bits, counts)
}

#[test]
fn cheap_steps_of_an_idle_group_run_inline_and_a_zero_budget_queues_them_all() {
    // A budget far above any step: every step after the first (which has no measured cost
    // yet, so it goes to the group's thread) runs inline.
    let (inline_bits, (steps, inline)) = run("inline", "10000");
    assert_eq!((steps, inline), (20, 19));
    let (queued_bits, (steps, inline)) = run("queued", "0");
    assert_eq!((steps, inline), (20, 0));
    assert_eq!(inline_bits, queued_bits, "the same rollout whoever runs the steps");
}

#[test]
fn concurrent_requests_to_one_group_are_each_answered_once() {
    let path = log_path("crowd");
    let server = ServerProcess::start_logging("crowd", &["--log", "info", "--inline-budget-ms", "10000"], &path);
    let c = client(&server.endpoint);
    let g = c.make("crowd", &make_request("RoofCrawl", 1, "NextStep", Some(1))).unwrap();
    g.reset(None, None).unwrap();
    let (owner, id) = (c.id(), g.info().group_id);
    // Six sessions (six links, so the server's callbacks run concurrently) step the owner's
    // group at once: some steps run inline, others queue behind them; every request gets
    // exactly one answer, a step result or `busy`.
    let threads: Vec<_> = (0..6u64)
        .map(|t| {
            let endpoint = server.endpoint.clone();
            std::thread::spawn(move || {
                let raw = raw_session(&endpoint);
                let (mut ok, mut busy) = (0u64, 0u64);
                for k in 0..40u64 {
                    let rid = 1000 * t + k + 1;
                    let step = Request::Step {
                        actions: vec![0.05 * ((t + k) % 7) as f32; 5],
                        action_len: 5,
                        want_outcomes: false,
                    };
                    let payload = step.encode(&header(Kind::Step, rid, id, owner, 1));
                    let (_, bytes) = raw_query(&raw, &group_key("crowd", id, Kind::Step), payload).expect("a reply");
                    match decode_reply(&bytes, Kind::Step, rid, DEFAULT_MAX_FRAME) {
                        Ok(Ok(_)) => ok += 1,
                        Ok(Err(e)) if e.code == ErrorCode::Busy => busy += 1,
                        other => panic!("session {t}, step {k}: {other:?}"),
                    }
                }
                (ok, busy)
            })
        })
        .collect();
    let (ok, busy) =
        threads.into_iter().map(|t| t.join().unwrap()).fold((0, 0), |(a, b), (ok, busy)| (a + ok, b + busy));
    assert_eq!(ok + busy, 240);
    g.close().unwrap();
    let (steps, inline) = closed_counts(&path, id);
    assert_eq!(steps, ok, "the server ran exactly the steps answered with a result");
    assert!(inline > 0 && inline < steps, "{inline} of {steps} steps inline");
    eprintln!("{steps} steps, {inline} inline, {} queued, {busy} busy", steps - inline);
    std::fs::remove_file(&path).ok();
}
