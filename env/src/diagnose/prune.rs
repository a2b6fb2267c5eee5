//! The parameter-level backward pass: a selected effect keeps only the parameters its data
//! pays for.
//!
//! An effect enters the selection with all its parameters (a voltage nonlinearity with its
//! quadratic term *and* its negative-side gain, a floor with its bowl *and* its tilt). A
//! parameter whose true value is 0 is still fitted to the noise, and where it is correlated
//! with a real one (the negative-side gain with the quadratic term: both act on arching
//! shots) it drags that one off too; the prediction of a held-out block that arches further
//! than the train block then misses by more than the noise. So after the selection, the
//! signed magnitude of a selected effect (one whose prior holds both signs) with the smallest
//! `|value| / standard error` is held at 0 and the rest refit; the hold stays when it lowers
//! BIC on the effective sample size (the same rule that admitted the effect), and the pass
//! repeats until a hold does not. An effect always keeps one magnitude free (dropping a whole
//! effect is the backward pass's business), and forced effects keep all theirs.

use super::fit::Free;
use super::select::{all_free, param_count, Search};
use crate::effects::EffectStack;
use crate::error::Result;

/// The stack after the pass, its held parameters, and the standard errors of all its
/// parameters, effect by effect (0 for a held one).
pub type Pruned = (EffectStack, Vec<Free>, Vec<f64>);

/// True when parameter `j` of effect `e` of `stack` is a signed magnitude (its prior holds
/// both signs: 0 is a value inside it).
fn signed_magnitude(stack: &EffectStack, (e, j): Free) -> bool {
    let p = &stack.effects[e].effect.info().params[j];
    p.is_magnitude() && p.prior.0 < 0.0 && p.prior.1 > 0.0
}

/// Magnitudes of effect `e` among `free`.
fn free_magnitudes(stack: &EffectStack, free: &[Free], e: usize) -> usize {
    free.iter().filter(|f| f.0 == e && stack.effects[f.0].effect.info().params[f.1].is_magnitude()).count()
}

impl Search<'_, '_> {
    /// The parameter-level backward pass over `stack` (see the module); `forced` names the
    /// effects that keep every parameter.
    pub(super) fn prune(&mut self, stack: EffectStack, forced: &[String]) -> Result<Pruned> {
        if stack.is_empty() {
            return Ok((stack, Vec::new(), Vec::new()));
        }
        let now = self.current(&stack)?;
        let mut free = all_free(&stack);
        let mut best = self.refit(&now, &stack, &free)?;
        let mut best_bic = self.bic(&now, best.sse, free.len());
        let mut held = Vec::new();
        loop {
            let weakest = (0..free.len())
                .filter(|&k| {
                    let f = free[k];
                    let name = best.stack.effects[f.0].name();
                    !forced.iter().any(|n| n == name)
                        && signed_magnitude(&best.stack, f)
                        && free_magnitudes(&best.stack, &free, f.0) >= 2
                })
                .map(|k| (best.stack.effects[free[k].0].params[free[k].1].abs() / best.std_errors[k].max(1e-300), k))
                .min_by(|a, b| a.0.total_cmp(&b.0));
            let Some((_, k)) = weakest else { break };
            let f = free[k];
            let mut trial = best.stack.clone();
            trial.effects[f.0].params[f.1] = 0.0;
            let fewer: Vec<Free> = free.iter().copied().filter(|&g| g != f).collect();
            let fit = self.refit(&now, &trial, &fewer)?;
            let bic = self.bic(&now, fit.sse, fewer.len());
            if bic >= best_bic {
                break;
            }
            (best, best_bic, free) = (fit, bic, fewer);
            held.push(f);
        }
        let mut std_errors = vec![0.0; param_count(&best.stack)];
        let offsets: Vec<usize> = best
            .stack
            .effects
            .iter()
            .scan(0, |at, e| {
                let here = *at;
                *at += e.params.len();
                Some(here)
            })
            .collect();
        for (k, &(e, j)) in free.iter().enumerate() {
            std_errors[offsets[e] + j] = best.std_errors[k];
        }
        Ok((best.stack, held, std_errors))
    }
}
