//! Newton's method on the contact positions of a fixed structure.
//!
//! Unknowns are the positions of the interior contact points and of the zone edges away from
//! the beam ends. Residuals: a point's slope mismatch `F = w' − g'` (zero at a tangent point)
//! and an edge's couple `C` less the couple an adhesive ground makes it carry (zero where
//! the beam lifts off smoothly, `±√(2 γ EI)` where it peels: [`super::peel`]).
//!
//! Moving a pinned point by `dp` moves its reaction `R`: a couple `R dp` on the beam there;
//! the point's own slope also changes by `(w'' − g'') dp`. Moving a zone edge by `dq` clamps
//! the beam flat where it was turning away at rate `a = w'' − g''` (a prescribed rotation
//! `−a dq`) and shifts the edge reaction, a couple `−R dq` taken by the clamp. Each Jacobian
//! column is the response of all residuals to one of these with the factorisation of the
//! current solve. Every unknown `i` both loads the beam along one sparse vector `v_i` (the unit
//! slope load `e_θ` at a point, the stiffness column `K(·, θ)` at an edge) and reads its
//! residual along the same vector, so the whole Jacobian comes from the matrix
//! `G = Vᵀ K⁻¹ V = (L⁻¹V)ᵀ D⁻¹ (L⁻¹V)`: one forward substitution per unknown, starting where
//! its `v_i` starts, and no back-substitution. Zone edges never grow across a jump in `EI κ`
//! (a flat zone cannot carry the couple that would need); they stop there.

use super::features::Feature;
use super::mesh::{Node, Side};
use super::placed::Placed;
use super::system::System;
use crate::math::dense;

/// Which position an unknown is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Which {
    /// The position of a contact point.
    Point,
    /// The start of a zone (lifted side before it).
    Start,
    /// The end of a zone (lifted side after it).
    End,
}

/// One position unknown.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Unknown {
    /// Index of the feature in the structure.
    pub feature: usize,
    /// Which of its positions.
    pub which: Which,
    /// Its node in the current mesh.
    pub node: usize,
    /// Residual: slope mismatch (points, rad) or couple less [`Unknown::target`] (edges, N·m).
    pub residual: f64,
    /// The couple an edge carries at equilibrium: the adhesion's peel couple, positive at a
    /// zone start, negative at its end (N·m; 0 for points and without adhesion).
    pub target: f64,
    /// Residual over its tolerance.
    pub scaled: f64,
    /// Point reaction, upward (N).
    pub reaction: f64,
    /// `w'' − g''` (points: mean of both sides; edges: lifted side) (1/m).
    pub bend: f64,
    /// Rotational stiffness of the lifted side at an edge (N·m/rad).
    pub stiffness: f64,
}

/// Buffers of the Newton iteration.
#[derive(Clone, Debug, Default)]
pub struct Newton {
    /// Unknowns of the last evaluation.
    pub unknowns: Vec<Unknown>,
    jac: Vec<f64>,
    step: Vec<f64>,
    /// `G = Vᵀ K⁻¹ V` of the last Jacobian (m × m).
    gram: Vec<f64>,
    /// `L⁻¹ v_j` of each unknown (stride: the system size), computed on demand.
    projections: Vec<f64>,
    /// Where each projection starts (`v_j` and `L⁻¹ v_j` are zero before); `usize::MAX`
    /// while not computed.
    projection_first: Vec<usize>,
    /// A copy of the Jacobian for the dense solve to overwrite (a reused buffer).
    scratch: Vec<f64>,
}

fn curvature(system: &System, e: usize, t: f64) -> f64 {
    let h = system.elements[e].h;
    system.element_shape(e).d2(t) / (h * h)
}

fn obstacle_curvature(nodes: &[Node], system: &System, e: usize, t: f64, side: Side) -> f64 {
    let h = system.elements[e].h;
    let ((ga, da), (gb, db)) = (nodes[e].obstacle(side), nodes[e + 1].obstacle(side));
    // No curvature without an obstacle, nor along a level stretch of one (the common flat
    // ground): the Hermite interpolant of equal heights and zero slopes is that constant.
    if !ga.is_finite() || !gb.is_finite() || (ga == gb && da == 0.0 && db == 0.0) {
        return 0.0;
    }
    super::element::local_shape(&[ga, da, gb, db], h, 0.0).d2(t) / (h * h)
}

