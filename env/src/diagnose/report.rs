//! The diagnosis as data: the JSON of `../shared/data/FORMAT.md` (noise floor, base and
//! after errors, ranking, selection, unexplained structure) with more detail: localisation,
//! symptoms, the `α(x)ᵀV` baseline, parameter uncertainties, confusable effects and the
//! experiment that would separate them.

use super::dataset::Dataset;
use super::fit::residuals;
use super::lms::Lms;
use super::noise::NoiseFloor;
use super::predict::Predictor;
use super::robust::{shot_label, without_shots};
use super::select::{Candidate, Selection};
use super::symptoms::{Localisation, Symptom};
use super::verdict::{judge, Residual, Verdict};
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

/// One ranked or fitted effect.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RankedEffect {
    /// Canonical name.
    pub effect: String,
    /// True for an effect the user forced in (`--add`, `add=`): not ranked or selected but
    /// refit with the forced set over the base model, whose ΔBIC, explained share and errors
    /// it reports (shared by all forced effects; no linear screening, `delta_bic_linear` is
    /// null).
    pub forced: bool,
    /// Fitted parameters (SI, names carry units).
    pub params: BTreeMap<String, f64>,
    /// Their standard errors.
    pub std_errors: BTreeMap<String, f64>,
    /// Parameters that ended on their prior bound (implausible or absorbing something else).
    pub at_prior_bound: Vec<String>,
    /// Parameters of a selected effect held at 0 by the parameter-level backward pass (their
    /// fit did not lower BIC: [`super::prune`]); empty in the ranking.
    pub held_at_zero: Vec<String>,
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
    /// The held-out rise with it added, in χ² units on the held-out block's effective sample
    /// size (negative: a fall).
    pub held_out_rise_chi2: Option<f64>,
    /// Vetoed: the held-out error rose beyond the noise's tolerance.
    pub vetoed: bool,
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
    /// Its standard error (mm²).
    pub noise_floor_se_mm2: f64,
    /// How the noise floor was found (`repeats`, `stated`, or `roughness`: an upper bound).
    pub noise_source: super::noise::NoiseSource,
    /// Spatial correlation length of the noise (mm).
    pub noise_correlation_mm: f64,
    /// Lag-1 autocorrelation of the noise between neighbouring points.
    pub noise_lag1: f64,
    /// Repeat pairs used for the floor, and left out as not pure noise.
    pub noise_pairs: (usize, usize),
    /// Outlier shots of the train file under the final model (`session#shot`), left out of
    /// the errors and verdicts ([`super::robust`] states the rule).
    pub outlier_shots: Vec<String>,
    /// Outlier shots of the held-out file.
    pub held_out_outlier_shots: Vec<String>,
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
    /// Swapped by the swap pass (`old → new`).
    pub swapped: Vec<String>,
    /// Candidates left out because the model could not evaluate them (name, why).
    pub skipped: Vec<(String, String)>,
    /// The forced effects (marked `forced`), then the selected ones, with their fitted
    /// parameters.
    pub fitted: Vec<RankedEffect>,
    /// Errors with the selected effects refit.
    pub after: Errors,
    /// The `α(x)ᵀV` baseline.
    pub lms: LmsBaseline,
    /// True when what remains is above the noise floor or structured.
    pub unexplained_structure: bool,
    /// The tests behind it.
    pub verdict: Verdict,
    /// Held-out (or train) MSE after, over the noise floor.
    pub chi2_after: f64,
    /// Model evaluations.
    pub evaluations: usize,
    /// Shot predictions whose elastica solve failed and fell back to the small-slope shape
    /// (over all evaluations): each costs one shot's accuracy in one evaluation.
    pub solver_fallbacks: usize,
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

/// The train points that count (outlier shots left out), and the held-out ones.
fn masks(inp: &Inputs) -> (Vec<bool>, Option<Vec<bool>>) {
    let (train_out, test_out) = &inp.selection.outliers;
    let train = without_shots(inp.train, None, train_out);
    (train, inp.test.map(|(d, m)| without_shots(d, Some(m), test_out)))
}

fn count(mask: &[bool]) -> usize {
    mask.iter().filter(|b| **b).count()
}

