//! RoofCrawl env-steps per second through the Rust vector env (the issue-15 target's
//! measurement without Python): `vec_throughput [seconds] [envs]` steps `envs` (default 16)
//! environments on 1 and on 2 threads with random actions (as PPO's exploration) and with
//! the tallest forward arch repeated (as a converged policy), each for `seconds` (default 3)
//! after a short warm-up. Wall times: on a shared machine, compare runs made side by side.
use inchworm::math::Rng;
use inchworm::rl::{AutoresetMode, Batch, EnvConfig, TaskKind, VecEnv};
use std::time::{Duration, Instant};

fn main() {
    let seconds: f64 = std::env::args().nth(1).map(|a| a.parse().expect("seconds: a number")).unwrap_or(3.0);
    let n: usize = std::env::args().nth(2).map(|a| a.parse().expect("envs: a number")).unwrap_or(16);
    let config = EnvConfig::default();
    for actions in ["random", "repeat"] {
        for threads in [1, 2] {
            let mut venv =
                VecEnv::new(TaskKind::RoofCrawl, &config, n, AutoresetMode::SameStep, None, Some(threads)).unwrap();
            let (d, a) = (venv.obs_len(), venv.action_len());
            let mut obs = vec![0.0; n * d];
            let seeds: Vec<Option<u64>> = (0..n as u64).map(|i| Some(100 + i)).collect();
            venv.reset(Some(&seeds), None, &mut obs).unwrap();
            let mut rng = Rng::seed_from_u64(9);
            let tallest = [1.0f32, 1.0, -1.0, 1.0, 1.0];
            let (mut rewards, mut term, mut trunc) = (vec![0.0; n], vec![false; n], vec![false; n]);
            let mut step = |rng: &mut Rng| {
                let acts: Vec<f32> = match actions {
                    "random" => (0..n * a).map(|_| rng.range(-1.0, 1.0) as f32).collect(),
                    _ => (0..n * a).map(|i| tallest[i % a]).collect(),
                };
                let batch =
                    Batch { obs: &mut obs, rewards: &mut rewards, terminated: &mut term, truncated: &mut trunc };
                venv.step(&acts, batch).unwrap();
            };
            let warm = Instant::now();
            while warm.elapsed() < Duration::from_secs_f64(0.2 * seconds) {
                step(&mut rng);
            }
            let (t, mut steps) = (Instant::now(), 0usize);
            while t.elapsed() < Duration::from_secs_f64(seconds) {
                step(&mut rng);
                steps += n;
            }
            let rate = steps as f64 / t.elapsed().as_secs_f64();
            println!("RoofCrawl, {actions} actions, N = {n}, {threads} thread(s): {rate:.0} env-steps/s");
        }
    }
}
