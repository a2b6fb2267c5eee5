//! RoofCrawl steps as a plain loop, for profilers (callgrind counts instructions stably where
//! wall times do not): `step_profile <workload> [steps] [options-json]` with `workload` one of
//! `random` (uniform random actions, as PPO's exploration), `repeat` (the tallest forward arch
//! every step, as a converged policy), `batch16` (16 environments stepped in turn on one
//! thread with random actions: the vector env's cache pressure without its thread pool).
//! Prints µs per env-step and the simulator's solves, factorisations and exact (elastica)
//! solves per env-step.
//!
//! `valgrind --tool=callgrind target/release/examples/step_profile random 200`
use inchworm::math::Rng;
use inchworm::rl::RoofCrawl;
use inchworm::rl::{EnvConfig, Task};
use std::time::Instant;

fn main() {
    let workload = std::env::args().nth(1).unwrap_or_else(|| "random".into());
    let steps: usize = std::env::args().nth(2).map(|a| a.parse().expect("steps: a number")).unwrap_or(300);
    let json = std::env::args().nth(3).unwrap_or_else(|| "{}".into());
    let config = EnvConfig::from_json(&json).expect("options: JSON of EnvConfig");
    let envs = if workload == "batch16" { 16 } else { 1 };
    let mut tasks: Vec<RoofCrawl> = (0..envs).map(|_| RoofCrawl::new(&config).expect("a RoofCrawl task")).collect();
    let mut rng = Rng::seed_from_u64(11);
    let d = tasks[0].observation_space().len();
    let mut obs = vec![0.0f32; d];
    for t in tasks.iter_mut() {
        t.reset(&mut rng, &mut obs).expect("reset");
    }
    let limits = tasks[0].voltage_limits();
    let tallest = [limits.max, limits.max, limits.min, limits.max, limits.max];
    let before: Vec<_> = tasks.iter().map(|t| t.crawler().counters()).collect();
    let start = Instant::now();
    let mut done = 0;
    for k in 0..steps {
        let task = &mut tasks[k % envs];
        let v: Vec<f64> = match workload.as_str() {
            "repeat" => tallest.to_vec(),
            "random" | "batch16" => (0..5).map(|_| limits.from_unit(rng.range(-1.0, 1.0))).collect(),
            other => panic!("unknown workload '{other}': random, repeat or batch16"),
        };
        let out = task.step(&v, &mut obs).expect("step");
        done += 1;
        if out.terminated {
            task.reset(&mut rng, &mut obs).expect("reset");
        }
    }
    let us = start.elapsed().as_secs_f64() * 1e6 / done as f64;
    let (mut solves, mut factorizations, mut exact, mut fallbacks) = (0u64, 0u64, 0u64, 0u64);
    for (t, b) in tasks.iter().zip(&before) {
        let c = t.crawler().counters();
        solves += c.solves - b.solves;
        factorizations += c.factorizations - b.factorizations;
        exact += c.exact_solves - b.exact_solves;
        fallbacks += c.exact_fallbacks - b.exact_fallbacks;
    }
    let per_step = |n: u64| n as f64 / done as f64;
    println!(
        "{workload}: {us:.1} µs per env-step; per step {:.1} solves, {:.1} factorisations, {:.1} exact solves \
         ({fallbacks} fell back to small-slope in all)",
        per_step(solves),
        per_step(factorizations),
        per_step(exact)
    );
}
