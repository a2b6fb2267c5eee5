//! The active-set search over contact structures: place a structure ([`super::placement`]),
//! check it against the optimality conditions ([`crate::beam::events`]), change it by the
//! most severe violation, never visiting a structure twice.

use super::{ShapeSolver, ACCEPTABLE_SHIFT, WARM_CHANGES, WARM_GIVE_UP_SHIFT};
use crate::beam::events::{apply, unifications, violations, Violation};
use crate::beam::features::{build_mesh, Structure};
use crate::beam::problem::ShapeProblem;
use crate::beam::shape::SolveStats;
use crate::beam::system::ContactModel;
use crate::beam::tolerances::Tolerances;
use crate::error::{Error, Result};

/// Structures whose feature positions agree to this many merge gaps count as the same
/// structure in the search's memory (nearby placements of one structure are one structure).
const VISITED_QUANTUM_GAPS: f64 = 4.0;
/// When a placement stalls with every condition met, ground features closer than this many
/// merge gaps are offered for unification (pieces of one flat zone Newton cannot join).
const UNIFY_REACH_GAPS: f64 = 8.0;

/// How a structure search runs: the start it comes from decides its budget and rules.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum SearchMode {
    /// From a nearby solution's structure: at most [`WARM_CHANGES`] changes, with shortcuts
    /// (zones Newton squeezes to nothing become points on the way; a placement that stalls
    /// far from the start gives up at once, for a cold start).
    Warm,
    /// From the structure stage or an adhesion step: up to the options'
    /// `max_structure_changes`, by the plain active-set rules, which settle more hard cases.
    Cold,
}

impl SearchMode {
    /// The structure changes this search may make.
    fn max_changes(self, solver: &ShapeSolver) -> usize {
        match self {
            SearchMode::Warm => WARM_CHANGES,
            SearchMode::Cold => solver.options.max_structure_changes,
        }
    }
}

/// The state of one search besides the structure itself.
struct Search {
    mode: SearchMode,
    /// A reused buffer for the next structure.
    candidate: Structure,
    /// The last placed structure and its violations: where to go back to when the next
    /// structure cannot hold the beam.
    fallback: Option<(Structure, Vec<Violation>)>,
    /// The valid structure whose placement came closest, with its predicted shift, in case
    /// the search ends without meeting the strict tolerances.
    best: Option<(f64, Structure)>,
    /// The largest shift at which `best` is still accepted (m).
    accept: f64,
    /// A warm placement stalled with a shift above this gives up (m).
    give_up: f64,
}

/// What one step of the search came to.
enum Outcome {
    /// The structure is placed and meets every condition.
    Settled,
    /// The structure changed; go on.
    Changed,
    /// A warm start far from the solution: give up without a best structure.
    Abandoned(Error),
    /// Nothing left to try: settle for the best structure, if it is close enough.
    Stuck(Error),
}

impl ShapeSolver {
    /// The active-set search over structures, from `structure`.
    pub(super) fn search(
        &mut self,
        problem: &ShapeProblem,
        tol: &Tolerances,
        structure: &mut Structure,
        stats: &mut SolveStats,
        mode: SearchMode,
    ) -> Result<()> {
        self.visited.clear();
        self.visited.insert(structure, VISITED_QUANTUM_GAPS * tol.merge_gap);
        let mut search = Search {
            mode,
            candidate: Structure::default(),
            fallback: None,
            best: None,
            accept: ACCEPTABLE_SHIFT * problem.length,
            give_up: WARM_GIVE_UP_SHIFT * self.options.structure_element,
        };
        let max_changes = mode.max_changes(self);
        for _ in 0..max_changes {
            match self.search_step(problem, tol, structure, stats, &mut search) {
                Outcome::Settled => return Ok(()),
                Outcome::Changed => {}
                Outcome::Abandoned(e) => return Err(e),
                Outcome::Stuck(e) => return self.settle_for_best(problem, tol, &mut search, stats, e),
            }
        }
        let e = Error::NonConvergence(format!("contact structure still changing after {max_changes} changes"));
        self.settle_for_best(problem, tol, &mut search, stats, e)
    }

