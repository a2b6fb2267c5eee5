//! Branching the simulation: many action sequences rolled out in parallel from one snapshot,
//! without touching the environment they came from — the primitive of shooting and MPC
//! controllers.

use super::single::Env;
use crate::error::{Error, Result};
use rayon::prelude::*;

/// What [`rollouts`] returns, branch-major (`branch × step`).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Rollouts {
    /// Observations after each step, `branches × horizon × obs_len`.
    pub obs: Vec<f32>,
    /// Rewards, `branches × horizon`.
    pub rewards: Vec<f64>,
    /// Terminated flags, `branches × horizon`.
    pub terminated: Vec<bool>,
    /// Steps each branch took before it terminated (or `horizon`).
    pub steps: Vec<usize>,
}

/// Rolls out `branches` action sequences of `horizon` steps (`actions`: `branches × horizon
/// × action_len`) from the snapshot `state` of an environment like `template`. A branch
/// that terminates stops there: its later steps repeat the final observation with reward 0
/// and `terminated` true. Bit-identical to stepping restored copies one by one.
pub fn rollouts(template: &Env, state: &[u8], actions: &[f32], branches: usize, horizon: usize) -> Result<Rollouts> {
    let a = template.action_len();
    let d = template.observation_space().len();
    if actions.len() != branches * horizon * a {
        return Err(Error::invalid(
            "rollout actions",
            format!("have {} entries, expected {branches} × {horizon} × {a}", actions.len()),
        ));
    }
    let mut start = template.clone();
    start.restore(state)?;
    if start.ended() {
        return Err(Error::invalid("rollout state", "its episode has terminated; nothing to roll out"));
    }
    if horizon == 0 || branches == 0 {
        return Ok(Rollouts { steps: vec![0; branches], ..Rollouts::default() });
    }
    for (k, act) in actions.chunks(a).enumerate() {
        start
            .check_action(act)
            .map_err(|e| Error::invalid(format!("rollout {} step {}", k / horizon, k % horizon), e))?;
    }
    let mut out = Rollouts {
        obs: vec![0.0; branches * horizon * d],
        rewards: vec![0.0; branches * horizon],
        terminated: vec![false; branches * horizon],
        steps: vec![0; branches],
    };
    out.obs
        .par_chunks_mut(horizon * d)
        .zip(out.rewards.par_chunks_mut(horizon))
        .zip(out.terminated.par_chunks_mut(horizon))
        .zip(out.steps.par_iter_mut())
        .zip(actions.par_chunks(horizon * a))
        .try_for_each(|((((obs, rewards), terminated), steps), acts)| -> Result<()> {
            let mut env = start.clone();
            let mut done = false;
            for t in 0..horizon {
                let (row, prev) = {
                    let (before, rest) = obs.split_at_mut(t * d);
                    (&mut rest[..d], if t > 0 { Some(&before[(t - 1) * d..]) } else { None })
                };
                if done {
                    row.copy_from_slice(prev.unwrap_or(env.last_observation()));
                    terminated[t] = true;
                    continue;
                }
                let o = env.step(&acts[t * a..(t + 1) * a], row)?;
                rewards[t] = o.reward;
                terminated[t] = o.terminated;
                *steps = t + 1;
                done = o.terminated;
            }
            Ok(())
        })?;
    Ok(out)
}
