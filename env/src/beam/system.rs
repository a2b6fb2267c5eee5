//! The linear system of one contact state: assembly, the prescribed unknowns, the
//! factorisation, the solution and the reactions.
//!
//! Unknowns are interleaved `(w₀, θ₀, w₁, θ₁, …)`. A tip contact prescribes the height, a
//! clamped contact height and slope; so do bilateral supports. An element between two
//! clamped ground nodes lies on the ground: its weight goes straight into the ground (a
//! distributed reaction), so the nodal multipliers are the *concentrated* reactions — point
//! forces and couples — which is what contact placement reads.

use super::element;
use super::mesh::{Node, NodeContact, Side};
use super::problem::{ShapeProblem, SupportKind};
use crate::math::banded::{BandedMatrix, SingularPivot};
use crate::math::poly::Quartic;

/// How contacts are represented in a solve.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ContactModel {
    /// Every contact only prescribes the height (the classic nodal obstacle problem, a
    /// convex QP); used to find the contact structure from a cold start.
    Pinned,
    /// Interior contacts are clamped and elements between clamped ground nodes rest on the
    /// ground; used to place contacts exactly.
    Clamped,
}

/// Per-element data of the current mesh.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ElementData {
    /// Index of the problem cell it lies in.
    pub cell: usize,
    /// Length (m).
    pub h: f64,
    /// Bending stiffness (N·m²).
    pub ei: f64,
    /// Free curvature (1/m).
    pub kappa: f64,
    /// Downward load (N/m) of the beam.
    pub q: f64,
    /// `Some(side)` when the element lies on that obstacle (both ends clamped to it).
    pub resting: Option<Side>,
}

/// Reusable buffers for assembling and solving one contact state.
#[derive(Clone, Debug, Default)]
pub struct System {
    matrix: BandedMatrix,
    original: BandedMatrix,
    rhs: Vec<f64>,
    rhs_original: Vec<f64>,
    fixed: Vec<bool>,
    /// Nodal unknowns of the last solve.
    pub u: Vec<f64>,
    /// Element data of the last assembly.
    pub elements: Vec<ElementData>,
    /// Exact local shape of each element in the last solve.
    polys: Vec<Quartic>,
    /// Number of factorisations since creation (a cost counter).
    pub factorizations: u64,
    /// True when the held assembly used the pinned model (it is then independent of the
    /// contact states).
    pinned_assembly: bool,
}

/// Relative pivot threshold below which the system counts as singular.
const PIVOT_TOL: f64 = 1e-13;

impl System {
    /// Assembles, prescribes, factors and solves for the node states in `nodes`.
    pub fn solve(&mut self, problem: &ShapeProblem, nodes: &[Node], model: ContactModel) -> Result<(), SingularPivot> {
        self.assemble(problem, nodes, model);
        self.matrix.clone_from(&self.original);
        self.rhs.clone_from(&self.rhs_original);
        self.pinned_assembly = model == ContactModel::Pinned;
        self.constrain_and_solve(nodes, model)
    }

    /// The stiffness and load of `nodes` before any unknown is prescribed, into
    /// `self.original` and `self.rhs_original`, and the element data.
    fn assemble(&mut self, problem: &ShapeProblem, nodes: &[Node], model: ContactModel) {
        let n = 2 * nodes.len();
        self.original.reset(n);
        self.rhs_original.clear();
        self.rhs_original.resize(n, 0.0);
        self.elements.clear();
        // Element middles increase along the beam: walk the cells instead of searching.
        let cells = &problem.cells[..];
        let last_cell = cells.len() - 1;
        let mut cell = 0;
        let clamped = model == ContactModel::Clamped;
        for (e, pair) in nodes.windows(2).enumerate() {
            let (a, b) = (&pair[0], &pair[1]);
            let h = b.s - a.s;
            let mid = 0.5 * (a.s + b.s);
            while cell < last_cell && cells[cell].end <= mid {
                cell += 1;
            }
            let c = &cells[cell];
            // Only the ground can carry a flat zone: a beam pressed flat against a roof would
            // need the roof to pull on it to hold its weight.
            let on_ground = |n: &Node| n.contact == NodeContact::Clamped(Side::Ground);
            let resting = (clamped && on_ground(a) && on_ground(b)).then_some(Side::Ground);
            let data = ElementData { cell, h, ei: c.stiffness, kappa: c.curvature, q: c.load, resting };
            self.elements.push(data);
            self.original.add_block4(2 * e, &element::stiffness(data.ei, h));
            // A resting element hands its weight to the obstacle directly.
            let q = if resting.is_some() { 0.0 } else { data.q };
            let f = element::load(data.ei, data.kappa, q, h);
            let r: &mut [f64; 4] = (&mut self.rhs_original[2 * e..2 * e + 4]).try_into().expect("four unknowns");
            for (ri, fi) in r.iter_mut().zip(f) {
                *ri += fi;
            }
        }
        for (r, node) in self.rhs_original.chunks_exact_mut(2).zip(nodes) {
            r[0] -= node.force_down;
            r[1] += node.couple_ccw;
        }
    }

