//! The roof-crawl planner: the arch of the next gait cycle, chosen by the design paper's roof
//! loss over the **whole** cycle.
//!
//! The arches form a one-parameter family ([`ArchFamily`]): for `θ ∈ [0, 1]` the outer
//! actuators curl at a fixed voltage and the middle three scale with θ — the paper's chosen
//! arches lie on it: (300, 258, −1292, 258, 300) V is θ = 0.861 of the default family
//! (300, [300, −1500, 300], 300) V — and for `θ ∈ [−1, 0)` the curls shrink too, down to
//! lying flat at θ = −1. A taller arch is a longer stride, so within the family the paper's
//! loss (`Δy_max + c` on a collision, else `|Δy|_min`) is smallest at the tallest arch that
//! just touches the safety line. (Over all five voltages its minimum would be a 4-D surface,
//! and the loss alone would not say which point of it crawls fastest.)
//!
//! A candidate arch is evaluated by the crawl simulator itself ([`Crawler::run_cycle`]): one
//! forward cycle under the roof as seen from the robot, every sub-step (and every bisection
//! midpoint) of every phase checked exactly against the safety line over the whole body
//! ([`crate::sim::clearance`]), with the robot moving as it will. The planner's own simulator
//! keeps the last cycle's shapes, so the next candidate's solves start from their
//! counterparts (warm starts from the previous position).
//!
//! Two planners behind [`RoofPlanner::plan`]:
//! - [`PlannerMethod::Gradient`]: safeguarded Newton on `Δy_max(θ) = −tol/2`, the slope from
//!   the solver's `∂w/∂V` at the critical sub-step and point, inside a bracket of evaluated
//!   safe and colliding arches, started from the last decision's θ.
//! - [`PlannerMethod::Bayes`]: Bayesian optimisation of the paper's loss over θ on a budget.
//!
//! Either way the plan is an arch whose simulated cycle stays clear of the safety line (or,
//! if even lying flat collides, θ = −1 flagged unsafe).
//!
//! With [`RoofPlannerOptions::horizon_cycles`] above 1 the plan looks further ahead: the
//! receding-horizon planner (`roof/horizon.rs`) branches the simulator over the next cycles and
//! may choose a lower arch now when that crawls further over the horizon.

use super::bayes::{self, BayesOptions};
use super::bounds::Bounds;
use crate::beam::{Perturbation, Sensitivity, Shape, ShapeProblem, ShapeSolver, SolverOptions};
use crate::diagnose::predict::s_at_x;
use crate::effects::EffectStack;
use crate::error::{Error, Result};
use crate::robot::Robot;
use crate::sim::crawl::{CrawlOptions, Crawler};
use crate::sim::gait::Gait;
use crate::sim::roof::{Roof, RoofLoss};

mod horizon;

/// A planned arch within this distance (m) below the safety line counts as touching it from
/// below; a numerical guard against round-off between the planner's and a plant's solves.
const TOUCH_GUARD_M: f64 = 1e-6;
/// The planner's simulator is moved back to x = 0 when it has crawled this far (m).
const RECENTRE_AFTER_M: f64 = 1.0;

/// The arches the planner chooses from (see the module documentation).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ArchFamily {
    /// Voltage of the two outer (curling) actuators at θ ≥ 0 (V).
    pub outer_v: f64,
    /// Voltages of actuators 2–4 at θ = 1 (V).
    pub middle_v: [f64; 3],
}

impl Default for ArchFamily {
    /// Outer 300 V, middle (300, −1500, 300) V: the family of the paper's arches.
    fn default() -> Self {
        ArchFamily { outer_v: 300.0, middle_v: [300.0, -1500.0, 300.0] }
    }
}

