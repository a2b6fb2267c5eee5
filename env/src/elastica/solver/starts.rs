//! Where the iteration of [`super::solve`] begins: the horizontal gauge, a warm start from a
//! previous shape (and whether its contact set is plausible), the flat start with penalty
//! springs, and the small-slope start; and the order the starts are tried in, with the
//! Newton iterations each may take.

use super::{Node, Solve};

/// A warm contact's ends land on mesh nodes within this fraction of the rod length of them.
const SEED_MATCH: f64 = 1e-9;
/// A warm shape's reaction belongs to its contact when their arc lengths agree to this (m):
/// they are the same number, written by the same solve.
const SAME_PLACE: f64 = 1e-12;
use crate::beam::{Shape, Side};
use crate::elastica::shape::{ElasticaShape, NodeStatus};
use crate::elastica::system::State;

/// Newton iterations a warm start may take before the solve restarts from the
/// small-slope solution (a far-away warm start can wander off to another equilibrium).
const WARM_BUDGET: usize = 25;

/// Newton iterations the small-slope start may take before the flat start takes over.
const SMALL_SLOPE_BUDGET: usize = 40;

/// Where a solve without a warm start begins.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum ColdStart {
    /// From the small-slope solution of [`crate::beam::ShapeSolver`] (contact zones within
    /// a node or two of the exact ones); falls back to `Penalty` if that solve fails.
    SmallSlope,
    /// Flat on the ground, penalty phases first (the fallback of every solve; asked for
    /// directly only by the tests that compare the two starts).
    #[cfg_attr(not(test), allow(dead_code))]
    Penalty,
}

/// One way of starting the iteration.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Start {
    /// From a previous shape.
    Warm,
    /// From the small-slope solution.
    SmallSlope,
    /// Flat on the ground, penalty phases first.
    Flat,
}

impl Start {
    /// The Newton iterations this start may take out of the `remaining` ones.
    pub(super) fn budget(self, remaining: usize) -> usize {
        match self {
            Start::Warm => remaining.min(WARM_BUDGET),
            Start::SmallSlope => remaining.min(SMALL_SLOPE_BUDGET),
            Start::Flat => remaining,
        }
    }
}

/// The starts to try, in order: the warm one if there is one, the small-slope one on a
/// ground when asked for, and the flat one, the fallback of every solve.
pub(super) fn plan(warm: bool, ground: bool, cold: ColdStart) -> Vec<Start> {
    let mut plan = Vec::with_capacity(3);
    if warm {
        plan.push(Start::Warm);
    }
    if ground && cold == ColdStart::SmallSlope {
        plan.push(Start::SmallSlope);
    }
    plan.push(Start::Flat);
    plan
}

