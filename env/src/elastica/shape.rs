//! The solved elastica: nodes, their tangents, contacts and reactions, and the smooth
//! curve through them.

use super::element::{hermite, hermite_slope, hermite_stationary, tangent, vertex};
use super::mesh::Mesh;
use super::system::{node_reaction, GroundAt, NodeAngle, State};

/// A stationary point of a segment's curve is a maximum when the curve still rises this
/// far (of the segment) before it.
const MAXIMUM_PROBE: f64 = 1e-6;

/// What a node is doing at the solution.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub(crate) enum NodeStatus {
    /// Above the ground.
    Free,
    /// On the ground (hard contact).
    Contact,
    /// Touching the ground at the lowest point of its arc, next to the node.
    Vertex,
    /// Held by a bilateral support.
    Support,
}

/// A point reaction of the solution.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Reaction {
    /// Where it acts (m of arc length).
    pub s: f64,
    /// Upward force (N); negative only for a bilateral support that pulls down.
    pub force: f64,
    /// True for a ground contact, false for a support.
    pub ground: bool,
}

/// The equilibrium shape of the geometrically exact rod at the mesh nodes (positions and
/// tangent angles), with a C¹ curve through them for queries between nodes (cubic Hermite
/// in arc length on each segment, matching the nodal positions and tangents). `x` is the
/// horizontal distance from the back end (`x(0) = 0`), `y` the height of the reference line.
/// It also serves as the warm start of a later solve.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ElasticaShape {
    pub(crate) length: f64,
    pub(crate) s: Vec<f64>,
    pub(crate) x: Vec<f64>,
    pub(crate) y: Vec<f64>,
    pub(crate) theta: Vec<f64>,
    pub(crate) status: Vec<NodeStatus>,
    /// Ground and support reactions, in order of `s`.
    pub(crate) reactions: Vec<Reaction>,
    /// Contact intervals in `s` (points as `[s, s]`).
    pub(crate) contacts: Vec<(f64, f64)>,
    pub(crate) total_load: f64,
    pub(crate) iterations: usize,
    pub(crate) warm: bool,
    /// The full iterate, for warm starts.
    pub(crate) state: State,
}

impl ElasticaShape {
    /// Arc length of every node (m).
    pub fn s(&self) -> &[f64] {
        &self.s
    }

    /// Horizontal position of every node, measured from the back end (m).
    pub fn x(&self) -> &[f64] {
        &self.x
    }

    /// Height of every node (m).
    pub fn y(&self) -> &[f64] {
        &self.y
    }

    /// Tangent angle of every node (rad, counter-clockwise from the +x axis).
    pub fn theta(&self) -> &[f64] {
        &self.theta
    }

    /// Arc length of the rod (m).
    pub fn length(&self) -> f64 {
        self.length
    }

    /// Newton iterations the solve took.
    pub fn iterations(&self) -> usize {
        self.iterations
    }

    /// True if the solve started from a warm start.
    pub fn was_warm(&self) -> bool {
        self.warm
    }

    /// Element index and local coordinate `τ ∈ [0, 1]` of arc length `s` (clamped).
    fn locate(&self, s: f64) -> (usize, f64) {
        let n = self.s.len();
        let s = if s.is_nan() { 0.0 } else { s.clamp(0.0, self.length) };
        let i = self.s.partition_point(|&v| v <= s);
        let e = i.clamp(1, n - 1) - 1;
        let h = self.s[e + 1] - self.s[e];
        (e, ((s - self.s[e]) / h).clamp(0.0, 1.0))
    }

    /// Hermite data of segment `e` for the height: `(y_a, y_b, dy_a, dy_b)` per unit `τ`.
    fn y_hermite(&self, e: usize) -> (f64, f64, f64, f64) {
        let h = self.s[e + 1] - self.s[e];
        (self.y[e], self.y[e + 1], h * self.theta[e].sin(), h * self.theta[e + 1].sin())
    }

    /// Height of the reference line at arc length `s` (m); `s` is clamped to `[0, L]`.
    pub fn height(&self, s: f64) -> f64 {
        let (e, t) = self.locate(s);
        let (a, b, da, db) = self.y_hermite(e);
        hermite(a, b, da, db, t)
    }

