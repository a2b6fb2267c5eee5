//! The diagnosis as data: the JSON of `../shared/data/FORMAT.md` (noise floor, base and
//! after errors, ranking, selection, unexplained structure) with more detail: localisation,
//! symptoms, the `α(x)ᵀV` baseline, parameter uncertainties, confusable effects and the
//! experiment that would separate them.

use super::dataset::Dataset;
use super::fit::residuals;
use super::lms::Lms;
use super::noise::NoiseFloor;
use super::predict::Predictor;
use super::select::{Candidate, Selection};
use super::symptoms::{Localisation, Symptom};
use crate::effects::{AppliedEffect, EffectStack};
use crate::error::Result;
use crate::robot::Robot;
use serde::Serialize;
use std::collections::BTreeMap;

/// Train and held-out errors.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Errors {
    /// Train MSE (mm²).
    pub train_mse_mm2: f64,
    /// Held-out MSE (mm²), if a held-out file was given.
    pub test_mse_mm2: Option<f64>,
}

/// One ranked effect.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RankedEffect {
    /// Canonical name.
    pub effect: String,
    /// Fitted parameters (SI, names carry units).
    pub params: BTreeMap<String, f64>,
    /// Their standard errors.
    pub std_errors: BTreeMap<String, f64>,
    /// Parameters that ended on their prior bound (implausible or absorbing something else).
    pub at_prior_bound: Vec<String>,
    /// ΔBIC of the nonlinear refit (negative is better; below −10 is very strong).
    pub delta_bic: f64,
    /// ΔBIC of the linear screening.
    pub delta_bic_linear: f64,
    /// Share of the reducible train error (above the noise floor) it removes.
    pub explained_fraction: f64,
    /// Train and held-out MSE with it added (mm²).
    pub after: Errors,
    /// Effects whose fitted signatures look like this one's here (cosine > 0.9), or that
    /// the library declares confusable.
    pub confusable_with: Vec<String>,
    /// The experiment that would separate them.
    pub separating_experiment: String,
}

/// The paper's `α(x)ᵀV` calibration as a baseline.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LmsBaseline {
    /// Base model + α(x)ᵀV.
    pub base_plus_lms: Errors,
    /// Selected physics + α(x)ᵀV.
    pub after_plus_lms: Errors,
    /// Share of the base train residual α(x)ᵀV absorbs (high means gain-like errors).
    pub base_explained_share: f64,
}

/// The diagnosis.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Diagnosis {
    /// Noise variance (mm²).
    pub noise_floor_mm2: f64,
    /// How the noise floor was found (`repeats`, `stated`, or `roughness`: an upper bound).
    pub noise_source: super::noise::NoiseSource,
    /// Spatial correlation length of the noise (mm).
    pub noise_correlation_mm: f64,
    /// Train points and their effective number for BIC.
    pub points: (usize, f64),
    /// The base model's errors.
    pub base: Errors,
    /// Where the base model fails.
    pub localisation: Localisation,
    /// Symptoms of the base residual.
    pub symptoms: Vec<Symptom>,
    /// First-round candidates, best first.
    pub ranking: Vec<RankedEffect>,
    /// Later rounds' candidates (after each accepted effect).
    pub later_rounds: Vec<Vec<RankedEffect>>,
    /// Accepted effects.
    pub selected: Vec<String>,
    /// Effects forced in by the user.
    pub forced: Vec<String>,
    /// Accepted effects that explain too little of what remains to be trusted as the cause.
    pub tentative: Vec<String>,
    /// Dropped by the backward pass.
    pub dropped: Vec<String>,
    /// Candidates left out because the model could not evaluate them (name, why).
    pub skipped: Vec<(String, String)>,
    /// The selected effects with their fitted parameters.
    pub fitted: Vec<RankedEffect>,
    /// Errors with the selected effects refit.
    pub after: Errors,
    /// The `α(x)ᵀV` baseline.
    pub lms: LmsBaseline,
    /// True when what remains is above the noise floor or structured.
    pub unexplained_structure: bool,
    /// Held-out (or train) MSE after, over the noise floor.
    pub chi2_after: f64,
    /// Model evaluations and wall time.
    pub evaluations: usize,
    /// Seconds the diagnosis took.
    pub seconds: f64,
}

