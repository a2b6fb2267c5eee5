//! Newton placement of the features of one contact structure: the inner loop of the
//! structure search ([`super`]), with step damping, backtracking, and the checks that end it
//! early when the contacts are where the shape can tell or the structure itself must change.

use super::ShapeSolver;
use crate::beam::features::{build_mesh, Feature, Structure};
use crate::beam::mesh::NodeOrigin;
use crate::beam::newton::Which;
use crate::beam::problem::ShapeProblem;
use crate::beam::shape::SolveStats;
use crate::beam::system::ContactModel;
use crate::beam::tolerances::Tolerances;
use crate::error::{Error, Result};

/// Step halvings tried when a Newton step does not reduce the residual.
const BACKTRACKS: usize = 5;

/// The progress of one placement, carried from Newton iteration to iteration.
struct Placement {
    /// Zones Newton squeezes to nothing become points on the way.
    contract: bool,
    /// The structure of the last iteration that reduced the residual.
    previous: Structure,
    /// Its largest scaled residual.
    previous_residual: f64,
    /// Scale of the steps (a trust region): halved at each backtrack, doubled back on progress.
    scale: f64,
    /// Backtracks since the last progress.
    backtracks: usize,
    /// The largest shift Newton predicted last (m).
    last_shift: f64,
    /// Whether the last step squeezed a zone to its shortest length.
    squeezed_before: bool,
}

impl Placement {
    /// The end of a placement that stalls: if every predicted shift is below the feature
    /// height, the contacts are where the shape can tell (a stalled micro-structure, far
    /// below any effect), and the placement counts as done.
    fn stalled(&self, tol: &Tolerances, stats: &mut SolveStats) -> bool {
        stats.residual_shift = self.last_shift;
        self.last_shift <= tol.feature_height
    }
}

impl ShapeSolver {
    /// Newton placement of the features of `structure`; leaves the last state solved.
    /// Returns true when the residuals are within tolerance. With `contract`, zones Newton
    /// squeezes to nothing become points on the way.
    pub(super) fn place(
        &mut self,
        problem: &ShapeProblem,
        tol: &Tolerances,
        structure: &mut Structure,
        stats: &mut SolveStats,
        contract: bool,
    ) -> Result<bool> {
        let mut run = Placement {
            contract,
            previous: structure.clone(),
            previous_residual: f64::INFINITY,
            scale: 1.0,
            backtracks: 0,
            last_shift: f64::INFINITY,
            squeezed_before: false,
        };
        for _ in 0..self.options.max_newton_iterations {
            if let Some(done) = self.newton_iteration(problem, tol, structure, stats, &mut run)? {
                return Ok(done);
            }
        }
        Ok(run.stalled(tol, stats))
    }

    /// One Newton iteration of a placement: solve, evaluate, backtrack or step. `Some` when
    /// the placement ends (with its outcome).
    fn newton_iteration(
        &mut self,
        problem: &ShapeProblem,
        tol: &Tolerances,
        structure: &mut Structure,
        stats: &mut SolveStats,
        run: &mut Placement,
    ) -> Result<Option<bool>> {
        stats.refinements += 1;
        if !self.solve_structure(problem, tol, structure) {
            return Err(Error::NonConvergence("the contact structure leaves the beam unsupported".into()));
        }
        let r = self.evaluate(structure, tol);
        if self.options.trace {
            self.trace_newton(r, run.scale);
        }
        if r <= 1.0 {
            stats.residual_shift = 0.0;
            return Ok(Some(true));
        }
        if r > run.previous_residual && run.backtracks < BACKTRACKS {
            // No progress: go back and take half the step.
            run.backtracks += 1;
            run.scale *= 0.5;
            *structure = run.previous.clone();
            if !self.solve_structure(problem, tol, structure) {
                return Ok(Some(false));
            }
            self.evaluate(structure, tol);
        } else if r > run.previous_residual {
            return Ok(Some(run.stalled(tol, stats)));
        } else {
            // Progress: widen the trust region again, gradually.
            run.previous_residual = r;
            run.previous.clone_from(structure);
            run.scale = (2.0 * run.scale).min(1.0);
            run.backtracks = 0;
        }
        Ok(self.newton_step(problem, tol, structure, stats, run))
    }

    /// Meshes and solves `structure` with its contacts clamped; false if it leaves the beam
    /// unsupported.
    fn solve_structure(&mut self, problem: &ShapeProblem, tol: &Tolerances, structure: &mut Structure) -> bool {
        build_mesh(problem, &self.base, structure, tol, &mut self.nodes, &mut self.mesh_scratch, &mut self.map);
        self.system.solve(problem, &self.nodes, ContactModel::Clamped).is_ok()
    }

