//! Bounded Gauss–Newton / Levenberg–Marquardt for small least-squares problems
//! `min ½‖r(V)‖²` over a box, with the exact Jacobian, and restarts.
//!
//! The variables are scaled to the unit cube. Each iteration fixes the variables that sit on
//! a bound with the gradient pushing outward (the active set), solves the damped normal
//! equations `(JᵀJ + μ (diag JᵀJ + δ)) p = −Jᵀr` for the others, projects the step onto the
//! box and accepts it if the gain ratio `ρ = actual / predicted reduction` is positive, with
//! Nielsen's update of the damping `μ`.
//!
//! The shape's dependence on the voltages is smooth inside one contact structure and only
//! continuous across a change of it (a contact appearing, a flat zone splitting): the loss has
//! kinks and, rarely, local minima there, and a run can stall on one (the damping climbs while
//! the gradient stays finite). A run that ends above the acceptable error is therefore
//! restarted from the next start point the caller supplies, until a run reaches the
//! acceptable error or ends at the best error so far again (an unreachable target's own
//! minimum, found twice); the best run wins.

use super::bounds::Bounds;
use crate::error::{Error, Result};

/// Two runs whose final costs agree within this fraction found the same minimum.
const SAME_MINIMUM: f64 = 1e-3;

/// A least-squares problem: residuals and their Jacobian at a point.
pub trait LeastSquares {
    /// Residuals `r(v)` into `residual` and `∂r_i/∂v_k` into `jacobian` (row-major, one row
    /// per residual).
    fn evaluate(&mut self, v: &[f64], residual: &mut Vec<f64>, jacobian: &mut Vec<f64>) -> Result<()>;
}

/// Settings of [`minimize`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GaussNewtonOptions {
    /// Evaluations (residual + Jacobian) per start at most.
    pub max_iterations: usize,
    /// Starts at most (the first one and restarts).
    pub max_starts: usize,
    /// A run reaching this mean squared residual ends the search (no more restarts).
    pub accept_mse: f64,
    /// A run stops when an accepted step moves no variable by more than this share of its
    /// range.
    pub step_tolerance: f64,
}

impl Default for GaussNewtonOptions {
    /// 40 iterations per start, 6 starts, accept at a mean squared residual of 1e-12
    /// (an RMS of 1 µm), steps of 1e-7 of the range (0.2 mV).
    fn default() -> Self {
        GaussNewtonOptions { max_iterations: 40, max_starts: 6, accept_mse: 1e-12, step_tolerance: 1e-7 }
    }
}

impl GaussNewtonOptions {
    /// Checks the settings.
    pub fn validate(&self) -> Result<()> {
        if self.max_iterations == 0 || self.max_starts == 0 {
            return Err(Error::invalid("Gauss-Newton options", "max_iterations and max_starts must be at least 1"));
        }
        if !(self.accept_mse.is_finite() && self.accept_mse >= 0.0) {
            return Err(Error::invalid("Gauss-Newton accept_mse", format!("{} must be ≥ 0", self.accept_mse)));
        }
        if !(self.step_tolerance.is_finite() && self.step_tolerance > 0.0) {
            return Err(Error::invalid(
                "Gauss-Newton step_tolerance",
                format!("{} must be positive", self.step_tolerance),
            ));
        }
        Ok(())
    }
}

/// The result of [`minimize`].
#[derive(Clone, Debug, PartialEq)]
pub struct GaussNewtonOutcome {
    /// The best point (in the problem's units).
    pub v: Vec<f64>,
    /// Its mean squared residual.
    pub mse: f64,
    /// Evaluations over all starts.
    pub evaluations: usize,
    /// Starts used.
    pub starts: usize,
}

/// One evaluated point of a run.
struct Point {
    z: Vec<f64>,
    r: Vec<f64>,
    /// Jacobian with respect to the unit-cube variables.
    jz: Vec<f64>,
    cost: f64,
}

/// The search state shared by the runs.
struct Search<'a, P: LeastSquares> {
    problem: &'a mut P,
    bounds: &'a Bounds,
    evaluations: usize,
    v: Vec<f64>,
}