/// What [`assemble`] needs.
pub struct Inputs<'a> {
    /// The robot.
    pub robot: &'a Robot,
    /// Train data.
    pub train: &'a Dataset,
    /// Held-out data and mask.
    pub test: Option<(&'a Dataset, &'a [bool])>,
    /// Predictors.
    pub train_pred: &'a mut Predictor,
    /// Held-out predictor.
    pub test_pred: &'a mut Predictor,
    /// Noise floor.
    pub floor: NoiseFloor,
    /// Effective sample size.
    pub n_eff: f64,
    /// Base residual.
    pub base_residual: &'a [f64],
    /// Localisation.
    pub localisation: Localisation,
    /// Symptoms.
    pub symptoms: Vec<Symptom>,
    /// The selection.
    pub selection: Selection,
    /// Forced effects.
    pub forced: &'a [AppliedEffect],
    /// Seconds so far.
    pub seconds: f64,
}

/// Above this held-out χ² (MSE over the noise floor) after the selection, no label is
/// reported as confident.
pub const CONFIDENT_CHI2: f64 = 1.5;

fn mse_mm2(sse: f64, n: usize) -> f64 {
    1e6 * sse / n.max(1) as f64
}

fn errors(inp: &mut Inputs, stack: &EffectStack) -> Result<Errors> {
    let (_, sse) = residuals(inp.train_pred, inp.train, stack, None)?;
    let test = match inp.test {
        Some((d, m)) => {
            let (_, s) = residuals(inp.test_pred, d, stack, Some(m))?;
            Some(mse_mm2(s, m.iter().filter(|b| **b).count()))
        }
        None => None,
    };
    Ok(Errors { train_mse_mm2: mse_mm2(sse, inp.train.len()), test_mse_mm2: test })
}

fn cosine(a: &[f64], b: &[f64]) -> f64 {
    let ab: f64 = a.iter().zip(b).map(|(x, y)| x * y).sum();
    let (aa, bb): (f64, f64) = (a.iter().map(|x| x * x).sum(), b.iter().map(|x| x * x).sum());
    if aa > 0.0 && bb > 0.0 {
        ab / (aa * bb).sqrt()
    } else {
        0.0
    }
}

fn ranked(c: &Candidate, round: &[Candidate], floor: f64, n: usize, test_n: usize) -> RankedEffect {
    let e = &c.fit.stack.effects[c.free[0].0];
    let info = e.effect.info();
    let mut params = BTreeMap::new();
    let mut std_errors = BTreeMap::new();
    let mut at_bound = Vec::new();
    let offset = c.fit.std_errors.len() - c.free.len();
    for (k, p) in info.params.iter().enumerate() {
        let v = e.params[k];
        params.insert(p.name.clone(), v);
        std_errors.insert(p.name.clone(), c.fit.std_errors.get(offset + k).copied().unwrap_or(f64::NAN));
        if v <= p.prior.0 || v >= p.prior.1 {
            at_bound.push(p.name.clone());
        }
    }
    // Nothing reducible (the error is already at the noise floor): nothing to explain.
    let reducible = c.sse.0 - n as f64 * floor;
    let mut confusable: Vec<String> = round
        .iter()
        .filter(|o| o.name != c.name && cosine(&o.signature, &c.signature) > 0.9)
        .map(|o| o.name.clone())
        .collect();
    for d in &info.confusable_with {
        if !confusable.contains(d) {
            confusable.push(d.clone());
        }
    }
    RankedEffect {
        effect: c.name.clone(),
        params,
        std_errors,
        at_prior_bound: at_bound,
        delta_bic: c.delta_bic,
        delta_bic_linear: c.delta_bic_linear,
        explained_fraction: if reducible > 0.0 { ((c.sse.0 - c.sse.1) / reducible).clamp(0.0, 1.0) } else { 0.0 },
        after: Errors {
            train_mse_mm2: mse_mm2(c.sse.1, n),
            test_mse_mm2: c.test_sse.map(|(_, after)| mse_mm2(after, test_n)),
        },
        confusable_with: confusable,
        separating_experiment: info.separating_experiment.clone(),
    }
}

