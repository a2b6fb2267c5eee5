//! The environments: observation bounds, determinism across thread counts, autoreset modes
//! against a hand-written reference loop over single environments (what gymnasium's
//! SyncVectorEnv does), snapshots by cloning, and bad actions.

use inchworm::math::Rng;
use inchworm::rl::{AutoresetMode, Batch, Env, EnvConfig, TaskKind, VecEnv};

fn config(json: &str) -> EnvConfig {
    EnvConfig::from_json(json).unwrap()
}

fn random_actions(rng: &mut Rng, n: usize, scale: f64) -> Vec<f32> {
    (0..n).map(|_| (scale * rng.range(-1.0, 1.0)) as f32).collect()
}

/// Bitwise equality of float slices (NaN-safe).
fn same_bits(a: &[f32], b: &[f32]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
}

#[test]
fn observations_stay_inside_their_spaces() {
    for (kind, json, steps) in [
        (TaskKind::RoofCrawl, r#"{"substeps": 2}"#, 12),
        (TaskKind::Gait, r#"{"substeps": 2, "course": "procedural"}"#, 25),
        (TaskKind::TargetShape, "{}", 25),
    ] {
        let mut env = Env::new(kind, &config(json)).unwrap();
        let space = env.observation_space().clone();
        assert_eq!(space.len(), space.labels.len());
        let mut obs = vec![0.0; space.len()];
        let mut rng = Rng::seed_from_u64(11);
        env.reset(Some(5), &mut obs).unwrap();
        for _ in 0..steps {
            for (k, &o) in obs.iter().enumerate() {
                assert!(o.is_finite() && o >= space.low[k] && o <= space.high[k], "{kind:?} {}: {o}", space.labels[k]);
            }
            let out = env.step(&random_actions(&mut rng, 5, 0.6), &mut obs).unwrap();
            assert!(out.reward.is_finite(), "{kind:?}: reward {}", out.reward);
            if out.terminated {
                env.reset(None, &mut obs).unwrap();
            }
        }
    }
}

#[test]
fn same_seed_same_episode_and_different_seeds_differ() {
    let cfg = config(r#"{"substeps": 2}"#);
    let run = |seed: u64| {
        let mut env = Env::new(TaskKind::RoofCrawl, &cfg).unwrap();
        let mut obs = vec![0.0; env.observation_space().len()];
        env.reset(Some(seed), &mut obs).unwrap();
        let mut trace = obs.clone();
        for k in 0..4 {
            let a = [0.6, 0.5, -0.7 + 0.05 * k as f32, 0.5, 0.6];
            if env.step(&a, &mut obs).unwrap().terminated {
                break;
            }
            trace.extend_from_slice(&obs);
        }
        trace
    };
    assert!(same_bits(&run(3), &run(3)));
    assert!(!same_bits(&run(3), &run(4)), "seeds 3 and 4 drew the same course");
}

/// Steps a vector env `steps` times with seeded random actions; returns all outputs.
fn vec_rollout(kind: TaskKind, json: &str, n: usize, threads: usize, mode: AutoresetMode, steps: usize) -> Vec<f32> {
    let mut venv = VecEnv::new(kind, &config(json), n, mode, Some(4), Some(threads)).unwrap();
    let (d, a) = (venv.obs_len(), venv.action_len());
    let mut obs = vec![0.0; n * d];
    let seeds: Vec<Option<u64>> = (0..n as u64).map(|i| Some(100 + i)).collect();
    venv.reset(Some(&seeds), None, &mut obs).unwrap();
    let mut rng = Rng::seed_from_u64(9);
    let mut trace = obs.clone();
    let (mut rewards, mut term, mut trunc) = (vec![0.0; n], vec![false; n], vec![false; n]);
    for _ in 0..steps {
        let actions = random_actions(&mut rng, n * a, 0.7);
        let batch = Batch { obs: &mut obs, rewards: &mut rewards, terminated: &mut term, truncated: &mut trunc };
        venv.step(&actions, batch).unwrap();
        trace.extend_from_slice(&obs);
        trace.extend(rewards.iter().map(|&r| r as f32));
        trace.extend(term.iter().chain(&trunc).map(|&b| b as u8 as f32));
    }
    trace
}

#[test]
fn vector_results_do_not_depend_on_the_thread_count() {
    let adaptive = r#"{"phase_tolerance_um": 2.0}"#;
    for (kind, json) in
        [(TaskKind::TargetShape, "{}"), (TaskKind::RoofCrawl, r#"{"substeps": 2}"#), (TaskKind::RoofCrawl, adaptive)]
    {
        let one = vec_rollout(kind, json, 6, 1, AutoresetMode::SameStep, 9);
        let two = vec_rollout(kind, json, 6, 2, AutoresetMode::SameStep, 9);
        assert!(same_bits(&one, &two), "{kind:?} {json}: 1 and 2 threads differ");
    }
}

/// What gymnasium's SyncVectorEnv does with time-limited single environments.
fn reference_rollout(json: &str, n: usize, mode: AutoresetMode, limit: u64, steps: usize) -> Vec<f32> {
    let cfg = config(json);
    let mut envs: Vec<Env> = (0..n).map(|_| Env::new(TaskKind::TargetShape, &cfg).unwrap()).collect();
    let d = envs[0].observation_space().len();
    let mut obs = vec![0.0; n * d];
    for (i, env) in envs.iter_mut().enumerate() {
        env.reset(Some(100 + i as u64), &mut obs[i * d..(i + 1) * d]).unwrap();
    }
    let mut elapsed = vec![0u64; n];
    let mut autoreset = vec![false; n];
    let mut rng = Rng::seed_from_u64(9);
    let mut trace = obs.clone();
    for _ in 0..steps {
        let actions = random_actions(&mut rng, n * 5, 0.7);
        let (mut rewards, mut term, mut trunc) = (vec![0.0; n], vec![false; n], vec![false; n]);
        for i in 0..n {
            let row = &mut obs[i * d..(i + 1) * d];
            if mode == AutoresetMode::NextStep && autoreset[i] {
                envs[i].reset(None, row).unwrap();
                elapsed[i] = 0;
            } else {
                let out = envs[i].step(&actions[i * 5..(i + 1) * 5], row).unwrap();
                elapsed[i] += 1;
                rewards[i] = out.reward;
                term[i] = out.terminated;
                trunc[i] = elapsed[i] >= limit;
                if mode == AutoresetMode::SameStep && (term[i] || trunc[i]) {
                    envs[i].reset(None, row).unwrap();
                    elapsed[i] = 0;
                }
            }
        }
        for i in 0..n {
            autoreset[i] = term[i] || trunc[i];
        }
        trace.extend_from_slice(&obs);
        trace.extend(rewards.iter().map(|&r| r as f32));
        trace.extend(term.iter().chain(&trunc).map(|&b| b as u8 as f32));
    }
    trace
}

#[test]
fn autoreset_modes_match_the_reference_loop() {
    // TargetShape episodes end by success (rarely) or the 4-step limit (often).
    for mode in [AutoresetMode::NextStep, AutoresetMode::SameStep] {
        let native = vec_rollout(TaskKind::TargetShape, "{}", 3, 2, mode, 11);
        let reference = reference_rollout("{}", 3, mode, 4, 11);
        assert!(same_bits(&native, &reference), "{mode:?} differs from the reference loop");
    }
}

#[test]
fn disabled_mode_needs_a_masked_reset() {
    let mut venv =
        VecEnv::new(TaskKind::TargetShape, &config("{}"), 2, AutoresetMode::Disabled, Some(2), Some(1)).unwrap();
    let d = venv.obs_len();
    let mut obs = vec![0.0; 2 * d];
    venv.reset(Some(&[Some(1), Some(2)]), None, &mut obs).unwrap();
    let (mut r, mut te, mut tr) = (vec![0.0; 2], vec![false; 2], vec![false; 2]);
    let act = vec![0.1f32; 10];
    for _ in 0..2 {
        venv.step(&act, Batch { obs: &mut obs, rewards: &mut r, terminated: &mut te, truncated: &mut tr }).unwrap();
    }
    assert_eq!(tr, vec![true, true]);
    let e =
        venv.step(&act, Batch { obs: &mut obs, rewards: &mut r, terminated: &mut te, truncated: &mut tr }).unwrap_err();
    assert!(e.to_string().contains("reset_mask"), "{e}");
    assert!(venv.reset(None, Some(&[false, false]), &mut obs).is_err());
    let before = obs[d..].to_vec();
    venv.reset(None, Some(&[true, false]), &mut obs).unwrap();
    assert_eq!(&obs[d..], &before[..], "the unmasked environment's row must be untouched");
    // Environment 1 is still ended.
    assert!(venv
        .step(&act, Batch { obs: &mut obs, rewards: &mut r, terminated: &mut te, truncated: &mut tr })
        .is_err());
    venv.reset(None, Some(&[false, true]), &mut obs).unwrap();
    venv.step(&act, Batch { obs: &mut obs, rewards: &mut r, terminated: &mut te, truncated: &mut tr }).unwrap();
}

#[test]
fn a_cloned_environment_has_the_same_future() {
    let mut env = Env::new(TaskKind::RoofCrawl, &config(r#"{"substeps": 2, "course": "open"}"#)).unwrap();
    let d = env.observation_space().len();
    let (mut obs, mut obs2) = (vec![0.0; d], vec![0.0; d]);
    env.reset(Some(1), &mut obs).unwrap();
    let a = [0.8f32, 0.9, -0.8, 0.9, 0.8];
    env.step(&a, &mut obs).unwrap();
    let mut twin = env.clone();
    // A different history for the original's solver caches.
    let mut other = Env::new(TaskKind::RoofCrawl, &config(r#"{"substeps": 2, "course": "open"}"#)).unwrap();
    other.reset(Some(2), &mut obs2).unwrap();
    for k in 0..3 {
        let b = [0.5f32, 0.7, -0.9 + 0.1 * k as f32, 0.7, 0.5];
        let r1 = env.step(&b, &mut obs).unwrap();
        let r2 = twin.step(&b, &mut obs2).unwrap();
        assert!(same_bits(&obs, &obs2));
        assert_eq!(r1.reward.to_bits(), r2.reward.to_bits());
    }
}

#[test]
fn bad_actions_are_errors_and_step_nothing() {
    let mut venv =
        VecEnv::new(TaskKind::TargetShape, &config("{}"), 2, AutoresetMode::NextStep, None, Some(1)).unwrap();
    let d = venv.obs_len();
    let mut obs = vec![0.0; 2 * d];
    venv.reset(Some(&[Some(1), Some(2)]), None, &mut obs).unwrap();
    let (mut r, mut te, mut tr) = (vec![0.0; 2], vec![false; 2], vec![false; 2]);
    let mut act = vec![0.2f32; 10];
    act[7] = f32::NAN;
    let before = obs.clone();
    let e =
        venv.step(&act, Batch { obs: &mut obs, rewards: &mut r, terminated: &mut te, truncated: &mut tr }).unwrap_err();
    let msg = e.to_string();
    assert!(msg.contains("environment 1") && msg.contains("action[2]"), "{msg}");
    assert_eq!(obs, before);
    assert!(venv
        .step(&act[..9], Batch { obs: &mut obs, rewards: &mut r, terminated: &mut te, truncated: &mut tr })
        .is_err());
    let mut env = Env::new(TaskKind::Gait, &config("{}")).unwrap();
    let mut o = vec![0.0; env.observation_space().len()];
    assert!(env.step(&[0.0; 5], &mut o).unwrap_err().to_string().contains("reset"));
    env.reset(Some(0), &mut o).unwrap();
    assert!(env.step(&[0.0, f32::INFINITY, 0.0, 0.0, 0.0], &mut o).unwrap_err().to_string().contains("action[1]"));
    assert!(env.step(&[0.0; 6], &mut o).unwrap_err().to_string().contains("6 entries"));
}

#[test]
fn roof_crawl_rewards_forward_motion_and_punishes_collisions() {
    let mut env = Env::new(TaskKind::RoofCrawl, &config(r#"{"course": "open"}"#)).unwrap();
    let mut obs = vec![0.0; env.observation_space().len()];
    env.reset(Some(0), &mut obs).unwrap();
    // The paper's arch: about 0.17 cm per cycle in the open, reward d / 0.25 cm.
    let limits = env.task().voltage_limits();
    let a: Vec<f32> =
        [300.0, 258.0, -1292.0, 258.0, 300.0].iter().map(|&v| inchworm::rl::action_of(&limits, v) as f32).collect();
    let out = env.step(&a, &mut obs).unwrap();
    assert!(out.displacement > 0.001 && !out.terminated, "{out:?}");
    assert!((out.reward - out.displacement / 0.0025).abs() < 1e-9);
    // Under the paper's step roof (1.4 cm, safety line 1.3 cm) the arch (peak 1.41 cm) collides.
    let mut env = Env::new(TaskKind::RoofCrawl, &config(r#"{"course": "paper_step"}"#)).unwrap();
    env.reset(Some(0), &mut obs).unwrap();
    let mut collided = false;
    for _ in 0..400 {
        let out = env.step(&a, &mut obs).unwrap();
        if out.terminated {
            collided = out.collided;
            assert!(out.reward < -10.0, "{out:?}");
            break;
        }
    }
    assert!(collided, "the paper's first arch must hit the 1.4 cm roof");
}

/// Effects act in the simulator: a fixed one changes the stride; a ranged one is drawn at
/// every reset, the same for the same seed and different across episodes.
#[test]
fn effects_change_the_physics_and_ranges_are_drawn_per_episode() {
    let first_stride = |json: &str, seed: u64| {
        let mut env = Env::new(TaskKind::RoofCrawl, &config(json)).unwrap();
        let mut obs = vec![0.0; env.observation_space().len()];
        env.reset(Some(seed), &mut obs).unwrap();
        env.step(&[0.8, 0.8, -1.0, 0.8, 0.8], &mut obs).unwrap().displacement
    };
    let plain = first_stride(r#"{"course": "open", "substeps": 2}"#, 0);
    let weak = first_stride(r#"{"course": "open", "substeps": 2, "effects": ["actuator_gain:gain_3=-0.4"]}"#, 0);
    assert!(weak < 0.9 * plain, "a 40 % weaker middle actuator arches less: {weak} vs {plain}");
    let ranged = r#"{"course": "open", "substeps": 2, "effects": ["actuator_gain:gain_3=-0.4..0.0"]}"#;
    let (a, b, c) = (first_stride(ranged, 1), first_stride(ranged, 1), first_stride(ranged, 2));
    assert_eq!(a.to_bits(), b.to_bits());
    assert_ne!(a.to_bits(), c.to_bits());
    assert!(a >= weak - 1e-12 && a <= plain + 1e-12, "{weak} ≤ {a} ≤ {plain}");
    // Effects the simulator cannot run are refused by name.
    let e = Env::new(TaskKind::RoofCrawl, &config(r#"{"effects": ["creep:per_decade=0.02"]}"#)).unwrap_err();
    assert!(e.to_string().contains("effects") && e.to_string().contains("creep"), "{e}");
    let e = Env::new(TaskKind::TargetShape, &config(r#"{"effects": []}"#)).unwrap_err();
    assert!(e.to_string().contains("does not apply"), "{e}");
}

/// `action_mode = "gait_fraction"`: +1 is the tallest forward arch, −1 lies flat, 0 half.
#[test]
fn gait_fraction_actions_scale_the_tallest_forward_arch() {
    let run = |json: &str, a: [f32; 5]| {
        let mut env = Env::new(TaskKind::RoofCrawl, &config(json)).unwrap();
        let mut obs = vec![0.0; env.observation_space().len()];
        env.reset(Some(0), &mut obs).unwrap();
        env.step(&a, &mut obs).unwrap().displacement
    };
    let fraction = r#"{"course": "open", "substeps": 2, "action_mode": "gait_fraction"}"#;
    let plain = r#"{"course": "open", "substeps": 2}"#;
    assert_eq!(run(fraction, [1.0; 5]).to_bits(), run(plain, [1.0, 1.0, -1.0, 1.0, 1.0]).to_bits());
    assert_eq!(run(fraction, [-1.0; 5]), 0.0);
    // Half of every voltage: +250 V outside, −750 V in the middle (actions 0.5 and −0.5).
    assert_eq!(run(fraction, [0.0; 5]).to_bits(), run(plain, [0.5, 0.5, -0.5, 0.5, 0.5]).to_bits());
    let e = Env::new(TaskKind::RoofCrawl, &config(r#"{"action_mode": "relative"}"#)).unwrap_err();
    assert!(e.to_string().contains("action_mode"), "{e}");
}

/// Snapshots restore bit-exactly, even into an environment with another history (whose
/// solver caches differ), for every task.
#[test]
fn snapshots_restore_identical_futures_into_fresh_environments() {
    for (kind, json) in [
        (TaskKind::RoofCrawl, r#"{"substeps": 3}"#),
        (TaskKind::RoofCrawl, r#"{"substeps": 3, "effects": ["actuator_gain:gain_3=-0.3..0.3"]}"#),
        (TaskKind::Gait, r#"{"substeps": 3, "course": "procedural"}"#),
        (TaskKind::TargetShape, "{}"),
    ] {
        let cfg = config(json);
        let mut env = Env::new(kind, &cfg).unwrap();
        let d = env.observation_space().len();
        let (mut obs, mut obs2) = (vec![0.0; d], vec![0.0; d]);
        env.reset(Some(21), &mut obs).unwrap();
        let mut rng = Rng::seed_from_u64(4);
        for _ in 0..3 {
            if env.step(&random_actions(&mut rng, 5, 0.4), &mut obs).unwrap().terminated {
                env.reset(None, &mut obs).unwrap();
            }
        }
        let snap = env.snapshot().unwrap();
        let mut other = Env::new(kind, &cfg).unwrap();
        other.reset(Some(99), &mut obs2).unwrap();
        other.step(&random_actions(&mut rng, 5, 0.9), &mut obs2).unwrap();
        other.restore(&snap).unwrap();
        assert!(same_bits(other.last_observation(), env.last_observation()));
        let future: Vec<Vec<f32>> = (0..4).map(|_| random_actions(&mut rng, 5, 0.4)).collect();
        for a in &future {
            if env.ended() {
                assert!(other.ended());
                env.reset(None, &mut obs).unwrap();
                other.reset(None, &mut obs2).unwrap();
            } else {
                let r1 = env.step(a, &mut obs).unwrap();
                let r2 = other.step(a, &mut obs2).unwrap();
                assert_eq!(r1.reward.to_bits(), r2.reward.to_bits(), "{kind:?}");
            }
            assert!(same_bits(&obs, &obs2), "{kind:?}: futures differ after restore");
        }
    }
}

#[test]
fn foreign_or_damaged_snapshots_are_refused_and_change_nothing() {
    let mut crawl = Env::new(TaskKind::RoofCrawl, &config(r#"{"substeps": 2}"#)).unwrap();
    let mut shape = Env::new(TaskKind::TargetShape, &config("{}")).unwrap();
    let mut o = vec![0.0; crawl.observation_space().len()];
    crawl.reset(Some(1), &mut o).unwrap();
    let mut o2 = vec![0.0; shape.observation_space().len()];
    shape.reset(Some(1), &mut o2).unwrap();
    let snap = crawl.snapshot().unwrap();
    let before = shape.snapshot().unwrap();
    let e = shape.restore(&snap).unwrap_err().to_string();
    assert!(e.contains("another task"), "{e}");
    let mut other_options = Env::new(TaskKind::RoofCrawl, &config(r#"{"substeps": 3}"#)).unwrap();
    assert!(other_options.restore(&snap).unwrap_err().to_string().contains("other options"));
    assert!(crawl.restore(b"hello").unwrap_err().to_string().contains("IWSNAP0"));
    let mut older = snap.clone();
    older[..8].copy_from_slice(b"IWSNAP04");
    assert!(crawl.restore(&older).unwrap_err().to_string().contains("of this version"));
    assert!(crawl.restore(&snap[..snap.len() / 2]).unwrap_err().to_string().contains("damaged"));
    let mut flipped = snap.clone();
    for b in flipped.iter_mut().skip(40).step_by(97) {
        *b ^= 0xA5;
    }
    let _ = crawl.restore(&flipped); // may or may not decode; must not panic
    assert_eq!(shape.snapshot().unwrap(), before, "a refused snapshot must leave the environment as it was");
}

#[test]
fn vector_snapshots_restore_one_sub_environment() {
    let mut venv =
        VecEnv::new(TaskKind::TargetShape, &config("{}"), 2, AutoresetMode::NextStep, Some(3), Some(1)).unwrap();
    let d = venv.obs_len();
    let mut obs = vec![0.0; 2 * d];
    venv.reset(Some(&[Some(1), Some(2)]), None, &mut obs).unwrap();
    let snap = venv.snapshot(0).unwrap();
    let first = obs[..d].to_vec();
    let (mut r, mut te, mut tr) = (vec![0.0; 2], vec![false; 2], vec![false; 2]);
    venv.step(&[0.3; 10], Batch { obs: &mut obs, rewards: &mut r, terminated: &mut te, truncated: &mut tr }).unwrap();
    let after_one = obs[..d].to_vec();
    assert_eq!(venv.restore(0, &snap).unwrap(), &first[..]);
    venv.step(&[0.3; 10], Batch { obs: &mut obs, rewards: &mut r, terminated: &mut te, truncated: &mut tr }).unwrap();
    assert!(same_bits(&obs[..d], &after_one));
    assert!(venv.snapshot(2).is_err());
}

#[test]
fn rollouts_branch_from_a_snapshot_like_stepping_copies() {
    use inchworm::rl::rollouts;
    let mut env = Env::new(TaskKind::RoofCrawl, &config(r#"{"substeps": 2, "course": "paper_step"}"#)).unwrap();
    let d = env.observation_space().len();
    let mut obs = vec![0.0; d];
    env.reset(Some(3), &mut obs).unwrap();
    let state = env.snapshot().unwrap();
    let mut rng = Rng::seed_from_u64(8);
    let (k, t) = (3, 4);
    let actions = random_actions(&mut rng, k * t * 5, 0.8);
    let out = rollouts(&env, &state, &actions, k, t).unwrap();
    assert_eq!(env.snapshot().unwrap(), state, "rollouts must not touch the environment");
    for b in 0..k {
        let mut copy = env.clone();
        for s in 0..out.steps[b] {
            let o = copy.step(&actions[(b * t + s) * 5..(b * t + s + 1) * 5], &mut obs).unwrap();
            assert_eq!(o.reward.to_bits(), out.rewards[b * t + s].to_bits());
            assert!(same_bits(&obs, &out.obs[(b * t + s) * d..(b * t + s + 1) * d]));
        }
    }
    assert!(rollouts(&env, &state, &actions[..7], k, t).is_err());
}