impl<P: LeastSquares> Search<'_, P> {
    fn evaluate(&mut self, z: &[f64]) -> Result<Point> {
        let n = self.bounds.dim();
        self.bounds.from_unit(z, &mut self.v);
        let (mut r, mut jz) = (Vec::new(), Vec::new());
        self.problem.evaluate(&self.v, &mut r, &mut jz)?;
        self.evaluations += 1;
        if jz.len() != r.len() * n || r.is_empty() {
            return Err(Error::invalid(
                "least-squares problem",
                format!("returned {} residuals and {} Jacobian entries for {n} variables", r.len(), jz.len()),
            ));
        }
        for row in jz.chunks_mut(n) {
            for (k, j) in row.iter_mut().enumerate() {
                *j *= self.bounds.width(k);
            }
        }
        let cost = 0.5 * r.iter().map(|a| a * a).sum::<f64>();
        if !cost.is_finite() || jz.iter().any(|j| !j.is_finite()) {
            return Err(Error::NonConvergence("the model returned non-finite residuals or sensitivities".into()));
        }
        Ok(Point { z: z.to_vec(), r, jz, cost })
    }

    /// One Levenberg–Marquardt run from `z0`; returns the best point.
    fn run(&mut self, z0: &[f64], options: &GaussNewtonOptions) -> Result<Point> {
        let n = self.bounds.dim();
        let mut x = self.evaluate(z0)?;
        let (mut mu, mut nu) = (1e-3, 2.0);
        let accept_cost = 0.5 * options.accept_mse * x.r.len() as f64;
        for _ in 1..options.max_iterations {
            if x.cost <= accept_cost {
                break;
            }
            let (g, h) = normal_equations(&x, n);
            let free: Vec<usize> = (0..n)
                .filter(|&k| {
                    self.bounds.width(k) > 0.0 && !(x.z[k] <= 0.0 && g[k] > 0.0) && !(x.z[k] >= 1.0 && g[k] < 0.0)
                })
                .collect();
            if free.is_empty() || free.iter().all(|&k| g[k] == 0.0) {
                break;
            }
            let Some(step) = damped_step(&g, &h, &free, mu, n) else { break };
            let mut z = x.z.clone();
            for (k, p) in step.iter().enumerate() {
                z[k] = (z[k] + p).clamp(0.0, 1.0);
            }
            let taken: Vec<f64> = z.iter().zip(&x.z).map(|(a, b)| a - b).collect();
            let predicted = -(dot(&g, &taken) + 0.5 * quadratic(&h, &taken, n));
            let trial = self.evaluate(&z)?;
            let actual = x.cost - trial.cost;
            let largest = taken.iter().fold(0.0f64, |m, t| m.max(t.abs()));
            if predicted > 0.0 && actual > 0.0 {
                let rho = actual / predicted;
                mu *= (1.0 - (2.0 * rho - 1.0).powi(3)).max(1.0 / 3.0);
                nu = 2.0;
                x = trial;
                if largest <= options.step_tolerance {
                    break;
                }
            } else {
                mu *= nu;
                nu *= 2.0;
                if mu > 1e12 || largest <= options.step_tolerance {
                    break;
                }
            }
        }
        Ok(x)
    }
}

/// `g = Jᵀr` and `H = JᵀJ` (row-major) of a point.
fn normal_equations(x: &Point, n: usize) -> (Vec<f64>, Vec<f64>) {
    let mut g = vec![0.0; n];
    let mut h = vec![0.0; n * n];
    for (row, &r) in x.jz.chunks(n).zip(&x.r) {
        for p in 0..n {
            g[p] += row[p] * r;
            for q in 0..n {
                h[p * n + q] += row[p] * row[q];
            }
        }
    }
    (g, h)
}

