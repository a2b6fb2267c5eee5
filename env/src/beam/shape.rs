//! The solved shape: heights, slopes, horizontal layout, peak, contraction and reactions,
//! evaluated exactly from the element polynomials.

use super::mesh::{Node, NodeContact};
use super::system::{ElementData, System};
use crate::math::poly::Quartic;

/// Margin on a Bernstein bound, relative to the sum of the coefficients' magnitudes, when
/// [`Shape::peak`] or [`Shape::max_slope`] skips an element by it: far above the round-off of
/// the bound and of the evaluated extremum, so that a skipped element could never have won.
const BOUND_MARGIN: f64 = 1e-9;

/// `1 / (k + 1)`: integrating `t^k` from 0.
const INVERSE_POWERS: [f64; 7] = [1.0, 0.5, 1.0 / 3.0, 0.25, 0.2, 1.0 / 6.0, 1.0 / 7.0];

/// The equilibrium shape of the beam, as solved. Besides its queries it is the warm start
/// of the next solve.
#[derive(Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct Shape {
    pub(crate) length: f64,
    pub(crate) nodes: Vec<Node>,
    pub(crate) elements: Vec<ElementData>,
    pub(crate) polys: Vec<Quartic>,
    /// Nodal point reactions: (force up N, couple ccw N·m) per node.
    pub(crate) reactions: Vec<(f64, f64)>,
    /// `∫₀^{s_i} ½ w'² ds` at each node.
    pub(crate) contraction_at_node: Vec<f64>,
    /// Per element, the polynomial `∫₀ᵗ ½ w'² ds` in the local coordinate (coefficients of
    /// t¹ … t⁷): the contraction inside an element in a dozen flops.
    pub(crate) contraction_polys: Vec<[f64; 7]>,
    pub(crate) total_load: f64,
    pub(crate) solve_id: u64,
    pub(crate) stats: SolveStats,
    /// [`Shape::peak`], found on first use (the simulator asks for it at every sub-step).
    #[serde(skip)]
    peak: std::sync::OnceLock<(f64, f64)>,
}

/// What one solve cost.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SolveStats {
    /// Factorisations of the banded system.
    pub factorizations: u32,
    /// Contact placement passes.
    pub refinements: u32,
    /// True if the solve started from the previous shape.
    pub warm: bool,
    /// True if a warm start failed and the solve restarted cold.
    pub restarted: bool,
    /// How far a contact may still be from its exact place (m): 0 when every contact met the
    /// strict tolerances; Newton's last predicted shift when the search stopped just short of
    /// them; half an element of the fine mesh after the last-resort solve.
    pub residual_shift: f64,
    /// True when the exact search did not settle and the shape comes from the last-resort
    /// solve (the nodal obstacle problem on a fine mesh, contacts pinned at its nodes).
    pub approximate: bool,
}

impl Clone for Shape {
    fn clone(&self) -> Self {
        let mut s = Shape::default();
        s.clone_from(self);
        s
    }

    /// Reuses this shape's buffers (the simulator copies shapes every sub-step).
    fn clone_from(&mut self, o: &Self) {
        self.length = o.length;
        self.nodes.clone_from(&o.nodes);
        self.elements.clone_from(&o.elements);
        self.polys.clone_from(&o.polys);
        self.reactions.clone_from(&o.reactions);
        self.contraction_at_node.clone_from(&o.contraction_at_node);
        self.contraction_polys.clone_from(&o.contraction_polys);
        self.total_load = o.total_load;
        self.solve_id = o.solve_id;
        self.stats = o.stats;
        self.peak = o.peak.clone();
    }
}

impl Shape {
    /// True once a solve has filled it.
    pub fn is_solved(&self) -> bool {
        !self.nodes.is_empty()
    }

    /// Arc length of the beam (m).
    pub fn length(&self) -> f64 {
        self.length
    }

    /// Mesh nodes of the solution (positions, contact states).
    pub fn nodes(&self) -> &[Node] {
        &self.nodes
    }

    /// Per-element data of the solution mesh.
    pub fn elements(&self) -> &[ElementData] {
        &self.elements
    }

    /// The exact local shape of element `e`: height as a quartic in its local coordinate
    /// `t = (s − s_e) / h_e`.
    pub fn element_polynomial(&self, e: usize) -> crate::math::poly::Quartic {
        self.polys[e]
    }

    /// Cost counters of the solve that produced this shape.
    pub fn stats(&self) -> SolveStats {
        self.stats
    }

