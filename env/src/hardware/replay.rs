//! A policy replayed on a task over a robot, one step (a gait cycle for `RoofCrawl`) at a
//! time, with a summary after each: [`replay`]. The task builds the policy's observation from
//! the robot's measured frames by the environment's own code, so the policy sees on the robot
//! what it saw in training.

use crate::control::Policy;
use crate::error::Result;
use crate::math::Rng;
use crate::rl::{voltages_of, Task};

/// What happened in one step of a replay.
#[derive(Clone, Debug, PartialEq)]
pub struct StepSummary {
    /// Step number (1-based).
    pub step: usize,
    /// The voltages the policy asked for (V).
    pub voltages: Vec<f64>,
    /// Displacement of the back end in the step (m, measured).
    pub displacement: f64,
    /// The worst `Δy_max` of the step (m; NaN without a roof overhead).
    pub delta_max: f64,
    /// True if the robot touched the safety line.
    pub collided: bool,
    /// The task's reward.
    pub reward: f64,
}

/// The whole replay.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ReplaySummary {
    /// Steps run.
    pub steps: usize,
    /// Total displacement of the back end (m).
    pub distance: f64,
    /// Steps that touched the safety line.
    pub collisions: usize,
    /// The closest approach to the safety line over the replay (m; `−Δy_max`, NaN if never
    /// under a roof).
    pub closest: f64,
    /// Why it stopped before the asked number of steps (the course finished, a collision
    /// ended the episode), if it did.
    pub ended: Option<String>,
}

/// Runs `policy` on `task` for up to `steps` steps from a reset with `seed`, calling
/// `on_step` after each (the live summary; [`crate::control::run_episode`] is the same loop
/// without it, for comparisons). Stops early when the episode terminates (a collision or the course's
/// end). Errors: the policy's, or the robot's (an interlock that tripped, a stuck DAQ).
pub fn replay(
    task: &mut dyn Task,
    policy: &mut dyn Policy,
    (steps, seed): (usize, u64),
    on_step: &mut dyn FnMut(&StepSummary),
) -> Result<ReplaySummary> {
    replay_until(task, policy, (steps, seed), &|| false, on_step)
}

/// [`replay`] that also ends when `stop` says so (an e-stop key): checked before each step;
/// once true, one last step goes to the robot — behind an [`super::Interlocked`] plant whose
/// [`super::EStop`] `stop` reads, that step is the interlock's safe ramp to 0 V, logged — and
/// the replay ends.
pub fn replay_until(
    task: &mut dyn Task,
    policy: &mut dyn Policy,
    (steps, seed): (usize, u64),
    stop: &dyn Fn() -> bool,
    on_step: &mut dyn FnMut(&StepSummary),
) -> Result<ReplaySummary> {
    let mut obs = vec![0.0f32; task.observation_layout().space().len()];
    let mut action = vec![0.0f32; task.action_len()];
    let mut voltages = Vec::with_capacity(task.action_len());
    let limits = task.voltage_limits();
    task.reset(&mut Rng::seed_from_u64(seed), &mut obs)?;
    policy.reset();
    let mut summary = ReplaySummary { closest: f64::NAN, ..ReplaySummary::default() };
    for step in 1..=steps {
        if stop() {
            task.step(&vec![0.0; task.action_len()], &mut obs)?;
            summary.ended = Some(format!("stopped before step {step}: the e-stop was pressed (ramped to 0 V)"));
            break;
        }
        policy.act(&obs, &mut action)?;
        // The environment's own action map; a non-finite action stops the replay (the
        // interlocks would ramp to 0 V, but a broken policy is not worth running on).
        voltages_of(&limits, &action, action.len(), &mut voltages)?;
        let outcome = task.step(&voltages, &mut obs)?;
        summary.steps = step;
        summary.distance += outcome.displacement;
        summary.collisions += outcome.collided as usize;
        if outcome.delta_max.is_finite() {
            // `f64::min` ignores the NaN of "not yet under a roof".
            summary.closest = summary.closest.min(-outcome.delta_max);
        }
        on_step(&StepSummary {
            step,
            voltages: voltages.clone(),
            displacement: outcome.displacement,
            delta_max: outcome.delta_max,
            collided: outcome.collided,
            reward: outcome.reward,
        });
        if outcome.terminated {
            let why = if outcome.collided { "a collision with the safety line" } else { "the course's finish" };
            summary.ended = Some(format!("the episode ended at step {step}: {why}"));
            break;
        }
    }
    Ok(summary)
}
