//! Nonlinear least squares through the solver: Levenberg–Marquardt on chosen effect
//! parameters, with finite-difference Jacobians (warm-started solves make each column cheap),
//! parameters scaled by their plausible magnitudes and clipped to their prior ranges, and
//! standard errors from `Jᵀ J` at the optimum. The normal equations are `nalgebra` matrices,
//! solved by Cholesky.
//!
//! With noise correlated along x (a camera's edge detector smooths), ordinary least squares
//! weighs the noise's slow, shot-wide swings as heavily as real shape detail and its estimates
//! scatter more than they need to. [`FitOptions::noise_lag1`] makes the fit a generalised
//! least-squares one: the residual and the Jacobian are prewhitened within each shot by the
//! first-order filter `rᵢ − ρ rᵢ₋₁` (the first point of a shot scaled by `√(1 − ρ²)`), ρ the
//! noise's own lag-1 correlation from the repeats. The fit minimises the whitened sum of
//! squares; [`Fit::sse`] and the residuals it returns stay the plain ones, which every BIC and
//! report counts (on an effective sample size).

use super::dataset::Dataset;
use super::predict::Predictor;
use crate::effects::EffectStack;
use crate::error::Result;
use crate::math::dense;
use nalgebra::{DMatrix, DVector};

/// A free parameter: `(effect index in the stack, parameter index)`.
pub type Free = (usize, usize);

/// Settings of a fit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FitOptions {
    /// Iteration limit.
    pub max_iterations: usize,
    /// Finite-difference step, as a fraction of each parameter's plausible magnitude.
    pub step: f64,
    /// Stop when the sum of squares falls by less than this fraction.
    pub tolerance: f64,
    /// The noise's lag-1 correlation between neighbouring points of a shot (from the
    /// repeats): the fit prewhitens by it (see the module); 0 is ordinary least squares.
    pub noise_lag1: f64,
}

impl Default for FitOptions {
    fn default() -> Self {
        FitOptions { max_iterations: 12, step: 0.01, tolerance: 1e-5, noise_lag1: 0.0 }
    }
}

/// The first-order prewhitening of values at the kept points, shot by shot (see the module).
struct Whitening {
    /// The filter's coefficient ρ (0: none).
    rho: f64,
    /// Per kept point: true when the previous kept point is its neighbour in the same shot.
    follows: Vec<bool>,
}

impl Whitening {
    fn new(data: &Dataset, kept: &[usize], rho: f64) -> Whitening {
        let rho = if rho.is_finite() { rho.clamp(0.0, 0.95) } else { 0.0 };
        let follows = (0..kept.len())
            .map(|k| k > 0 && kept[k - 1] + 1 == kept[k] && data.shot_of[kept[k - 1]] == data.shot_of[kept[k]])
            .collect();
        Whitening { rho, follows }
    }

    /// `v` (one value per kept point) whitened in place.
    fn apply(&self, v: &mut [f64]) {
        if self.rho == 0.0 {
            return;
        }
        let head = (1.0 - self.rho * self.rho).sqrt();
        for k in (0..v.len()).rev() {
            v[k] = if self.follows[k] { v[k] - self.rho * v[k - 1] } else { head * v[k] };
        }
    }

    /// The whitened residual at the kept points.
    fn residual(&self, mut r: DVector<f64>) -> DVector<f64> {
        self.apply(r.as_mut_slice());
        r
    }

    /// The Jacobian whitened column by column, in place.
    fn jacobian(&self, jac: &mut DMatrix<f64>) {
        let rows = jac.nrows().max(1);
        // Column-major storage: each chunk is one column.
        for column in jac.as_mut_slice().chunks_mut(rows) {
            self.apply(column);
        }
    }
}

/// The outcome of a fit.
#[derive(Clone, Debug)]
pub struct Fit {
    /// The effects at the fitted values.
    pub stack: EffectStack,
    /// Sum of squared residuals (m²).
    pub sse: f64,
    /// Residuals `y − ŷ` (m).
    pub residual: Vec<f64>,
    /// Standard errors of the free parameters (their units), from `σ² (Jᵀ J)⁻¹`.
    pub std_errors: Vec<f64>,
    /// Model evaluations used.
    pub evaluations: usize,
}

/// Residuals and sum of squares of `stack` on `data` (over the points `mask` selects).
pub fn residuals(
    pred: &mut Predictor,
    data: &Dataset,
    stack: &EffectStack,
    mask: Option<&[bool]>,
) -> Result<(Vec<f64>, f64)> {
    let mut y = Vec::new();
    pred.predict(data, stack, &mut y)?;
    let r: Vec<f64> = data.y.iter().zip(&y).map(|(m, p)| m - p).collect();
    let sse = r.iter().enumerate().filter(|(i, _)| mask.is_none_or(|m| m[*i])).map(|(_, v)| v * v).sum();
    Ok((r, sse))
}

