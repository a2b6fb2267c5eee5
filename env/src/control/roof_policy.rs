//! The roof planner as a policy on `RoofCrawl` observations: what the observation says about
//! the roof becomes a conservative safety line, the planner picks the arch, and the arch is
//! written as the environment's action. Any plant that produces the observation (the
//! simulator, a server, the robot's camera) can be driven by it.
//!
//! The observation is read through the task's own [`ObservationLayout`]: the field
//! `safety_line_cm` (heights in cm at floor positions from the back end, each the lowest of
//! its cell) is all the planner needs; the other entries are ignored.

use super::roof::{Plan, RoofPlanner, RoofPlannerOptions};
use crate::effects::EffectStack;
use crate::error::{Error, Result};
use crate::rl::{
    action_of, tallest_arch_voltages, voltage_of, ActionMode, EnvConfig, ObservationLayout, Positions, RoofCrawl, Task,
};
use crate::robot::{Robot, VoltageLimits};
use crate::sim::Roof;

/// Safety-line heights below this (m) are raised to it, so that the roof stays a valid one
/// (the robot cannot pass under it anyway).
const LOWEST_LINE_M: f64 = 1e-6;

/// The observation field the planner reads.
const SAFETY_LINE_FIELD: &str = "safety_line_cm";

/// Where the safety line sits in an observation.
#[derive(Clone, Debug, PartialEq)]
struct SafetyLineView {
    /// Entries of a whole observation.
    len: usize,
    /// Index of the first safety-line entry.
    start: usize,
    /// Sample positions from the back end (m), increasing.
    sample_x: Vec<f64>,
}

impl SafetyLineView {
    fn of(layout: &ObservationLayout) -> Result<SafetyLineView> {
        let field = layout.field(SAFETY_LINE_FIELD).ok_or_else(|| {
            Error::invalid("observation layout", format!("has no field '{SAFETY_LINE_FIELD}' (not a RoofCrawl layout)"))
        })?;
        let Positions::FloorX(xs) = &field.positions else {
            return Err(Error::invalid(
                format!("observation field '{SAFETY_LINE_FIELD}'"),
                "does not say where along the floor it samples",
            ));
        };
        if xs.len() != field.len || xs.len() < 2 || xs.windows(2).any(|w| !(w[1] > w[0])) || !xs[0].is_finite() {
            return Err(Error::invalid(
                format!("observation field '{SAFETY_LINE_FIELD}'"),
                format!("needs at least 2 increasing finite positions, one per entry ({} entries)", field.len),
            ));
        }
        Ok(SafetyLineView { len: layout.space().len(), start: field.start, sample_x: xs.clone() })
    }
}

/// An observation decoded into physical units.
#[derive(Clone, Debug, PartialEq)]
pub struct RoofObservation {
    /// Sample positions from the back end (m).
    pub sample_x: Vec<f64>,
    /// The lowest safety-line height in each sample's cell (m; 0.03 reads as "no roof or a
    /// roof at least that high").
    pub safety_line: Vec<f64>,
}

impl SafetyLineView {
    /// Decodes one observation (errors name the entry).
    fn decode(&self, obs: &[f32]) -> Result<RoofObservation> {
        if obs.len() != self.len {
            return Err(Error::invalid(
                "RoofCrawl observation",
                format!("has {} entries, expected {}", obs.len(), self.len),
            ));
        }
        if let Some(i) = obs.iter().position(|v| !v.is_finite()) {
            return Err(Error::invalid(format!("RoofCrawl observation[{i}]"), format!("{} is not finite", obs[i])));
        }
        let line = &obs[self.start..self.start + self.sample_x.len()];
        Ok(RoofObservation {
            sample_x: self.sample_x.clone(),
            safety_line: line.iter().map(|&cm| 0.01 * cm as f64).collect(),
        })
    }
}

impl RoofObservation {
    /// The safety line as a roof (robot frame) that lies nowhere above the true one: each
    /// sample's lowest height held over its whole cell (to the half-way points between
    /// samples), a staircase. The first cell reaches as far behind its sample as the second
    /// sample lies half-way ahead, the last as far ahead.
    pub fn safety_roof(&self) -> Result<Roof> {
        let xs = &self.sample_x;
        let n = xs.len();
        if n < 2 || self.safety_line.len() != n {
            return Err(Error::invalid("roof observation", "needs at least 2 samples, one height per position"));
        }
        let edge = |k: usize| match k {
            0 => xs[0] - 0.5 * (xs[1] - xs[0]),
            k if k == n => xs[n - 1] + 0.5 * (xs[n - 1] - xs[n - 2]),
            k => 0.5 * (xs[k - 1] + xs[k]),
        };
        let mut vertices: Vec<(f64, f64)> = Vec::with_capacity(2 * n);
        for (k, &h) in self.safety_line.iter().enumerate() {
            let h = h.max(LOWEST_LINE_M);
            let (left, right) = (edge(k), edge(k + 1));
            match vertices.last().copied() {
                None => vertices.extend([(left, h), (right, h)]),
                // Same height as the previous cell: extend it.
                Some(last) if last.1 == h => vertices.last_mut().expect("not empty").0 = right,
                // A step at the shared cell edge (two vertices at one x).
                Some(last) => vertices.extend([(last.0, h), (right, h)]),
            }
        }
        Roof::new("observed safety line", vertices)
    }
}

/// The roof planner driving a `RoofCrawl`-style plant from its observations.
#[derive(Clone, Debug)]
pub struct RoofPolicy {
    planner: RoofPlanner,
    view: SafetyLineView,
    mode: ActionMode,
    limits: VoltageLimits,
    /// The tallest forward arch (what `gait_fraction` actions scale).
    tallest: Vec<f64>,
    last_plan: Option<Plan>,
}