    /// Element index and local coordinate of arc length `s` (clamped to the beam).
    #[inline]
    pub fn locate(&self, s: f64) -> (usize, f64) {
        let s = s.clamp(0.0, self.length);
        let n = self.nodes.len();
        let i = self.nodes.partition_point(|nd| nd.s <= s);
        let e = i.clamp(1, n - 1) - 1;
        let (a, h) = (self.nodes[e].s, self.elements[e].h);
        (e, ((s - a) / h).clamp(0.0, 1.0))
    }

    /// Height w(s) of the beam's reference line above the nominal floor (m).
    #[inline]
    pub fn height(&self, s: f64) -> f64 {
        let (e, t) = self.locate(s);
        self.polys[e].eval(t)
    }

    /// Slope w'(s) (rad, small-slope).
    #[inline]
    pub fn slope(&self, s: f64) -> f64 {
        let (e, t) = self.locate(s);
        self.polys[e].d1(t) / self.elements[e].h
    }

    /// Curvature w''(s) (1/m).
    pub fn curvature(&self, s: f64) -> f64 {
        let (e, t) = self.locate(s);
        let h = self.elements[e].h;
        self.polys[e].d2(t) / (h * h)
    }

    /// Bending moment EI (w'' − κ) at `s` (N·m).
    pub fn moment(&self, s: f64) -> f64 {
        let (e, t) = self.locate(s);
        let d = &self.elements[e];
        d.ei * (self.polys[e].d2(t) / (d.h * d.h) - d.kappa)
    }

    /// Small-slope contraction `∫₀ˢ ½ w'² ds` (m).
    #[inline]
    pub fn contraction_to(&self, s: f64) -> f64 {
        let (e, t) = self.locate(s);
        let c = &self.contraction_polys[e];
        let mut acc = c[6];
        for k in (0..6).rev() {
            acc = acc * t + c[k];
        }
        self.contraction_at_node[e] + acc * t
    }

    /// Horizontal distance of the point at arc length `s` from the back end (s = 0),
    /// `X(s) = s − ∫₀ˢ ½ w'²` (m).
    #[inline]
    pub fn x_of(&self, s: f64) -> f64 {
        s - self.contraction_to(s)
    }

    /// `X(s)` at node `i` (m): [`Shape::x_of`] at `nodes()[i].s`, without locating it.
    #[inline]
    pub fn x_at_node(&self, i: usize) -> f64 {
        self.nodes[i].s - self.contraction_at_node[i]
    }

    /// Contraction `L − X(L)` of the whole robot (m).
    pub fn contraction(&self) -> f64 {
        *self.contraction_at_node.last().unwrap_or(&0.0)
    }

    /// Horizontal span `X(L)` (m).
    pub fn span(&self) -> f64 {
        self.length - self.contraction()
    }

    /// The highest point: `(height m, arc length m)`.
    pub fn peak(&self) -> (f64, f64) {
        *self.peak.get_or_init(|| {
            let mut best = (f64::NEG_INFINITY, 0.0);
            for (e, p) in self.polys.iter().enumerate() {
                // The Bernstein bound rules out most elements without root-finding; the margin
                // covers its round-off and the evaluation's, both relative to the coefficients.
                let size: f64 = p.0.iter().map(|c| c.abs()).sum();
                if p.upper_bound_on_unit() + BOUND_MARGIN * size < best.0 {
                    continue;
                }
                let (t, v) = p.max_on_unit();
                if v > best.0 {
                    best = (v, self.nodes[e].s + t * self.elements[e].h);
                }
            }
            best
        })
    }

    /// The lowest point: `(height m, arc length m)`.
    pub fn lowest(&self) -> (f64, f64) {
        let mut best = (f64::INFINITY, 0.0);
        for (e, p) in self.polys.iter().enumerate() {
            let (t, v) = p.min_on_unit();
            if v < best.0 {
                best = (v, self.nodes[e].s + t * self.elements[e].h);
            }
        }
        best
    }

    /// Steepest slope magnitude (rad), from the element polynomials.
    pub fn max_slope(&self) -> f64 {
        let mut best = 0.0f64;
        for (e, p) in self.polys.iter().enumerate() {
            let h = self.elements[e].h;
            // Slope extrema: ends, and roots of w'' (a quadratic) — sample them exactly.
            let d1 = Quartic([p.0[1], 2.0 * p.0[2], 3.0 * p.0[3], 4.0 * p.0[4], 0.0]);
            // The Bernstein bounds of the slope rule out most elements without root-finding
            // (with a margin over round-off, as in [`Shape::peak`]).
            let size: f64 = d1.0.iter().map(|c| c.abs()).sum();
            let bound = d1.upper_bound_on_unit().max(-d1.lower_bound_on_unit());
            if (bound + BOUND_MARGIN * size) / h < best {
                continue;
            }
            let (_, lo) = d1.min_on_unit();
            let (_, hi) = d1.max_on_unit();
            best = best.max(lo.abs() / h).max(hi.abs() / h);
        }
        best
    }

