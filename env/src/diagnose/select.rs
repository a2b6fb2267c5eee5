//! Which effect is missing: stepwise selection over the library.
//!
//! Each round, every candidate effect gets a *signature* — the secant change of the
//! prediction when one of its magnitudes goes from 0 to a plausible value (location
//! parameters tried on a grid) — and is screened by a linear least-squares fit of the current
//! residual on its signature columns. The best few are refit nonlinearly, jointly with the
//! effects already accepted, through the solver. The winner is accepted when it lowers BIC by
//! more than 10 on the effective number of independent points (correlated noise counts less)
//! and lowers the error on the held-out file. A backward pass drops an accepted effect whose
//! removal lowers BIC. Selection stops after `max_effects` or when nothing qualifies.

use super::dataset::Dataset;
use super::fit::{fit, residuals, Fit, FitOptions, Free};
use super::predict::Predictor;
use crate::effects::{AppliedEffect, Effect, EffectStack};
use crate::error::Result;
use std::sync::Arc;

/// Settings of the selection.
#[derive(Clone, Debug)]
pub struct SelectOptions {
    /// Candidates refit nonlinearly per round.
    pub refit: usize,
    /// Most effects accepted.
    pub max_effects: usize,
    /// ΔBIC an effect must beat (negative: "very strong" evidence at −10).
    pub bic_threshold: f64,
    /// The nonlinear fit.
    pub fit: FitOptions,
}

impl Default for SelectOptions {
    fn default() -> Self {
        SelectOptions { refit: 5, max_effects: 4, bic_threshold: -10.0, fit: FitOptions::default() }
    }
}

/// The train data, the held-out data (with the train history prepended), and their
/// predictors.
pub struct Problem<'a> {
    /// Train points.
    pub train: &'a Dataset,
    /// Held-out points with their sessions' earlier shots, if any.
    pub test: Option<(&'a Dataset, &'a [bool])>,
    /// Train predictor.
    pub train_pred: &'a mut Predictor,
    /// Held-out predictor.
    pub test_pred: &'a mut Predictor,
    /// Effective number of independent train points.
    pub n_eff: f64,
}

/// One refit candidate of a round.
#[derive(Clone, Debug)]
pub struct Candidate {
    /// The effect.
    pub name: String,
    /// The stack with it added and everything refit.
    pub fit: Fit,
    /// ΔBIC of the linear screening.
    pub delta_bic_linear: f64,
    /// ΔBIC of the nonlinear refit.
    pub delta_bic: f64,
    /// Train sum of squares before and after.
    pub sse: (f64, f64),
    /// Held-out sum of squares before and after (if held-out data).
    pub test_sse: Option<(f64, f64)>,
    /// Its fitted signature (change of prediction it makes), for confusability.
    pub signature: Vec<f64>,
    /// Free parameters of its effect in the refit stack.
    pub free: Vec<Free>,
}

/// What the selection found.
#[derive(Clone, Debug)]
pub struct Selection {
    /// The accepted effects at their fitted values.
    pub stack: EffectStack,
    /// The candidates of every round, best first within a round.
    pub rounds: Vec<Vec<Candidate>>,
    /// Effects dropped by the backward pass.
    pub dropped: Vec<String>,
    /// Candidates the model could not evaluate (name, why): left out of the ranking.
    pub skipped: Vec<(String, String)>,
    /// Model evaluations used.
    pub evaluations: usize,
}

/// BIC of a Gaussian fit with `k` parameters (up to a constant).
pub fn bic(sse: f64, n: usize, n_eff: f64, k: usize) -> f64 {
    n_eff * (sse / n as f64).max(1e-300).ln() + k as f64 * n_eff.max(1.0).ln()
}

fn param_count(stack: &EffectStack) -> usize {
    stack.effects.iter().map(|e| e.params.len()).sum()
}

/// Every parameter of every effect in `stack`.
pub fn all_free(stack: &EffectStack) -> Vec<Free> {
    stack.effects.iter().enumerate().flat_map(|(i, e)| (0..e.params.len()).map(move |j| (i, j))).collect()
}