fn get(stack: &EffectStack, f: Free) -> f64 {
    stack.effects[f.0].params[f.1]
}

fn set(stack: &mut EffectStack, f: Free, value: f64) {
    let e = &mut stack.effects[f.0];
    let (lo, hi) = e.effect.info().params[f.1].prior;
    e.params[f.1] = value.clamp(lo, hi);
}

fn scale(stack: &EffectStack, f: Free) -> f64 {
    stack.effects[f.0].effect.info().params[f.1].plausible.abs().max(1e-12)
}

/// A parameter whose `Jᵀ J` diagonal is at most this fraction of the largest (its column of
/// `J` below 10⁻⁴ of the strongest) has no influence on the data that a finite difference can
/// tell from the solver's convergence noise: a massless point mass's position shows 10⁻²⁰ to
/// 3·10⁻¹¹ here, real parameters of the library's effects 2·10⁻³ and more. It is held where it
/// is: undamped (`λ·diag(JᵀJ)` is zero there) the Levenberg–Marquardt system would be singular,
/// and damped by a floor its step would be noise divided by the floor. Its standard error is
/// infinite.
pub const NO_INFLUENCE: f64 = 1e-8;

/// What one fit works on: the predictor, the data and which points and parameters count.
struct Problem<'a> {
    pred: &'a mut Predictor,
    data: &'a Dataset,
    free: &'a [Free],
    mask: Option<&'a [bool]>,
    /// The indices of the points `mask` keeps.
    kept: Vec<usize>,
}

impl Problem<'_> {
    fn residuals(&mut self, stack: &EffectStack) -> Result<(Vec<f64>, f64)> {
        residuals(self.pred, self.data, stack, self.mask)
    }

    /// `r` at the kept points.
    fn kept_residual(&self, r: &[f64]) -> DVector<f64> {
        DVector::from_iterator(self.kept.len(), self.kept.iter().map(|&i| r[i]))
    }

    /// The Jacobian of the kept residuals in scaled parameters (`∂r/∂(θ/scale)`) by forward
    /// differences (backward at the top of a prior range), into `jac`.
    fn jacobian(&mut self, stack: &EffectStack, r: &[f64], step: f64, jac: &mut DMatrix<f64>) -> Result<()> {
        for (j, &f) in self.free.iter().enumerate() {
            let h = step * scale(stack, f);
            let mut trial = stack.clone();
            let x0 = get(stack, f);
            let (lo, hi) = stack.effects[f.0].effect.info().params[f.1].prior;
            let step = if x0 + h <= hi { h } else { -h.min(x0 - lo).max(1e-12 * scale(stack, f)) };
            set(&mut trial, f, x0 + step);
            let (rt, _) = self.residuals(&trial)?;
            let actual = get(&trial, f) - x0;
            for (row, &i) in self.kept.iter().enumerate() {
                jac[(row, j)] = if actual != 0.0 { (rt[i] - r[i]) / actual * scale(stack, f) } else { 0.0 };
            }
        }
        Ok(())
    }
}

/// The parameters (indices into the free list) with an influence on the data (see
/// [`NO_INFLUENCE`]); empty when none has.
fn influential(jtj: &DMatrix<f64>) -> Vec<usize> {
    let largest = jtj.diagonal().iter().fold(0.0f64, |m, &d| m.max(d));
    if !(largest > 0.0 && largest.is_finite()) {
        return Vec::new();
    }
    (0..jtj.nrows()).filter(|&k| jtj[(k, k)] > NO_INFLUENCE * largest).collect()
}

/// Fits the `free` parameters of `start` to `data` (the points of `mask`, all if `None`).
pub fn fit(
    pred: &mut Predictor,
    data: &Dataset,
    start: &EffectStack,
    free: &[Free],
    mask: Option<&[bool]>,
    options: &FitOptions,
) -> Result<Fit> {
    let kept: Vec<usize> = (0..data.len()).filter(|&i| mask.is_none_or(|m| m[i])).collect();
    let whitening = Whitening::new(data, &kept, options.noise_lag1);
    let mut pb = Problem { pred, data, free, mask, kept };
    let mut stack = start.clone();
    let (mut r, mut sse) = pb.residuals(&stack)?;
    let mut white = whitening.residual(pb.kept_residual(&r));
    let mut wsse = white.norm_squared();
    let mut evaluations = 1;
    let mut lambda = 1e-3;
    let mut jac = DMatrix::zeros(pb.kept.len(), free.len());
    for _ in 0..options.max_iterations {
        if free.is_empty() {
            break;
        }
        pb.jacobian(&stack, &r, options.step, &mut jac)?;
        whitening.jacobian(&mut jac);
        evaluations += free.len();
        // The normal equations of the parameters with an influence; λ·diag(JᵀJ) is positive there.
        let jtj_all = jac.tr_mul(&jac);
        let active = influential(&jtj_all);
        if active.is_empty() {
            break;
        }
        let jtj = jtj_all.select_rows(&active).select_columns(&active);
        let gradient = jac.select_columns(&active).tr_mul(&white);
        let mut improved = false;
        for _ in 0..8 {
            let damped = &jtj + DMatrix::from_diagonal(&(jtj.diagonal() * lambda));
            let Some(delta) = dense::solve_spd(damped, &-&gradient) else {
                lambda *= 10.0;
                continue;
            };
            let mut trial = stack.clone();
            for (&k, d) in active.iter().zip(delta.iter()) {
                let f = free[k];
                set(&mut trial, f, get(&stack, f) + d * scale(&stack, f));
            }
            let (rt, st) = pb.residuals(&trial)?;
            let wt = whitening.residual(pb.kept_residual(&rt));
            let wst = wt.norm_squared();
            evaluations += 1;
            if wst < wsse {
                let gain = (wsse - wst) / wsse.max(1e-300);
                (stack, r, sse, white, wsse) = (trial, rt, st, wt, wst);
                lambda = (lambda / 3.0).max(1e-9);
                improved = gain > options.tolerance;
                break;
            }
            lambda *= 4.0;
        }
        if !improved {
            break;
        }
    }
    let std_errors = standard_errors(&jac, free, &stack, wsse);
    Ok(Fit { stack, sse, residual: r, std_errors, evaluations })
}