/// The damped Gauss–Newton step on the free variables (zero on the others).
fn damped_step(g: &[f64], h: &[f64], free: &[usize], mu: f64, n: usize) -> Option<Vec<f64>> {
    let m = free.len();
    let scale = free.iter().map(|&k| h[k * n + k]).fold(0.0f64, f64::max).max(1e-300);
    let mut a = vec![0.0; m * m];
    let mut b = vec![0.0; m];
    for (i, &p) in free.iter().enumerate() {
        b[i] = -g[p];
        for (j, &q) in free.iter().enumerate() {
            a[i * m + j] = h[p * n + q];
        }
        a[i * m + i] += mu * (h[p * n + p] + 1e-9 * scale);
    }
    if !crate::math::dense::solve_in_place(&mut a, &mut b, m) {
        return None;
    }
    let mut step = vec![0.0; n];
    for (i, &p) in free.iter().enumerate() {
        step[p] = b[i];
    }
    Some(step)
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn quadratic(h: &[f64], p: &[f64], n: usize) -> f64 {
    (0..n).map(|i| p[i] * (0..n).map(|j| h[i * n + j] * p[j]).sum::<f64>()).sum()
}

/// Minimises `½‖r(v)‖²` over `bounds`, from `starts` in order (each projected onto the box)
/// until a run reaches `options.accept_mse` or the starts or `options.max_starts` run out.
pub fn minimize<P: LeastSquares>(
    problem: &mut P,
    bounds: &Bounds,
    starts: &[Vec<f64>],
    options: &GaussNewtonOptions,
) -> Result<GaussNewtonOutcome> {
    options.validate()?;
    let n = bounds.dim();
    if starts.is_empty() {
        return Err(Error::invalid("Gauss-Newton starts", "none given"));
    }
    let mut search = Search { problem, bounds, evaluations: 0, v: vec![0.0; n] };
    let mut best: Option<Point> = None;
    let mut used = 0;
    for start in starts.iter().take(options.max_starts) {
        if start.len() != n || start.iter().any(|v| !v.is_finite()) {
            return Err(Error::invalid("Gauss-Newton start", format!("{start:?} is not {n} finite values")));
        }
        let mut z0 = vec![0.0; n];
        bounds.to_unit(start, &mut z0);
        let run = search.run(&z0, options)?;
        used += 1;
        // A second run ending at the best error so far has found the same minimum again.
        let repeated = best.as_ref().is_some_and(|b| (run.cost - b.cost).abs() <= SAME_MINIMUM * b.cost);
        if best.as_ref().is_none_or(|b| run.cost < b.cost) {
            best = Some(run);
        }
        let b = best.as_ref().expect("set above");
        if repeated || 2.0 * b.cost / b.r.len() as f64 <= options.accept_mse {
            break;
        }
    }
    let best = best.expect("at least one start ran");
    let mut v = vec![0.0; n];
    bounds.from_unit(&best.z, &mut v);
    Ok(GaussNewtonOutcome {
        v,
        mse: 2.0 * best.cost / best.r.len() as f64,
        evaluations: search.evaluations,
        starts: used,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Rosenbrock as least squares, r = (10 (y − x²), 1 − x).
    struct Rosenbrock;
    impl LeastSquares for Rosenbrock {
        fn evaluate(&mut self, v: &[f64], r: &mut Vec<f64>, j: &mut Vec<f64>) -> Result<()> {
            let (x, y) = (v[0], v[1]);
            *r = vec![10.0 * (y - x * x), 1.0 - x];
            *j = vec![-20.0 * x, 10.0, -1.0, 0.0];
            Ok(())
        }
    }

    #[test]
    fn finds_the_rosenbrock_minimum_inside_and_on_a_bound() {
        let options = GaussNewtonOptions { max_iterations: 200, ..GaussNewtonOptions::default() };
        let start = vec![vec![-1.2, 1.0]];
        let b = Bounds::from_ranges(&[-2.0, -2.0], &[2.0, 2.0]).unwrap();
        let out = minimize(&mut Rosenbrock, &b, &start, &options).unwrap();
        assert!((out.v[0] - 1.0).abs() < 1e-6 && (out.v[1] - 1.0).abs() < 1e-6, "{out:?}");
        // With x ≤ 0.5 the minimum lies on the bound: (0.5, 0.25), ‖r‖² = 0.25.
        let b = Bounds::from_ranges(&[-1.5, -1.5], &[0.5, 0.5]).unwrap();
        let out = minimize(&mut Rosenbrock, &b, &start, &options).unwrap();
        assert!(out.v[0] == 0.5 && (out.v[1] - 0.25).abs() < 1e-6, "{out:?}");
        assert!((out.mse - 0.125).abs() < 1e-9, "{out:?}");
        // A fixed variable stays where its bounds put it (from x = 0 the descent ends on the
        // bound x = 0.5; from x = −1.2 it would end in the local minimum near x = −0.53).
        let b = Bounds::from_ranges(&[-1.5, 0.3], &[0.5, 0.3]).unwrap();
        let out = minimize(&mut Rosenbrock, &b, &[vec![0.0, 0.3]], &options).unwrap();
        assert!(out.v[1] == 0.3 && out.v[0] == 0.5 && (out.mse - 0.25).abs() < 1e-9, "{out:?}");
    }

    #[test]
    fn restarts_until_a_start_reaches_the_accepted_error() {
        // r = (x² − 1)·(x − 2): a local minimum near x = −0.28 is not the zero at x = −1, 1, 2.
        struct Bumpy;
        impl LeastSquares for Bumpy {
            fn evaluate(&mut self, v: &[f64], r: &mut Vec<f64>, j: &mut Vec<f64>) -> Result<()> {
                let x = v[0];
                *r = vec![(x * x - 1.0) * (x - 2.0)];
                *j = vec![3.0 * x * x - 4.0 * x - 1.0];
                Ok(())
            }
        }
        let b = Bounds::from_ranges(&[-3.0], &[0.0]).unwrap();
        let starts = vec![vec![-0.2], vec![-2.5]];
        let out = minimize(&mut Bumpy, &b, &starts, &GaussNewtonOptions::default()).unwrap();
        assert_eq!(out.starts, 2, "{out:?}");
        assert!((out.v[0] + 1.0).abs() < 1e-6 && out.mse < 1e-12, "{out:?}");
        let one = GaussNewtonOptions { max_starts: 1, ..GaussNewtonOptions::default() };
        let stuck = minimize(&mut Bumpy, &b, &starts, &one).unwrap();
        assert!(stuck.mse > 0.1, "{stuck:?}");
        assert!(minimize(&mut Bumpy, &b, &[], &one).unwrap_err().to_string().contains("none given"));
    }
}