    /// The last evaluation's unknowns and residual as a debug event.
    fn trace_newton(&self, residual: f64, scale: f64) {
        let us: Vec<String> = self
            .newton
            .unknowns
            .iter()
            .map(|u| format!("{}{:?}@{:.4}:{:.1e}", u.feature, u.which, self.nodes[u.node].s * 100.0, u.scaled))
            .collect();
        tracing::debug!(residual, scale, unknowns = %us.join(" "), "newton");
    }

    /// Moves the features by the damped Newton shifts of the last evaluation. `Some` when
    /// the placement ends: placed as well as the mesh allows, or stalled.
    fn newton_step(
        &mut self,
        problem: &ShapeProblem,
        tol: &Tolerances,
        structure: &mut Structure,
        stats: &mut SolveStats,
        run: &mut Placement,
    ) -> Option<bool> {
        let max_step = self.options.structure_element;
        let mut shifts = std::mem::take(&mut self.shifts);
        self.newton.shifts(&self.system, &mut shifts);
        // Placed as well as the mesh allows: every remaining shift is below the position
        // tolerance, or keeps a feature within reach of the breakpoint it sits on.
        let placed = self.newton.unknowns.iter().zip(&shifts).all(|(u, d)| {
            let at_breakpoint = self.nodes[u.node].origin == NodeOrigin::Breakpoint;
            d.abs() <= tol.position || (at_breakpoint && d.abs() < tol.min_gap)
        });
        if placed {
            self.shifts = shifts;
            stats.residual_shift = 0.0;
            return Some(true);
        }
        run.last_shift = shifts.iter().fold(0.0f64, |m, d| m.max(d.abs()));
        let biggest = shifts.iter().fold(0.0f64, |m, d| m.max(d.abs()));
        let damp = run.scale * if biggest > max_step { max_step / biggest } else { 1.0 };
        let count = structure.features.len();
        let moved = self.move_features(problem, tol, structure, &shifts, damp);
        self.shifts = shifts;
        if !moved {
            return Some(run.stalled(tol, stats));
        }
        // A zone Newton has squeezed to its shortest length twice running wants to vanish:
        // it becomes a point (a tip at a beam end), as the structure search would make it
        // after a stalled placement, without the futile backtracking in between.
        let squeezed_now = !self.squeezed.is_empty();
        if run.contract && squeezed_now && run.squeezed_before {
            self.contract_squeezed(problem.length, tol, structure);
        }
        run.squeezed_before = squeezed_now && !run.squeezed_before;
        if structure.features.len() != count {
            // Features merged: a new structure, whose residual is not comparable.
            run.previous_residual = f64::INFINITY;
            run.previous.clone_from(structure);
            run.scale = 1.0;
        }
        None
    }

    /// Newton's residuals of `structure`, placed and solved (see [`crate::beam::newton`]).
    fn evaluate(&mut self, structure: &Structure, tol: &Tolerances) -> f64 {
        self.newton.evaluate(&placed!(self, structure, tol))
    }

    /// Applies damped Newton shifts to the feature positions, keeping features in order and
    /// stopping zone edges that would grow across a jump in EIκ. Returns false if nothing
    /// could move.
    fn move_features(
        &mut self,
        problem: &ShapeProblem,
        tol: &Tolerances,
        structure: &mut Structure,
        shifts: &[f64],
        damp: f64,
    ) -> bool {
        let l = problem.length;
        let mut moved = false;
        self.squeezed.clear();
        let shortest = 0.25 * tol.merge_gap;
        for (u, &d) in self.newton.unknowns.iter().zip(shifts) {
            let mut shift = d * damp;
            if !shift.is_finite() || shift == 0.0 {
                continue;
            }
            if !self.peel.is_off() {
                shift = peel_closing(structure, u.feature, u.which, d, shift, l);
            }
            let f = &mut structure.features[u.feature];
            match (f, u.which) {
                (Feature::Point { s, .. }, Which::Point) => {
                    *s = (*s + shift).clamp(tol.min_gap, l - tol.min_gap);
                    moved = true;
                }
                (Feature::Zone { start, end }, Which::Start) => {
                    if *start + shift > *end - shortest {
                        self.squeezed.push(*end);
                    }
                    // max-then-min, not clamp: a zone shorter than the bound must not panic.
                    let mut to = (*start + shift).min(*end - shortest).max(0.0);
                    if shift < 0.0 {
                        if let Some(&j) = self.jumps.iter().rev().find(|&&j| j < *start - tol.min_gap && j >= to) {
                            to = j; // cannot grow across a jump
                        }
                    } else if !self.peel.is_off() {
                        // Peeling in, the edge's couple jumps there: it may have to stay.
                        if let Some(&j) = self.jumps.iter().find(|&&j| j > *start + tol.min_gap && j <= to) {
                            to = j;
                        }
                    }
                    moved |= (to - *start).abs() > 0.0;
                    *start = to;
                }
                (Feature::Zone { start, end }, Which::End) => {
                    if *end + shift < *start + shortest {
                        self.squeezed.push(*start);
                    }
                    let mut to = (*end + shift).max(*start + shortest).min(l);
                    if shift > 0.0 {
                        if let Some(&j) = self.jumps.iter().find(|&&j| j > *end + tol.min_gap && j <= to) {
                            to = j;
                        }
                    } else if !self.peel.is_off() {
                        if let Some(&j) = self.jumps.iter().rev().find(|&&j| j < *end - tol.min_gap && j >= to) {
                            to = j;
                        }
                    }
                    moved |= (to - *end).abs() > 0.0;
                    *end = to;
                }
                _ => {}
            }
        }
        structure.normalize(tol.merge_gap);
        moved
    }

