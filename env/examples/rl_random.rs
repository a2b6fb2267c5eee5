//! Random-action RoofCrawl steps (profiling aid): `rl_random [steps]`. Prints µs per step.
use inchworm::math::Rng;
use inchworm::rl::{Env, EnvConfig, TaskKind};
use std::time::Instant;

fn main() {
    let steps: usize = std::env::args().nth(1).map(|a| a.parse().unwrap()).unwrap_or(200);
    let cfg = EnvConfig::from_json("{}").unwrap();
    let mut env = Env::new(TaskKind::RoofCrawl, &cfg).unwrap();
    let mut obs = vec![0.0; env.observation_space().len()];
    env.reset(Some(1), &mut obs).unwrap();
    let mut rng = Rng::seed_from_u64(5);
    let t = Instant::now();
    let (mut reward, mut resets) = (0.0f64, 0);
    for _ in 0..steps {
        let a: Vec<f32> = (0..5).map(|_| rng.range(-1.0, 1.0) as f32).collect();
        let out = env.step(&a, &mut obs).unwrap();
        reward += out.reward as f64;
        if out.terminated {
            resets += 1;
            env.reset(None, &mut obs).unwrap();
        }
    }
    let dt = t.elapsed().as_secs_f64() * 1e6 / steps as f64;
    println!("{dt:.1} µs per step; total reward {reward:.9}, {resets} resets");
}
