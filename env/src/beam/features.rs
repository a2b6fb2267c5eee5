//! The contact structure of a shape as explicit features — isolated contact points and flat
//! zones with continuous positions — and the mesh and node states it implies.
//!
//! Node states are a function of the structure: nodes of a zone are clamped to the ground,
//! a point's node is pinned (height prescribed, slope free), all others are free. Moving a
//! feature moves its nodes; nothing else about the mesh changes.

use super::mesh::{node_at, Node, NodeContact, NodeOrigin, Side};
use super::problem::ShapeProblem;
use super::tolerances::Tolerances;

/// One contact feature.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Feature {
    /// An isolated contact at `s`: a tangent point inside the beam, a tip at an end.
    Point {
        /// Arc length (m).
        s: f64,
        /// Obstacle.
        side: Side,
    },
    /// The beam lying on the ground over `[start, end]`.
    Zone {
        /// Arc length of the first contact (m).
        start: f64,
        /// Arc length of the last contact (m).
        end: f64,
    },
}

impl Feature {
    /// Where it begins (m).
    pub fn start(&self) -> f64 {
        match *self {
            Feature::Point { s, .. } => s,
            Feature::Zone { start, .. } => start,
        }
    }

    /// Where it ends (m).
    pub fn end(&self) -> f64 {
        match *self {
            Feature::Point { s, .. } => s,
            Feature::Zone { end, .. } => end,
        }
    }

    /// The obstacle.
    pub fn side(&self) -> Side {
        match *self {
            Feature::Point { side, .. } => side,
            Feature::Zone { .. } => Side::Ground,
        }
    }
}

/// The contact features in order along the beam.
#[derive(Debug, Default, PartialEq)]
pub struct Structure {
    /// Features sorted by position, not overlapping.
    pub features: Vec<Feature>,
}

impl Clone for Structure {
    fn clone(&self) -> Self {
        Self { features: self.features.clone() }
    }

    /// Reuses the buffer (Newton keeps the last structure that made progress).
    fn clone_from(&mut self, source: &Self) {
        self.features.clone_from(&source.features);
    }
}

/// The signatures of the structures a search has tried, stored flat (no allocation per
/// structure once warm).
#[derive(Clone, Debug, Default)]
pub struct Visited {
    flat: Vec<i64>,
    ends: Vec<usize>,
    scratch: Vec<i64>,
}

impl Visited {
    /// Forgets every structure.
    pub fn clear(&mut self) {
        self.flat.clear();
        self.ends.clear();
    }

    /// Records `structure` (its signature at `quantum`); false if it was
    /// recorded before.
    pub fn insert(&mut self, structure: &Structure, quantum: f64) -> bool {
        structure.signature_into(quantum, &mut self.scratch);
        let mut start = 0;
        for &end in &self.ends {
            if self.flat[start..end] == self.scratch[..] {
                return false;
            }
            start = end;
        }
        self.flat.extend_from_slice(&self.scratch);
        self.ends.push(self.flat.len());
        true
    }
}

/// Node indices of one feature in the mesh: `(first, last)`, equal for a point.
pub type FeatureNodes = (usize, usize);

impl Structure {
    /// Sorts the features and merges overlapping or touching ones (closer than `gap`): two
    /// points become one, a point at a zone joins it, overlapping zones unite.
    pub fn normalize(&mut self, gap: f64) {
        let features = &mut self.features;
        features.sort_by(|a, b| a.start().total_cmp(&b.start()));
        // Compacts in place: `kept` features are final, each next one joins the last kept.
        let mut kept = 0;
        for r in 0..features.len() {
            let f = features[r];
            if kept > 0 {
                let prev = &mut features[kept - 1];
                if f.start() - prev.end() < gap && f.side() == prev.side() {
                    *prev = match (*prev, f) {
                        (Feature::Point { s: a, side }, Feature::Point { s: b, .. }) => {
                            Feature::Point { s: 0.5 * (a + b), side }
                        }
                        _ => Feature::Zone { start: prev.start().min(f.start()), end: prev.end().max(f.end()) },
                    };
                    continue;
                }
            }
            features[kept] = f;
            kept += 1;
        }
        features.truncate(kept);
    }