impl ArchFamily {
    /// Checks that every arch of the family is within `robot`'s command limits.
    pub fn validate(&self, robot: &Robot) -> Result<()> {
        if robot.actuator_count() != 5 {
            return Err(Error::invalid(
                "arch family",
                format!("needs 5 actuators, the robot has {}", robot.actuator_count()),
            ));
        }
        let l = robot.limits;
        if l.min > 0.0 || l.max < 0.0 {
            return Err(Error::invalid(
                "arch family",
                format!("needs command limits that contain 0 V (the flat robot), got [{}, {}] V", l.min, l.max),
            ));
        }
        for (what, v) in [
            ("outer_v", self.outer_v),
            ("middle_v[0]", self.middle_v[0]),
            ("middle_v[1]", self.middle_v[1]),
            ("middle_v[2]", self.middle_v[2]),
        ] {
            if !v.is_finite() || v < l.min || v > l.max {
                return Err(Error::invalid(
                    format!("arch family {what}"),
                    format!("{v} V must be finite and within the command limits [{}, {}] V", l.min, l.max),
                ));
            }
        }
        Ok(())
    }

    /// The arch at `θ` (clamped to [−1, 1]).
    pub fn voltages(&self, theta: f64) -> [f64; 5] {
        let t = theta.clamp(-1.0, 1.0);
        if t >= 0.0 {
            let [a, b, c] = self.middle_v;
            [self.outer_v, t * a, t * b, t * c, self.outer_v]
        } else {
            let o = (1.0 + t) * self.outer_v;
            [o, 0.0, 0.0, 0.0, o]
        }
    }

    /// `∂V/∂θ` at `θ` (the right derivative at 0).
    pub fn rate(&self, theta: f64) -> [f64; 5] {
        if theta >= 0.0 {
            let [a, b, c] = self.middle_v;
            [0.0, a, b, c, 0.0]
        } else {
            [self.outer_v, 0.0, 0.0, 0.0, self.outer_v]
        }
    }
}

/// Which planner.
#[derive(Clone, Debug, PartialEq)]
pub enum PlannerMethod {
    /// Safeguarded Newton with the solver's sensitivities.
    Gradient,
    /// Bayesian optimisation of the paper's loss over θ.
    Bayes(BayesOptions),
}

/// Settings of the [`RoofPlanner`].
#[derive(Clone, Debug, PartialEq)]
pub struct RoofPlannerOptions {
    /// The arches to choose from.
    pub family: ArchFamily,
    /// The safety margin below the roof (m; the paper's 1 mm).
    pub margin: f64,
    /// How close below the safety line a plan must come where the roof binds (m).
    pub tolerance: f64,
    /// Simulated cycles per one-cycle decision at most (the gradient planner).
    pub max_evaluations: usize,
    /// Sub-steps per gait phase of the planner's simulator (match the plant's).
    pub substeps: usize,
    /// The planner.
    pub method: PlannerMethod,
    /// Cycles the plan looks ahead: 1 plans the next cycle alone; more makes the
    /// receding-horizon planner compare first arches by how far the robot
    /// crawls over this many cycles (at most [`MAX_HORIZON_CYCLES`]).
    pub horizon_cycles: usize,
    /// First-cycle arches the receding-horizon planner branches over (the one-step choice
    /// and lower ones; at least 2, at most [`MAX_HORIZON_BRANCHES`]).
    pub horizon_branches: usize,
}

/// The longest horizon of the receding-horizon planner (cycles).
pub const MAX_HORIZON_CYCLES: usize = 8;
/// The most first-cycle arches the receding-horizon planner branches over.
pub const MAX_HORIZON_BRANCHES: usize = 16;

impl Default for RoofPlannerOptions {
    /// The paper's family and 1 mm margin, a tolerance of 0.05 mm, 12 cycles per decision,
    /// 8 sub-steps (the environments' default), the gradient planner, one cycle ahead (4
    /// branches when a longer horizon is asked for).
    fn default() -> Self {
        RoofPlannerOptions {
            family: ArchFamily::default(),
            margin: 1e-3,
            tolerance: 5e-5,
            max_evaluations: 12,
            substeps: 8,
            method: PlannerMethod::Gradient,
            horizon_cycles: 1,
            horizon_branches: 4,
        }
    }
}

