//! The discrete equilibrium equations and their Newton linearisation.
//!
//! Unknowns: the angle `θ_e` and shear `V_e` of every segment, the height `y_j` of every
//! node, and at a node with a tangent-point contact the reaction `μ_j`. They are ordered
//! node by node, `y_j, [μ_j], θ_j, V_j`, which keeps the symmetric indefinite KKT matrix
//! inside a band of half-width 4.
//!
//! The discrete Lagrangian is
//! `Σ_j [½ A_j c_j² − K_j c_j] + Σ_j (W_j + F_j) y_j − Σ_j C_j α_j
//!  − Σ_e V_e (y_{e+1} − y_e − h_e sin θ_e) − Σ_j λ_j (y_j − g_j) − Σ_j μ_j (y_j − g_j + m_j)`
//! with the nodal curvature `c_j = (θ_j − θ_{j−1})/ĥ_j` over the dual cell of length `ĥ_j`,
//! `A_j = ∫ EI`, `K_j = ∫ EI κ` over that cell (exact for piecewise-constant sections),
//! trapezoid weights `W_j`, node tangents `α_j` and the tangent-point gaps `m_j`
//! ([`super::element::vertex`]). No horizontal force appears: loads and (frictionless,
//! vertical) reactions are all vertical, so the internal force is the shear `V` alone.

use super::band::{BandLu, Singular};
use super::element::{tangent, vertex_gap};
use super::mesh::Mesh;

/// How a node's height row is treated.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum NodeRow {
    /// Free: the vertical force balance of the node.
    Free,
    /// Held at `target` (a ground contact or a support): identity row; the reaction follows
    /// from the force balance afterwards.
    Held(f64),
    /// On a penalty spring of stiffness `k` (N/m) against the ground at `ground`.
    Spring { k: f64, ground: f64 },
}

/// The iterate: everything the Newton system updates.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct State {
    /// Tangent angle of every segment, at its midpoint (rad).
    pub theta: Vec<f64>,
    /// Height of every node (m).
    pub y: Vec<f64>,
    /// Shear per segment (N): the net upward external force on the rod left of it.
    pub shear: Vec<f64>,
    /// Tangent-point reaction at each node (N), `Some` when that contact is active.
    pub vertex: Vec<Option<f64>>,
}

/// Per-node ground data, lagged: heights and slope angles at the current horizontal positions.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct GroundAt {
    /// Ground height under node `j` (m).
    pub height: Vec<f64>,
    /// Ground slope angle under node `j` (rad).
    pub angle: Vec<f64>,
}

/// Reusable buffers of the linear solve.
#[derive(Clone, Debug, Default)]
pub struct Workspace {
    pub(crate) lu: BandLu,
    pub(crate) rhs: Vec<f64>,
    pub(crate) base: Vec<usize>,
}

/// The Newton correction, unpacked.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Step {
    /// Segment angle corrections.
    pub theta: Vec<f64>,
    /// Height corrections.
    pub y: Vec<f64>,
    /// Shear corrections.
    pub shear: Vec<f64>,
    /// Tangent-point reaction corrections (zero where inactive).
    pub vertex: Vec<f64>,
}

/// Half-bandwidth of the Newton matrix with the node-by-node ordering.
const BAND: usize = 4;

/// What a node's prescribed angle does: a clamp fixes the tangent at the node.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum NodeAngle {
    /// Not prescribed (free end or interior node).
    Free,
    /// Tangent prescribed (rad): a clamp.
    Clamped(f64),
}

/// Pivots of the Newton matrix's LU below this (relative) mean a singular system: a rigid
/// motion nothing holds.
const PIVOT_TOLERANCE: f64 = 1e-14;

/// Where the Newton system is linearised: the mesh, the iterate, and how each node is held.
#[derive(Clone, Copy, Debug)]
pub struct Linearization<'a> {
    /// The mesh.
    pub mesh: &'a Mesh,
    /// The iterate.
    pub state: &'a State,
    /// How each node's height row is treated.
    pub rows: &'a [NodeRow],
    /// Which nodes are clamped.
    pub angles: &'a [NodeAngle],
    /// The first segment angle, fixed (`Some(θ₀)`) for a rod that nothing else orients.
    pub gauge: Option<f64>,
    /// The ground under the nodes.
    pub ground: &'a GroundAt,
}

/// Positions of the unknowns of each node in the node-by-node ordering.
struct Layout<'a> {
    base: &'a [usize],
    vertex: &'a [Option<f64>],
}