/// Standard errors `sqrt(diag(σ̂² (JᵀJ)⁻¹))` in the parameters' own units, `J` over the kept
/// points (whitened, with `sse` the whitened sum of squares, when the fit prewhitens). A parameter without influence ([`NO_INFLUENCE`]) is unidentified: infinite, and left
/// out of the others' covariance; if the rest is still singular, all are infinite.
fn standard_errors(jac: &DMatrix<f64>, free: &[Free], stack: &EffectStack, sse: f64) -> Vec<f64> {
    let (n, p) = jac.shape();
    let mut out = vec![f64::INFINITY; p];
    if p == 0 {
        return out;
    }
    let jtj = jac.tr_mul(jac);
    let identified = influential(&jtj);
    let Some(inverse) = jtj.select_rows(&identified).select_columns(&identified).cholesky().map(|c| c.inverse()) else {
        return out;
    };
    let s2 = sse / n.saturating_sub(p).max(1) as f64;
    for (row, &k) in identified.iter().enumerate() {
        out[k] = (s2 * inverse[(row, row)]).max(0.0).sqrt() * scale(stack, free[k]);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::diagnose::synth::{synthesize, SynthOptions};
    use crate::effects::AppliedEffect;
    use crate::robot::Robot;

    fn stack(specs: &[&str]) -> EffectStack {
        EffectStack::new(specs.iter().map(|s| AppliedEffect::parse(s).unwrap()).collect())
    }

    /// A massless point mass's position moves nothing (a zero column of `J` up to solver
    /// convergence noise, a zero row and column of `JᵀJ`): with `λ·diag(JᵀJ)` alone the LM system was
    /// singular and no step was taken, so the precurvature beside it was never fitted. Now it
    /// is fitted, the dead parameter is held where it was and its standard error is infinite.
    #[test]
    fn a_parameter_without_influence_does_not_stop_the_fit() {
        let robot = Robot::default_robot();
        let truth = stack(&["precurvature:kappa0_per_m=0.3"]);
        let options = SynthOptions { shots: 8, points: 40, ..SynthOptions::default() };
        let (train, _) = synthesize(&robot, &truth, &options).unwrap();
        let data = Dataset::new(&train, robot.actuator_count()).unwrap();
        let mut pred = Predictor::new(&robot).unwrap();
        let start = stack(&["precurvature:kappa0_per_m=0", "point_mass:mass_kg=0,s_m=0.2"]);
        let free = [(0, 0), (1, 1)];
        let f = fit(&mut pred, &data, &start, &free, None, &FitOptions::default()).unwrap();
        let kappa = f.stack.effects[0].params[0];
        assert!((kappa - 0.3).abs() < 0.01, "kappa0 fitted {kappa}");
        assert_eq!(f.stack.effects[1].params[1], 0.2, "the dead parameter moved");
        assert!(f.std_errors[1].is_infinite(), "{:?}", f.std_errors);
        assert!(f.std_errors[0] > 0.0 && f.std_errors[0] < 0.01, "{:?}", f.std_errors);
    }

    #[test]
    fn parameters_without_influence_are_told_apart() {
        let jtj = DMatrix::from_row_slice(3, 3, &[4.0, 0.0, 1.0, 0.0, 1e-10, 0.0, 1.0, 0.0, 1e-6]);
        assert_eq!(influential(&jtj), vec![0, 2]);
        assert!(influential(&DMatrix::zeros(2, 2)).is_empty());
        assert!(influential(&DMatrix::from_element(1, 1, f64::NAN)).is_empty());
    }
}
