//! The paper's target-shape controller: the voltages whose shape comes closest to a target
//! profile, `min_V L(V) = mean_i (ŷ(x_i, V) − y_i)²` over the command box, for a target
//! sampled at `x_i` (m along the floor from the back end, the camera view) with heights
//! `y_i`. (With evenly spaced samples this is the paper's `∫ (ŷ − y_target)² dx` over the
//! span, divided by the span.)
//!
//! Two solvers behind one interface ([`TargetShapeController::solve`]):
//! - [`Method::Gradient`]: bounded Gauss–Newton/Levenberg–Marquardt on the residuals with the
//!   solver's exact `∂ŷ/∂V` ([`super::shape_model`], [`super::gauss_newton`]), started from a
//!   curvature fit of the target and restarted from seeded random points when a run ends
//!   above the acceptable error (a kink of the contact structure).
//! - [`Method::Bayes`]: Bayesian optimisation of `log₁₀ L` with a Gaussian-process surrogate
//!   and expected improvement ([`super::bayes`]), the paper's method, on a stated budget.

use super::bayes::{self, BayesOptions};
use super::bounds::Bounds;
use super::gauss_newton::{self, GaussNewtonOptions, LeastSquares};
use super::shape_model::ShapeModel;
use crate::calibration::Calibration;
use crate::error::{Error, Result};
use crate::math::rng::Rng;
use crate::robot::Robot;

/// Largest admissible target height (m): anything taller is a unit mistake.
const MAX_TARGET_HEIGHT_M: f64 = 0.1;

/// Targets whose heights stay below this (m) on an actuator's span are taken as lying flat
/// there by the initial guess.
const FLAT_BELOW_M: f64 = 3e-4;

/// A target profile: heights `y` (m) at positions `x` (m from the back end).
#[derive(Clone, Debug, PartialEq)]
pub struct Target {
    x: Vec<f64>,
    y: Vec<f64>,
}

impl Target {
    /// A target for `robot`: at least two samples, as many `x` as `y`, every value finite,
    /// `x` within the robot's length and `|y|` below 10 cm. Errors name the sample.
    pub fn new(robot: &Robot, x: &[f64], y: &[f64]) -> Result<Target> {
        if x.len() != y.len() {
            return Err(Error::invalid("target shape", format!("has {} x positions but {} heights", x.len(), y.len())));
        }
        if x.len() < 2 {
            return Err(Error::invalid("target shape", format!("needs at least 2 samples, got {}", x.len())));
        }
        let length = robot.length();
        for (i, (&xi, &yi)) in x.iter().zip(y).enumerate() {
            if !xi.is_finite() || !(0.0..=length).contains(&xi) {
                return Err(Error::invalid(
                    format!("target x[{i}]"),
                    format!("{xi} m is not a position on the robot, [0, {length}] m from the back end"),
                ));
            }
            if !yi.is_finite() || yi.abs() > MAX_TARGET_HEIGHT_M {
                return Err(Error::invalid(
                    format!("target y[{i}]"),
                    format!("{yi} m is not a finite height below {MAX_TARGET_HEIGHT_M} m (is it in metres?)"),
                ));
            }
        }
        Ok(Target { x: x.to_vec(), y: y.to_vec() })
    }

    /// The shape of `volts` under `model`, sampled at `x`: a reachable target.
    pub fn of_voltages(model: &mut ShapeModel, volts: &[f64], x: &[f64]) -> Result<Target> {
        let mut y = Vec::new();
        model.heights(volts, x, &mut y)?;
        Target::new(model.robot(), x, &y)
    }

    /// The sample positions (m).
    pub fn x(&self) -> &[f64] {
        &self.x
    }

    /// The target heights (m).
    pub fn y(&self) -> &[f64] {
        &self.y
    }

    /// The mean squared error (m²) of `heights` at the samples.
    pub fn mse(&self, heights: &[f64]) -> f64 {
        heights.iter().zip(&self.y).map(|(h, t)| (h - t) * (h - t)).sum::<f64>() / self.y.len() as f64
    }
}

/// Which solver, with its settings.
#[derive(Clone, Debug, PartialEq)]
pub enum Method {
    /// Bounded Gauss–Newton with restarts.
    Gradient(GaussNewtonOptions),
    /// Bayesian optimisation.
    Bayes(BayesOptions),
}

/// What one solve found and what it cost.
#[derive(Clone, Debug, PartialEq)]
pub struct ShapeSolution {
    /// The voltages (V).
    pub volts: Vec<f64>,
    /// The model's mean squared error at them (m²).
    pub mse: f64,
    /// Model evaluations (shape solves).
    pub evaluations: usize,
    /// Wall-clock time (s).
    pub seconds: f64,
}

/// The target-shape controller.
#[derive(Clone, Debug)]
pub struct TargetShapeController {
    model: ShapeModel,
    bounds: Bounds,
    method: Method,
    /// Extra random starts of the gradient method are drawn from this seed.
    seed: u64,
}

/// The residuals `ŷ(x_i, V) − y_i` of a target under a model, as a least-squares problem.
pub struct TargetResiduals<'a> {
    model: &'a mut ShapeModel,
    target: &'a Target,
    heights: Vec<f64>,
}

impl<'a> TargetResiduals<'a> {
    /// The residuals of `target` under `model`.
    pub fn new(model: &'a mut ShapeModel, target: &'a Target) -> TargetResiduals<'a> {
        TargetResiduals { model, target, heights: Vec::new() }
    }
}