    /// The structure's signature at `quantum` (its features quantised to multiples of it), into a reused buffer.
    pub fn signature_into(&self, quantum: f64, sig: &mut Vec<i64>) {
        sig.clear();
        for f in &self.features {
            sig.push(match f {
                Feature::Point { side: Side::Ground, .. } => 1,
                Feature::Point { side: Side::Roof, .. } => 2,
                Feature::Zone { .. } => 3,
            });
            sig.push((f.start() / quantum).round() as i64);
            sig.push((f.end() / quantum).round() as i64);
        }
    }
}

/// Reusable buffers of [`build_mesh`].
#[derive(Clone, Debug, Default)]
pub struct MeshScratch {
    extra: Vec<Node>,
    dropped: Vec<usize>,
}

/// Builds the mesh of `structure` from the base nodes: a feature node replaces a
/// subdivision node closer than `min_gap`, and snaps to a breakpoint closer than that
/// (moving the feature). States are assigned, and the feature-to-node map written to `map`.
pub fn build_mesh(
    problem: &ShapeProblem,
    base: &[Node],
    structure: &mut Structure,
    tol: &Tolerances,
    nodes: &mut Vec<Node>,
    scratch: &mut MeshScratch,
    map: &mut Vec<FeatureNodes>,
) {
    let l = problem.length;
    // Feature nodes in order (features are sorted and do not overlap); subdivision nodes
    // they replace are marked.
    let MeshScratch { extra, dropped } = scratch;
    extra.clear();
    dropped.clear();
    for f in structure.features.iter_mut() {
        let mut place = |s: &mut f64| {
            *s = s.clamp(0.0, l);
            let i = super::mesh::nearest(base, *s);
            if (base[i].s - *s).abs() < tol.min_gap {
                if base[i].origin == NodeOrigin::Breakpoint {
                    *s = base[i].s;
                    return;
                }
                dropped.push(i); // the contact node replaces this subdivision node
            }
            extra.push(node_at(problem, *s, NodeOrigin::Contact));
        };
        match f {
            Feature::Point { s, .. } => place(s),
            Feature::Zone { start, end } => {
                place(start);
                place(end);
            }
        }
    }
    if extra.windows(2).any(|w| w[1].s < w[0].s) {
        extra.sort_by(|a, b| a.s.total_cmp(&b.s));
    }
    // Merge the two sorted lists.
    nodes.clear();
    let (mut i, mut j) = (0, 0);
    while i < base.len() || j < extra.len() {
        if i < base.len() && dropped.contains(&i) {
            i += 1;
            continue;
        }
        let take_base = j >= extra.len() || (i < base.len() && base[i].s <= extra[j].s);
        if take_base {
            let mut n = base[i];
            n.contact = NodeContact::Free;
            nodes.push(n);
            i += 1;
        } else {
            nodes.push(extra[j]);
            j += 1;
        }
    }
    nodes.dedup_by(|b, a| b.s - a.s < 0.5 * tol.min_gap && b.origin == NodeOrigin::Contact);
    map.clear();
    for f in &structure.features {
        let first = nodes.partition_point(|n| n.s < f.start() - 0.5 * tol.min_gap);
        let mut last = nodes.partition_point(|n| n.s <= f.end() + 0.5 * tol.min_gap);
        last = last.saturating_sub(1).max(first);
        let state = match f {
            Feature::Point { side, .. } => NodeContact::Pinned(*side),
            Feature::Zone { .. } => NodeContact::Clamped(Side::Ground),
        };
        for n in nodes[first..=last].iter_mut() {
            if n.support.is_none() {
                n.contact = state;
            }
        }
        map.push((first, last));
    }
}

/// The contact structure of `nodes`, into a reused structure.
pub fn structure_of_into(nodes: &[Node], structure: &mut Structure) {
    let features = &mut structure.features;
    features.clear();
    let mut i = 0;
    while i < nodes.len() {
        match nodes[i].contact {
            NodeContact::Free => i += 1,
            NodeContact::Pinned(side) => {
                features.push(Feature::Point { s: nodes[i].s, side });
                i += 1;
            }
            NodeContact::Clamped(side) => {
                let mut j = i;
                while j + 1 < nodes.len() && nodes[j + 1].contact == NodeContact::Clamped(side) {
                    j += 1;
                }
                if j == i || side == Side::Roof {
                    features.push(Feature::Point { s: nodes[i].s, side });
                } else {
                    features.push(Feature::Zone { start: nodes[i].s, end: nodes[j].s });
                }
                i = j + 1;
            }
        }
    }
}
