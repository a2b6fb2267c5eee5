//! Running a controller on a task, through the plant boundary: any [`Task`] (a `RoofCrawl`
//! over the simulator, over a twin with hidden effects, over a rig — see
//! [`crate::rl::RoofCrawl::with_plant`]) driven by any [`Policy`] on its observations, with
//! the metrics the comparison reports.

use super::roof_policy::RoofPolicy;
use crate::error::Result;
use crate::math::Rng;
use crate::rl::action::voltages_of;
use crate::rl::Task;
use std::time::Instant;

/// Something that turns a task's observation into an action (SB3's `predict`).
pub trait Policy {
    /// Writes the action for `obs` into `action` (one entry per actuator).
    fn act(&mut self, obs: &[f32], action: &mut [f32]) -> Result<()>;

    /// Forgets what the last episode taught it (called when an episode starts).
    fn reset(&mut self) {}

    /// How often a safety shield replaced the policy's own action so far (0 without one).
    fn interventions(&self) -> usize {
        0
    }
}

impl Policy for RoofPolicy {
    fn act(&mut self, obs: &[f32], action: &mut [f32]) -> Result<()> {
        RoofPolicy::act(self, obs, action)
    }

    fn reset(&mut self) {
        RoofPolicy::reset(self);
    }
}

/// Any policy `P` behind the model-based safety shield ([`RoofPolicy::shield`]).
#[derive(Clone, Debug)]
pub struct Shielded<P> {
    /// The policy whose actions are checked.
    pub inner: P,
    /// The shield's planner and model.
    pub shield: RoofPolicy,
    interventions: usize,
}

impl<P: Policy> Shielded<P> {
    /// `inner` behind `shield`.
    pub fn new(inner: P, shield: RoofPolicy) -> Shielded<P> {
        Shielded { inner, shield, interventions: 0 }
    }
}

impl<P: Policy> Policy for Shielded<P> {
    fn act(&mut self, obs: &[f32], action: &mut [f32]) -> Result<()> {
        self.inner.act(obs, action)?;
        if self.shield.shield(obs, action)? {
            self.interventions += 1;
        }
        Ok(())
    }

    fn reset(&mut self) {
        self.inner.reset();
        self.shield.reset();
    }

    fn interventions(&self) -> usize {
        self.interventions + self.inner.interventions()
    }
}

/// What one episode showed (the comparison's metrics).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct EpisodeReport {
    /// Cycles (steps) run.
    pub cycles: usize,
    /// The task was accomplished (course finished without a collision).
    pub success: bool,
    /// The robot crossed the safety line (the episode ended there).
    pub collided: bool,
    /// Total forward displacement (m).
    pub displacement: f64,
    /// The closest approach to the safety line over the episode (m, `−Δy_max`; `+∞` if no
    /// roof was ever over the body, negative after a collision).
    pub min_clearance: f64,
    /// Mean time per decision of the policy (s, wall clock).
    pub seconds_per_decision: f64,
    /// Shield interventions during the episode.
    pub interventions: usize,
}

impl EpisodeReport {
    /// Mean displacement per cycle (m; 0 for an episode of no cycles).
    pub fn displacement_per_cycle(&self) -> f64 {
        if self.cycles == 0 {
            0.0
        } else {
            self.displacement / self.cycles as f64
        }
    }
}

/// Runs one episode of `task`, reset with `seed`, for at most `max_cycles` cycles, with the
/// actions of `policy` (mapped onto voltages by the task's limits, as the environments do).
/// A model failure of the task is an error.
pub fn run_episode(
    task: &mut dyn Task,
    policy: &mut dyn Policy,
    seed: u64,
    max_cycles: usize,
) -> Result<EpisodeReport> {
    let n = task.action_len();
    let limits = task.voltage_limits();
    let mut obs = vec![0.0f32; task.observation_space().len()];
    let mut action = vec![0.0f32; n];
    let mut volts = Vec::with_capacity(n);
    task.reset(&mut Rng::seed_from_u64(seed), &mut obs)?;
    policy.reset();
    let before = policy.interventions();
    let mut report = EpisodeReport { min_clearance: f64::INFINITY, ..EpisodeReport::default() };
    let mut thinking = 0.0;
    for _ in 0..max_cycles {
        let started = Instant::now();
        policy.act(&obs, &mut action)?;
        thinking += started.elapsed().as_secs_f64();
        voltages_of(&limits, &action, n, &mut volts)?;
        let out = task.step(&volts, &mut obs)?;
        report.cycles += 1;
        report.displacement += out.displacement;
        if out.delta_max.is_finite() {
            report.min_clearance = report.min_clearance.min(-out.delta_max);
        }
        report.collided |= out.collided;
        report.success |= out.success;
        if out.terminated {
            break;
        }
    }
    report.seconds_per_decision = thinking / report.cycles.max(1) as f64;
    report.interventions = policy.interventions() - before;
    Ok(report)
}
