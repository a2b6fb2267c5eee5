//! Prints one hash per task configuration of seeded rollouts with pseudo-random actions
//! (observations, rewards, termination bit for bit). Run it on two commits to check that a
//! refactor left the environments' behaviour bit-identical:
//! `cargo run --release -p inchworm --example rollout_hash`.

use inchworm::rl::{Env, EnvConfig, TaskKind};
fn main() {
    let mut total: u64 = 0xcbf29ce484222325;
    fn mix(total: &mut u64, x: u64) {
        *total ^= x;
        *total = total.wrapping_mul(0x100000001b3);
    }
    let cases = [
        (TaskKind::RoofCrawl, r#"{"substeps": 4}"#),
        (TaskKind::RoofCrawl, r#"{"substeps": 4, "action_mode": "gait_fraction"}"#),
        (
            TaskKind::RoofCrawl,
            r#"{"substeps": 2, "course": "paper_step", "effects": ["actuator_gain:gain_3=-0.2..0.2"]}"#,
        ),
        (TaskKind::Gait, r#"{"substeps": 4, "course": "procedural"}"#),
        (TaskKind::TargetShape, "{}"),
    ];
    for (kind, json) in cases {
        let cfg = EnvConfig::from_json(json).unwrap();
        let mut env = Env::new(kind, &cfg).unwrap();
        let d = env.observation_space().len();
        let mut obs = vec![0.0f32; d];
        let mut seed = 12345u64;
        let mut rnd = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            ((seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0) as f32
        };
        for ep in 0..3 {
            env.reset(Some(100 + ep), &mut obs).unwrap();
            for v in &obs {
                mix(&mut total, v.to_bits() as u64);
            }
            for _ in 0..40 {
                let a: Vec<f32> = (0..env.action_len()).map(|_| rnd()).collect();
                let o = env.step(&a, &mut obs).unwrap();
                for v in &obs {
                    mix(&mut total, v.to_bits() as u64);
                }
                mix(&mut total, o.reward.to_bits());
                mix(&mut total, o.terminated as u64);
                if o.terminated {
                    break;
                }
            }
        }
        println!("{:?} {json}: {total:016x}", kind);
    }
}
