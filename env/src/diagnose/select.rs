//! Which effect is missing: stepwise selection over the library.
//!
//! Each round, every candidate effect gets *signatures* — the secant change of the prediction
//! when its magnitudes go from 0 to a plausible value, of either sign where its prior allows
//! (through the contact the two signs make different shapes), location parameters tried on a
//! grid — and is screened by a linear least-squares fit of the current residual on them. Every
//! candidate the screening does not find clearly irrelevant (linear ΔBIC below
//! [`SelectOptions::relevant_bic`], at least [`SelectOptions::min_refit`] of them, at most
//! [`SelectOptions::refit`]) is refit nonlinearly, jointly with the effects already accepted,
//! through the solver. The best candidate that lowers BIC by more than 10 on the effective
//! number of independent points (correlated noise counts less) and does not raise the
//! held-out error by more than [`VETO_CHI2`] χ² units on the held-out block's effective sample
//! size is accepted (a vetoed candidate lets the next one be tried). A swap pass then tries the
//! next-best candidates of every round so far in place of each effect of the stack, making the
//! best swap that lowers BIC and repeating until none does (a first pick that stood in for two
//! effects gives way, and a later pick that stood in for an earlier round's candidate), and
//! the backward pass drops, again and again until nothing drops, an earlier effect whose
//! removal lowers BIC. The linear screening scores each variant at the coefficients its
//! prior allows (a fit that wants a negative mass explains nothing). Selection stops after
//! `max_effects` or when nothing qualifies; then the selected effects keep only the
//! parameters that pay their BIC ([`super::prune`]). Every round works on robust residuals:
//! the outlier shots of the current model's residual ([`super::robust`]) are left out of its
//! screening, refits, BIC and held-out comparison, on the train and held-out data alike.

use super::dataset::Dataset;
use super::fit::{fit, residuals, Fit, FitOptions, Free};
use super::linear::{least_squares, remaining_sse};
use super::noise::NoiseFloor;
use super::predict::Predictor;
use super::robust::{outlier_shots, without_shots};
use crate::effects::{AppliedEffect, Effect, EffectStack};
use crate::error::Result;
use std::sync::Arc;

/// A held-out rise beyond this many χ² units (the rise of the held-out sum of squares over the
/// noise variance, on the held-out block's effective sample size) vetoes a candidate.
pub const VETO_CHI2: f64 = 4.0;

/// Next-best (not vetoed) candidates of each round the swap pass tries in place of an
/// effect of the stack.
pub const SWAP_ALTERNATIVES: usize = 3;

/// Settings of the selection.
#[derive(Clone, Debug)]
pub struct SelectOptions {
    /// Most candidates refit nonlinearly per round.
    pub refit: usize,
    /// Fewest candidates refit per round (the best screened).
    pub min_refit: usize,
    /// A candidate whose linear screening ΔBIC is not below this is clearly irrelevant: not
    /// refit (beyond the `min_refit` best).
    pub relevant_bic: f64,
    /// Most effects accepted.
    pub max_effects: usize,
    /// ΔBIC an effect must beat (negative: "very strong" evidence at −10).
    pub bic_threshold: f64,
    /// The nonlinear fit (its [`FitOptions::noise_lag1`] is taken from the noise floor when
    /// `whiten` is set).
    pub fit: FitOptions,
    /// Fit by generalised least squares, prewhitened by the noise floor's lag-1 correlation
    /// ([`super::fit`]): estimates scatter less under correlated noise.
    pub whiten: bool,
}