    /// [`System::solve`] after a change of contact states only: the same problem and node
    /// positions as the last solve. With the pinned model the assembly does not depend on
    /// the contacts and is reused; otherwise this is a full solve.
    pub fn solve_contacts(
        &mut self,
        problem: &ShapeProblem,
        nodes: &[Node],
        model: ContactModel,
    ) -> Result<(), SingularPivot> {
        if !(model == ContactModel::Pinned && self.pinned_assembly && self.original.len() == 2 * nodes.len()) {
            return self.solve(problem, nodes, model);
        }
        self.matrix.clone_from(&self.original);
        self.rhs.clone_from(&self.rhs_original);
        self.constrain_and_solve(nodes, model)
    }

    /// Prescribes the supported and touching unknowns of the assembled system, factors and
    /// solves it.
    fn constrain_and_solve(&mut self, nodes: &[Node], model: ContactModel) -> Result<(), SingularPivot> {
        let n = 2 * nodes.len();
        self.fixed.clear();
        self.fixed.resize(n, false);
        for (i, node) in nodes.iter().enumerate() {
            let (w, t) = (2 * i, 2 * i + 1);
            if let Some(sp) = node.support {
                self.fix(w, sp.height);
                if sp.kind == SupportKind::Clamped {
                    self.fix(t, sp.slope);
                }
                continue;
            }
            match node.contact {
                NodeContact::Free => {}
                NodeContact::Clamped(side) => {
                    let (g, dg) = node.obstacle(side);
                    self.fix(w, g);
                    if model == ContactModel::Clamped {
                        self.fix(t, dg);
                    }
                }
                NodeContact::Pinned(side) => self.fix(w, node.obstacle(side).0),
            }
        }
        self.factorizations += 1;
        self.matrix.factor(PIVOT_TOL)?;
        self.u.clone_from(&self.rhs);
        self.matrix.solve(&mut self.u);
        self.polys.clear();
        let element_unknowns = self.u.windows(4).step_by(2);
        self.polys.extend(self.elements.iter().zip(element_unknowns).map(|(d, u)| {
            let r = if d.resting.is_some() { 0.0 } else { d.q / d.ei };
            element::local_shape(&[u[0], u[1], u[2], u[3]], d.h, r)
        }));
        Ok(())
    }

    fn fix(&mut self, dof: usize, value: f64) {
        self.fixed[dof] = true;
        self.matrix.fix(dof, value, &mut self.rhs);
    }

    /// True when unknown `dof` was prescribed in the last solve.
    pub fn is_fixed(&self, dof: usize) -> bool {
        self.fixed[dof]
    }

    /// The generalised reaction on unknown `dof`: the force (N, upward) on a height, the
    /// couple (N·m, counter-clockwise) on a slope. Zero on unknowns that were not prescribed
    /// (up to round-off).
    pub fn reaction(&self, dof: usize) -> f64 {
        self.original.row_dot(dof, &self.u) - self.rhs_original[dof]
    }

    /// Nodal unknowns `(w_a, θ_a, w_b, θ_b)` of element `e`.
    #[inline]
    pub fn element_unknowns(&self, e: usize) -> [f64; 4] {
        let u = &self.u[2 * e..2 * e + 4];
        [u[0], u[1], u[2], u[3]]
    }

    /// Exact local shape of element `e` in the last solve (no bubble on resting elements).
    #[inline]
    pub fn element_shape(&self, e: usize) -> Quartic {
        self.polys[e]
    }

    /// Solves `K_reduced x = b` with the current factorisation, for sensitivities.
    /// `b` must be zero on prescribed unknowns.
    pub fn solve_again(&self, b: &mut [f64]) {
        self.matrix.solve(b);
    }

    /// Forward substitution `b ← L⁻¹ b` with the current factorisation, for `b` zero before
    /// `first` and on prescribed unknowns (see [`System::inverse_form`]).
    pub fn project(&self, b: &mut [f64], first: usize) {
        self.matrix.forward_from(b, first);
    }

    /// `aᵀ K_reduced⁻¹ c` from the projections `y = L⁻¹ a`, `z = L⁻¹ c` of
    /// [`System::project`], both zero before `first`.
    pub fn inverse_form(&self, y: &[f64], z: &[f64], first: usize) -> f64 {
        self.matrix.weighted_dot(y, z, first)
    }

    /// Entry `(i, j)` of the assembled stiffness before any unknown was prescribed.
    pub fn stiffness(&self, i: usize, j: usize) -> f64 {
        self.original.get(i, j)
    }

    /// Number of unknowns.
    pub fn len(&self) -> usize {
        self.u.len()
    }
}
