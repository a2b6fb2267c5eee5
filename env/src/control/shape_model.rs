//! The model the target-shape controller queries: the robot's height `ŷ(x, V)` at positions
//! `x` along the floor from the back end (the camera view), optionally calibrated
//! (`ŷ = ỹ + α(x)ᵀV`), and its exact Jacobian `∂ŷ/∂V` from the solver's sensitivities.
//!
//! A point at fixed `x` sits at the arc length `s(x, V)` where `X(s) = s − C(s) = x`, with
//! `C(s) = ∫₀ˢ ½ w'²`. So `∂ŷ/∂V = ∂w/∂V(s) + w'(s) ∂s/∂V`, and from `X(s) = x` at fixed
//! x, `∂s/∂V = (∂C(s)/∂V) / (1 − ½ w'(s)²)` with `∂C(s)/∂V = ∫₀ˢ w' ∂w'/∂V ds` — integrated
//! exactly by Gauss quadrature on the solver's element polynomials.

use crate::beam::element::GAUSS4;
use crate::beam::{Perturbation, Sensitivity, Shape, ShapeProblem, ShapeSolver, SolverOptions};
use crate::calibration::{Calibration, CalibrationShot};
use crate::diagnose::predict::s_at_x;
use crate::error::{Error, Result};
use crate::robot::Robot;

/// The robot's shape model with warm starts, an evaluation counter and an optional
/// calibration.
#[derive(Clone, Debug)]
pub struct ShapeModel {
    robot: Robot,
    solver: ShapeSolver,
    problem: ShapeProblem,
    shape: Shape,
    perturbations: Vec<Perturbation>,
    sensitivity: Sensitivity,
    calibration: Option<Calibration>,
    arc: Vec<f64>,
    evaluations: usize,
}

impl ShapeModel {
    /// The model of `robot` (uncalibrated).
    pub fn new(robot: &Robot) -> Result<ShapeModel> {
        let n = robot.actuator_count();
        Ok(ShapeModel {
            problem: robot.problem(&vec![0.0; n])?,
            solver: ShapeSolver::new(SolverOptions::default())?,
            shape: Shape::default(),
            perturbations: (0..n).map(|k| robot.voltage_perturbation(k)).collect(),
            sensitivity: Sensitivity::default(),
            calibration: None,
            arc: Vec::new(),
            evaluations: 0,
            robot: robot.clone(),
        })
    }

    /// The robot.
    pub fn robot(&self) -> &Robot {
        &self.robot
    }

    /// Uses `calibration` (`None`: the plain model) from the next evaluation on.
    pub fn set_calibration(&mut self, calibration: Option<Calibration>) -> Result<()> {
        if let Some(c) = &calibration {
            if c.alpha(0).len() != self.robot.actuator_count() {
                return Err(Error::invalid(
                    "calibration",
                    format!("is for {} actuators, the robot has {}", c.alpha(0).len(), self.robot.actuator_count()),
                ));
            }
        }
        self.calibration = calibration;
        Ok(())
    }

    /// The calibration in use.
    pub fn calibration(&self) -> Option<&Calibration> {
        self.calibration.as_ref()
    }

    /// Shape solves so far (the controllers' "model evaluations").
    pub fn evaluations(&self) -> usize {
        self.evaluations
    }

    /// The shape of the last evaluation.
    pub fn shape(&self) -> &Shape {
        &self.shape
    }

    /// Solves the shape at `volts` (warm-started from the last one).
    fn solve(&mut self, volts: &[f64]) -> Result<()> {
        self.robot.cells_into(volts, &mut self.problem.cells)?;
        self.solver.solve_into(&self.problem, &mut self.shape)?;
        self.evaluations += 1;
        Ok(())
    }

    /// The model's heights `ŷ(x_i, V)` (m) at positions `xs` (m from the back end) into `out`.
    pub fn heights(&mut self, volts: &[f64], xs: &[f64], out: &mut Vec<f64>) -> Result<()> {
        self.solve(volts)?;
        self.arc.clear();
        self.arc.extend(xs.iter().map(|&x| s_at_x(&self.shape, x)));
        out.clear();
        out.extend(self.arc.iter().map(|&s| self.shape.height(s)));
        if let Some(c) = &self.calibration {
            for (o, &x) in out.iter_mut().zip(xs) {
                *o += c.correction(x, volts);
            }
        }
        Ok(())
    }