impl Default for SelectOptions {
    fn default() -> Self {
        SelectOptions {
            refit: 8,
            min_refit: 3,
            relevant_bic: 0.0,
            max_effects: 4,
            bic_threshold: -10.0,
            fit: FitOptions::default(),
            whiten: true,
        }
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
    /// The noise floor (outlier shots, the held-out veto).
    pub floor: NoiseFloor,
}

impl Problem<'_> {
    /// Effective independent points per point (correlated noise counts less).
    fn eff_per_point(&self) -> f64 {
        self.n_eff / self.train.len().max(1) as f64
    }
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
    /// The held-out rise in χ² units on the block's effective sample size (negative: a fall).
    pub held_out_rise_chi2: Option<f64>,
    /// Vetoed by the held-out error (rose by more than [`VETO_CHI2`]).
    pub vetoed: bool,
    /// Train and held-out points its sums of squares run over (outlier shots left out).
    pub points: (usize, usize),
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
    /// The effects forced in, refit together over the base model before the rounds: one
    /// entry per effect (they share the fit, its ΔBIC and errors; no linear screening: its
    /// ΔBIC is NaN).
    pub forced: Vec<Candidate>,
    /// The candidates of every round, best first within a round.
    pub rounds: Vec<Vec<Candidate>>,
    /// Effects dropped by the backward pass.
    pub dropped: Vec<String>,
    /// Swaps made by the swap pass (`old → new`).
    pub swapped: Vec<String>,
    /// Candidates the model could not evaluate (name, why): left out of the ranking.
    pub skipped: Vec<(String, String)>,
    /// Model evaluations used.
    pub evaluations: usize,
    /// Train and held-out outlier shots of the final model's residual.
    pub outliers: (Vec<usize>, Vec<usize>),
    /// Parameters of the selected effects held at zero (`(effect index, parameter index)`):
    /// their fit did not earn its BIC ([`super::prune`]).
    pub held: Vec<Free>,
    /// Standard errors of every parameter of the final stack, effect by effect (0 for a held
    /// one), from its last refit; empty when nothing was selected.
    pub std_errors: Vec<f64>,
}

/// BIC of a Gaussian fit with `k` parameters (up to a constant).
pub fn bic(sse: f64, n: usize, n_eff: f64, k: usize) -> f64 {
    n_eff * (sse / n as f64).max(1e-300).ln() + k as f64 * n_eff.max(1.0).ln()
}

pub(super) fn param_count(stack: &EffectStack) -> usize {
    stack.effects.iter().map(|e| e.params.len()).sum()
}

/// Every parameter of every effect in `stack`.
pub fn all_free(stack: &EffectStack) -> Vec<Free> {
    stack.effects.iter().enumerate().flat_map(|(i, e)| (0..e.params.len()).map(move |j| (i, j))).collect()
}

/// The screening's variants of `effect`: the product of its location grids, each with its
/// magnitudes stepped by `+plausible` and, where every magnitude's prior allows it, by
/// `−plausible` (`(parameters at the grid point, step sign)`).
fn variants(effect: &Arc<dyn Effect>) -> Vec<(Vec<f64>, f64)> {
    let info = effect.info();
    let mut grid: Vec<Vec<f64>> = vec![info.params.iter().map(|p| p.default_value()).collect()];
    for (j, p) in info.params.iter().enumerate().filter(|(_, p)| !p.is_magnitude()) {
        grid = grid
            .into_iter()
            .flat_map(|v| {
                p.grid.iter().map(move |&g| {
                    let mut w = v.clone();
                    w[j] = g;
                    w
                })
            })
            .collect();
    }
    let negative_allowed = info.params.iter().filter(|p| p.is_magnitude()).all(|p| p.prior.0 <= -p.plausible);
    let signs: &[f64] = if negative_allowed { &[1.0, -1.0] } else { &[1.0] };
    grid.into_iter().flat_map(|v| signs.iter().map(move |&sign| (v.clone(), sign))).collect()
}