impl Layout<'_> {
    /// The height `y_j`.
    fn y(&self, j: usize) -> usize {
        self.base[j]
    }
    /// The tangent-point reaction `μ_j` (only where it is active).
    fn mu(&self, j: usize) -> usize {
        self.base[j] + 1
    }
    /// The angle `θ_j` of the segment after node `j`.
    fn theta(&self, j: usize) -> usize {
        self.base[j] + 1 + usize::from(self.vertex[j].is_some())
    }
    /// The shear `V_j` of the segment after node `j`.
    fn shear(&self, j: usize) -> usize {
        self.theta(j) + 1
    }
}

/// Assembles and solves the Newton system at `at` into `step`.
pub fn newton_step(at: &Linearization<'_>, ws: &mut Workspace, step: &mut Step) -> Result<(), Singular> {
    assemble(at, ws);
    ws.lu.factor(PIVOT_TOLERANCE)?;
    ws.lu.solve(&mut ws.rhs);
    let (mesh, state) = (at.mesh, at.state);
    let (n, ne, r, base) = (mesh.nodes(), mesh.nodes() - 1, &ws.rhs, &ws.base);
    step.theta.clear();
    step.y.clear();
    step.shear.clear();
    step.vertex.clear();
    for j in 0..n {
        let m = usize::from(state.vertex[j].is_some());
        step.y.push(r[base[j]]);
        step.vertex.push(if m == 1 { r[base[j] + 1] } else { 0.0 });
        if j < ne {
            step.theta.push(r[base[j] + 1 + m]);
            step.shear.push(r[base[j] + 2 + m]);
        }
    }
    Ok(())
}

/// Fills `ws` with the Newton matrix (the Jacobian of the residual) and the right-hand side
/// `−R` at `at`, unknowns ordered as in the module documentation.
pub fn assemble(at: &Linearization<'_>, ws: &mut Workspace) {
    let (mesh, state) = (at.mesh, at.state);
    let n = mesh.nodes();
    let ne = n - 1;
    ws.base.clear();
    let mut next = 0;
    for j in 0..n {
        ws.base.push(next);
        next += 1 + usize::from(state.vertex[j].is_some()) + if j < ne { 2 } else { 0 };
    }
    let size = next;
    ws.lu.reset(size, BAND, BAND);
    ws.rhs.clear();
    ws.rhs.resize(size, 0.0);
    let Workspace { lu, rhs: r, base } = ws;
    let idx = Layout { base, vertex: &state.vertex };
    // `r` accumulates the residual R; the right-hand side is −R.
    for e in 0..ne {
        add_segment(at, &idx, e, lu, r);
    }
    for j in 0..n {
        r[idx.y(j)] += mesh.nodal_weight(j) + mesh.force[j];
        match at.angles[j] {
            NodeAngle::Clamped(tc) => add_clamp(at, &idx, j, tc, lu, r),
            NodeAngle::Free => add_bending(at, &idx, j, lu, r),
        }
        if let Some(mu) = state.vertex[j] {
            add_tangent_point(at, &idx, j, mu, lu, r);
        }
    }
    for v in r.iter_mut() {
        *v = -*v;
    }
    for j in 0..n {
        let y = idx.y(j);
        match at.rows[j] {
            NodeRow::Free => {}
            NodeRow::Held(target) => {
                lu.set_identity_row(y);
                r[y] = target - state.y[j];
            }
            NodeRow::Spring { k, ground } => {
                // Energy ½ k (y − ground)² while penetrating: reaction −k·gap.
                r[y] -= k * (state.y[j] - ground);
                lu.add(y, y, k);
            }
        }
    }
    if let Some(t0) = at.gauge {
        lu.set_identity_row(idx.theta(0));
        r[idx.theta(0)] = t0 - state.theta[0];
    }
}

/// Segment `e`: its shear's work on the angle and the arc-rise constraint tying the heights
/// of its two nodes to its angle.
fn add_segment(at: &Linearization<'_>, idx: &Layout<'_>, e: usize, lu: &mut BandLu, r: &mut [f64]) {
    let (mesh, state) = (at.mesh, at.state);
    let el = &mesh.elements[e];
    let (t, v, ya, yb) = (idx.theta(e), idx.shear(e), idx.y(e), idx.y(e + 1));
    let (s, c) = state.theta[e].sin_cos();
    let shear = state.shear[e];
    r[t] += shear * el.h * c;
    lu.add(t, t, -shear * el.h * s);
    lu.add(t, v, el.h * c);
    lu.add(v, t, el.h * c);
    r[v] = -(state.y[e + 1] - state.y[e] - el.h * s);
    r[ya] += shear;
    r[yb] -= shear;
    lu.add(v, ya, 1.0);
    lu.add(ya, v, 1.0);
    lu.add(v, yb, -1.0);
    lu.add(yb, v, -1.0);
}

