//! Nonlinear least squares through the solver: Levenberg–Marquardt on chosen effect
//! parameters, with finite-difference Jacobians (warm-started solves make each column cheap),
//! parameters scaled by their plausible magnitudes and clipped to their prior ranges, and
//! standard errors from `Jᵀ J` at the optimum.

use super::dataset::Dataset;
use super::predict::Predictor;
use crate::effects::EffectStack;
use crate::error::Result;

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
}

impl Default for FitOptions {
    fn default() -> Self {
        FitOptions { max_iterations: 12, step: 0.01, tolerance: 1e-5 }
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

/// Fits the `free` parameters of `start` to `data` (the points of `mask`, all if `None`).
pub fn fit(
    pred: &mut Predictor,
    data: &Dataset,
    start: &EffectStack,
    free: &[Free],
    mask: Option<&[bool]>,
    options: &FitOptions,
) -> Result<Fit> {
    let mut stack = start.clone();
    let (mut r, mut sse) = residuals(pred, data, &stack, mask)?;
    let mut evaluations = 1;
    let p = free.len();
    let keep = |i: usize| mask.is_none_or(|m| m[i]);
    let mut lambda = 1e-3;
    let mut jac = vec![vec![0.0; r.len()]; p];
    for _ in 0..options.max_iterations {
        if p == 0 {
            break;
        }
        // Jacobian of the residual in scaled parameters (∂r/∂(θ/scale)).
        for (j, &f) in free.iter().enumerate() {
            let h = options.step * scale(&stack, f);
            let mut trial = stack.clone();
            let x0 = get(&stack, f);
            let (lo, hi) = stack.effects[f.0].effect.info().params[f.1].prior;
            let step = if x0 + h <= hi { h } else { -h.min(x0 - lo).max(1e-12 * scale(&stack, f)) };
            set(&mut trial, f, x0 + step);
            let (rt, _) = residuals(pred, data, &trial, mask)?;
            evaluations += 1;
            let actual = get(&trial, f) - x0;
            for (jv, (a, b)) in jac[j].iter_mut().zip(rt.iter().zip(&r)) {
                *jv = if actual != 0.0 { (a - b) / actual * scale(&stack, f) } else { 0.0 };
            }
        }
        let (jtj, jtr) = normal_equations(&jac, &r, &keep);
        let mut improved = false;
        for _ in 0..8 {
            let mut a = jtj.clone();
            for k in 0..p {
                a[k * p + k] += lambda * jtj[k * p + k].max(1e-30);
            }
            let mut delta: Vec<f64> = jtr.iter().map(|v| -v).collect();
            if !crate::math::dense::solve_in_place(&mut a, &mut delta, p) {
                lambda *= 10.0;
                continue;
            }
            let mut trial = stack.clone();
            for (k, &f) in free.iter().enumerate() {
                let x = get(&stack, f) + delta[k] * scale(&stack, f);
                set(&mut trial, f, x);
            }
            let (rt, st) = residuals(pred, data, &trial, mask)?;
            evaluations += 1;
            if st < sse {
                let gain = (sse - st) / sse.max(1e-300);
                stack = trial;
                r = rt;
                sse = st;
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
    let std_errors = standard_errors(&jac, &r, &keep, free, &stack, sse);
    Ok(Fit { stack, sse, residual: r, std_errors, evaluations })
}

/// `Jᵀ J` (row-major) and `Jᵀ r` over the kept points.
fn normal_equations(jac: &[Vec<f64>], r: &[f64], keep: &dyn Fn(usize) -> bool) -> (Vec<f64>, Vec<f64>) {
    let p = jac.len();
    let mut jtj = vec![0.0; p * p];
    let mut jtr = vec![0.0; p];
    for i in (0..r.len()).filter(|&i| keep(i)) {
        for a in 0..p {
            jtr[a] += jac[a][i] * r[i];
            for b in a..p {
                jtj[a * p + b] += jac[a][i] * jac[b][i];
            }
        }
    }
    for a in 0..p {
        for b in 0..a {
            jtj[a * p + b] = jtj[b * p + a];
        }
    }
    (jtj, jtr)
}

/// Standard errors `sqrt(diag(σ̂² (JᵀJ)⁻¹))` in the parameters' own units.
fn standard_errors(
    jac: &[Vec<f64>],
    r: &[f64],
    keep: &dyn Fn(usize) -> bool,
    free: &[Free],
    stack: &EffectStack,
    sse: f64,
) -> Vec<f64> {
    let p = free.len();
    if p == 0 {
        return Vec::new();
    }
    let n = (0..r.len()).filter(|&i| keep(i)).count();
    let s2 = sse / (n.saturating_sub(p)).max(1) as f64;
    let (jtj, _) = normal_equations(jac, r, keep);
    (0..p)
        .map(|k| {
            let mut a = jtj.clone();
            let mut e = vec![0.0; p];
            e[k] = 1.0;
            if crate::math::dense::solve_in_place(&mut a, &mut e, p) {
                (s2 * e[k]).max(0.0).sqrt() * scale(stack, free[k])
            } else {
                f64::INFINITY
            }
        })
        .collect()
}