impl Solve<'_> {
    /// Horizontal positions from the current angles, and the ground under them.
    pub(super) fn horizontal(&mut self) {
        let m = self.mesh;
        self.x[0] = 0.0;
        for e in 0..m.elements.len() {
            self.x[e + 1] = self.x[e] + m.elements[e].h * self.state.theta[e].cos();
        }
        if let Some(g) = self.ground {
            for j in 0..m.nodes() {
                let (h, slope) = g.eval(if g.is_flat() { 0.0 } else { self.x[j] });
                self.at.height[j] = h;
                self.at.angle[j] = slope.atan();
            }
        }
    }

    /// Starts from a previous solution: its iterate and contact state as they are on the
    /// same mesh; interpolated, with its contacts put on the nearest nodes, on another.
    pub(super) fn start_warm(&mut self, w: &ElasticaShape) {
        let m = self.mesh;
        let (n, ne) = (m.nodes(), m.elements.len());
        for sp in &m.supports {
            self.nodes[sp.node] = Node::Support;
        }
        let same = m.same_nodes(&w.s);
        if same {
            self.state = w.state.clone();
        } else {
            // Segment angles at the new midpoints, heights at the new nodes.
            self.state.theta = (0..ne).map(|e| w.angle(0.5 * (m.s[e] + m.s[e + 1]))).collect();
            self.state.y = m.s.iter().map(|&s| w.height(s)).collect();
            self.state.shear = (0..ne).map(|e| w.shear_at(0.5 * (m.s[e] + m.s[e + 1]))).collect();
            self.state.vertex = vec![None; n];
        }
        self.horizontal();
        if self.ground.is_none() {
            self.state.vertex.iter_mut().for_each(|v| *v = None);
            return;
        }
        if same {
            for j in 0..n {
                if self.nodes[j] == Node::Support {
                    self.state.vertex[j] = None;
                    continue;
                }
                self.nodes[j] = match w.status[j] {
                    NodeStatus::Contact => Node::Hard,
                    NodeStatus::Vertex if self.state.vertex[j].is_some() => Node::Vertex,
                    _ => Node::Free,
                };
                if self.nodes[j] != Node::Vertex {
                    self.state.vertex[j] = None;
                }
            }
        } else {
            let force_at =
                |s: f64| w.reactions.iter().filter(|r| r.ground && (r.s - s).abs() < SAME_PLACE).map(|r| r.force).sum();
            let seeds: Vec<(f64, f64, f64)> = w.contacts.iter().map(|&(a, b)| (a, b, force_at(a))).collect();
            self.seed_contacts(&seeds);
        }
    }

    /// Whether the warm start's contact set is the small-slope one, node for node. When it is
    /// not, the small-slope start is the better one: a contact zone that must move is
    /// released only a few nodes per iteration, and a zone that must become a tangent point
    /// is degenerate on a flat warm iterate, while the small-slope zones are within a node or
    /// two of the exact ones. Measured on 20 random-arch `auto` cycles (`exact_debug`-style
    /// counts of the crawl's solves, 150 elements): 3 648 Newton iterations for 552 exact
    /// solves when up to 4 nodes may differ, 2 760 when none may, 2 783 never warm.
    /// `small` is the small-slope solution (`None` if it failed: then the warm start is taken).
    pub(super) fn warm_contacts_plausible(&mut self, small: Option<&Shape>) -> bool {
        let (Some(shape), Some(_)) = (small, self.ground) else { return true };
        let seeds: Vec<(f64, f64, f64)> =
            shape.contacts().iter().filter(|c| c.side == Side::Ground).map(|c| (c.start, c.end, c.force)).collect();
        let (warm_nodes, warm_vertex) = (self.nodes.clone(), self.state.vertex.clone());
        for node in self.nodes.iter_mut().filter(|n| **n != Node::Support) {
            *node = Node::Free;
        }
        self.seed_contacts(&seeds);
        let held = |n: &Node| matches!(n, Node::Hard | Node::Vertex);
        let differ = warm_nodes.iter().zip(&self.nodes).filter(|(a, b)| held(a) != held(b)).count();
        self.nodes = warm_nodes;
        self.state.vertex = warm_vertex;
        differ == 0
    }

    /// Contacts `(start, end, force)` onto the mesh: zones as held nodes, points as
    /// tangent-point contacts on the nearest interior node.
    pub(super) fn seed_contacts(&mut self, contacts: &[(f64, f64, f64)]) {
        let m = self.mesh;
        let n = m.nodes();
        let tol = SEED_MATCH * m.s[n - 1];
        for &(start, end, force) in contacts {
            let first = m.s.partition_point(|&s| s < start - tol);
            let last = m.s.partition_point(|&s| s <= end + tol);
            if last > first + 1 {
                for j in first..last {
                    if self.nodes[j] != Node::Support {
                        self.nodes[j] = Node::Hard;
                    }
                }
            } else {
                let j = m.nearest(0.5 * (start + end));
                if self.nodes[j] != Node::Support {
                    let inner = j > 0 && j + 1 < n;
                    self.nodes[j] = if inner { Node::Vertex } else { Node::Hard };
                    self.state.vertex[j] = if inner { Some(force.max(0.0)) } else { None };
                }
            }
        }
    }

    /// The flat start: straight on the ground (or, with no ground, the stress-free shape
    /// of the unloaded rod), every node on a penalty spring.
    pub(super) fn start_flat(&mut self) {
        let m = self.mesh;
        let (n, ne) = (m.nodes(), m.elements.len());
        for sp in &m.supports {
            self.nodes[sp.node] = Node::Support;
        }
        self.state = State { theta: vec![0.0; ne], y: vec![0.0; n], shear: vec![0.0; ne], vertex: vec![None; n] };
        if let Some(t0) = self.gauge {
            let mut t = t0;
            for e in 0..ne {
                if e > 0 {
                    let nd = &m.dual[e];
                    t += nd.moment / nd.stiffness * nd.length;
                }
                self.state.theta[e] = t;
                self.state.y[e + 1] = self.state.y[e] + m.elements[e].h * t.sin();
            }
        }
        self.horizontal();
        if self.ground.is_some() {
            for j in 0..n {
                self.state.y[j] = self.at.height[j];
                if self.nodes[j] != Node::Support {
                    self.nodes[j] = Node::Spring;
                }
            }
        }
        for sp in &m.supports {
            self.state.y[sp.node] = sp.height;
        }
    }

    /// Starts from the small-slope solution `shape`: heights, `θ = asin w'`, and its contacts
    /// (zones as held nodes, points as tangent-point contacts on the nearest node). Returns
    /// false, leaving the flat start in place, if its slopes are not finite.
    pub(super) fn start_small_slope(&mut self, shape: &Shape) -> bool {
        let m = self.mesh;
        let (n, ne) = (m.nodes(), m.elements.len());
        for e in 0..ne {
            let slope = shape.slope(0.5 * (m.s[e] + m.s[e + 1]));
            if !slope.is_finite() {
                return false;
            }
            self.state.theta[e] = slope.clamp(-1.0, 1.0).asin();
        }
        for j in 0..n {
            if self.nodes[j] != Node::Support {
                self.state.y[j] = shape.height(m.s[j]);
                self.nodes[j] = Node::Free;
            }
        }
        let seeds: Vec<(f64, f64, f64)> =
            shape.contacts().iter().filter(|c| c.side == Side::Ground).map(|c| (c.start, c.end, c.force)).collect();
        self.seed_contacts(&seeds);
        self.horizontal();
        true
    }
}