/// `w'' − g''` of element `e` at its end next to node `node`.
pub fn bend_at(nodes: &[Node], system: &System, e: usize, node: usize, side: Side) -> f64 {
    let t = if e == node { 0.0 } else { 1.0 };
    curvature(system, e, t) - obstacle_curvature(nodes, system, e, t, side)
}

impl Newton {
    /// Collects the unknowns and residuals of the placed and solved structure; returns the
    /// largest scaled residual (≤ 1 means converged).
    pub fn evaluate(&mut self, placed: &Placed<'_>) -> f64 {
        self.unknowns.clear();
        self.projection_first.clear();
        let last = placed.last();
        for (fi, (f, &(first, end))) in placed.structure.features.iter().zip(placed.map).enumerate() {
            match *f {
                // A tip has no position to find.
                Feature::Point { side, .. } if first != 0 && first != last => self.push_point(placed, fi, first, side),
                Feature::Point { .. } => {}
                Feature::Zone { .. } => {
                    for (which, i, lifted_el) in [(Which::Start, first, first.wrapping_sub(1)), (Which::End, end, end)]
                    {
                        let at_end = (which == Which::Start && i == 0) || (which == Which::End && i == last);
                        if !at_end {
                            self.push_edge(placed, fi, which, i, lifted_el);
                        }
                    }
                }
            }
        }
        self.unknowns.iter().fold(0.0, |m, u| m.max(u.scaled))
    }

    /// The unknown of the interior contact point of feature `fi` at node `i`.
    fn push_point(&mut self, placed: &Placed<'_>, fi: usize, i: usize, side: Side) {
        let (nodes, system) = (placed.nodes, placed.system);
        let length = nodes[placed.last()].s;
        let residual = system.u[2 * i + 1] - nodes[i].obstacle(side).1;
        let bend = 0.5 * (bend_at(nodes, system, i - 1, i, side) + bend_at(nodes, system, i, i, side));
        // The point is at most |F| / (w'' − g'') from its place (J ≥ w'' − g'').
        let reach = (bend * side.sign()).max(1.0 / length);
        self.unknowns.push(Unknown {
            feature: fi,
            which: Which::Point,
            node: i,
            residual,
            scaled: residual.abs() / reach / placed.tol.position,
            target: 0.0,
            reaction: system.reaction(2 * i),
            bend,
            stiffness: 0.0,
        });
    }

    /// The unknown of zone edge `which` of feature `fi` at node `i`, next to the lifted
    /// element `lifted_el`, unless it is held at a jump in `EI κ`.
    fn push_edge(&mut self, placed: &Placed<'_>, fi: usize, which: Which, i: usize, lifted_el: usize) {
        let (nodes, system, tol, peel) = (placed.nodes, placed.system, placed.tol, placed.peel);
        let inward = if which == Which::Start { 1.0 } else { -1.0 };
        let target = if peel.is_off() { 0.0 } else { inward * peel.couple(system.elements[lifted_el].ei) };
        let residual = system.reaction(2 * i + 1) - target;
        // An edge held at a jump in EIκ by a couple pushing it outward cannot move: that
        // couple is a matter for the structure, not for Newton.
        if placed.jump_at(nodes[i].s) && residual * inward < 0.0 {
            return;
        }
        let reaction = system.reaction(2 * i);
        let bend = bend_at(nodes, system, lifted_el, i, Side::Ground);
        let j = self.unknowns.len();
        self.unknowns.push(Unknown {
            feature: fi,
            which,
            node: i,
            residual,
            scaled: 0.0,
            target,
            reaction,
            bend,
            stiffness: f64::NAN,
        });
        // The edge's stiffness costs a forward substitution: only when it matters (the
        // Jacobian computes it later if another unknown needs a step).
        if residual.abs() > tol.couple {
            let k = self.edge_stiffness(j, system);
            let jac = (reaction + k * bend).max(reaction.abs()).max(tol.force);
            self.unknowns[j].stiffness = k;
            self.unknowns[j].scaled = residual.abs() / jac / tol.position;
        }
    }