/// Linear screening of `effect` added to `stack` over the points `keep` marks: the best
/// variant's starting parameters and the sum of squares of the residual after the linear fit.
fn screen(
    pb: &mut Problem,
    stack: &EffectStack,
    now: &Current,
    effect: &Arc<dyn Effect>,
    evals: &mut usize,
) -> Result<(Vec<f64>, f64)> {
    let info = effect.info();
    let magnitudes: Vec<usize> = (0..info.params.len()).filter(|&j| info.params[j].is_magnitude()).collect();
    let n = now.y.len();
    let mut best: Option<(Vec<f64>, f64)> = None;
    for (variant, sign) in variants(effect) {
        let mut columns = Vec::with_capacity(magnitudes.len());
        for &j in &magnitudes {
            let mut params = variant.clone();
            let step = sign * info.params[j].plausible;
            params[j] = step;
            let mut trial = stack.clone();
            trial.effects.push(AppliedEffect::new(effect.clone(), params)?);
            let mut y = Vec::with_capacity(n);
            pb.train_pred.predict(pb.train, &trial, &mut y)?;
            *evals += 1;
            columns.push(y.iter().zip(&now.y).map(|(a, b)| (a - b) / step).collect::<Vec<f64>>());
        }
        let (beta, _) = least_squares(&columns, &now.residual, Some(&now.train_mask));
        let mut params = variant.clone();
        let mut clamped = Vec::with_capacity(beta.len());
        for (&j, b) in magnitudes.iter().zip(&beta) {
            let (lo, hi) = info.params[j].prior;
            params[j] = b.clamp(lo, hi);
            clamped.push(params[j]);
        }
        // Scored at the coefficients the prior allows: a fit that wants a negative mass
        // explains nothing a point mass can.
        let sse = remaining_sse(&columns, &clamped, &now.residual, &now.train_mask);
        if best.as_ref().is_none_or(|(_, s)| sse < *s) {
            best = Some((params, sse));
        }
    }
    Ok(best.unwrap_or_else(|| (vec![0.0; info.params.len()], now.sse)))
}

/// The prediction of the current stack on the train data, its robust masks and its scores,
/// which a round's candidates are measured against.
pub(super) struct Current {
    /// The prediction.
    y: Vec<f64>,
    /// Its residual `measured − predicted`.
    residual: Vec<f64>,
    /// Train points kept (not in an outlier shot).
    train_mask: Vec<bool>,
    /// Held-out points kept (held out and not in an outlier shot), if held-out data.
    test_mask: Option<Vec<bool>>,
    /// Train outlier shots, and held-out ones.
    outliers: (Vec<usize>, Vec<usize>),
    /// Train sum of squares over the kept points.
    sse: f64,
    /// Held-out sum of squares over the kept points, if held-out data.
    test_sse: Option<f64>,
    /// BIC.
    pub(super) bic: f64,
}

impl Current {
    /// Kept train points.
    fn kept(&self) -> usize {
        self.train_mask.iter().filter(|k| **k).count()
    }

    /// Kept train and held-out points.
    fn points(&self) -> (usize, usize) {
        (self.kept(), self.test_mask.as_ref().map_or(0, |m| m.iter().filter(|k| **k).count()))
    }
}

/// A candidate after the linear screening: the effect, its starting parameters, the ΔBIC.
type Screened = (Arc<dyn Effect>, Vec<f64>, f64);

/// The selection's working state: the problem, the settings, and what it has counted and
/// skipped so far.
pub(super) struct Search<'p, 'a> {
    pb: &'p mut Problem<'a>,
    pub(super) options: &'p SelectOptions,
    evaluations: usize,
    skipped: Vec<(String, String)>,
}

impl Search<'_, '_> {
    /// BIC of `sse` over the points `now` keeps with `k` parameters.
    pub(super) fn bic(&self, now: &Current, sse: f64, k: usize) -> f64 {
        let kept = now.kept();
        bic(sse, kept, self.pb.eff_per_point() * kept as f64, k)
    }

    /// The held-out sum of squares of `stack` over the points `now` keeps.
    fn test_sse(&mut self, now: &Current, stack: &EffectStack) -> Result<Option<f64>> {
        match (self.pb.test, &now.test_mask) {
            (Some((data, _)), Some(mask)) => Ok(Some(residuals(self.pb.test_pred, data, stack, Some(mask))?.1)),
            _ => Ok(None),
        }
    }

    /// Fits every parameter of `stack` to the train points `now` keeps.
    fn refit_all(&mut self, now: &Current, stack: &EffectStack) -> Result<Fit> {
        self.refit(now, stack, &all_free(stack))
    }