    /// Horizontal distance of the point at arc length `s` from the back end, `x(s) − x(0)` (m).
    pub fn x_of(&self, s: f64) -> f64 {
        let (e, t) = self.locate(s);
        let h = self.s[e + 1] - self.s[e];
        hermite(self.x[e], self.x[e + 1], h * self.theta[e].cos(), h * self.theta[e + 1].cos(), t)
    }

    /// Tangent angle at arc length `s` (rad), linear between nodes.
    pub fn angle(&self, s: f64) -> f64 {
        let (e, t) = self.locate(s);
        self.theta[e] + t * (self.theta[e + 1] - self.theta[e])
    }

    /// The highest point: `(height, s)` (a maximum between nodes is located on the curve).
    pub fn peak(&self) -> (f64, f64) {
        let mut best = (self.y[0], self.s[0]);
        for j in 0..self.s.len() {
            if self.y[j] > best.0 {
                best = (self.y[j], self.s[j]);
            }
            if j + 1 < self.s.len() {
                let (a, b, da, db) = self.y_hermite(j);
                for t in hermite_stationary(a, b, da, db).into_iter().flatten() {
                    let y = hermite(a, b, da, db, t);
                    if y > best.0 && hermite_slope(a, b, da, db, t - MAXIMUM_PROBE) > 0.0 {
                        best = (y, self.s[j] + t * (self.s[j + 1] - self.s[j]));
                    }
                }
            }
        }
        best
    }

    /// Largest tangent angle magnitude (rad).
    pub fn max_angle(&self) -> f64 {
        self.theta.iter().fold(0.0f64, |m, t| m.max(t.abs()))
    }

    /// Horizontal span `X = x(L) − x(0)` (m).
    pub fn span(&self) -> f64 {
        self.x.last().copied().unwrap_or(0.0)
    }

    /// Contraction `L − (x(L) − x(0))` (m).
    pub fn contraction(&self) -> f64 {
        self.length - self.span()
    }

    /// Ground-contact intervals in arc length, in order (a tangent point is `[s, s]`;
    /// consecutive contact nodes, and a contact inside an element next to a contact node,
    /// merge into one interval).
    pub fn contacts(&self) -> Vec<(f64, f64)> {
        self.contacts.clone()
    }

    /// Every point reaction: ground contacts (at nodes or at tangent points inside
    /// elements) and supports.
    pub fn reactions(&self) -> &[Reaction] {
        &self.reactions
    }

    /// True at nodes that rest on the ground.
    pub fn node_on_ground(&self, j: usize) -> bool {
        self.status.get(j) == Some(&NodeStatus::Contact)
    }

    /// Sum of all reactions, ground and supports (N): equals the weight plus the point
    /// forces at equilibrium.
    pub fn total_reaction(&self) -> f64 {
        self.reactions.iter().map(|r| r.force).sum()
    }

    /// Total downward load: distributed weight plus point forces (N).
    pub fn total_load(&self) -> f64 {
        self.total_load
    }

    /// The shear of this solution at arc length `s` (piecewise constant per segment).
    pub(crate) fn shear_at(&self, s: f64) -> f64 {
        let ne = self.state.shear.len();
        if ne == 0 {
            return 0.0;
        }
        let i = self.s.partition_point(|&v| v <= s);
        self.state.shear[i.clamp(1, ne) - 1]
    }

    /// True if the nodal arrays and the iterate have matching sizes, the nodes increase and
    /// every value is finite (what a decoded snapshot must hold before a solver reads it).
    pub fn is_consistent(&self) -> bool {
        let n = self.s.len();
        let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
        n >= 2
            && [self.x.len(), self.y.len(), self.theta.len(), self.status.len()].iter().all(|&l| l == n)
            && self.state.theta.len() == n - 1
            && self.state.y.len() == n
            && self.state.shear.len() == n - 1
            && self.state.vertex.len() == n
            && self.s.windows(2).all(|w| w[0] < w[1])
            && [&self.s, &self.x, &self.y, &self.theta, &self.state.theta, &self.state.y, &self.state.shear]
                .iter()
                .all(|v| finite(v))
            && self.length.is_finite()
            && self.length > 0.0
    }