impl LeastSquares for TargetResiduals<'_> {
    fn evaluate(&mut self, v: &[f64], residual: &mut Vec<f64>, jacobian: &mut Vec<f64>) -> Result<()> {
        self.model.heights_and_jacobian(v, &self.target.x, &mut self.heights, jacobian)?;
        residual.clear();
        residual.extend(self.heights.iter().zip(&self.target.y).map(|(h, t)| h - t));
        Ok(())
    }
}

impl TargetShapeController {
    /// A controller for `robot` using `method`, within `bounds` (the command limits if `None`).
    pub fn new(robot: &Robot, method: Method, bounds: Option<Bounds>) -> Result<TargetShapeController> {
        let bounds = bounds.unwrap_or_else(|| Bounds::of_robot(robot));
        if bounds.dim() != robot.actuator_count() {
            return Err(Error::invalid(
                "voltage bounds",
                format!("are for {} actuators, the robot has {}", bounds.dim(), robot.actuator_count()),
            ));
        }
        match &method {
            Method::Gradient(o) => o.validate()?,
            Method::Bayes(o) => o.validate()?,
        }
        Ok(TargetShapeController { model: ShapeModel::new(robot)?, bounds, method, seed: 1 })
    }

    /// The model (its evaluation count, its calibration).
    pub fn model(&self) -> &ShapeModel {
        &self.model
    }

    /// The model, mutable (for its residuals of a measurement).
    pub fn model_mut(&mut self) -> &mut ShapeModel {
        &mut self.model
    }

    /// Plans with the calibrated model `ŷ = ỹ + α(x)ᵀV` (`None`: the plain model).
    pub fn set_calibration(&mut self, calibration: Option<Calibration>) -> Result<()> {
        self.model.set_calibration(calibration)
    }

    /// The voltage bounds.
    pub fn bounds(&self) -> &Bounds {
        &self.bounds
    }

    /// The voltages within the bounds whose model shape comes closest to `target`.
    pub fn solve(&mut self, target: &Target) -> Result<ShapeSolution> {
        let started = std::time::Instant::now();
        let before = self.model.evaluations();
        let volts = match &self.method {
            Method::Gradient(options) => {
                let starts = self.starts(target, options.max_starts);
                let mut problem = TargetResiduals::new(&mut self.model, target);
                gauss_newton::minimize(&mut problem, &self.bounds, &starts, options)?.v
            }
            Method::Bayes(options) => {
                let (model, bounds) = (&mut self.model, &self.bounds);
                let mut heights = Vec::new();
                let objective = |v: &[f64]| -> Result<f64> {
                    model.heights(v, &target.x, &mut heights)?;
                    Ok((1e4 * target.mse(&heights) + 1e-12).log10())
                };
                bayes::minimize(objective, bounds, options)?.best
            }
        };
        let mut heights = Vec::new();
        self.model.heights(&volts, &target.x, &mut heights)?;
        Ok(ShapeSolution {
            mse: target.mse(&heights),
            evaluations: self.model.evaluations() - before - 1,
            seconds: started.elapsed().as_secs_f64(),
            volts,
        })
    }

    /// Start points of the gradient method: the curvature fit of the target, then seeded
    /// uniform draws in the box.
    fn starts(&self, target: &Target, count: usize) -> Vec<Vec<f64>> {
        let mut starts = vec![curvature_guess(self.model.robot(), target, &self.bounds)];
        let mut rng = Rng::seed_from_u64(self.seed);
        let (lo, hi) = (self.bounds.lower(), self.bounds.upper());
        while starts.len() < count {
            starts.push((0..self.bounds.dim()).map(|k| rng.range(lo[k], hi[k])).collect());
        }
        starts
    }
}

/// An initial guess from the target alone: on each actuator's span, the curvature of a
/// quadratic fitted to the target gives the free curvature `γ V` (gravity neglected); a span
/// where the target lies flat gets 0 V. Clamped into the bounds.
pub fn curvature_guess(robot: &Robot, target: &Target, bounds: &Bounds) -> Vec<f64> {
    let mut v: Vec<f64> = robot
        .segments
        .iter()
        .map(|seg| {
            let points: Vec<(f64, f64)> = target
                .x
                .iter()
                .zip(&target.y)
                .filter(|(x, _)| **x >= seg.start && **x <= seg.end)
                .map(|(x, y)| (*x - 0.5 * (seg.start + seg.end), *y))
                .collect();
            if points.len() < 3 || points.iter().all(|p| p.1.abs() < FLAT_BELOW_M) {
                return 0.0;
            }
            quadratic_curvature(&points).map_or(0.0, |k| k / seg.gamma)
        })
        .collect();
    bounds.project(&mut v);
    v
}

/// `2c` of the least-squares fit `y ≈ a + b x + c x²`.
fn quadratic_curvature(points: &[(f64, f64)]) -> Option<f64> {
    let mut a = [0.0; 9];
    let mut b = [0.0; 3];
    for &(x, y) in points {
        let phi = [1.0, x, x * x];
        for p in 0..3 {
            b[p] += phi[p] * y;
            for q in 0..3 {
                a[p * 3 + q] += phi[p] * phi[q];
            }
        }
    }
    crate::math::dense::solve_in_place(&mut a, &mut b, 3).then_some(2.0 * b[2])
}