/// Linear screening of `effect` added to `stack`: the best grid variant's starting
/// parameters and the sum of squares of the residual after the linear fit.
fn screen(
    pb: &mut Problem,
    stack: &EffectStack,
    base_y: &[f64],
    residual: &[f64],
    effect: &Arc<dyn Effect>,
    evals: &mut usize,
) -> Result<(Vec<f64>, f64)> {
    let info = effect.info();
    let magnitudes: Vec<usize> = (0..info.params.len()).filter(|&j| info.params[j].is_magnitude()).collect();
    let located: Vec<usize> = (0..info.params.len()).filter(|&j| !info.params[j].is_magnitude()).collect();
    // Grid variants: the product of the location grids (usually one location parameter).
    let mut variants: Vec<Vec<f64>> =
        vec![info.params.iter().map(|p| if p.is_magnitude() { 0.0 } else { p.plausible }).collect()];
    for &j in &located {
        variants = variants
            .into_iter()
            .flat_map(|v| {
                info.params[j].grid.iter().map(move |&g| {
                    let mut w = v.clone();
                    w[j] = g;
                    w
                })
            })
            .collect();
    }
    let n = base_y.len();
    let mut best: Option<(Vec<f64>, f64)> = None;
    for variant in variants {
        let mut columns = Vec::with_capacity(magnitudes.len());
        for &j in &magnitudes {
            let mut params = variant.clone();
            let step = info.params[j].plausible;
            params[j] = step;
            let mut trial = stack.clone();
            trial.effects.push(AppliedEffect::new(effect.clone(), params)?);
            let mut y = Vec::with_capacity(n);
            pb.train_pred.predict(pb.train, &trial, &mut y)?;
            *evals += 1;
            columns.push(y.iter().zip(base_y).map(|(a, b)| (a - b) / step).collect::<Vec<f64>>());
        }
        let (beta, sse) = least_squares(&columns, residual);
        let mut params = variant.clone();
        for (&j, b) in magnitudes.iter().zip(&beta) {
            let (lo, hi) = info.params[j].prior;
            params[j] = b.clamp(lo, hi);
        }
        if best.as_ref().is_none_or(|(_, s)| sse < *s) {
            best = Some((params, sse));
        }
    }
    Ok(best.unwrap_or_else(|| (vec![0.0; info.params.len()], residual.iter().map(|r| r * r).sum())))
}

/// Least squares of `r` on the columns: coefficients and the remaining sum of squares.
pub fn least_squares(columns: &[Vec<f64>], r: &[f64]) -> (Vec<f64>, f64) {
    let p = columns.len();
    let mut a = vec![0.0; p * p];
    let mut b = vec![0.0; p];
    for i in 0..p {
        b[i] = columns[i].iter().zip(r).map(|(c, v)| c * v).sum();
        for j in 0..p {
            a[i * p + j] = columns[i].iter().zip(&columns[j]).map(|(x, y)| x * y).sum();
        }
        a[i * p + i] *= 1.0 + 1e-9;
    }
    if p == 0 || !crate::math::dense::solve_in_place(&mut a, &mut b, p) {
        return (vec![0.0; p], r.iter().map(|v| v * v).sum());
    }
    let sse = r
        .iter()
        .enumerate()
        .map(|(i, v)| {
            let fit: f64 = (0..p).map(|k| b[k] * columns[k][i]).sum();
            (v - fit) * (v - fit)
        })
        .sum();
    (b, sse)
}

fn test_sse(pb: &mut Problem, stack: &EffectStack) -> Result<Option<f64>> {
    match pb.test {
        None => Ok(None),
        Some((data, mask)) => Ok(Some(residuals(pb.test_pred, data, stack, Some(mask))?.1)),
    }
}