/// The planned arch of one cycle and what the planner's model predicts for it.
#[derive(Clone, Debug, PartialEq)]
pub struct Plan {
    /// Arch voltages V1…V5 (V).
    pub volts: [f64; 5],
    /// Its family parameter.
    pub theta: f64,
    /// Predicted worst `Δy` over the cycle (m; `−∞` when no roof is over the body).
    pub delta_max: f64,
    /// Predicted displacement of the back end over the cycle (m).
    pub displacement: f64,
    /// False if even lying flat collides (then θ = −1).
    pub safe: bool,
    /// Cycles simulated for this decision.
    pub evaluations: usize,
    /// Predicted displacement over the planner's horizon (m; the cycle's own displacement
    /// when it plans one cycle ahead).
    pub horizon_displacement: f64,
}

/// What the planner's model predicts for one cycle of a given arch ([`RoofPlanner::predict`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CyclePrediction {
    /// Predicted worst `Δy` over the cycle (m; `−∞` when no roof is over the body).
    pub delta_max: f64,
    /// Predicted displacement of the back end over the cycle (m).
    pub displacement: f64,
    /// True if the cycle stays clear of the safety line.
    pub safe: bool,
}

/// One simulated candidate.
#[derive(Clone, Debug)]
struct Candidate {
    theta: f64,
    delta: f64,
    displacement: f64,
    /// `∂Δy_max/∂θ`, when asked for and a roof is over the body.
    slope: Option<f64>,
}

/// The critical moment of a simulated cycle: where `Δy` was largest.
#[derive(Clone, Debug, Default)]
struct Critical {
    delta: f64,
    phase: usize,
    fraction: f64,
    voltages: Vec<f64>,
    /// Position of the critical point from the back end at that moment (m).
    x: f64,
}

/// The roof-crawl planner.
#[derive(Clone, Debug)]
pub struct RoofPlanner {
    options: RoofPlannerOptions,
    loss: RoofLoss,
    crawler: Crawler,
    solver: ShapeSolver,
    problem: ShapeProblem,
    shape: Shape,
    sensitivity: Sensitivity,
    perturbations: Vec<Perturbation>,
    theta: f64,
    evaluations: usize,
}

/// The next arch of the Newton search after candidate `c`, given the tallest safe and the
/// lowest colliding arch evaluated so far: the Newton step on `Δy_max(θ) = −tol/2` if it lands
/// inside the bracket, the family's end if it leaves an open side, else the bracket's middle.
fn next_theta(c: &Candidate, safe: Option<f64>, colliding: Option<f64>, tol: f64) -> f64 {
    if !c.delta.is_finite() {
        // No roof over the body at this arch: nothing to aim at; try the tallest.
        return colliding.map_or(1.0, |h| 0.5 * (safe.unwrap_or(c.theta) + h));
    }
    let (lo, hi) = (safe.unwrap_or(-1.0), colliding.unwrap_or(1.0));
    let newton = c.slope.filter(|s| *s > 0.0).map(|s| c.theta + (-0.5 * tol - c.delta) / s);
    let theta = match newton {
        Some(t) if t > lo && t < hi => t,
        Some(t) if t >= hi && colliding.is_none() => 1.0,
        Some(t) if t <= lo && safe.is_none() => -1.0,
        _ => 0.5 * (lo + hi),
    };
    if (theta - c.theta).abs() < 1e-12 {
        0.5 * (lo + hi)
    } else {
        theta
    }
}

/// `roof` moved by `dx` along x (m).
pub fn roof_shifted(roof: &Roof, dx: f64) -> Result<Roof> {
    if roof.is_open() {
        return Ok(Roof::open());
    }
    Roof::new(roof.name(), roof.vertices().iter().map(|&(x, y)| (x + dx, y)).collect())
}

impl RoofPlanner {
    /// A planner for `robot` (five actuators) with `options`.
    pub fn new(robot: &Robot, options: RoofPlannerOptions) -> Result<RoofPlanner> {
        options.family.validate(robot)?;
        let loss = RoofLoss::new(options.margin, RoofLoss::default().collision_constant)?;
        if !(options.tolerance.is_finite() && options.tolerance > TOUCH_GUARD_M && options.tolerance < 0.01) {
            return Err(Error::invalid(
                "roof planner tolerance",
                format!("{} m must be in ({TOUCH_GUARD_M}, 0.01) m", options.tolerance),
            ));
        }
        if options.max_evaluations < 2 {
            return Err(Error::invalid("roof planner max_evaluations", "must be at least 2"));
        }
        if let PlannerMethod::Bayes(b) = &options.method {
            b.validate()?;
        }
        horizon::validate(&options)?;
        let crawl = CrawlOptions { substeps: options.substeps, ..CrawlOptions::default() };
        Ok(RoofPlanner {
            crawler: Crawler::new(robot.clone(), crawl, 0.0)?,
            solver: ShapeSolver::new(SolverOptions::default())?,
            problem: robot.problem(&[0.0; 5])?,
            shape: Shape::default(),
            sensitivity: Sensitivity::default(),
            perturbations: (0..5).map(|k| robot.voltage_perturbation(k)).collect(),
            theta: 1.0,
            evaluations: 0,
            loss,
            options,
        })
    }