    /// Fits the `free` parameters of `stack` to the train points `now` keeps (prewhitened by
    /// the noise's lag-1 correlation when the options say so).
    pub(super) fn refit(&mut self, now: &Current, stack: &EffectStack, free: &[Free]) -> Result<Fit> {
        let mut options = self.options.fit;
        if self.options.whiten {
            options.noise_lag1 = self.pb.floor.lag1;
        }
        let f = fit(self.pb.train_pred, self.pb.train, stack, free, Some(&now.train_mask), &options)?;
        self.evaluations += f.evaluations;
        Ok(f)
    }

    /// The prediction, robust masks and scores of `stack`.
    pub(super) fn current(&mut self, stack: &EffectStack) -> Result<Current> {
        let mut y = Vec::new();
        self.pb.train_pred.predict(self.pb.train, stack, &mut y)?;
        self.evaluations += 1;
        let residual: Vec<f64> = self.pb.train.y.iter().zip(&y).map(|(m, p)| m - p).collect();
        let variance = self.pb.floor.variance;
        let train_out = outlier_shots(self.pb.train, &residual, variance, None);
        let train_mask = without_shots(self.pb.train, None, &train_out);
        let (test_mask, test_out) = match self.pb.test {
            Some((data, held_out)) => {
                let (r, _) = residuals(self.pb.test_pred, data, stack, None)?;
                let out = outlier_shots(data, &r, variance, Some(held_out));
                (Some(without_shots(data, Some(held_out), &out)), out)
            }
            None => (None, Vec::new()),
        };
        let sse: f64 = (0..residual.len()).filter(|&i| train_mask[i]).map(|i| residual[i] * residual[i]).sum();
        let mut now = Current {
            y,
            residual,
            train_mask,
            test_mask,
            outliers: (train_out, test_out),
            sse,
            test_sse: None,
            bic: 0.0,
        };
        now.test_sse = self.test_sse(&now, stack)?;
        now.bic = self.bic(&now, sse, param_count(stack));
        Ok(now)
    }

    /// Screens every library effect not yet in `stack`, best (lowest linear ΔBIC) first;
    /// effects the model cannot evaluate are skipped.
    fn screen_all(
        &mut self,
        stack: &EffectStack,
        now: &Current,
        library: &[Arc<dyn Effect>],
        progress: &mut dyn FnMut(&str),
    ) -> Vec<Screened> {
        let mut screened = Vec::new();
        for effect in library.iter().filter(|e| stack.effects.iter().all(|s| s.name() != e.info().name)) {
            progress(&format!("screening {}", effect.info().name));
            let (params, sse_lin) = match screen(self.pb, stack, now, effect, &mut self.evaluations) {
                Ok(v) => v,
                Err(e) => {
                    self.skipped.push((effect.info().name.clone(), e.to_string()));
                    continue;
                }
            };
            let k = effect.info().params.len();
            let dbic = self.bic(now, sse_lin, param_count(stack) + k) - now.bic;
            screened.push((effect.clone(), params, dbic));
        }
        screened.sort_by(|a, b| a.2.total_cmp(&b.2));
        screened
    }

    /// The held-out rise of `after` over `now` in χ² units on the held-out block's effective
    /// sample size.
    fn held_out_rise(&self, now: &Current, after: Option<f64>) -> Option<f64> {
        let variance = self.pb.floor.variance.max(1e-300);
        now.test_sse.zip(after).map(|(before, after)| (after - before) / variance * self.pb.eff_per_point())
    }

