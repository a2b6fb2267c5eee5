//! The arc-length mesh: nodes on every cell boundary, point load and support, elements
//! spread over the stretches between them in proportion to their length, and the
//! per-element section data.

use crate::beam::{ShapeProblem, SupportKind};
use crate::error::{Error, Result};

/// Section data of one element (uniform inside it: elements never straddle a cell boundary).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ElementData {
    /// Length (m).
    pub h: f64,
    /// Bending stiffness EI (N·m²).
    pub stiffness: f64,
    /// Free curvature κ (1/m).
    pub curvature: f64,
    /// Distributed load q (N/m), downward.
    pub load: f64,
}

/// The dual cell of an interior node: from the midpoint of the segment before it to the
/// midpoint of the one after it, where the discrete curvature is constant.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DualCell {
    /// Length `ĥ = (h_{j−1} + h_j)/2` (m); zero at the ends.
    pub length: f64,
    /// Mean bending stiffness over the cell, `∫EI / ĥ` (N·m²).
    pub stiffness: f64,
    /// Mean free moment over the cell, `∫EI κ / ĥ` (N·m): the moment the rod carries
    /// when straight.
    pub moment: f64,
    /// Length of the segment on the left (m).
    pub h_left: f64,
    /// Length of the segment on the right (m).
    pub h_right: f64,
    /// Stiffness of the segment on the left (N·m²).
    pub stiffness_left: f64,
    /// Stiffness of the segment on the right (N·m²).
    pub stiffness_right: f64,
    /// Free curvature of the segment on the left (1/m).
    pub curvature_left: f64,
    /// Free curvature of the segment on the right (1/m).
    pub curvature_right: f64,
}

/// A bilateral support on a node.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NodeSupport {
    /// Node index.
    pub node: usize,
    /// Prescribed height (m).
    pub height: f64,
    /// Prescribed tangent angle (rad), for clamps.
    pub angle: Option<f64>,
}

/// Nodes, elements and the loads lumped on nodes.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Mesh {
    /// Arc length of every node (m), `0 = s₀ < … < s_N = L`.
    pub s: Vec<f64>,
    /// Element `e` joins nodes `e` and `e + 1`.
    pub elements: Vec<ElementData>,
    /// The dual cell of every node (zero-length at the two ends).
    pub dual: Vec<DualCell>,
    /// Downward point force on each node (N).
    pub force: Vec<f64>,
    /// Counter-clockwise point couple on each node (N·m).
    pub couple: Vec<f64>,
    /// Bilateral supports (vertical rollers: no horizontal reaction).
    pub supports: Vec<NodeSupport>,
}

impl Mesh {
    /// Builds the mesh of about `segments` elements for `problem` (at least one element per
    /// stretch between consecutive breakpoints).
    pub fn build(problem: &ShapeProblem, segments: usize) -> Result<Self> {
        let breaks = breakpoints(problem);
        if breaks.len() < 2 {
            return Err(Error::invalid("beam length", "too short to mesh"));
        }
        let s = nodes_between(&breaks, segments, problem.length);
        let mut elements = Vec::with_capacity(s.len() - 1);
        for w in s.windows(2) {
            let c = &problem.cells[problem.cell_at(0.5 * (w[0] + w[1]))];
            elements.push(ElementData { h: w[1] - w[0], stiffness: c.stiffness, curvature: c.curvature, load: c.load });
        }
        let dual = dual_cells(&elements);
        let mut force = vec![0.0; s.len()];
        let mut couple = vec![0.0; s.len()];
        for p in &problem.point_loads {
            let j = nearest_node(&s, p.s);
            force[j] += p.force_down;
            couple[j] += p.couple_ccw;
        }
        let supports = node_supports(problem, &s)?;
        Ok(Self { s, elements, dual, force, couple, supports })
    }

    /// Index of the node nearest to arc length `x`.
    pub fn nearest(&self, x: f64) -> usize {
        nearest_node(&self.s, x)
    }

    /// Number of nodes.
    pub fn nodes(&self) -> usize {
        self.s.len()
    }

    /// Lumped distributed load on node `j` (N): half of each adjacent element's weight.
    pub fn nodal_weight(&self, j: usize) -> f64 {
        let mut w = 0.0;
        if j > 0 {
            let e = &self.elements[j - 1];
            w += 0.5 * e.load * e.h;
        }
        if j < self.elements.len() {
            let e = &self.elements[j];
            w += 0.5 * e.load * e.h;
        }
        w
    }

    /// Total downward load: distributed plus point forces (N).
    pub fn total_load(&self) -> f64 {
        self.elements.iter().map(|e| e.load * e.h).sum::<f64>() + self.force.iter().sum::<f64>()
    }