    /// Response of the free nodal unknowns to a unit move of unknown `j`, into `out`: for a
    /// point the couple `R` at its slope, for an edge the prescribed rotation `−a` at its
    /// (fixed) slope, whose own change is not included in `out`.
    pub fn move_response(&self, j: usize, system: &System, out: &mut Vec<f64>) {
        let u = self.unknowns[j];
        let theta = 2 * u.node + 1;
        if u.which == Which::Point {
            out.clear();
            out.resize(system.len(), 0.0);
            out[theta] = u.reaction;
            system.solve_again(out);
        } else {
            unit_rotation_response(system, theta, out);
            for v in out.iter_mut() {
                *v *= -u.bend;
            }
        }
    }

    /// Change of residual `i` for the free-unknown change `du`, with load change `df` (the
    /// couple at an edge is `(K u − f)` at its slope).
    pub fn residual_change(&self, i: usize, system: &System, du: &[f64], df_at_slope: f64) -> f64 {
        let u = self.unknowns[i];
        let theta = 2 * u.node + 1;
        match u.which {
            Which::Point => du[theta],
            _ => reaction_change(system, theta, du) - df_at_slope,
        }
    }

    /// Fills the Jacobian of the residuals with respect to the positions (row-major, m × m).
    pub fn jacobian(&mut self, system: &System) -> &[f64] {
        let m = self.unknowns.len();
        for j in 0..m {
            let u = self.unknowns[j];
            if u.which != Which::Point && u.stiffness.is_nan() {
                self.unknowns[j].stiffness = self.edge_stiffness(j, system);
            } else {
                self.project(j, system);
            }
        }
        self.gram.clear();
        self.gram.resize(m * m, 0.0);
        for i in 0..m {
            for j in i..m {
                let g = self.inverse_form(i, j, system);
                self.gram[i * m + j] = g;
                self.gram[j * m + i] = g;
            }
        }
        self.jac.clear();
        self.jac.resize(m * m, 0.0);
        for j in 0..m {
            let uj = self.unknowns[j];
            let theta_j = 2 * uj.node + 1;
            // Column j is the response `scale K⁻¹ v_j` read along each v_i: the point's
            // reaction turned into a couple, or the edge's prescribed rotation −a against the
            // stiffness column −K(·, θ).
            let scale = if uj.which == Which::Point { uj.reaction } else { uj.bend };
            for i in 0..m {
                let ui = self.unknowns[i];
                let theta_i = 2 * ui.node + 1;
                let g = scale * self.gram[i * m + j];
                self.jac[i * m + j] = match ui.which {
                    Which::Point => g + if i == j { ui.bend } else { 0.0 },
                    _ if i == j => -(uj.reaction + uj.stiffness * uj.bend),
                    _ => {
                        let edge_j = uj.which != Which::Point;
                        if edge_j && theta_i.abs_diff(theta_j) <= 3 && lifted_between(system, ui.node, uj.node) {
                            g - uj.bend * system.stiffness(theta_i, theta_j)
                        } else {
                            g
                        }
                    }
                };
            }
        }
        &self.jac
    }

    /// `v_iᵀ K⁻¹ v_j` from the projections of unknowns `i` and `j` (both computed).
    fn inverse_form(&self, i: usize, j: usize, system: &System) -> f64 {
        let n = system.len();
        let first = self.projection_first[i].max(self.projection_first[j]);
        let (yi, yj) = (&self.projections[i * n..(i + 1) * n], &self.projections[j * n..(j + 1) * n]);
        system.inverse_form(yi, yj, first)
    }