    /// Refits the screened candidates that are not clearly irrelevant jointly with `stack`,
    /// best (lowest ΔBIC) first; candidates whose fit fails are skipped.
    fn refit_round(
        &mut self,
        stack: &EffectStack,
        now: &Current,
        screened: Vec<Screened>,
        progress: &mut dyn FnMut(&str),
    ) -> Result<Vec<Candidate>> {
        let o = self.options;
        let relevant = screened.iter().filter(|c| c.2 < o.relevant_bic).count();
        let take = relevant.clamp(o.min_refit.min(o.refit), o.refit);
        let mut round: Vec<Candidate> = Vec::new();
        for (effect, params, dbic_lin) in screened.into_iter().take(take) {
            progress(&format!("refitting {}", effect.info().name));
            let mut trial = stack.clone();
            trial.effects.push(AppliedEffect::new(effect.clone(), params)?);
            let fitted = self.refit_all(now, &trial).and_then(|f| self.test_sse(now, &f.stack).map(|t| (f, t)));
            let (f, t1) = match fitted {
                Ok(v) => v,
                Err(e) => {
                    self.skipped.push((effect.info().name.clone(), e.to_string()));
                    continue;
                }
            };
            let dbic = self.bic(now, f.sse, param_count(&f.stack)) - now.bic;
            let signature: Vec<f64> = now.residual.iter().zip(&f.residual).map(|(a, b)| a - b).collect();
            let e = f.stack.effects.len() - 1;
            let free = (0..effect.info().params.len()).map(|j| (e, j)).collect();
            let rise = self.held_out_rise(now, t1);
            round.push(Candidate {
                name: effect.info().name.clone(),
                sse: (now.sse, f.sse),
                test_sse: now.test_sse.zip(t1),
                held_out_rise_chi2: rise,
                vetoed: rise.is_some_and(|r| r > VETO_CHI2),
                points: now.points(),
                fit: f,
                delta_bic_linear: dbic_lin,
                delta_bic: dbic,
                signature,
                free,
            });
        }
        round.sort_by(|a, b| a.delta_bic.total_cmp(&b.delta_bic));
        Ok(round)
    }

    /// The effects of `start` refit together over the base model: the stack at their fitted
    /// values and one candidate per effect.
    fn forced(&mut self, start: &EffectStack) -> Result<(EffectStack, Vec<Candidate>)> {
        if start.is_empty() {
            return Ok((start.clone(), Vec::new()));
        }
        let base = self.current(&EffectStack::default())?;
        let f = self.refit_all(&base, start)?;
        let test_after = self.test_sse(&base, &f.stack)?;
        let delta_bic = self.bic(&base, f.sse, param_count(&f.stack)) - base.bic;
        let signature: Vec<f64> = base.residual.iter().zip(&f.residual).map(|(a, b)| a - b).collect();
        let rise = self.held_out_rise(&base, test_after);
        let candidates = f
            .stack
            .effects
            .iter()
            .enumerate()
            .map(|(i, e)| Candidate {
                name: e.name().to_string(),
                fit: f.clone(),
                delta_bic_linear: f64::NAN,
                delta_bic,
                sse: (base.sse, f.sse),
                test_sse: base.test_sse.zip(test_after),
                held_out_rise_chi2: rise,
                vetoed: false,
                points: base.points(),
                signature: signature.clone(),
                free: (0..e.params.len()).map(|j| (i, j)).collect(),
            })
            .collect();
        Ok((f.stack.clone(), candidates))
    }

    /// The stack the round's best candidate that beats the BIC threshold and is not vetoed
    /// by the held-out error makes, and its index in the round.
    fn accepted(&self, round: &[Candidate]) -> Option<(usize, EffectStack)> {
        round
            .iter()
            .position(|c| c.delta_bic < self.options.bic_threshold && !c.vetoed)
            .map(|i| (i, round[i].fit.stack.clone()))
    }

    /// The backward pass, repeated until nothing drops: drops an earlier effect (not a forced
    /// one, not the one just accepted) whose removal lowers BIC, the latest-added first,
    /// refitting the rest; returns the stack and the dropped names.
    fn backward(&mut self, mut stack: EffectStack, forced: &[String]) -> Result<(EffectStack, Vec<String>)> {
        let mut dropped = Vec::new();
        let Some(newest) = stack.effects.last().map(|e| e.name().to_string()) else {
            return Ok((stack, dropped));
        };
        'pass: loop {
            let now = self.current(&stack)?;
            for i in (0..stack.effects.len()).rev() {
                let name = stack.effects[i].name().to_string();
                if name == newest || forced.contains(&name) {
                    continue;
                }
                let mut without = stack.clone();
                without.effects.remove(i);
                let f = self.refit_all(&now, &without)?;
                if self.bic(&now, f.sse, param_count(&f.stack)) < now.bic {
                    stack = f.stack;
                    dropped.push(name);
                    continue 'pass;
                }
            }
            return Ok((stack, dropped));
        }
    }
}