    /// `count` evenly spaced samples `[s, x, y]` along the rod.
    pub fn samples(&self, count: usize) -> Vec<[f64; 3]> {
        let count = count.max(2);
        (0..count)
            .map(|k| {
                let s = self.length * k as f64 / (count - 1) as f64;
                [s, self.x_of(s), self.height(s)]
            })
            .collect()
    }
}

/// A converged iterate, with what the shape is built from.
pub(crate) struct Converged<'a> {
    /// The iterate.
    pub state: State,
    /// What each node is doing.
    pub status: Vec<NodeStatus>,
    /// Which nodes are clamped.
    pub angles: &'a [NodeAngle],
    /// The ground under the nodes.
    pub ground: &'a GroundAt,
    /// Horizontal node positions (m from the back end).
    pub x: Vec<f64>,
    /// Newton iterations spent.
    pub iterations: usize,
    /// True if it came from a warm start.
    pub warm: bool,
}

/// Builds the shape from a converged iterate.
pub(crate) fn assemble(mesh: &Mesh, solution: Converged<'_>) -> ElasticaShape {
    let theta = node_angles(mesh, &solution.state, solution.angles);
    let (reactions, contacts) = reactions_and_contacts(mesh, &solution);
    let ne = mesh.nodes() - 1;
    let Converged { state, status, x, iterations, warm, .. } = solution;
    ElasticaShape {
        length: mesh.s[ne],
        s: mesh.s.clone(),
        x,
        y: state.y.clone(),
        theta,
        status,
        reactions,
        contacts,
        total_load: mesh.total_load(),
        iterations,
        warm,
        state,
    }
}

/// The tangent angle at every node: a clamp's, the end segments' continued by half their
/// free curvature, the tangent of the two segments' arcs inside.
fn node_angles(mesh: &Mesh, state: &State, angles: &[NodeAngle]) -> Vec<f64> {
    let n = mesh.nodes();
    let ne = n - 1;
    let el = &mesh.elements;
    (0..n)
        .map(|j| match angles[j] {
            NodeAngle::Clamped(a) => a,
            NodeAngle::Free if j == 0 => state.theta[0] - 0.5 * el[0].curvature * el[0].h,
            NodeAngle::Free if j == ne => state.theta[ne - 1] + 0.5 * el[ne - 1].curvature * el[ne - 1].h,
            NodeAngle::Free => tangent(&mesh.dual[j], [state.theta[j - 1], state.theta[j]]).v,
        })
        .collect()
}

/// The support and ground reactions in order of `s`, and the contact intervals (runs of
/// contact nodes; a tangent point at its exact place).
fn reactions_and_contacts(mesh: &Mesh, solution: &Converged<'_>) -> (Vec<Reaction>, Vec<(f64, f64)>) {
    let (state, ground) = (&solution.state, solution.ground);
    let n = mesh.nodes();
    let ne = n - 1;
    let mut reactions = Vec::new();
    let mut contacts: Vec<(f64, f64)> = Vec::new();
    let mut last_contact: Option<usize> = None;
    for j in 0..n {
        let at = match solution.status[j] {
            NodeStatus::Free => None,
            NodeStatus::Support => {
                reactions.push(Reaction { s: mesh.s[j], force: node_reaction(mesh, state, j), ground: false });
                None
            }
            NodeStatus::Contact => {
                reactions.push(Reaction { s: mesh.s[j], force: node_reaction(mesh, state, j), ground: true });
                Some(mesh.s[j])
            }
            NodeStatus::Vertex => {
                let nd = &mesh.dual[j];
                let th = [state.theta[j - 1], state.theta[j]];
                let d = vertex(nd, th, ground.angle[j], 0.0).map(|v| v.0).unwrap_or(0.0);
                let s = (mesh.s[j] + d).clamp(0.0, mesh.s[ne]);
                reactions.push(Reaction { s, force: state.vertex[j].unwrap_or(0.0), ground: true });
                Some(s)
            }
        };
        if let Some(s) = at {
            match (last_contact, contacts.last_mut()) {
                (Some(k), Some(c)) if k + 1 == j => c.1 = s,
                _ => contacts.push((s, s)),
            }
            last_contact = Some(j);
        }
    }
    (reactions, contacts)
}
