//! The simulator's dynamic state: what a snapshot stores, and its restore with the checks a
//! decoded state must pass.

use super::{Crawler, LENGTH_MATCH};
use crate::effects::AppliedEffect;
use crate::error::{Error, Result};
use crate::sim::fidelity::CrawlShape;

/// The dynamic state of a [`Crawler`] (see [`Crawler::state`]).
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct CrawlerState {
    /// Current voltages (V).
    pub voltages: Vec<f64>,
    /// World x of the back end (m).
    pub back_x: f64,
    /// Current shape.
    pub shape: CrawlShape,
    /// The last cycle's sub-step shapes (warm starts of the next cycle).
    pub cycle_cache: Vec<(Vec<f64>, CrawlShape)>,
    /// The last cycle's bisection midpoints, per sub-step.
    pub split_cache: Vec<Vec<(Vec<f64>, CrawlShape)>>,
    /// Parameters of the physical effects acting (one list per effect of
    /// [`Crawler::effects`]).
    pub effect_params: Vec<Vec<f64>>,
}

impl Crawler {
    /// The simulator's state: what, with the robot and the options, determines every later
    /// step bit for bit (the solver's caches do not).
    pub fn state(&self) -> CrawlerState {
        let (cycle_cache, split_cache) = self.memory.shapes();
        CrawlerState {
            voltages: self.voltages.clone(),
            back_x: self.back_x,
            shape: self.shape.clone(),
            cycle_cache,
            split_cache,
            effect_params: self.effects.effects.iter().map(|e| e.params.clone()).collect(),
        }
    }

    /// Restores a state from [`Crawler::state`] of a simulator of the same robot.
    pub fn restore(&mut self, state: &CrawlerState) -> Result<()> {
        let n = self.robot.actuator_count();
        let wrong = |l: f64| (l - self.robot.length()).abs() > LENGTH_MATCH * self.robot.length();
        let bad_length = |s: &CrawlShape| {
            (s.small.is_solved() && wrong(s.small.length())) || s.exact.as_ref().is_some_and(|e| wrong(e.length()))
        };
        let cached = || state.cycle_cache.iter().chain(state.split_cache.iter().flatten());
        if state.voltages.len() != n || cached().any(|(v, _)| v.len() != n && !v.is_empty()) {
            return Err(Error::invalid("crawler state", format!("voltages are not for {n} actuators")));
        }
        if !state.shape.small.is_solved() || bad_length(&state.shape) || cached().any(|(_, s)| bad_length(s)) {
            return Err(Error::invalid("crawler state", "its shapes do not belong to this robot"));
        }
        crate::error::finite("crawler state back_x", state.back_x)?;
        if state.effect_params.len() != self.effects.effects.len() {
            return Err(Error::invalid(
                "crawler state",
                format!(
                    "holds {} effects, the simulator has {}",
                    state.effect_params.len(),
                    self.effects.effects.len()
                ),
            ));
        }
        let mut effects = self.effects.clone();
        for (applied, params) in effects.effects.iter_mut().zip(&state.effect_params) {
            *applied = AppliedEffect::new(applied.effect.clone(), params.clone())?;
        }
        self.effects = effects;
        self.voltages.clone_from(&state.voltages);
        self.back_x = state.back_x;
        self.shape.clone_from(&state.shape);
        self.memory.restore(&state.cycle_cache, &state.split_cache);
        self.here = None;
        // Restored shapes are never the solver's own last solution.
        self.shape.small.solve_id = 0;
        Ok(())
    }
}