impl Search<'_, '_> {
    /// The swap pass: an effect of the stack (not a forced one) replaced by one of
    /// `alternatives` (the best not-accepted candidates of every round so far, at their fitted
    /// values) when the swapped stack, refit, has a lower BIC; the best swap is made and the
    /// pass repeated until no swap lowers BIC (at most once per effect). A first pick that
    /// stood in for two effects gives way, and so does a later pick that stood in for a
    /// candidate of an earlier round (two swaps in turn can replace both). Returns the stack
    /// and the swaps made.
    fn swap(
        &mut self,
        mut stack: EffectStack,
        forced: &[String],
        alternatives: &[Candidate],
    ) -> Result<(EffectStack, Vec<String>)> {
        let mut swaps = Vec::new();
        for _ in 0..stack.effects.len() {
            let now = self.current(&stack)?;
            let mut best: Option<(f64, EffectStack, String)> = None;
            for i in 0..stack.effects.len() {
                let name = stack.effects[i].name().to_string();
                if forced.contains(&name) {
                    continue;
                }
                for alt in alternatives.iter().filter(|a| stack.effects.iter().all(|e| e.name() != a.name)) {
                    let mut trial = stack.clone();
                    trial.effects[i] = alt.fit.stack.effects[alt.free[0].0].clone();
                    let Ok(f) = self.refit_all(&now, &trial) else { continue };
                    let b = self.bic(&now, f.sse, param_count(&f.stack));
                    if b < now.bic && best.as_ref().is_none_or(|(bb, _, _)| b < *bb) {
                        best = Some((b, f.stack, format!("{name} → {}", alt.name)));
                    }
                }
            }
            let Some((_, swapped, what)) = best else { break };
            swaps.push(what);
            stack = swapped;
        }
        Ok((stack, swaps))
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
    let mut search = Search { pb, options, evaluations: 0, skipped: Vec::new() };
    let (mut stack, forced_fits) = search.forced(start)?;
    let forced: Vec<String> = start.effects.iter().map(|e| e.name().to_string()).collect();
    let mut rounds = Vec::new();
    let (mut dropped, mut swapped) = (Vec::new(), Vec::new());
    while stack.effects.len() < options.max_effects + forced.len() {
        let now = search.current(&stack)?;
        let screened = search.screen_all(&stack, &now, library, &mut progress);
        let mut round = search.refit_round(&stack, &now, screened, &mut progress)?;
        let accepted = search.accepted(&round);
        // The accepted candidate leads its round (a vetoed better one follows it).
        if let Some((i, _)) = accepted {
            let c = round.remove(i);
            round.insert(0, c);
        }
        let Some((_, next)) = accepted else {
            rounds.push(round);
            break;
        };
        rounds.push(round);
        // The best not-accepted candidates of every round so far, this round's first.
        let mut alternatives: Vec<Candidate> = Vec::new();
        for r in rounds.iter().rev() {
            let fresh = r.iter().skip(1).filter(|c| alternatives.iter().all(|a| a.name != c.name));
            let fresh: Vec<Candidate> = fresh.filter(|c| !c.vetoed).take(SWAP_ALTERNATIVES).cloned().collect();
            alternatives.extend(fresh);
        }
        let (next, swaps) = search.swap(next, &forced, &alternatives)?;
        let (next, gone) = search.backward(next, &forced)?;
        stack = next;
        swapped.extend(swaps);
        dropped.extend(gone);
    }
    let (stack, held, std_errors) = search.prune(stack, &forced)?;
    let outliers = search.current(&stack)?.outliers;
    let Search { evaluations, mut skipped, .. } = search;
    let mut seen = std::collections::HashSet::new();
    skipped.retain(|(name, _)| seen.insert(name.clone()));
    let forced = forced_fits;
    Ok(Selection { stack, forced, rounds, dropped, swapped, skipped, evaluations, outliers, held, std_errors })
}
