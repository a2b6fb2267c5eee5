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
        let max_step = self.options.structure_element;
        let mut previous = structure.clone();
        let mut previous_residual = f64::INFINITY;
        let mut scale: f64 = 1.0;
        let mut backtracks = 0;
        // If Newton stalls with every predicted shift below the feature height, the contacts
        // are where the shape can tell (a stalled micro-structure, far below any effect).
        let mut last_shift = f64::INFINITY;
        let mut squeezed_before = false;
        let stalled = |last_shift: f64, stats: &mut SolveStats| {
            stats.residual_shift = last_shift;
            Ok(last_shift <= tol.feature_height)
        };
        for _ in 0..self.options.max_newton_iterations {
            stats.refinements += 1;
            build_mesh(problem, &self.base, structure, tol, &mut self.nodes, &mut self.mesh_scratch, &mut self.map);
            if self.system.solve(problem, &self.nodes, ContactModel::Clamped).is_err() {
                return Err(Error::NonConvergence("the contact structure leaves the beam unsupported".into()));
            }
            let r = self.newton.evaluate(structure, &self.map, &self.nodes, &self.system, tol, &self.jumps, self.peel);
            if self.options.trace {
                let us: Vec<String> = self
                    .newton
                    .unknowns
                    .iter()
                    .map(|u| format!("{}{:?}@{:.4}:{:.1e}", u.feature, u.which, self.nodes[u.node].s * 100.0, u.scaled))
                    .collect();
                eprintln!("    newton: residual {r:.3e} (scale {scale}) {}", us.join(" "));
            }
            if r <= 1.0 {
                stats.residual_shift = 0.0;
                return Ok(true);
            }
            if r > previous_residual && backtracks < BACKTRACKS {
                // No progress: go back and take half the step.
                backtracks += 1;
                scale *= 0.5;
                *structure = previous.clone();
                build_mesh(problem, &self.base, structure, tol, &mut self.nodes, &mut self.mesh_scratch, &mut self.map);
                if self.system.solve(problem, &self.nodes, ContactModel::Clamped).is_err() {
                    return Ok(false);
                }
                self.newton.evaluate(structure, &self.map, &self.nodes, &self.system, tol, &self.jumps, self.peel);
            } else if r > previous_residual {
                return stalled(last_shift, stats);
            } else {
                // Progress: widen the trust region again, gradually.
                previous_residual = r;
                previous.clone_from(structure);
                scale = (2.0 * scale).min(1.0);
                backtracks = 0;
            }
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
                return Ok(true);
            }
            last_shift = shifts.iter().fold(0.0f64, |m, d| m.max(d.abs()));
            let biggest = shifts.iter().fold(0.0f64, |m, d| m.max(d.abs()));
            let damp = scale * if biggest > max_step { max_step / biggest } else { 1.0 };
            let count = structure.features.len();
            let moved = self.move_features(problem, tol, structure, &shifts, damp);
            self.shifts = shifts;
            if !moved {
                return stalled(last_shift, stats);
            }
            // A zone Newton has squeezed to its shortest length twice running wants to vanish:
            // it becomes a point (a tip at a beam end), as the structure search would make it
            // after a stalled placement, without the futile backtracking in between.
            let squeezed_now = !self.squeezed.is_empty();
            if contract && squeezed_now && squeezed_before {
                self.contract_squeezed(problem.length, tol, structure);
            }
            squeezed_before = squeezed_now && !squeezed_before;
            if structure.features.len() != count {
                // Features merged: a new structure, whose residual is not comparable.
                previous_residual = f64::INFINITY;
                previous.clone_from(structure);
                scale = 1.0;
            }
        }
        stalled(last_shift, stats)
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
                eprintln!(
                    "    squeezed zone {:.4}-{:.4} cm becomes a point at {:.4}",
                    start * 100.0,
                    end * 100.0,
                    s * 100.0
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