/// Runs the selection from `start` (effects the user forced in, refit) over `library`.
pub fn select(
    pb: &mut Problem,
    start: &EffectStack,
    library: &[Arc<dyn Effect>],
    options: &SelectOptions,
    mut progress: impl FnMut(&str),
) -> Result<Selection> {
    let n = pb.train.len();
    let mut evaluations = 0;
    let mut stack = if start.is_empty() {
        start.clone()
    } else {
        let f = fit(pb.train_pred, pb.train, start, &all_free(start), None, &options.fit)?;
        evaluations += f.evaluations;
        f.stack
    };
    let forced: Vec<String> = start.effects.iter().map(|e| e.name().to_string()).collect();
    let mut rounds = Vec::new();
    let mut dropped = Vec::new();
    let mut skipped = Vec::new();
    while stack.effects.len() < options.max_effects + forced.len() {
        let mut base_y = Vec::new();
        pb.train_pred.predict(pb.train, &stack, &mut base_y)?;
        evaluations += 1;
        let residual: Vec<f64> = pb.train.y.iter().zip(&base_y).map(|(m, p)| m - p).collect();
        let sse0: f64 = residual.iter().map(|r| r * r).sum();
        let test0 = test_sse(pb, &stack)?;
        let bic0 = bic(sse0, n, pb.n_eff, param_count(&stack));
        let mut screened = Vec::new();
        for effect in library.iter().filter(|e| stack.effects.iter().all(|s| s.name() != e.info().name)) {
            progress(&format!("screening {}", effect.info().name));
            let (params, sse_lin) = match screen(pb, &stack, &base_y, &residual, effect, &mut evaluations) {
                Ok(v) => v,
                Err(e) => {
                    skipped.push((effect.info().name.clone(), e.to_string()));
                    continue;
                }
            };
            let k = effect.info().params.len();
            let dbic = bic(sse_lin, n, pb.n_eff, param_count(&stack) + k) - bic0;
            screened.push((effect.clone(), params, dbic));
        }
        screened.sort_by(|a, b| a.2.total_cmp(&b.2));
        let mut round: Vec<Candidate> = Vec::new();
        for (effect, params, dbic_lin) in screened.into_iter().take(options.refit) {
            progress(&format!("refitting {}", effect.info().name));
            let mut trial = stack.clone();
            trial.effects.push(AppliedEffect::new(effect.clone(), params)?);
            let fitted = fit(pb.train_pred, pb.train, &trial, &all_free(&trial), None, &options.fit)
                .and_then(|f| test_sse(pb, &f.stack).map(|t| (f, t)));
            let (f, t1) = match fitted {
                Ok(v) => v,
                Err(e) => {
                    skipped.push((effect.info().name.clone(), e.to_string()));
                    continue;
                }
            };
            evaluations += f.evaluations;
            let dbic = bic(f.sse, n, pb.n_eff, param_count(&f.stack)) - bic0;
            let signature: Vec<f64> = residual.iter().zip(&f.residual).map(|(a, b)| a - b).collect();
            let e = f.stack.effects.len() - 1;
            let free = (0..effect.info().params.len()).map(|j| (e, j)).collect();
            round.push(Candidate {
                name: effect.info().name.clone(),
                sse: (sse0, f.sse),
                test_sse: test0.zip(t1),
                fit: f,
                delta_bic_linear: dbic_lin,
                delta_bic: dbic,
                signature,
                free,
            });
        }
        round.sort_by(|a, b| a.delta_bic.total_cmp(&b.delta_bic));
        let accept = round
            .first()
            .filter(|c| c.delta_bic < options.bic_threshold && c.test_sse.is_none_or(|(before, after)| after < before));
        let accepted = accept.map(|c| c.fit.stack.clone());
        rounds.push(round);
        match accepted {
            Some(s) => stack = s,
            None => break,
        }
        // Backward pass: drop an earlier effect whose removal lowers BIC.
        if stack.effects.len() >= 2 {
            let sse_now = residuals(pb.train_pred, pb.train, &stack, None)?.1;
            let bic_now = bic(sse_now, n, pb.n_eff, param_count(&stack));
            for i in (0..stack.effects.len() - 1).rev() {
                if forced.iter().any(|f| f == stack.effects[i].name()) {
                    continue;
                }
                let mut without = stack.clone();
                let gone = without.effects.remove(i);
                let f = fit(pb.train_pred, pb.train, &without, &all_free(&without), None, &options.fit)?;
                evaluations += f.evaluations;
                if bic(f.sse, n, pb.n_eff, param_count(&f.stack)) < bic_now {
                    dropped.push(gone.name().to_string());
                    stack = f.stack;
                    break;
                }
            }
        }
    }
    let mut seen = std::collections::HashSet::new();
    skipped.retain(|(name, _)| seen.insert(name.clone()));
    Ok(Selection { stack, rounds, dropped, skipped, evaluations })
}
