//! The remote path's cost, side by side in one run (Rust client): the bare Zenoh get/reply
//! round trip with the step's own payload sizes (the transport's floor), the in-process
//! batched step, and the batched step over Zenoh, at each N, with repeated and random actions,
//! measured interleaved (short bursts of each in turn, so a change of load touches all alike).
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
use inchworm_zenoh::{Client, ClientOptions, NetworkSettings, RemoteGroup, Side};
use std::time::{Duration, Instant};
use zenoh::query::{ConsolidationMode, Querier};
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

/// One measured operation of an interleaved run: its row's names, its latencies (s) and the
/// operation (called with a running count).
struct Probe<'a> {
    what: &'static str,
    actions: &'static str,
    lat: Vec<f64>,
    calls: usize,
    step: Box<dyn FnMut(usize) + 'a>,
}

impl<'a> Probe<'a> {
    fn new(what: &'static str, actions: &'static str, step: impl FnMut(usize) + 'a) -> Probe<'a> {
        Probe { what, actions, lat: Vec::new(), calls: 0, step: Box::new(step) }
    }

    /// Calls the operation for `seconds` (at least `min`, at most [`BURST_CALLS`] times);
    /// records the latencies if `timed`.
    fn burst(&mut self, seconds: f64, min: usize, timed: bool) {
        let (start, mut k) = (Instant::now(), 0);
        while (start.elapsed().as_secs_f64() < seconds || k < min) && k < BURST_CALLS {
            let t = Instant::now();
            (self.step)(self.calls);
            if timed {
                self.lat.push(t.elapsed().as_secs_f64());
            }
            self.calls += 1;
            k += 1;
        }
    }
}

/// Runs the probes in turn, `ROUNDS` short bursts each, so that a change of the machine's load
/// during the run touches every row alike: `seconds` per probe in all, after a warm-up of a
/// fifth of that.
fn interleave(probes: &mut [Probe<'_>], seconds: f64) {
    for p in probes.iter_mut() {
        p.burst(seconds / 5.0, 5, false);
    }
    for _ in 0..ROUNDS {
        for p in probes.iter_mut() {
            p.burst(seconds / ROUNDS as f64, 3, true);
        }
    }
}

/// Bursts per probe in an interleaved run.
const ROUNDS: usize = 10;
/// Most calls in one burst.
const BURST_CALLS: usize = 2_000;

/// Prints one row (`group`: the remote group's id, 0 for the other rows).
fn report(what: &str, n: usize, actions: &str, lat: &mut [f64], bytes: (usize, usize), group: u64) {
    lat.sort_by(f64::total_cmp);
    let q = |p: f64| lat[((lat.len() - 1) as f64 * p).round() as usize] * 1e3;
    let mean = lat.iter().sum::<f64>() / lat.len() as f64;
    let rate = if what == "floor" { 0.0 } else { n as f64 / mean };
    println!(
        "{}",
        serde_json::json!({"client": "rust", "what": what, "n": n, "actions": actions, "p50_ms": q(0.5), "p99_ms": q(0.99),
            "mean_ms": mean * 1e3, "env_steps_per_s": rate, "samples": lat.len(), "request_bytes": bytes.0, "reply_bytes": bytes.1, "group": group})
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

/// The querier and request payload of the bare round trip to the floor server with a step's
/// request and reply sizes.
fn floor_probe(floor: &zenoh::Session, n: usize) -> (Querier<'static>, Vec<u8>, (usize, usize)) {
    let probe =
        VecEnv::new(TaskKind::RoofCrawl, &EnvConfig::default(), 1, AutoresetMode::NextStep, None, Some(1)).unwrap();
    let (req_len, rep_len) = step_sizes(n, probe.obs_len(), probe.action_len());
    let querier = floor
        .declare_querier(format!("inchworm/floor/{rep_len}"))
        .consolidation(ConsolidationMode::None)
        .wait()
        .unwrap();
    (querier, vec![0u8; req_len], (req_len, rep_len))
}

/// The options of a row: repeated actions in the open (no roof, no collision: the simulator
/// replays the remembered cycle, so the transport is what is measured); random actions on the
/// task's default procedural courses.
fn options(substeps: usize, repeat: bool) -> serde_json::Value {
    if repeat {
        serde_json::json!({"substeps": substeps, "course": "open"})
    } else {
        serde_json::json!({"substeps": substeps})
    }
}

/// An in-process vector env and a remote group of the same row, both reset with seeds `0..n`.
fn pair(client: &Client, a: &Args, n: usize, repeat: bool) -> (VecEnv, RemoteGroup) {
    let options = options(a.substeps, repeat);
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
    let mut local = VecEnv::new(TaskKind::RoofCrawl, &config, n, AutoresetMode::NextStep, Some(1000), None).unwrap();
    let seeds: Vec<Option<u64>> = (0..n as u64).map(Some).collect();
    local.reset(Some(&seeds), None, &mut vec![0.0; n * local.obs_len()]).unwrap();
    group.reset(Some(&seeds), None).unwrap();
    (local, group)
}

/// The in-process step of `local` over the actions of `pool`, as a probe.
fn local_probe<'a>(actions: &'static str, local: &'a mut VecEnv, pool: &'a [Vec<f32>]) -> Probe<'a> {
    let (n, d) = (local.num_envs(), local.obs_len());
    let (mut obs, mut r, mut t, mut u) = (vec![0.0; n * d], vec![0.0; n], vec![false; n], vec![false; n]);
    Probe::new("in-process", actions, move |k| {
        let batch = Batch { obs: &mut obs, rewards: &mut r, terminated: &mut t, truncated: &mut u };
        local.step(&pool[k % pool.len()], batch).unwrap();
    })
}

fn main() {
    let a = args();
    let client = Client::connect(&ClientOptions::endpoint(&a.server)).expect("the bench client connects");
    let floor_net = NetworkSettings { connect: Some(vec![a.floor.clone()]), ..NetworkSettings::default() };
    let floor = zenoh::open(floor_net.zenoh_config(Side::Client).unwrap()).wait().unwrap();
    std::thread::sleep(Duration::from_millis(500));
    for &n in &a.ns {
        // Both rows' environments and groups first, then every measurement interleaved.
        let (mut local_repeat, group_repeat) = pair(&client, &a, n, true);
        let (mut local_random, group_random) = pair(&client, &a, n, false);
        let (d, al) = (local_repeat.obs_len(), local_repeat.action_len());
        let (repeat_pool, random_pool) = (action_pool(n, al, true), action_pool(n, al, false));
        let (querier, payload, floor_sizes) = floor_probe(&floor, n);
        let mut probes = vec![
            Probe::new("floor", "-", |_| {
                let r = querier.get().payload(payload.clone()).wait().unwrap();
                assert_eq!(r.recv().unwrap().result().unwrap().payload().len(), floor_sizes.1);
            }),
            local_probe("repeat", &mut local_repeat, &repeat_pool),
            Probe::new("remote", "repeat", |k| {
                group_repeat.step(&repeat_pool[k % repeat_pool.len()], false).unwrap();
            }),
            local_probe("random", &mut local_random, &random_pool),
            Probe::new("remote", "random", |k| {
                group_random.step(&random_pool[k % random_pool.len()], false).unwrap();
            }),
        ];
        interleave(&mut probes, a.seconds);
        let groups = [("repeat", group_repeat.info().group_id), ("random", group_random.info().group_id)];
        for p in &mut probes {
            let (bytes, group) = match p.what {
                "floor" => (floor_sizes, 0),
                "remote" => (step_sizes(n, d, al), groups.iter().find(|g| g.0 == p.actions).map_or(0, |g| g.1)),
                _ => ((0, 0), 0),
            };
            report(p.what, n, p.actions, &mut p.lat, bytes, group);
        }
        drop(probes);
        group_repeat.close().unwrap();
        group_random.close().unwrap();
    }
}