    /// Places `structure`, checks it, and changes it by the most severe violation.
    fn search_step(
        &mut self,
        problem: &ShapeProblem,
        tol: &Tolerances,
        structure: &mut Structure,
        stats: &mut SolveStats,
        search: &mut Search,
    ) -> Outcome {
        let warm = search.mode == SearchMode::Warm;
        let placed = match self.place(problem, tol, structure, stats, warm) {
            Ok(false) if warm && stats.residual_shift > search.give_up => {
                if self.options.trace {
                    tracing::debug!(
                        shift_m = stats.residual_shift,
                        features = ?structure.features,
                        "warm placement stalled"
                    );
                }
                let e = Error::NonConvergence("the warm start's contacts are far from the solution".into());
                return Outcome::Abandoned(e);
            }
            Ok(placed) => placed,
            Err(e) => return self.back_off(problem, tol, structure, search, e),
        };
        self.check(problem, tol, structure, placed, stats);
        if placed && self.violations.is_empty() {
            return Outcome::Settled;
        }
        if self.violations.is_empty() && search.best.as_ref().is_none_or(|(shift, _)| stats.residual_shift < *shift) {
            search.best = Some((stats.residual_shift, structure.clone()));
        }
        search.fallback = Some((structure.clone(), self.violations.clone()));
        if !self.next_structure(problem, tol, structure, &mut search.candidate) {
            return Outcome::Stuck(Error::NonConvergence(if placed {
                "every structural change leads back to a structure already tried".into()
            } else {
                "contact placement does not converge and no structural change helps".into()
            }));
        }
        Outcome::Changed
    }

    /// Fills `self.violations` for the placed `structure`; when its placement stalled with
    /// every condition met, with the unifications of close neighbours instead.
    fn check(
        &mut self,
        problem: &ShapeProblem,
        tol: &Tolerances,
        structure: &Structure,
        placed: bool,
        stats: &SolveStats,
    ) {
        violations(problem, &placed!(self, structure, tol), &mut self.violations);
        if !placed && self.violations.is_empty() {
            unifications(structure, UNIFY_REACH_GAPS * tol.merge_gap, &mut self.violations);
        }
        if self.options.trace {
            tracing::debug!(
                placed,
                shift_m = stats.residual_shift,
                features = ?structure.features,
                violations = ?&self.violations[..self.violations.len().min(3)],
                "structure checked"
            );
        }
    }

    /// After `structure` failed to hold the beam (`e`): back to the last placed structure
    /// and on to its next change.
    fn back_off(
        &mut self,
        problem: &ShapeProblem,
        tol: &Tolerances,
        structure: &mut Structure,
        search: &mut Search,
        e: Error,
    ) -> Outcome {
        if self.options.trace {
            tracing::debug!(error = %e, features = ?structure.features, "placement failed");
        }
        let Some((previous, violations)) = search.fallback.take() else { return Outcome::Stuck(e) };
        *structure = previous;
        self.violations = violations;
        if !self.next_structure(problem, tol, structure, &mut search.candidate) {
            return Outcome::Stuck(e);
        }
        Outcome::Changed
    }

    /// The end of a search that did not settle (with `err`): its best structure when Newton
    /// predicted it within the acceptable shift, solved again; `err` otherwise.
    fn settle_for_best(
        &mut self,
        problem: &ShapeProblem,
        tol: &Tolerances,
        search: &mut Search,
        stats: &mut SolveStats,
        err: Error,
    ) -> Result<()> {
        match search.best.take() {
            Some((shift, mut s)) if shift <= search.accept => {
                build_mesh(problem, &self.base, &mut s, tol, &mut self.nodes, &mut self.mesh_scratch, &mut self.map);
                self.system.solve(problem, &self.nodes, ContactModel::Clamped).map_err(|_| {
                    Error::NonConvergence("the best contact structure leaves the beam unsupported".into())
                })?;
                stats.residual_shift = shift;
                Ok(())
            }
            _ => Err(err),
        }
    }

    /// Replaces `structure` by the first change suggested by `self.violations` that leads to
    /// a structure not tried yet (consuming the suggestions it passes). False if none does.
    fn next_structure(
        &mut self,
        problem: &ShapeProblem,
        tol: &Tolerances,
        structure: &mut Structure,
        candidate: &mut Structure,
    ) -> bool {
        while !self.violations.is_empty() {
            let v = self.violations.remove(0);
            apply(structure, v.change, problem.length, tol, candidate);
            if self.visited.insert(candidate, VISITED_QUANTUM_GAPS * tol.merge_gap) {
                std::mem::swap(structure, candidate);
                return true;
            }
        }
        false
    }
}
