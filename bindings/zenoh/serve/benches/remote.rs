//! The remote path's cost, side by side in one run (Rust client): the bare Zenoh get/reply
//! round trip with the step's own payload sizes (the transport's floor), the in-process
//! batched step, and the batched step over Zenoh, at each N, with repeated and random actions.
//! Prints one JSON object per measurement (`baselines/bench_remote.py` runs it, adds the
//! Python client's rows and prints the table).
//!
//! ```text
//! cargo bench -p inchworm-serve --bench remote -- --server tcp/127.0.0.1:7447 --server-id ID \
//!     --floor tcp/127.0.0.1:7450 [--ns 1,16,64] [--seconds 3] [--substeps 8]
//! ```
//! The servers are started by the caller: `inchworm-serve` and `inchworm-remote floor-serve`.

use inchworm::rl::{AutoresetMode, Batch, EnvConfig, TaskKind, VecEnv};
use inchworm_wire::{Header, Kind, MakeRequest, Reply, Request, StepReply};
use inchworm_zenoh::{Client, ClientOptions, NetworkSettings, Side};
use std::time::{Duration, Instant};
use zenoh::query::ConsolidationMode;
use zenoh::Wait;

struct Args {
    server: String,
    server_id: String,
    floor: String,
    ns: Vec<usize>,
    seconds: f64,
    substeps: usize,
}

fn args() -> Args {
    let mut a = Args {
        server: String::new(),
        server_id: String::new(),
        floor: String::new(),
        ns: vec![1, 16, 64],
        seconds: 3.0,
        substeps: 8,
    };
    let argv: Vec<String> = std::env::args().skip(1).filter(|s| s != "--bench").collect();
    for pair in argv.chunks(2) {
        let v = pair.get(1).cloned().unwrap_or_default();
        match pair[0].as_str() {
            "--server" => a.server = v,
            "--server-id" => a.server_id = v,
            "--floor" => a.floor = v,
            "--ns" => a.ns = v.split(',').map(|x| x.parse().expect("--ns: integers")).collect(),
            "--seconds" => a.seconds = v.parse().expect("--seconds: a number"),
            "--substeps" => a.substeps = v.parse().expect("--substeps: an integer"),
            other => panic!("unknown argument {other}"),
        }
    }
    assert!(
        !a.server.is_empty() && !a.floor.is_empty() && !a.server_id.is_empty(),
        "--server, --server-id and --floor are required"
    );
    a
}

/// Latencies (s) of `step` called until `seconds` passed (at least 30, at most 20 000 calls),
/// after a warm-up of a fifth of that.
fn sample(seconds: f64, mut step: impl FnMut(usize)) -> Vec<f64> {
    let warm = Instant::now();
    let mut k = 0;
    while warm.elapsed().as_secs_f64() < seconds / 5.0 || k < 5 {
        step(k);
        k += 1;
    }
    let (start, mut out) = (Instant::now(), Vec::new());
    while (start.elapsed().as_secs_f64() < seconds || out.len() < 30) && out.len() < 20_000 {
        let t = Instant::now();
        step(k);
        out.push(t.elapsed().as_secs_f64());
        k += 1;
    }
    out
}

fn report(what: &str, n: usize, actions: &str, lat: &mut [f64], bytes: (usize, usize)) {
    lat.sort_by(f64::total_cmp);
    let q = |p: f64| lat[((lat.len() - 1) as f64 * p).round() as usize] * 1e3;
    let mean = lat.iter().sum::<f64>() / lat.len() as f64;
    let rate = if what == "floor" { 0.0 } else { n as f64 / mean };
    println!(
        "{}",
        serde_json::json!({"client": "rust", "what": what, "n": n, "actions": actions, "p50_ms": q(0.5), "p99_ms": q(0.99),
            "mean_ms": mean * 1e3, "env_steps_per_s": rate, "samples": lat.len(), "request_bytes": bytes.0, "reply_bytes": bytes.1})
    );
}

/// Seeded action batches: random in [-1, 1], or every env repeating the tallest forward arch.
fn action_pool(n: usize, a: usize, repeat: bool) -> Vec<Vec<f32>> {
    let arch = [1.0, 1.0, -1.0, 1.0, 1.0];
    let mut s = 0x2545_f491_4f6c_dd1du64;
    (0..if repeat { 1 } else { 64 })
        .map(|_| {
            (0..n * a)
                .map(|i| {
                    if repeat {
                        return arch[i % a];
                    }
                    s ^= s << 13;
                    s ^= s >> 7;
                    s ^= s << 17;
                    (s >> 40) as f32 / (1u64 << 23) as f32 - 1.0
                })
                .collect()
        })
        .collect()
}