fn errors(inp: &mut Inputs, stack: &EffectStack) -> Result<Errors> {
    let (train_mask, test_mask) = masks(inp);
    let (_, sse) = residuals(inp.train_pred, inp.train, stack, Some(&train_mask))?;
    let test = match (inp.test, &test_mask) {
        (Some((d, _)), Some(m)) => {
            let (_, s) = residuals(inp.test_pred, d, stack, Some(m))?;
            Some(mse_mm2(s, count(m)))
        }
        _ => None,
    };
    Ok(Errors { train_mse_mm2: mse_mm2(sse, count(&train_mask)), test_mse_mm2: test })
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

fn ranked(c: &Candidate, round: &[Candidate], floor: f64) -> RankedEffect {
    let (n, test_n) = c.points;
    let e = &c.fit.stack.effects[c.free[0].0];
    let info = e.effect.info();
    let mut params = BTreeMap::new();
    let mut std_errors = BTreeMap::new();
    let mut at_bound = Vec::new();
    // The fit's standard errors run over every parameter of its stack, effect by effect.
    let offset: usize = c.fit.stack.effects[..c.free[0].0].iter().map(|e| e.params.len()).sum();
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
        forced: false,
        params,
        std_errors,
        at_prior_bound: at_bound,
        held_at_zero: Vec::new(),
        delta_bic: c.delta_bic,
        delta_bic_linear: c.delta_bic_linear,
        explained_fraction: if reducible > 0.0 { ((c.sse.0 - c.sse.1) / reducible).clamp(0.0, 1.0) } else { 0.0 },
        after: Errors {
            train_mse_mm2: mse_mm2(c.sse.1, n),
            test_mse_mm2: c.test_sse.map(|(_, after)| mse_mm2(after, test_n)),
        },
        confusable_with: confusable,
        separating_experiment: info.separating_experiment.clone(),
        held_out_rise_chi2: c.held_out_rise_chi2,
        vetoed: c.vetoed,
    }
}

/// The `α(x)ᵀV` calibration fitted to the train residual of `stack`: the errors with it
/// added, and the share of the train residual it absorbs.
fn with_lms(inp: &mut Inputs, stack: &EffectStack) -> Result<(Errors, f64)> {
    let (train_mask, test_mask) = masks(inp);
    let (r, sse) = residuals(inp.train_pred, inp.train, stack, Some(&train_mask))?;
    let lms = Lms::fit(inp.train, &r, inp.robot.length(), Some(&train_mask))?;
    let c = lms.correction(inp.train);
    let sq = |r: &[f64], c: &[f64], m: &[bool]| -> f64 {
        (0..r.len()).filter(|&i| m[i]).map(|i| (r[i] - c[i]) * (r[i] - c[i])).sum()
    };
    let sse_lms = sq(&r, &c, &train_mask);
    let test = match (inp.test, &test_mask) {
        (Some((d, _)), Some(m)) => {
            let (rt, _) = residuals(inp.test_pred, d, stack, Some(m))?;
            Some(mse_mm2(sq(&rt, &lms.correction(d), m), count(m)))
        }
        _ => None,
    };
    let errors = Errors { train_mse_mm2: mse_mm2(sse_lms, count(&train_mask)), test_mse_mm2: test };
    Ok((errors, 1.0 - sse_lms / sse.max(1e-300)))
}

/// `r` (a selected effect's entry, from the round that chose it) with the parameters, standard
/// errors and held parameters of the selection's final stack, after the later rounds' joint
/// refits and the parameter-level backward pass; a forced effect's entry is left as it is.
fn at_final(mut r: RankedEffect, selection: &Selection) -> RankedEffect {
    let stack = &selection.stack;
    let Some(e) = stack.effects.iter().position(|a| a.name() == r.effect).filter(|_| !r.forced) else {
        return r;
    };
    let offset: usize = stack.effects[..e].iter().map(|a| a.params.len()).sum();
    let info = stack.effects[e].effect.info();
    r.at_prior_bound.clear();
    for (j, p) in info.params.iter().enumerate() {
        let v = stack.effects[e].params[j];
        r.params.insert(p.name.clone(), v);
        let se = selection.std_errors.get(offset + j).copied().unwrap_or(f64::NAN);
        r.std_errors.insert(p.name.clone(), se);
        if selection.held.contains(&(e, j)) {
            r.held_at_zero.push(p.name.clone());
        } else if v <= p.prior.0 || v >= p.prior.1 {
            r.at_prior_bound.push(p.name.clone());
        }
    }
    r
}

/// What remains after the selection: its χ² (held-out, else train, MSE over the noise floor)
/// and the verdict on it ([`super::verdict`]).
fn remaining(inp: &mut Inputs, stack: &EffectStack, after: &Errors) -> Result<(f64, Verdict)> {
    let (train_mask, test_mask) = masks(inp);
    let (r, _) = residuals(inp.train_pred, inp.train, stack, None)?;
    let shapes = inp.train_pred.shapes();
    let data = inp.train;
    let in_contact: Vec<bool> = (0..data.len())
        .map(|i| {
            let shape = &shapes[data.shot_of[i]];
            shape.height(super::predict::s_at_x(shape, data.x[i])) < 2e-5
        })
        .collect();
    let held_out = match (inp.test, &test_mask) {
        (Some((d, _)), Some(m)) => Some((d, residuals(inp.test_pred, d, stack, None)?.0, m)),
        _ => None,
    };
    let train = Residual { data, r: &r, keep: &train_mask };
    let held = held_out.as_ref().map(|(d, r, m)| Residual { data: d, r, keep: m });
    let robot = inp.robot;
    let spans = robot.actuator_count();
    let span_of = |x: f64| ((x / robot.length() * spans as f64) as usize).min(spans - 1);
    let verdict = judge(&train, held.as_ref(), &inp.floor, &in_contact, span_of, spans);
    let chi2 = after.test_mse_mm2.unwrap_or(after.train_mse_mm2) / (1e6 * inp.floor.variance).max(1e-12);
    Ok((chi2, verdict))
}

