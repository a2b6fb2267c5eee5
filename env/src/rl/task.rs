//! The interface every task implements, and what a step reports.

use super::observation::ObservationLayout;
use super::registry::TaskKind;
use super::snapshot::TaskState;
use super::spaces::BoxSpace;
use crate::error::Result;
use crate::math::rng::Rng;
use crate::render::scene::Scene;
use crate::robot::VoltageLimits;
use crate::sim::course::Course;
use crate::sim::Fidelity;

/// What a step reports besides the observation.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StepOutcome {
    /// The reward.
    pub reward: f64,
    /// The episode ended (collision, course finished, target reached, or the model failed).
    pub terminated: bool,
    /// The episode ended because the task was accomplished (course finished, target reached).
    pub success: bool,
    /// The robot crossed the roof's safety line during the step.
    pub collided: bool,
    /// The shape solver failed; the observation is the last good one, clamped.
    pub sim_unstable: bool,
    /// Forward displacement of the step (m): back end per cycle (`RoofCrawl`), body middle
    /// per phase (`Gait`), NaN for `TargetShape` (nothing moves).
    pub displacement: f64,
    /// The step's closest approach to the safety line (m, `Δy_max`, `> 0` a collision);
    /// NaN when no roof was over the body or the task has none.
    pub delta_max: f64,
    /// The shape error of `TargetShape` (mean squared height error, m²); NaN otherwise.
    pub shape_error: f64,
    /// The largest slope magnitude of the step's shapes (rad): the small-slope model is off
    /// by millimetres beyond a few tenths (README "Fidelity at large slopes").
    pub max_slope: f64,
    /// The model that produced the step's steepest shape (small-slope or exact).
    pub fidelity: Fidelity,
}

/// One task: a robot (a [`crate::plant::Plant`]), its world and the rules of an episode.
/// Deterministic: the same seed and actions give bit-identical observations and rewards.
/// Tasks over the simulator are also cheap to clone (the vector env and the model-based
/// baselines branch them); see [`super::registry`] for how a task is made known by name.
pub trait Task: Send {
    /// Which task this is.
    fn kind(&self) -> TaskKind;

    /// What each observation entry is (names, units, bounds, positions).
    fn observation_layout(&self) -> &ObservationLayout;

    /// The observation space (fixed at construction).
    fn observation_space(&self) -> &BoxSpace {
        self.observation_layout().space()
    }

    /// Number of action entries (one per actuator).
    fn action_len(&self) -> usize;

    /// Starts an episode with randomness from `rng`; writes the first observation.
    fn reset(&mut self, rng: &mut Rng, obs: &mut [f32]) -> Result<()>;

    /// Applies `action` (already length- and finiteness-checked voltages in V); writes the
    /// observation. An `Err` is a model failure: the caller reports it as `sim_unstable`.
    fn step(&mut self, voltages: &[f64], obs: &mut [f32]) -> Result<StepOutcome>;

    /// The robot's command limits map actions onto voltages.
    fn voltage_limits(&self) -> VoltageLimits;

    /// A picture of the current state (robot, roof, safety line, ground; the target for
    /// `TargetShape`).
    fn scene(&self) -> Scene;

    /// The course and the robot's back- and front-end x (m) of a crawling task; `None` for
    /// a task without one.
    fn course(&self) -> Option<(&Course, f64, f64)> {
        None
    }

    /// The dynamic state (for snapshots); errors if the task's plant cannot be saved (real
    /// hardware).
    fn state(&self) -> Result<TaskState>;

    /// Restores a state of [`Task::state`]; errors (leaving the task unusable until the
    /// next successful restore or reset) if it belongs to another task or robot.
    fn restore(&mut self, state: &TaskState) -> Result<()>;
}