/// A clamp at node `j` holding the tangent at `tc`: the half segments beside it bend
/// between the clamp and their midpoint angles.
fn add_clamp(at: &Linearization<'_>, idx: &Layout<'_>, j: usize, tc: f64, lu: &mut BandLu, r: &mut [f64]) {
    let (mesh, state) = (at.mesh, at.state);
    let ne = mesh.nodes() - 1;
    if j > 0 {
        let el = &mesh.elements[j - 1];
        let t = idx.theta(j - 1);
        let curv = (tc - state.theta[j - 1]) / (0.5 * el.h);
        r[t] -= el.stiffness * (curv - el.curvature);
        lu.add(t, t, 2.0 * el.stiffness / el.h);
    }
    if j < ne {
        let el = &mesh.elements[j];
        let t = idx.theta(j);
        let curv = (state.theta[j] - tc) / (0.5 * el.h);
        r[t] += el.stiffness * (curv - el.curvature);
        lu.add(t, t, 2.0 * el.stiffness / el.h);
    }
}

/// A free node `j`: the bending moment of its dual cell, and a point couple acting on its
/// tangent.
fn add_bending(at: &Linearization<'_>, idx: &Layout<'_>, j: usize, lu: &mut BandLu, r: &mut [f64]) {
    let (mesh, state) = (at.mesh, at.state);
    let ne = mesh.nodes() - 1;
    if j > 0 && j < ne {
        let nd = &mesh.dual[j];
        let (tl, tr) = (idx.theta(j - 1), idx.theta(j));
        let moment = nd.stiffness * (state.theta[j] - state.theta[j - 1]) / nd.length - nd.moment;
        let k = nd.stiffness / nd.length;
        r[tl] -= moment;
        r[tr] += moment;
        lu.add(tl, tl, k);
        lu.add(tl, tr, -k);
        lu.add(tr, tl, -k);
        lu.add(tr, tr, k);
    }
    // Couples act on the node tangent α_j (linear in the two angles).
    let cpl = mesh.couple[j];
    if cpl != 0.0 {
        if j == 0 {
            r[idx.theta(0)] -= cpl;
        } else if j == ne {
            r[idx.theta(ne - 1)] -= cpl;
        } else {
            let a = tangent(&mesh.dual[j], [state.theta[j - 1], state.theta[j]]);
            r[idx.theta(j - 1)] -= cpl * a.g[0];
            r[idx.theta(j)] -= cpl * a.g[1];
        }
    }
}

/// The active tangent-point contact of node `j` with reaction `mu`: its gap constraint and
/// the reaction's work on the two angles and the height.
fn add_tangent_point(at: &Linearization<'_>, idx: &Layout<'_>, j: usize, mu: f64, lu: &mut BandLu, r: &mut [f64]) {
    let (mesh, state) = (at.mesh, at.state);
    let nd = &mesh.dual[j];
    let (tl, tr, m, y) = (idx.theta(j - 1), idx.theta(j), idx.mu(j), idx.y(j));
    let gap = vertex_gap(nd, [state.theta[j - 1], state.theta[j]], at.ground.angle[j]);
    let angles = [tl, tr];
    for a in 0..2 {
        r[angles[a]] -= mu * gap.g[a];
        for b in 0..2 {
            lu.add(angles[a], angles[b], -mu * gap.h[a][b]);
        }
        lu.add(angles[a], m, -gap.g[a]);
        lu.add(m, angles[a], -gap.g[a]);
    }
    r[y] -= mu;
    lu.add(y, m, -1.0);
    lu.add(m, y, -1.0);
    r[m] = -(state.y[j] - at.ground.height[j] + gap.v);
}

/// The upward reaction a node's force balance requires (N): what a held node's support or
/// ground contact pushes with. Exact for any iterate: the height row is linear in the forces.
pub fn node_reaction(mesh: &Mesh, state: &State, j: usize) -> f64 {
    let ne = mesh.elements.len();
    let left = if j > 0 { state.shear[j - 1] } else { 0.0 };
    let right = if j < ne { state.shear[j] } else { 0.0 };
    mesh.nodal_weight(j) + mesh.force[j] - left + right - state.vertex[j].unwrap_or(0.0)
}