/// Assembles the diagnosis.
pub fn assemble(mut inp: Inputs) -> Result<Diagnosis> {
    let n = inp.train.len();
    let test_n = inp.test.map_or(0, |(_, m)| m.iter().filter(|b| **b).count());
    let floor = inp.floor.variance;
    let base = errors(&mut inp, &EffectStack::default())?;
    let stack = inp.selection.stack.clone();
    let after = errors(&mut inp, &stack)?;
    let rounds: Vec<Vec<RankedEffect>> =
        inp.selection.rounds.iter().map(|r| r.iter().map(|c| ranked(c, r, floor, n, test_n)).collect()).collect();
    // The fitted selected effects: the accepted candidate of each round (last fit values).
    let forced: Vec<String> = inp.forced.iter().map(|e| e.name().to_string()).collect();
    let selected: Vec<String> =
        stack.effects.iter().map(|e| e.name().to_string()).filter(|n| !forced.contains(n)).collect();
    // Each round that accepted an effect accepted its best candidate (the first).
    let fitted: Vec<RankedEffect> =
        rounds.iter().filter_map(|r| r.first()).filter(|r| selected.contains(&r.effect)).cloned().collect();
    // The α(x)ᵀV baseline on the base and on the final residual.
    let length = inp.robot.length();
    let lms_errors = |inp: &mut Inputs, stack: &EffectStack| -> Result<(Errors, f64)> {
        let (r, sse) = residuals(inp.train_pred, inp.train, stack, None)?;
        let lms = Lms::fit(inp.train, &r, length, None);
        let c = lms.correction(inp.train);
        let sse_lms: f64 = r.iter().zip(&c).map(|(a, b)| (a - b) * (a - b)).sum();
        let test = match inp.test {
            Some((d, m)) => {
                let (rt, _) = residuals(inp.test_pred, d, stack, Some(m))?;
                let ct = lms.correction(d);
                let s: f64 = (0..d.len()).filter(|&i| m[i]).map(|i| (rt[i] - ct[i]) * (rt[i] - ct[i])).sum();
                Some(mse_mm2(s, test_n))
            }
            None => None,
        };
        Ok((Errors { train_mse_mm2: mse_mm2(sse_lms, n), test_mse_mm2: test }, 1.0 - sse_lms / sse.max(1e-300)))
    };
    let (base_plus_lms, share) = lms_errors(&mut inp, &EffectStack::default())?;
    let (after_plus_lms, _) = lms_errors(&mut inp, &stack)?;
    // What remains: above the floor, or structured along x.
    let (r_after, _) = residuals(inp.train_pred, inp.train, &stack, None)?;
    let (mut num, mut den) = (0.0, 0.0);
    for p in &inp.train.points {
        let v = &r_after[p.clone()];
        num += v.windows(2).map(|w| w[0] * w[1]).sum::<f64>();
        den += v.iter().map(|x| x * x).sum::<f64>();
    }
    let lag1 = if den > 0.0 { num / den } else { 0.0 };
    let chi2 = after.test_mse_mm2.unwrap_or(after.train_mse_mm2) / (1e6 * floor).max(1e-12);
    let unexplained = chi2 > 1.2 || lag1 > 0.3;
    let _ = inp.base_residual;
    // Labels are only as good as the model they complete: when the held-out error stays well
    // above the noise floor (χ² > 1.5), something the library lacks is there and every label
    // is tentative; with milder leftovers, only effects that explained little are.
    let tentative: Vec<String> = if chi2 > CONFIDENT_CHI2 {
        selected.clone()
    } else if unexplained {
        fitted.iter().filter(|f| f.explained_fraction < 0.5).map(|f| f.effect.clone()).collect()
    } else {
        Vec::new()
    };
    let selected: Vec<String> = selected.into_iter().filter(|s| !tentative.contains(s)).collect();
    let mut rounds = rounds.into_iter();
    let ranking = rounds.next().unwrap_or_default();
    Ok(Diagnosis {
        noise_floor_mm2: 1e6 * floor,
        noise_source: inp.floor.source,
        noise_correlation_mm: 1e3 * inp.floor.correlation_length,
        points: (n, inp.n_eff),
        base,
        localisation: inp.localisation,
        symptoms: inp.symptoms,
        ranking,
        later_rounds: rounds.collect(),
        selected,
        forced,
        tentative,
        dropped: inp.selection.dropped.clone(),
        skipped: inp.selection.skipped.clone(),
        fitted,
        after,
        lms: LmsBaseline { base_plus_lms, after_plus_lms, base_explained_share: share },
        unexplained_structure: unexplained,
        chi2_after: chi2,
        evaluations: inp.selection.evaluations,
        seconds: inp.seconds,
    })
}
