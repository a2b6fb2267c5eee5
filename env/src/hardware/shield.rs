//! The model shield of the interlocks ([`ModelShield`]): before a ramp reaches the robot, the
//! controller's model predicts the shapes the command makes against the roof the robot is
//! under; a predicted crossing of the safety line replaces the command by the largest scaling
//! of it toward 0 V that the model predicts clear (an arch lowered, not a new gait).
//!
//! The prediction is static (the model's shape at each checked voltage on flat ground) and
//! placed twice — back end where the robot's back end is, and front end where its front end
//! is — because a ramp moves whichever end slips; the worse of the two counts. The voltages
//! are checked at [`CHECKPOINTS`] points along the ramp, its end included, so an arch that
//! rises above the line mid-ramp is caught too. The model is the controller's: the robot
//! plus the effects it includes ([`ModelShield::with_effects`], what `inchworm replay
//! --model-effect` adds to the planner's model too).

use crate::beam::{ShapeProblem, ShapeSolver, SolverOptions};
use crate::effects::EffectStack;
use crate::error::Result;
use crate::robot::Robot;
use crate::sim::roof::{Roof, RoofLoss};
use crate::sim::shape_clearance;

/// Points along a ramp (fractions k/CHECKPOINTS, k = 1…CHECKPOINTS) whose shapes are checked.
pub const CHECKPOINTS: usize = 4;
/// The default allowance (m): a static prediction at the checkpoints misses the crawl's
/// round-off-sized differences (a tallest-arch policy behind a shield of 0 m still grazed the
/// paper's step roof by 0.002 mm; with 0.1 mm it never did in 300 cycles).
pub const DEFAULT_ALLOWANCE_M: f64 = 1e-4;
/// Bisection steps of the safe scaling (2⁻⁸ of the command: about 0.4 %).
const BISECTIONS: usize = 8;

/// What the shield decided about one command.
#[derive(Clone, Debug, PartialEq)]
pub struct ShieldVerdict {
    /// The command's worst predicted `Δy` (m; positive: across the safety line).
    pub predicted_delta_max: f64,
    /// Where (world x, m).
    pub x_at: f64,
    /// The share of the command kept (1: as asked; 0: a ramp to 0 V).
    pub scale: f64,
    /// The command to send.
    pub target: Vec<f64>,
}

/// The controller's model, checking commands against the roof (see the
/// [module documentation](self)).
pub struct ModelShield {
    robot: Robot,
    /// The effects the model includes (the controller's `--model-effect`s).
    effects: EffectStack,
    solver: ShapeSolver,
    /// The shape problem of the checked voltages (rebuilt at every checkpoint).
    problem: ShapeProblem,
    /// How far below the safety line a predicted shape must stay (m).
    allowance: f64,
    /// Commands checked so far.
    checks: u64,
}

impl std::fmt::Debug for ModelShield {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let effects: Vec<&str> = self.effects.effects.iter().map(|e| e.name()).collect();
        f.debug_struct("ModelShield")
            .field("robot", &self.robot.name)
            .field("effects", &effects)
            .field("checks", &self.checks)
            .finish()
    }
}

impl ModelShield {
    /// The shield with `robot` as its model and the [`DEFAULT_ALLOWANCE_M`].
    pub fn new(robot: Robot) -> Result<ModelShield> {
        let problem = robot.problem(&vec![0.0; robot.actuator_count()])?;
        Ok(ModelShield {
            robot,
            effects: EffectStack::default(),
            solver: ShapeSolver::new(SolverOptions::default())?,
            problem,
            allowance: DEFAULT_ALLOWANCE_M,
            checks: 0,
        })
    }

    /// The same shield tripping when a predicted shape comes within `allowance` (m, ≥ 0) of
    /// the safety line (room for what the static prediction leaves out: the robot's slide
    /// within a ramp, the shapes between the checkpoints).
    pub fn with_allowance(mut self, allowance: f64) -> Result<ModelShield> {
        if !(allowance.is_finite() && allowance >= 0.0) {
            return Err(crate::error::Error::invalid("shield allowance", format!("{allowance} m must be ≥ 0")));
        }
        self.allowance = allowance;
        Ok(self)
    }

    /// The same shield whose model includes `effects` (the controller's model: a shield
    /// that knows an effect the diagnosis named predicts the shapes the robot makes).
    pub fn with_effects(mut self, effects: EffectStack) -> Result<ModelShield> {
        let zeros = vec![0.0; self.robot.actuator_count()];
        self.problem = self.robot.problem(&zeros)?;
        effects.build(&self.robot, &zeros, &mut self.problem)?;
        self.effects = effects;
        Ok(self)
    }

    /// Commands checked so far.
    pub fn checks(&self) -> u64 {
        self.checks
    }

    /// The worst predicted `Δy` (m) and its world x over the ramp from `start` to `target`
    /// with the robot's ends at `ends` (world m); `−∞` when no roof is over the body.
    pub fn predict(
        &mut self,
        start: &[f64],
        target: &[f64],
        ends: (f64, f64),
        roof: (&Roof, &RoofLoss),
    ) -> Result<(f64, f64)> {
        let mut worst = (f64::NEG_INFINITY, f64::NAN);
        let mut v = Vec::with_capacity(target.len());
        for k in 1..=CHECKPOINTS {
            crate::plant::ramp_voltages(start, target, k as f64 / CHECKPOINTS as f64, &mut v);
            self.effects.build(&self.robot, &v, &mut self.problem)?;
            let shape = self.solver.solve(&self.problem)?;
            for back_x in [ends.0, ends.1 - shape.span()] {
                let c = shape_clearance(&shape, back_x, self.robot.thickness(), roof.0, roof.1);
                if c.delta_max > worst.0 {
                    worst = (c.delta_max, c.x_at);
                }
            }
        }
        Ok(worst)
    }

    /// `None` if the ramp from `start` to `target` is predicted clear of the safety line (by
    /// the allowance);
    /// else the verdict with the largest scaling `α · target` (α ∈ [0, 1], by bisection)
    /// predicted clear, or 0 V if none is.
    pub fn check(
        &mut self,
        start: &[f64],
        target: &[f64],
        ends: (f64, f64),
        roof: (&Roof, &RoofLoss),
    ) -> Result<Option<ShieldVerdict>> {
        self.checks += 1;
        let (delta, x_at) = self.predict(start, target, ends, roof)?;
        let line = -self.allowance;
        if delta <= line {
            return Ok(None);
        }
        let scaled = |a: f64| target.iter().map(|v| a * v).collect::<Vec<f64>>();
        let (mut safe, mut unsafe_) = (0.0, 1.0);
        if self.predict(start, &scaled(0.0), ends, roof)?.0 > line {
            return Ok(Some(ShieldVerdict { predicted_delta_max: delta, x_at, scale: 0.0, target: scaled(0.0) }));
        }
        for _ in 0..BISECTIONS {
            let mid = 0.5 * (safe + unsafe_);
            if self.predict(start, &scaled(mid), ends, roof)?.0 > line {
                unsafe_ = mid;
            } else {
                safe = mid;
            }
        }
        Ok(Some(ShieldVerdict { predicted_delta_max: delta, x_at, scale: safe, target: scaled(safe) }))
    }
}