    /// [`ShapeModel::heights`] and the Jacobian `∂ŷ(x_i)/∂V_k` (m/V) into `jacobian`, row-major
    /// (`xs.len()` rows of one entry per actuator).
    pub fn heights_and_jacobian(
        &mut self,
        volts: &[f64],
        xs: &[f64],
        out: &mut Vec<f64>,
        jacobian: &mut Vec<f64>,
    ) -> Result<()> {
        self.heights(volts, xs, out)?;
        let n = self.robot.actuator_count();
        jacobian.clear();
        jacobian.resize(xs.len() * n, 0.0);
        let mut sensitivity = std::mem::take(&mut self.sensitivity);
        let mut rates = Vec::with_capacity(xs.len());
        let length = self.shape.length();
        for k in 0..n {
            self.solver.sensitivity_into(&self.shape, &self.perturbations[k], &mut sensitivity)?;
            contraction_rates(&self.shape, &sensitivity, &self.arc, &mut rates);
            for (i, &s) in self.arc.iter().enumerate() {
                let slope = self.shape.slope(s);
                // A position past the front end reads the end's height: s stays at L.
                let ds = if s < length { rates[i] / (1.0 - 0.5 * slope * slope) } else { 0.0 };
                jacobian[i * n + k] = sensitivity.height(&self.shape, s) + slope * ds;
            }
        }
        self.sensitivity = sensitivity;
        if let Some(c) = &self.calibration {
            for (i, &x) in xs.iter().enumerate() {
                for (j, a) in jacobian[i * n..(i + 1) * n].iter_mut().zip(c.alpha_at(x)) {
                    *j += a;
                }
            }
        }
        Ok(())
    }

    /// The calibration shot of a measurement `(x, y)` (m) at `volts`: the residuals of the
    /// **uncalibrated** model, what [`Calibration`] fits.
    pub fn residuals_of(&mut self, volts: &[f64], x: &[f64], y: &[f64]) -> Result<CalibrationShot> {
        if x.len() != y.len() {
            return Err(Error::invalid("measurement", format!("has {} x but {} y values", x.len(), y.len())));
        }
        let calibration = self.calibration.take();
        let mut model = Vec::new();
        let done = self.heights(volts, x, &mut model);
        self.calibration = calibration;
        done?;
        let residual = y.iter().zip(&model).map(|(a, b)| a - b).collect();
        Ok(CalibrationShot { volts: volts.to_vec(), x: x.to_vec(), residual })
    }
}

/// `∂C(s)/∂p = ∫₀ˢ w' ∂w'/∂p ds` at every arc length of `arc` into `out`, by 4-point Gauss
/// quadrature per element (exact: the integrand is a polynomial of degree 6 per element).
fn contraction_rates(shape: &Shape, sens: &Sensitivity, arc: &[f64], out: &mut Vec<f64>) {
    let nodes = shape.nodes();
    let elements = shape.elements();
    // ∫ over [a, b] inside one element.
    let piece = |a: f64, b: f64| -> f64 {
        let h = b - a;
        if h <= 0.0 {
            return 0.0;
        }
        GAUSS4
            .iter()
            .map(|&(t, w)| {
                let s = a + t * h;
                w * shape.slope(s) * sens.slope(shape, s)
            })
            .sum::<f64>()
            * h
    };
    // Cumulative integral at the nodes.
    let mut at_node = Vec::with_capacity(nodes.len());
    let mut sum = 0.0;
    at_node.push(0.0);
    for (e, d) in elements.iter().enumerate() {
        sum += piece(nodes[e].s, nodes[e].s + d.h);
        at_node.push(sum);
    }
    out.clear();
    out.extend(arc.iter().map(|&s| {
        let (e, _) = shape.locate(s);
        at_node[e] + piece(nodes[e].s, s.clamp(nodes[e].s, nodes[e].s + elements[e].h))
    }));
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_jacobian_matches_finite_differences_at_fixed_x() {
        let robot = Robot::default_robot();
        let mut model = ShapeModel::new(&robot).unwrap();
        let mut fd = ShapeModel::new(&robot).unwrap();
        let xs: Vec<f64> = (0..=40).map(|i| 0.012 * i as f64).collect();
        for v in [[300.0, 258.0, -1292.0, 258.0, 300.0], [-300.0, 100.0, -900.0, -200.0, 400.0]] {
            let (mut y, mut jac) = (Vec::new(), Vec::new());
            model.heights_and_jacobian(&v, &xs, &mut y, &mut jac).unwrap();
            for k in 0..5 {
                let (mut up, mut down) = (v, v);
                up[k] += 0.05;
                down[k] -= 0.05;
                let (mut yu, mut yd) = (Vec::new(), Vec::new());
                fd.heights(&up, &xs, &mut yu).unwrap();
                fd.heights(&down, &xs, &mut yd).unwrap();
                let mut worst = 0.0f64;
                let mut scale = 0.0f64;
                for i in 0..xs.len() {
                    let d = (yu[i] - yd[i]) / 0.1;
                    scale = scale.max(d.abs());
                    worst = worst.max((d - jac[i * 5 + k]).abs());
                }
                assert!(worst <= 2e-4 * scale, "{v:?} V{}: {worst:e} of {scale:e}", k + 1);
            }
        }
    }
}
