//! Cold starts on an adhesive ground, by continuation from the plain contact problem.
//!
//! The structure stage knows nothing of adhesion, and from its guess the exact search may
//! wander: adhesion closes humps and lengthens zones by whole centimetres. So a cold start
//! on an adhesive ground first solves the plain problem exactly, then raises the adhesion
//! energy in a few steps, each search warm from the last solution's contacts. The peel
//! condition enters only through the solver's [`Peel`], so the steps need no new problem.

use super::ShapeSolver;
use crate::beam::features::structure_of_into;
use crate::beam::peel::Peel;
use crate::beam::problem::ShapeProblem;
use crate::beam::shape::SolveStats;
use crate::beam::tolerances::Tolerances;
use crate::error::Result;

/// The fractions of the adhesion energy the continuation steps through; when a step does
/// not settle, the next, finer ladder starts again from the plain solution.
const LADDERS: [&[f64]; 2] = [&[0.25, 1.0], &[0.05, 0.1, 0.2, 0.3, 0.45, 0.6, 0.8, 1.0]];

impl ShapeSolver {
    /// The cold search: the plain one without adhesion, continued up to the ground's
    /// adhesion; the fine-mesh last resort (without adhesion, flagged approximate) when no
    /// ladder settles.
    pub(super) fn cold(&mut self, problem: &ShapeProblem, tol: &Tolerances, stats: &mut SolveStats) -> Result<()> {
        let peel = self.peel;
        if peel.is_off() {
            return self.cold_plain(problem, tol, stats);
        }
        let mut failure = None;
        for ladder in LADDERS {
            self.peel = Peel::default();
            let plain = self.cold_plain(problem, tol, stats);
            self.peel = peel;
            plain?;
            if stats.approximate {
                return Ok(());
            }
            match self.climb(problem, tol, stats, peel, ladder) {
                Ok(()) => return Ok(()),
                Err(e) => failure = Some(e),
            }
        }
        self.peel = peel;
        let e = failure.expect("a ladder ran");
        self.last_resort(problem, tol, stats, e)
    }

    /// Raises the adhesion through `ladder` (fractions of `peel`), each step a search from
    /// the last solution's contacts.
    fn climb(
        &mut self,
        problem: &ShapeProblem,
        tol: &Tolerances,
        stats: &mut SolveStats,
        peel: Peel,
        ladder: &[f64],
    ) -> Result<()> {
        for &fraction in ladder {
            self.peel = Peel::with_energy(peel.energy() * fraction);
            let mut structure = std::mem::take(&mut self.start);
            structure_of_into(&self.nodes, &mut structure);
            if self.options.trace {
                tracing::debug!(energy_j_per_m = self.peel.energy(), features = ?structure.features, "adhesion step");
            }
            let result = self.search(problem, tol, &mut structure, stats, super::SearchMode::Cold);
            self.start = structure;
            if result.is_err() {
                self.peel = peel;
                return result;
            }
        }
        self.peel = peel;
        Ok(())
    }
}