impl RoofPolicy {
    /// A policy for `robot` reading observations laid out as `layout` (a `RoofCrawl` task's
    /// [`Task::observation_layout`]) and writing actions that mean what `mode` says. The
    /// observation already holds the safety line (the environment's margin subtracted), so
    /// the planner's own margin is set to 0 here.
    pub fn new(
        robot: &Robot,
        options: RoofPlannerOptions,
        layout: &ObservationLayout,
        mode: ActionMode,
    ) -> Result<RoofPolicy> {
        let view = SafetyLineView::of(layout)?;
        let options = RoofPlannerOptions { margin: 0.0, ..options };
        Ok(RoofPolicy {
            planner: RoofPlanner::new(robot, options)?,
            view,
            mode,
            limits: robot.limits,
            tallest: tallest_arch_voltages(robot.actuator_count(), robot.limits),
            last_plan: None,
        })
    }

    /// A policy for the `RoofCrawl` environment `config` makes: its robot, observation
    /// layout, action mode and sub-steps (`options.substeps` is replaced by the env's).
    pub fn for_env(config: &EnvConfig, options: RoofPlannerOptions) -> Result<RoofPolicy> {
        let robot = config.load_robot()?;
        let task = RoofCrawl::new(config)?;
        let substeps = config.substeps.unwrap_or(options.substeps);
        let mode = ActionMode::from_option(config.action_mode.as_deref())?;
        RoofPolicy::new(&robot, RoofPlannerOptions { substeps, ..options }, task.observation_layout(), mode)
    }

    /// Entries of one observation.
    pub fn observation_len(&self) -> usize {
        self.view.len
    }

    /// Lets `effects` act in the planner's model (a model that knows, e.g. from a diagnosis,
    /// the plant's effects).
    pub fn set_model_effects(&mut self, effects: EffectStack) -> Result<()> {
        self.planner.set_effects(effects)
    }

    /// Forgets the last decision (call at an episode's start).
    pub fn reset(&mut self) {
        self.planner.reset();
        self.last_plan = None;
    }

    /// The plan behind the last action.
    pub fn last_plan(&self) -> Option<&Plan> {
        self.last_plan.as_ref()
    }

    /// The planner (for predictions under the same model, e.g. a safety shield).
    pub fn planner_mut(&mut self) -> &mut RoofPlanner {
        &mut self.planner
    }

    /// Decodes one observation: the safety line it holds (errors name the entry).
    pub fn observe(&self, obs: &[f32]) -> Result<RoofObservation> {
        self.view.decode(obs)
    }

    /// The plan for observation `obs` (without writing an action).
    pub fn plan(&mut self, obs: &[f32]) -> Result<Plan> {
        let decoded = self.view.decode(obs)?;
        let plan = self.planner.plan(&decoded.safety_roof()?)?;
        self.last_plan = Some(plan.clone());
        Ok(plan)
    }

    /// The action for observation `obs` (into `action`, one entry per actuator).
    pub fn act(&mut self, obs: &[f32], action: &mut [f32]) -> Result<()> {
        self.check_action_len(action.len())?;
        let plan = self.plan(obs)?;
        self.write_action(&plan.volts, action);
        Ok(())
    }

    /// Writes the action that makes the environment run the arch `volts` (V).
    pub fn write_action(&self, volts: &[f64; 5], action: &mut [f32]) {
        for (k, (a, &v)) in action.iter_mut().zip(volts).enumerate() {
            *a = match self.mode {
                ActionMode::Voltage => action_of(&self.limits, v),
                ActionMode::GaitFraction => {
                    let full = self.tallest[k];
                    if full == 0.0 {
                        -1.0
                    } else {
                        (2.0 * v / full - 1.0).clamp(-1.0, 1.0)
                    }
                }
            } as f32;
        }
    }

    /// The arch (V) the environment runs for `action`, as its action mode says (errors name
    /// a non-finite entry or a wrong length).
    pub fn arch_of_action(&self, action: &[f32]) -> Result<[f64; 5]> {
        self.check_action_len(action.len())?;
        let mut volts = [0.0; 5];
        for (k, (v, &a)) in volts.iter_mut().zip(action).enumerate() {
            if !a.is_finite() {
                return Err(Error::invalid(format!("action[{k}]"), format!("{a} is not finite")));
            }
            let a = (a as f64).clamp(-1.0, 1.0);
            *v = match self.mode {
                ActionMode::Voltage => voltage_of(&self.limits, a),
                ActionMode::GaitFraction => self.tallest[k] * 0.5 * (a + 1.0),
            };
        }
        Ok(volts)
    }

    /// The safety shield: checks the proposed `action` (another policy's, e.g. a learned
    /// one) with the planner's model over the coming cycle under the observed safety line;
    /// a predicted collision replaces it by this policy's own action. Returns true if it
    /// intervened.
    pub fn shield(&mut self, obs: &[f32], action: &mut [f32]) -> Result<bool> {
        let arch = self.arch_of_action(action)?;
        let roof = self.view.decode(obs)?.safety_roof()?;
        if self.planner.predict(&arch, &roof)?.safe {
            return Ok(false);
        }
        self.act(obs, action)?;
        Ok(true)
    }

    fn check_action_len(&self, len: usize) -> Result<()> {
        if len != self.tallest.len() {
            return Err(Error::invalid("action", format!("has {len} entries, expected {}", self.tallest.len())));
        }
        Ok(())
    }
}