    /// Computes `L⁻¹ v_j` of unknown `j` unless done already.
    fn project(&mut self, j: usize, system: &System) {
        let n = system.len();
        if self.projection_first.len() <= j {
            self.projection_first.resize(j + 1, usize::MAX);
        }
        if self.projection_first[j] != usize::MAX {
            return;
        }
        if self.projections.len() < (j + 1) * n {
            self.projections.resize((j + 1) * n, 0.0);
        }
        let u = self.unknowns[j];
        let theta = 2 * u.node + 1;
        let y = &mut self.projections[j * n..(j + 1) * n];
        let first = if u.which == Which::Point {
            y[theta] = 1.0;
            theta
        } else {
            let (lo, hi) = (theta.saturating_sub(3), (theta + 3).min(n - 1));
            let mut first = theta;
            for (k, yk) in y.iter_mut().enumerate().take(hi + 1).skip(lo) {
                let free = k != theta && !system.is_fixed(k);
                *yk = if free { system.stiffness(k, theta) } else { 0.0 };
                if free {
                    first = first.min(k);
                }
            }
            first
        };
        // Zero after the vector's own entries; before `first` nothing is read.
        let end = if u.which == Which::Point { theta + 1 } else { (theta + 4).min(n) };
        y[end..].fill(0.0);
        system.project(y, first);
        self.projection_first[j] = first;
    }

    /// Rotational stiffness of the lifted side at edge unknown `j`: the couple needed per
    /// unit rotation there, everything else held — the lifted element's own `4 EI / h` less
    /// what the free beam gives back, `v_jᵀ K⁻¹ v_j`.
    fn edge_stiffness(&mut self, j: usize, system: &System) -> f64 {
        self.project(j, system);
        let u = self.unknowns[j];
        let lifted_el = if u.which == Which::Start { u.node.wrapping_sub(1) } else { u.node };
        let mut k = -self.inverse_form(j, j, system);
        if let Some(d) = system.elements.get(lifted_el) {
            if d.resting.is_none() {
                k += 4.0 * d.ei / d.h;
            }
        }
        k.max(0.0)
    }

    /// The Newton shifts of the unknowns (m), undamped, written to `out` in unknown order.
    pub fn shifts(&mut self, system: &System, out: &mut Vec<f64>) {
        let m = self.unknowns.len();
        out.clear();
        if m == 0 {
            return;
        }
        self.jacobian(system);
        self.step.clear();
        self.step.extend(self.unknowns.iter().map(|u| -u.residual));
        self.scratch.clone_from(&self.jac);
        if !dense::solve_in_place(&mut self.scratch, &mut self.step, m) {
            for (i, u) in self.unknowns.iter().enumerate() {
                let d = self.jac[i * m + i];
                self.step[i] = if d != 0.0 { -u.residual / d } else { 0.0 };
            }
        }
        out.extend_from_slice(&self.step);
    }
}

/// Response of the free unknowns to a unit rotation prescribed at the fixed unknown `dof`.
fn unit_rotation_response(system: &System, dof: usize, out: &mut Vec<f64>) {
    let n = system.len();
    out.clear();
    out.resize(n, 0.0);
    let (lo, hi) = (dof.saturating_sub(3), (dof + 3).min(n - 1));
    for j in lo..=hi {
        if j != dof && !system.is_fixed(j) {
            out[j] = -system.stiffness(j, dof);
        }
    }
    system.solve_again(out);
}

/// Change of the reaction at the fixed unknown `dof` caused by free-unknown changes `du`.
fn reaction_change(system: &System, dof: usize, du: &[f64]) -> f64 {
    let n = system.len();
    let (lo, hi) = (dof.saturating_sub(3), (dof + 3).min(n - 1));
    let mut v = 0.0;
    for j in lo..=hi {
        if j != dof && !system.is_fixed(j) {
            v += system.stiffness(dof, j) * du[j];
        }
    }
    v
}

fn lifted_between(system: &System, a: usize, b: usize) -> bool {
    let (lo, hi) = if a < b { (a, b) } else { (b, a) };
    hi == lo + 1 && system.elements[lo].resting.is_none()
}