/// The selected effects that are only tentative labels. Labels are only as good as the
/// model they complete: when structure remains unexplained, or the held-out error stays well
/// above the noise floor (χ² > [`CONFIDENT_CHI2`]), something the library lacks is there —
/// and an effect the library lacks is fitted by whatever library effect looks most like it
/// (an actuator bonded off its place by a segment's stiffness), which explains most of it —
/// so every label is tentative.
fn tentative(selected: &[String], chi2: f64, unexplained: bool) -> Vec<String> {
    if chi2 > CONFIDENT_CHI2 || unexplained {
        selected.to_vec()
    } else {
        Vec::new()
    }
}

/// Assembles the diagnosis.
pub fn assemble(mut inp: Inputs) -> Result<Diagnosis> {
    let floor = inp.floor.variance;
    let base = errors(&mut inp, &EffectStack::default())?;
    let stack = inp.selection.stack.clone();
    let after = errors(&mut inp, &stack)?;
    let rounds: Vec<Vec<RankedEffect>> =
        inp.selection.rounds.iter().map(|r| r.iter().map(|c| ranked(c, r, floor)).collect()).collect();
    let forced: Vec<String> = inp.forced.iter().map(|e| e.name().to_string()).collect();
    let selected: Vec<String> =
        stack.effects.iter().map(|e| e.name().to_string()).filter(|n| !forced.contains(n)).collect();
    // The fitted effects: the forced ones at their joint refit, then the selected ones (each
    // round that accepted an effect leads with it) at that round's fitted values.
    let forced_fits = inp.selection.forced.iter().map(|c| RankedEffect { forced: true, ..ranked(c, &[], floor) });
    // An effect the swap pass brought in leads no round: its candidate entry stands for it.
    let of_selected = selected.iter().filter_map(|name| {
        let leader = rounds.iter().filter_map(|r| r.first()).find(|r| &r.effect == name);
        leader.or_else(|| rounds.iter().flatten().find(|r| &r.effect == name)).cloned()
    });
    let fitted: Vec<RankedEffect> = forced_fits.chain(of_selected).map(|r| at_final(r, &inp.selection)).collect();
    let (base_plus_lms, share) = with_lms(&mut inp, &EffectStack::default())?;
    let (after_plus_lms, _) = with_lms(&mut inp, &stack)?;
    let (chi2, verdict) = remaining(&mut inp, &stack, &after)?;
    let unexplained = verdict.unexplained();
    let label = |file: &Dataset, shots: &[usize]| shots.iter().map(|&s| shot_label(file, s)).collect::<Vec<_>>();
    let outlier_shots = label(inp.train, &inp.selection.outliers.0);
    let held_out_outlier_shots = inp.test.map_or(Vec::new(), |(d, _)| label(d, &inp.selection.outliers.1));
    let tentative = tentative(&selected, chi2, unexplained);
    let selected: Vec<String> = selected.into_iter().filter(|s| !tentative.contains(s)).collect();
    let mut rounds = rounds.into_iter();
    let ranking = rounds.next().unwrap_or_default();
    Ok(Diagnosis {
        noise_floor_mm2: 1e6 * floor,
        noise_floor_se_mm2: 1e6 * inp.floor.variance_se,
        noise_source: inp.floor.source,
        noise_correlation_mm: 1e3 * inp.floor.correlation_length,
        noise_lag1: inp.floor.lag1,
        noise_pairs: inp.floor.pairs,
        outlier_shots,
        held_out_outlier_shots,
        points: (inp.train.len(), inp.n_eff),
        base,
        localisation: inp.localisation,
        symptoms: inp.symptoms,
        ranking,
        later_rounds: rounds.collect(),
        selected,
        forced,
        tentative,
        dropped: inp.selection.dropped.clone(),
        swapped: inp.selection.swapped.clone(),
        skipped: inp.selection.skipped.clone(),
        fitted,
        after,
        lms: LmsBaseline { base_plus_lms, after_plus_lms, base_explained_share: share },
        unexplained_structure: unexplained,
        verdict,
        chi2_after: chi2,
        evaluations: inp.selection.evaluations,
        solver_fallbacks: inp.train_pred.fallbacks + inp.test_pred.fallbacks,
        seconds: inp.seconds,
    })
}