    /// Replaces each zone squeezed in the last [`ShapeSolver::move_features`] (it holds the
    /// edge that did not move) by a point at its middle, or by the tip if it touches a beam
    /// end.
    fn contract_squeezed(&mut self, length: f64, tol: &Tolerances, structure: &mut Structure) {
        for f in structure.features.iter_mut() {
            let Feature::Zone { start, end } = *f else { continue };
            let held = self.squeezed.iter().any(|&p| p >= start - tol.min_gap && p <= end + tol.min_gap);
            if !held || end - start > 0.5 * tol.merge_gap {
                continue;
            }
            let s = if start <= 0.0 {
                0.0
            } else if end >= length {
                length
            } else {
                0.5 * (start + end)
            };
            if self.options.trace {
                tracing::debug!(
                    start_cm = start * 100.0,
                    end_cm = end * 100.0,
                    point_cm = s * 100.0,
                    "squeezed zone becomes a point"
                );
            }
            *f = Feature::Point { s, side: crate::beam::mesh::Side::Ground };
        }
        structure.normalize(tol.merge_gap);
    }
}

/// On an adhesive ground a lifted stretch can close: a curled end whose couple the adhesion
/// comes to hold, a hump it pulls down. Newton's full step then carries the edge onto the
/// beam end or past the neighbouring feature, and the damped steps only creep towards a
/// solution that does not exist: the edge goes there at once (the features merge, or the
/// zone reaches the end). Returns the shift to apply instead of `damped`.
fn peel_closing(structure: &Structure, feature: usize, which: Which, full: f64, damped: f64, length: f64) -> f64 {
    let f = &structure.features;
    match which {
        Which::Start if full < 0.0 => {
            let limit = feature.checked_sub(1).map_or(0.0, |k| f[k].end());
            let start = f[feature].start();
            if start + full <= limit {
                limit - start
            } else {
                damped
            }
        }
        Which::End if full > 0.0 => {
            let limit = f.get(feature + 1).map_or(length, |g| g.start());
            let end = f[feature].end();
            if end + full >= limit {
                limit - end
            } else {
                damped
            }
        }
        _ => damped,
    }
}

#[cfg(test)]
mod tests {
    use crate::beam::{Shape, ShapeSolver, SolverOptions};
    use crate::robot::Robot;

    /// Along the gait ramp the end zone shrinks to a tip between two sub-steps: the warm
    /// search must find the tip itself instead of restarting cold.
    #[test]
    fn warm_start_contracts_a_vanishing_end_zone() {
        let robot = Robot::default_robot();
        let at = |a: f64| robot.problem(&[520.0, 520.0 * a, -1500.0 * a, 520.0 * a, 0.0]).unwrap();
        let mut solver = ShapeSolver::new(SolverOptions::default()).unwrap();
        let mut shape = Shape::default();
        solver.solve_into(&at(0.625), &mut shape).unwrap();
        assert!(shape.contacts().last().is_some_and(|c| c.end - c.start > 1e-3), "starts with an end zone");
        solver.solve_into(&at(0.5), &mut shape).unwrap();
        let stats = shape.stats();
        assert!(stats.warm && !stats.restarted && !stats.approximate, "{stats:?}");
        let tip = *shape.contacts().last().unwrap();
        assert!(tip.end - tip.start == 0.0 && (tip.end - shape.length()).abs() < 1e-12, "{tip:?}");
    }
}