/// The encoded sizes of a step request and its reply (NextStep: no final observations).
fn step_sizes(n: usize, d: usize, a: usize) -> (usize, usize) {
    let header = Header::request(Kind::Step as u8, 1, 1, 1, n as u32);
    let request = Request::Step { actions: vec![0.0; n * a], action_len: a as u32, want_outcomes: false };
    let reply = StepReply {
        obs: vec![0.0; n * d],
        obs_len: d as u32,
        rewards: vec![0.0; n],
        terminated: vec![false; n],
        truncated: vec![false; n],
        final_obs: None,
        outcomes: None,
    };
    (request.encode(&header).len(), Reply::Step(Box::new(reply)).encode(&header).len())
}

/// The bare round trip to the floor server with a step's request and reply sizes.
fn floor_row(floor: &zenoh::Session, n: usize, seconds: f64) {
    let probe =
        VecEnv::new(TaskKind::RoofCrawl, &EnvConfig::default(), 1, AutoresetMode::NextStep, None, Some(1)).unwrap();
    let (req_len, rep_len) = step_sizes(n, probe.obs_len(), probe.action_len());
    let querier = floor
        .declare_querier(format!("inchworm/floor/{rep_len}"))
        .consolidation(ConsolidationMode::None)
        .wait()
        .unwrap();
    let payload = vec![0u8; req_len];
    let mut lat = sample(seconds, |_| {
        let r = querier.get().payload(payload.clone()).wait().unwrap();
        assert_eq!(r.recv().unwrap().result().unwrap().payload().len(), rep_len);
    });
    report("floor", n, "-", &mut lat, (req_len, rep_len));
}

fn main() {
    let a = args();
    let client = Client::connect(&ClientOptions::endpoint(&a.server)).expect("the bench client connects");
    let floor_net = NetworkSettings { connect: Some(vec![a.floor.clone()]), ..NetworkSettings::default() };
    let floor = zenoh::open(floor_net.zenoh_config(Side::Client).unwrap()).wait().unwrap();
    std::thread::sleep(Duration::from_millis(500));
    for &n in &a.ns {
        floor_row(&floor, n, a.seconds);
        for (name, repeat) in [("repeat", true), ("random", false)] {
            // Repeated actions in the open (no roof, no collision: the simulator replays the
            // remembered cycle, so the transport is what is measured); random actions on the
            // task's default procedural courses.
            let options = if repeat {
                serde_json::json!({"substeps": a.substeps, "course": "open"})
            } else {
                serde_json::json!({"substeps": a.substeps})
            };
            let request = MakeRequest {
                task: "RoofCrawl".into(),
                num_envs: n as u32,
                options: options.clone(),
                autoreset_mode: "NextStep".into(),
                max_episode_steps: Some(1000),
                seed: Some(0),
            };
            let group = client.make(&a.server_id, &request).expect("make");
            let config = EnvConfig::from_json(&options.to_string()).unwrap();
            let mut local =
                VecEnv::new(TaskKind::RoofCrawl, &config, n, AutoresetMode::NextStep, Some(1000), None).unwrap();
            let (d, al) = (local.obs_len(), local.action_len());
            let pool = action_pool(n, al, repeat);
            let seeds: Vec<Option<u64>> = (0..n as u64).map(Some).collect();
            let mut obs = vec![0.0; n * d];
            local.reset(Some(&seeds), None, &mut obs).unwrap();
            let (mut r, mut t, mut u) = (vec![0.0; n], vec![false; n], vec![false; n]);
            let mut lat = sample(a.seconds, |k| {
                let batch = Batch { obs: &mut obs, rewards: &mut r, terminated: &mut t, truncated: &mut u };
                local.step(&pool[k % pool.len()], batch).unwrap();
            });
            report("in-process", n, name, &mut lat, (0, 0));
            group.reset(Some(&seeds), None).unwrap();
            let mut lat = sample(a.seconds, |k| {
                group.step(&pool[k % pool.len()], false).unwrap();
            });
            report("remote", n, name, &mut lat, step_sizes(n, d, al));
            group.close().unwrap();
        }
    }
}
