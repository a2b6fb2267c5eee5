//! How close a solved shape comes to a roof's safety line — exactly, not on a sampled
//! outline.
//!
//! `Δy = y_top − y_safety` is largest where the top surface peaks under a flat stretch of
//! roof, at a roof vertex (a step or a kink) above the robot, or where the robot's slope
//! matches a sloping stretch. Those candidates are found per element from its exact
//! polynomial; elements whose Bernstein bound cannot beat the best value found so far (from
//! the peak on) are skipped, which is most of them.

use super::roof::{Clearance, Roof, RoofLoss};
use crate::beam::Shape;
use crate::math::poly::Quartic;

/// Newton iterations that put the robot exactly under a roof vertex (inverting `x(s)` from
/// the linear guess; the small-slope `x` is nearly linear in `s`, so a few are exact).
const VERTEX_NEWTON_STEPS: usize = 4;

/// The clearance of `shape` (back end at world `back_x`, top surface `thickness` above the
/// underside) under `roof` with the loss parameters `loss`.
pub fn shape_clearance(shape: &Shape, back_x: f64, thickness: f64, roof: &Roof, loss: &RoofLoss) -> Clearance {
    let Some(extent) = roof.extent() else {
        return Clearance::unconstrained();
    };
    let mut search = Search { shape, back_x, thickness, roof, loss, best: f64::NEG_INFINITY, best_x: f64::NAN };
    // Start from the peak: a value the answer cannot be below, so the bound skips most
    // elements from the first one on.
    let (peak, peak_s) = shape.peak();
    let x = back_x + shape.x_of(peak_s);
    let safety = roof.height_at(x) - loss.margin;
    if safety.is_finite() && x >= extent.0 && x <= extent.1 {
        (search.best, search.best_x) = (peak + thickness - safety, x);
    }
    for e in 0..shape.elements().len() {
        search.element(e, extent);
    }
    let Search { best, best_x, .. } = search;
    if !best.is_finite() {
        return Clearance::unconstrained();
    }
    Clearance { delta_max: best, x_at: best_x, collided: best > 0.0, loss: loss.loss_of(best) }
}

/// The shape under the roof, and the largest `Δy` found so far with its world x.
struct Search<'a> {
    shape: &'a Shape,
    back_x: f64,
    thickness: f64,
    roof: &'a Roof,
    loss: &'a RoofLoss,
    best: f64,
    best_x: f64,
}

/// One element of the shape: its arc lengths, world x at both ends, length and polynomial.
struct Element {
    sa: f64,
    sb: f64,
    xa: f64,
    xb: f64,
    h: f64,
    poly: Quartic,
}

impl Element {
    /// The element parameter of world `x`, x taken as linear in it (clamped to the element).
    #[inline]
    fn t_of(&self, x: f64) -> f64 {
        ((x - self.xa) / (self.xb - self.xa)).clamp(0.0, 1.0)
    }
}

impl Search<'_> {
    /// The candidates of element `e` (under the roof's `extent`), unless its Bernstein bound
    /// cannot beat the best value found so far.
    #[inline]
    fn element(&mut self, e: usize, (rx0, rx1): (f64, f64)) {
        let (shape, back_x) = (self.shape, self.back_x);
        let nodes = shape.nodes();
        let (sa, sb) = (nodes[e].s, nodes[e + 1].s);
        let (xa, xb) = (back_x + shape.x_at_node(e), back_x + shape.x_at_node(e + 1));
        if xb < rx0 || xa > rx1 {
            return;
        }
        let poly = shape.element_polynomial(e);
        let safety_low = self.roof.min_height_over(xa.max(rx0), xb.min(rx1)) - self.loss.margin;
        if poly.upper_bound_on_unit() + self.thickness - safety_low <= self.best {
            return;
        }
        let el = Element { sa, sb, xa, xb, h: shape.elements()[e].h, poly };
        self.consider(&el, 0.0);
        self.consider(&el, 1.0);
        let (tm, _) = poly.max_on_unit();
        self.consider(&el, tm);
        // Roof vertices above the element, and slope-matching points of sloping stretches.
        let vertices = self.roof.vertices();
        let first = vertices.partition_point(|v| v.0 < xa);
        let mut k = first.saturating_sub(1);
        while k < vertices.len() && vertices[k].0 <= xb {
            let (x0, y0) = vertices[k];
            if x0 >= xa && x0 <= xb {
                self.under_vertex(&el, (x0, y0));
            }
            if let Some(&(x1, y1)) = vertices.get(k + 1) {
                if x1 > x0 && x1 >= xa && x0 <= xb && y1 != y0 {
                    self.slope_matches(&el, (x0, y0), (x1, y1));
                }
            }
            k += 1;
        }
    }

    /// The point at parameter `t` of the element (clamped to it).
    #[inline]
    fn consider(&mut self, el: &Element, t: f64) {
        let s = el.sa + t.clamp(0.0, 1.0) * el.h;
        let x = self.back_x + self.shape.x_of(s);
        let safety = self.roof.height_at(x) - self.loss.margin;
        if !safety.is_finite() {
            return;
        }
        let dy = self.shape.height(s) + self.thickness - safety;
        if dy > self.best {
            self.best = dy;
            self.best_x = x;
        }
    }

    /// The robot exactly under the roof vertex `(x0, y0)`: `x(s)` inverted by Newton from the
    /// linear guess.
    #[inline]
    fn under_vertex(&mut self, el: &Element, (x0, y0): (f64, f64)) {
        let shape = self.shape;
        let mut s = el.sa + el.t_of(x0) * el.h;
        for _ in 0..VERTEX_NEWTON_STEPS {
            let slope = shape.slope(s);
            s -= (self.back_x + shape.x_of(s) - x0) / (1.0 - 0.5 * slope * slope);
            s = s.clamp(el.sa, el.sb);
        }
        let dy = shape.height(s) + self.thickness - (y0 - self.loss.margin);
        if dy > self.best {
            self.best = dy;
            self.best_x = x0;
        }
    }

    /// The points of the element where its slope matches the roof stretch from `(x0, y0)`
    /// to `(x1, y1)`: the maxima of `w − m x` on the overlap, x ≈ linear in t over the element.
    #[inline]
    fn slope_matches(&mut self, el: &Element, (x0, y0): (f64, f64), (x1, y1): (f64, f64)) {
        let m = (y1 - y0) / (x1 - x0);
        let mut q = el.poly;
        q.0[1] -= m * (el.xb - el.xa);
        let (t0, t1) = (el.t_of(x0), el.t_of(x1));
        let mut roots = [0.0; 3];
        let n = q.derivative_roots(&mut roots);
        for &t in &roots[..n] {
            if t >= t0 && t <= t1 {
                self.consider(el, t);
            }
        }
    }
}
