//! The exact phase's primal–dual active-set update of [`super::Solve`]: contacts that pull
//! are released, penetrations caught, two-node zones on a rod curving up at both become a
//! tangent point, and tangent points move to the neighbouring node when they leave their arc.

use super::{Node, Solve, HANDOVER, MIN_CURVATURE};
use crate::elastica::system::node_reaction;

impl Solve<'_> {
    /// Exact phase: primal–dual active-set update. Returns true if anything changed.
    pub(super) fn update_contacts(&mut self) -> bool {
        if self.ground.is_none() {
            return false;
        }
        let m = self.mesh;
        let n = m.nodes();
        let before = self.nodes.clone();
        let contact = |v: Node| matches!(v, Node::Hard | Node::Vertex);
        // Release what pulls on the ground; catch nodes below it. A zone edge that pulls
        // releases `boost` nodes: edges of beam contact zones otherwise retreat by one node
        // per iteration (inside a zone every node carries just its weight).
        let pulling: Vec<bool> =
            (0..n).map(|j| self.nodes[j] == Node::Hard && node_reaction(m, &self.state, j) < 0.0).collect();
        let mut released = false;
        let mut caught = false;
        for j in 0..n {
            match before[j] {
                Node::Hard => {
                    if pulling[j] {
                        released = true;
                        self.nodes[j] = Node::Free;
                        let right_edge =
                            j > 0 && before[j - 1] == Node::Hard && !(j + 1 < n && before[j + 1] == Node::Hard);
                        let left_edge =
                            j + 1 < n && before[j + 1] == Node::Hard && !(j > 0 && before[j - 1] == Node::Hard);
                        for k in 1..self.boost {
                            let i = if right_edge {
                                j.checked_sub(k)
                            } else if left_edge {
                                Some(j + k).filter(|&i| i < n)
                            } else {
                                None
                            };
                            // Keep the last node of the run.
                            let more = |i: usize| {
                                let next = if right_edge { i.checked_sub(1) } else { Some(i + 1).filter(|&x| x < n) };
                                next.is_some_and(|x| before[x] == Node::Hard)
                            };
                            match i {
                                Some(i) if before[i] == Node::Hard && more(i) => self.nodes[i] = Node::Free,
                                _ => break,
                            }
                        }
                    }
                }
                Node::Vertex => {
                    if self.state.vertex[j].unwrap_or(0.0) < 0.0 {
                        self.nodes[j] = Node::Free;
                        self.state.vertex[j] = None;
                    }
                }
                Node::Free | Node::Spring => {
                    let below = self.state.y[j] - self.at.height[j] < -self.gap_tol;
                    if below {
                        self.nodes[j] = Node::Hard;
                        caught |= before[j] == Node::Free;
                    } else if self.nodes[j] == Node::Spring {
                        self.nodes[j] = Node::Free;
                    }
                }
                Node::Support => {}
            }
        }
        self.boost = if caught {
            1
        } else if released {
            (2 * self.boost).min(n)
        } else {
            self.boost
        };
        // Two neighbouring contact nodes on a rod that curves up at both are a tangent point
        // between them, not a flat zone: keep the one carrying more.
        let mut j = 1;
        while j + 2 < n {
            let pair = self.nodes[j] == Node::Hard && self.nodes[j + 1] == Node::Hard;
            let alone = !contact(self.nodes[j - 1]) && (j + 2 >= n || !contact(self.nodes[j + 2]));
            if pair && alone && self.curvature(j) > MIN_CURVATURE && self.curvature(j + 1) > MIN_CURVATURE {
                let (a, b) = (node_reaction(m, &self.state, j), node_reaction(m, &self.state, j + 1));
                let (keep, drop) = if a >= b { (j, j + 1) } else { (j + 1, j) };
                self.nodes[drop] = Node::Free;
                self.nodes[keep] = Node::Vertex;
                self.state.vertex[keep] = Some((a + b).max(0.0));
                j += 2;
            } else {
                j += 1;
            }
        }
        // Tangent points: an isolated contact rests on the lowest point of its arc; a
        // tangent point that moved past the half-way point goes to the neighbour.
        for j in 0..n {
            let isolated =
                |nodes: &[Node], j: usize| (j == 0 || !contact(nodes[j - 1])) && (j + 1 >= n || !contact(nodes[j + 1]));
            match self.nodes[j] {
                Node::Hard if isolated(&self.nodes, j) && self.vertex_of(j).is_some() => {
                    let lambda = node_reaction(m, &self.state, j).max(0.0);
                    self.nodes[j] = Node::Vertex;
                    self.state.vertex[j] = Some(lambda);
                }
                Node::Vertex => match self.vertex_of(j) {
                    Some((d, _)) if isolated(&self.nodes, j) => {
                        let (hl, hr) = (m.elements[j - 1].h, m.elements[j].h);
                        let to = if d > (0.5 + HANDOVER) * hr {
                            Some(j + 1)
                        } else if d < -(0.5 + HANDOVER) * hl {
                            Some(j - 1)
                        } else {
                            None
                        };
                        if let Some(k) = to {
                            let mu = self.state.vertex[j].take();
                            self.nodes[j] = Node::Free;
                            if self.nodes[k] != Node::Support {
                                let ok = k > 0 && k + 1 < n;
                                self.nodes[k] = if ok { Node::Vertex } else { Node::Hard };
                                self.state.vertex[k] = if ok { mu } else { None };
                            }
                        }
                    }
                    _ => {
                        self.nodes[j] = Node::Hard;
                        self.state.vertex[j] = None;
                    }
                },
                Node::Free => {
                    if let Some((d, gap)) = self.vertex_of(j) {
                        let (hl, hr) = (m.elements[j - 1].h, m.elements[j].h);
                        if gap < -self.gap_tol && d <= 0.5 * hr && d >= -0.5 * hl && isolated(&self.nodes, j) {
                            self.nodes[j] = Node::Vertex;
                            self.state.vertex[j] = Some(0.0);
                        }
                    }
                }
                _ => {}
            }
        }
        for j in 0..n {
            if self.nodes[j] != Node::Vertex {
                self.state.vertex[j] = None;
            }
        }
        let held = self.nodes.iter().any(|v| matches!(v, Node::Hard | Node::Vertex | Node::Support));
        if !held {
            let j = self.lowest_node();
            self.nodes[j] = Node::Hard;
        }
        self.nodes != before
    }
}