    /// True if the mesh has the same nodes as `s` (to rounding).
    pub fn same_nodes(&self, s: &[f64]) -> bool {
        let tol = SAME_NODE * self.s.last().copied().unwrap_or(1.0);
        self.s.len() == s.len() && self.s.iter().zip(s).all(|(a, b)| (a - b).abs() <= tol)
    }
}

/// Breakpoints closer than this fraction of the rod length are one node.
const BREAKPOINT_MERGE: f64 = 1e-9;
/// Element counts are rounded up from a share of the segments less this, so that a share
/// that is a whole number up to round-off gets no extra element.
const SHARE_ROUND_OFF: f64 = 1e-9;
/// Two meshes have the same nodes when they agree to this fraction of the rod length.
const SAME_NODE: f64 = 1e-12;

/// The sorted breakpoints of `problem`: its ends, cell boundaries, point loads and supports,
/// those within [`BREAKPOINT_MERGE`] of the one before dropped (the exact ends kept).
fn breakpoints(problem: &ShapeProblem) -> Vec<f64> {
    let length = problem.length;
    let tol = BREAKPOINT_MERGE * length;
    let mut breaks: Vec<f64> = vec![0.0, length];
    for c in &problem.cells {
        breaks.push(c.end);
    }
    breaks.extend(problem.point_loads.iter().map(|p| p.s));
    breaks.extend(problem.supports.iter().map(|p| p.s));
    breaks.sort_by(|a, b| a.total_cmp(b));
    let mut uniq: Vec<f64> = Vec::with_capacity(breaks.len());
    for b in breaks {
        let b = b.clamp(0.0, length);
        match uniq.last() {
            Some(&last) if b - last <= tol => {
                // Keep the exact ends of the beam.
                if b == length {
                    *uniq.last_mut().unwrap() = length;
                }
            }
            _ => uniq.push(b),
        }
    }
    uniq
}

/// Nodes from 0 through every breakpoint: each stretch between two gets its share of the
/// `segments` elements of the rod of `length`, evenly spaced, at least one.
fn nodes_between(breaks: &[f64], segments: usize, length: f64) -> Vec<f64> {
    let mut s = vec![0.0];
    for w in breaks.windows(2) {
        let (a, b) = (w[0], w[1]);
        let n = ((segments as f64) * (b - a) / length - SHARE_ROUND_OFF).ceil().max(1.0) as usize;
        for k in 1..=n {
            s.push(if k == n { b } else { a + (b - a) * k as f64 / n as f64 });
        }
    }
    s
}

/// The dual cell of every node (zero-length at the two ends).
fn dual_cells(elements: &[ElementData]) -> Vec<DualCell> {
    let mut dual = vec![DualCell::default(); elements.len() + 1];
    for j in 1..elements.len() {
        let (l, r) = (&elements[j - 1], &elements[j]);
        let length = 0.5 * (l.h + r.h);
        let ei = 0.5 * (l.stiffness * l.h + r.stiffness * r.h) / length;
        let moment = 0.5 * (l.stiffness * l.curvature * l.h + r.stiffness * r.curvature * r.h) / length;
        dual[j] = DualCell {
            length,
            stiffness: ei,
            moment,
            h_left: l.h,
            h_right: r.h,
            stiffness_left: l.stiffness,
            stiffness_right: r.stiffness,
            curvature_left: l.curvature,
            curvature_right: r.curvature,
        };
    }
    dual
}

/// The supports of `problem` on the nodes `s` nearest to them; two on one node are an error.
fn node_supports(problem: &ShapeProblem, s: &[f64]) -> Result<Vec<NodeSupport>> {
    let mut supports: Vec<NodeSupport> = Vec::new();
    for (i, sp) in problem.supports.iter().enumerate() {
        let node = nearest_node(s, sp.s);
        let angle = match sp.kind {
            SupportKind::Pinned => None,
            SupportKind::Clamped => Some(sp.slope.atan()),
        };
        if let Some(other) = supports.iter().find(|o| o.node == node) {
            return Err(Error::invalid(
                format_args!("support {i}"),
                format!("shares its node with another support at s = {} m", s[other.node]),
            ));
        }
        supports.push(NodeSupport { node, height: sp.height, angle });
    }
    Ok(supports)
}

/// Index of the node of the sorted arc lengths `s` nearest to `x` (ties go right).
fn nearest_node(s: &[f64], x: f64) -> usize {
    let i = s.partition_point(|&v| v < x);
    if i == 0 {
        0
    } else if i >= s.len() {
        s.len() - 1
    } else if (s[i] - x).abs() <= (x - s[i - 1]).abs() {
        i
    } else {
        i - 1
    }
}