    /// `n ≥ 2` evenly spaced samples `(s, X(s), w(s))` along the arc length.
    pub fn samples(&self, n: usize) -> Vec<[f64; 3]> {
        let n = n.max(2);
        (0..n)
            .map(|k| {
                let s = self.length * k as f64 / (n - 1) as f64;
                [s, self.x_of(s), self.height(s)]
            })
            .collect()
    }

    /// Total weight the obstacles and supports must carry (N, downward positive).
    pub fn total_load(&self) -> f64 {
        self.total_load
    }

    /// Nodal point reactions `(force up, couple ccw)`; zone elements carry their own weight
    /// in addition (see [`Shape::contacts`]).
    pub fn point_reactions(&self) -> &[(f64, f64)] {
        &self.reactions
    }

    pub(crate) fn fill(
        &mut self,
        length: f64,
        nodes: &[Node],
        system: &System,
        total_load: f64,
        solve_id: u64,
        stats: SolveStats,
    ) {
        self.length = length;
        self.nodes.clear();
        self.nodes.extend_from_slice(nodes);
        self.elements.clone_from(&system.elements);
        self.polys.clear();
        self.contraction_at_node.clear();
        self.contraction_at_node.push(0.0);
        self.contraction_polys.clear();
        let mut acc = 0.0;
        for e in 0..self.elements.len() {
            let p = system.element_shape(e);
            let h = self.elements[e].h;
            // w'(s) h = p'(t) = a0 + a1 t + a2 t² + a3 t³; ½ w'² ds = p'(t)² / (2h) dt.
            let a = [p.0[1], 2.0 * p.0[2], 3.0 * p.0[3], 4.0 * p.0[4]];
            let mut poly = [0.0; 7];
            for (i, ai) in a.iter().enumerate() {
                for (j, aj) in a.iter().enumerate() {
                    poly[i + j] += ai * aj;
                }
            }
            let half_over_h = 0.5 / h;
            for (c, inv) in poly.iter_mut().zip(INVERSE_POWERS) {
                *c *= half_over_h * inv;
            }
            acc += poly.iter().sum::<f64>();
            self.contraction_at_node.push(acc);
            self.contraction_polys.push(poly);
            self.polys.push(p);
        }
        self.reactions.clear();
        for (i, n) in nodes.iter().enumerate() {
            let constrained = n.support.is_some() || n.contact != NodeContact::Free;
            if constrained {
                self.reactions.push((system.reaction(2 * i), system.reaction(2 * i + 1)));
            } else {
                self.reactions.push((0.0, 0.0));
            }
        }
        self.total_load = total_load;
        self.solve_id = solve_id;
        self.stats = stats;
        self.peak = std::sync::OnceLock::new();
    }
}

#[cfg(test)]
mod tests {
    use super::Quartic;
    use crate::beam::{ShapeSolver, SolverOptions};
    use crate::math::Rng;
    use crate::robot::Robot;

    /// The peak and the steepest slope found with the Bernstein skips are those of root-finding
    /// every element, value and place, on random arches (warm solves, as the simulator makes).
    #[test]
    fn bound_skips_keep_the_peak_and_the_steepest_slope() {
        let robot = Robot::default_robot();
        let mut solver = ShapeSolver::new(SolverOptions::default()).unwrap();
        let mut shape = super::Shape::default();
        let mut rng = Rng::seed_from_u64(7);
        for _ in 0..200 {
            let v: Vec<f64> = (0..5).map(|_| rng.range(-1500.0, 520.0)).collect();
            solver.solve_into(&robot.problem(&v).unwrap(), &mut shape).unwrap();
            let mut peak = (f64::NEG_INFINITY, 0.0);
            let mut slope = 0.0f64;
            for (e, p) in shape.polys.iter().enumerate() {
                let (t, v) = p.max_on_unit();
                if v > peak.0 {
                    peak = (v, shape.nodes[e].s + t * shape.elements[e].h);
                }
                let h = shape.elements[e].h;
                let d1 = Quartic([p.0[1], 2.0 * p.0[2], 3.0 * p.0[3], 4.0 * p.0[4], 0.0]);
                slope = slope.max(d1.min_on_unit().1.abs() / h).max(d1.max_on_unit().1.abs() / h);
            }
            assert_eq!(shape.peak(), peak, "{v:?}");
            assert_eq!(shape.max_slope(), slope, "{v:?}");
        }
    }
}