    /// The settings.
    pub fn options(&self) -> &RoofPlannerOptions {
        &self.options
    }

    /// Lets `effects` act in the planner's model (a model that knows the plant's effects).
    pub fn set_effects(&mut self, effects: EffectStack) -> Result<()> {
        self.crawler.set_effects(effects);
        self.crawler.reset(0.0, None)
    }

    /// Forgets the last decision (the next plan starts from the tallest arch).
    pub fn reset(&mut self) {
        self.theta = 1.0;
    }

    /// Cycles simulated since the planner was made.
    pub fn evaluations(&self) -> usize {
        self.evaluations
    }

    /// The arch of the next cycle for the robot lying flat with its back end at x = 0 of
    /// `roof` (the roof as seen from the robot).
    pub fn plan(&mut self, roof: &Roof) -> Result<Plan> {
        let before = self.evaluations;
        let (chosen, horizon_displacement) = if self.options.horizon_cycles > 1 {
            self.plan_over_horizon(roof)?
        } else {
            let c = self.plan_one_cycle(roof)?;
            let d = c.displacement;
            (c, d)
        };
        self.theta = chosen.theta;
        Ok(Plan {
            volts: self.options.family.voltages(chosen.theta),
            theta: chosen.theta,
            delta_max: chosen.delta,
            displacement: chosen.displacement,
            safe: chosen.delta <= 0.0,
            evaluations: self.evaluations - before,
            horizon_displacement,
        })
    }

    /// The arch of the next cycle by the configured method, looking one cycle ahead.
    fn plan_one_cycle(&mut self, roof: &Roof) -> Result<Candidate> {
        match self.options.method.clone() {
            PlannerMethod::Gradient => self.plan_by_newton(roof),
            PlannerMethod::Bayes(options) => self.plan_by_bayes(roof, &options),
        }
    }

    /// Newton on `Δy_max(θ) = −tol/2` inside a bracket `[safe, colliding]`.
    fn plan_by_newton(&mut self, roof: &Roof) -> Result<Candidate> {
        let tol = self.options.tolerance;
        let mut safe: Option<Candidate> = None;
        let mut colliding: Option<f64> = None;
        let mut theta = self.theta.clamp(-1.0, 1.0);
        for _ in 0..self.options.max_evaluations {
            let c = self.evaluate(theta, roof, true)?;
            if c.delta <= -TOUCH_GUARD_M {
                let touching = c.delta >= -tol || c.theta >= 1.0;
                if safe.as_ref().is_none_or(|s| c.theta > s.theta) {
                    safe = Some(c.clone());
                }
                if touching {
                    return Ok(c);
                }
            } else {
                colliding = Some(colliding.map_or(c.theta, |h: f64| h.min(c.theta)));
                if c.theta <= -1.0 {
                    return Ok(c);
                }
            }
            theta = next_theta(&c, safe.as_ref().map(|s| s.theta), colliding, tol);
        }
        match safe {
            Some(s) => Ok(s),
            None => self.evaluate(-1.0, roof, false),
        }
    }

