//! The exact phase's primal–dual active-set update of [`super::Solve`]: contacts that pull
//! are released, penetrations caught, two-node zones on a rod curving up at both become a
//! tangent point, and tangent points move to the neighbouring node when they leave their arc.

use super::{Node, Solve, HANDOVER, MIN_CURVATURE};
use crate::elastica::system::node_reaction;

/// Whether a node is on the ground (hard contact or tangent point).
fn contact(v: Node) -> bool {
    matches!(v, Node::Hard | Node::Vertex)
}

/// What the release-and-catch pass did.
struct Released {
    /// A contact was released.
    released: bool,
    /// A free node was caught below the ground.
    caught: bool,
}

impl Solve<'_> {
    /// Exact phase: primal–dual active-set update. Returns true if anything changed.
    pub(super) fn update_contacts(&mut self) -> bool {
        if self.ground.is_none() {
            return false;
        }
        let n = self.mesh.nodes();
        let before = self.nodes.clone();
        let pass = self.release_and_catch(&before);
        self.boost = if pass.caught {
            1
        } else if pass.released {
            (2 * self.boost).min(n)
        } else {
            self.boost
        };
        self.pairs_to_tangent_points();
        self.place_tangent_points();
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

    /// Releases what pulls on the ground and catches nodes below it (`before`: the contact
    /// state the pass starts from). A zone edge that pulls releases `boost` nodes: edges of
    /// beam contact zones otherwise retreat by one node per iteration (inside a zone every
    /// node carries just its weight).
    fn release_and_catch(&mut self, before: &[Node]) -> Released {
        let (m, n) = (self.mesh, self.mesh.nodes());
        let pulling: Vec<bool> =
            (0..n).map(|j| self.nodes[j] == Node::Hard && node_reaction(m, &self.state, j) < 0.0).collect();
        let mut pass = Released { released: false, caught: false };
        for j in 0..n {
            match before[j] {
                Node::Hard => {
                    if pulling[j] {
                        pass.released = true;
                        self.nodes[j] = Node::Free;
                        self.release_edge_run(before, j);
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
                        pass.caught |= before[j] == Node::Free;
                    } else if self.nodes[j] == Node::Spring {
                        self.nodes[j] = Node::Free;
                    }
                }
                Node::Support => {}
            }
        }
        pass
    }

    /// After the pulling node `j` was released: if it is the edge of a run of hard
    /// contacts, up to `boost − 1` more nodes of the run go with it (the run's last node
    /// stays).
    fn release_edge_run(&mut self, before: &[Node], j: usize) {
        let n = self.mesh.nodes();
        let right_edge = j > 0 && before[j - 1] == Node::Hard && !(j + 1 < n && before[j + 1] == Node::Hard);
        let left_edge = j + 1 < n && before[j + 1] == Node::Hard && !(j > 0 && before[j - 1] == Node::Hard);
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

    /// Two neighbouring contact nodes on a rod that curves up at both are a tangent point
    /// between them, not a flat zone: keeps the one carrying more.
    fn pairs_to_tangent_points(&mut self) {
        let (m, n) = (self.mesh, self.mesh.nodes());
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
    }

    /// Tangent points: an isolated contact rests on the lowest point of its arc; a tangent
    /// point that moved past the half-way point goes to the neighbour; a free node whose arc
    /// dips below the ground becomes one.
    fn place_tangent_points(&mut self) {
        let (m, n) = (self.mesh, self.mesh.nodes());
        let isolated =
            |nodes: &[Node], j: usize| (j == 0 || !contact(nodes[j - 1])) && (j + 1 >= n || !contact(nodes[j + 1]));
        for j in 0..n {
            match self.nodes[j] {
                Node::Hard if isolated(&self.nodes, j) && self.vertex_of(j).is_some() => {
                    let lambda = node_reaction(m, &self.state, j).max(0.0);
                    self.nodes[j] = Node::Vertex;
                    self.state.vertex[j] = Some(lambda);
                }
                Node::Vertex => match self.vertex_of(j) {
                    Some((d, _)) if isolated(&self.nodes, j) => self.hand_over(j, d),
                    _ => {
                        self.nodes[j] = Node::Hard;
                        self.state.vertex[j] = None;
                    }
                },
                Node::Free if self.may_dip_below_ground(j) => {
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
    }

    /// Whether the rod within half a segment of interior node `j` can reach the ground: a
    /// point at arc distance `d` lies at most `|d|` below the node, the ground line through
    /// it at most `|d| |tan φ|` above, so a node higher than `h (1 + |tan φ|)` has no tangent
    /// point in reach (the exact test, [`Solve::vertex_of`], is skipped for it).
    fn may_dip_below_ground(&self, j: usize) -> bool {
        let m = self.mesh;
        if j == 0 || j + 1 >= m.nodes() {
            return false;
        }
        let (h, phi) = (m.elements[j - 1].h.max(m.elements[j].h), self.at.angle[j]);
        let gap = self.state.y[j] - self.at.height[j];
        gap <= h || (phi != 0.0 && gap <= h * (1.0 + phi.tan().abs()))
    }

    /// The tangent point of node `j`, `d` from it along the rod: handed to the neighbour
    /// once it lies [`HANDOVER`] beyond the half-way point (a tip gets a hard contact).
    fn hand_over(&mut self, j: usize, d: f64) {
        let (m, n) = (self.mesh, self.mesh.nodes());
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
}