    /// Bayesian optimisation of the paper's loss over θ ∈ [−1, 1]; the best safe arch.
    fn plan_by_bayes(&mut self, roof: &Roof, options: &BayesOptions) -> Result<Candidate> {
        let bounds = Bounds::from_ranges(&[-1.0], &[1.0])?;
        let mut seen: Vec<Candidate> = Vec::new();
        let loss = self.loss;
        bayes::minimize(
            |v| {
                let c = self.evaluate(v[0], roof, false)?;
                // No roof over the body: the loss cannot rank arches, so rank by stride.
                let value = if c.delta.is_finite() { loss.loss_of(c.delta) } else { 1.0 - c.displacement };
                seen.push(c);
                Ok(value)
            },
            &bounds,
            options,
        )?;
        let best_safe = seen
            .iter()
            .filter(|c| c.delta <= -TOUCH_GUARD_M)
            .min_by(|a, b| loss.loss_of(a.delta).total_cmp(&loss.loss_of(b.delta)).then(b.theta.total_cmp(&a.theta)));
        match best_safe {
            Some(c) => Ok(c.clone()),
            None => self.evaluate(-1.0, roof, false),
        }
    }

    /// What the planner's model predicts for one forward cycle of the arch `volts` (V) under
    /// `roof` (robot frame, the robot lying flat with its back end at x = 0): the worst `Δy`
    /// over every sub-step and the displacement. A safety shield's check.
    pub fn predict(&mut self, volts: &[f64; 5], roof: &Roof) -> Result<CyclePrediction> {
        let (delta_max, displacement, _) = self.simulate(volts, roof)?;
        Ok(CyclePrediction { delta_max, displacement, safe: delta_max <= -TOUCH_GUARD_M })
    }

    /// Simulates one cycle of the arch `volts` under `roof` (robot frame): its worst `Δy`,
    /// displacement and critical moment.
    fn simulate(&mut self, volts: &[f64; 5], roof: &Roof) -> Result<(f64, f64, Critical)> {
        if self.crawler.back_x().abs() > RECENTRE_AFTER_M {
            self.crawler.reset(0.0, None)?;
        }
        let world = roof_shifted(roof, self.crawler.back_x())?;
        let gait = Gait::forward(volts)?;
        let mut critical = Critical { delta: f64::NEG_INFINITY, ..Critical::default() };
        let report = self.crawler.run_cycle(&gait, Some((&world, &self.loss)), |rec, _| {
            if let Some(c) = rec.clearance {
                if c.delta_max > critical.delta {
                    critical.delta = c.delta_max;
                    critical.phase = rec.phase;
                    critical.fraction = rec.fraction;
                    critical.voltages.clone_from(&rec.voltages);
                    critical.x = c.x_at - rec.back_x;
                }
            }
        })?;
        self.evaluations += 1;
        Ok((report.worst_delta.unwrap_or(f64::NEG_INFINITY), report.displacement, critical))
    }

    /// Simulates one cycle of the arch `θ` under `roof` (robot frame), with the slope of its
    /// worst `Δy` if `slope` is asked for.
    fn evaluate(&mut self, theta: f64, roof: &Roof, slope: bool) -> Result<Candidate> {
        let theta = theta.clamp(-1.0, 1.0);
        let (delta, displacement, critical) = self.simulate(&self.options.family.voltages(theta), roof)?;
        let slope = if slope && delta.is_finite() { Some(self.slope_at(theta, &critical)?) } else { None };
        Ok(Candidate { theta, delta, displacement, slope })
    }

    /// `∂Δy/∂θ` at the critical moment: `Σ_k ∂w(s*)/∂V_k · ∂V_k/∂θ` with the sub-step's
    /// voltages `(1 − a)·state_p + a·state_{p+1}` of the gait built on `∂V/∂θ`.
    fn slope_at(&mut self, theta: f64, critical: &Critical) -> Result<f64> {
        self.crawler.robot().cells_into(&critical.voltages, &mut self.problem.cells)?;
        self.solver.solve_into(&self.problem, &mut self.shape)?;
        let rates = Gait::forward(&self.options.family.rate(theta))?;
        let (from, to) = rates.phase(critical.phase);
        let a = critical.fraction;
        let s = s_at_x(&self.shape, critical.x);
        let mut sum = 0.0;
        for k in 0..5 {
            let dv = (1.0 - a) * from[k] + a * to[k];
            if dv != 0.0 {
                self.solver.sensitivity_into(&self.shape, &self.perturbations[k], &mut self.sensitivity)?;
                sum += self.sensitivity.height(&self.shape, s) * dv;
            }
        }
        Ok(sum)
    }
}
