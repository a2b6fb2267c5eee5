//! How close a geometrically exact (elastica) shape comes to a roof's safety line: the
//! counterpart of [`super::clearance`] for [`ElasticaShape`], on its C¹ curve (a cubic
//! Hermite `x(τ)`, `y(τ)` per segment), not on sampled points.
//!
//! `Δy = y_top − y_safety` is largest at a segment's end, at a maximum of its height under a
//! flat stretch of roof, under a roof vertex, or where the curve's slope `y'/x'` matches a
//! sloping stretch (a root of the quadratic `y' − m x'`). As in the small-slope clearance, the
//! top surface lies `thickness` above the underside; segments whose Bernstein bound (the
//! largest of the Hermite cubic's control values) cannot beat the best value found so far
//! are skipped.

use super::roof::{Clearance, Roof, RoofLoss};
use crate::elastica::{hermite, hermite_slope, hermite_stationary, ElasticaShape};

/// Newton iterations that put the curve exactly under a roof vertex (x(τ) is monotone and
/// nearly linear on a segment).
const VERTEX_NEWTON_STEPS: usize = 8;

/// The clearance of `shape` (back end at world `back_x`, top surface `thickness` above the
/// underside) under `roof` with the loss parameters `loss`.
pub fn exact_clearance(shape: &ElasticaShape, back_x: f64, thickness: f64, roof: &Roof, loss: &RoofLoss) -> Clearance {
    let Some((rx0, rx1)) = roof.extent() else {
        return Clearance::unconstrained();
    };
    let mut best = (f64::NEG_INFINITY, f64::NAN);
    let (peak, peak_s) = shape.peak();
    let x = back_x + shape.x_of(peak_s);
    let safety = roof.height_at(x) - loss.margin;
    if safety.is_finite() {
        best = (peak + thickness - safety, x);
    }
    for e in 0..shape.s.len().saturating_sub(1) {
        let seg = Segment::of(shape, e, back_x);
        if seg.x.1 < rx0 || seg.x.0 > rx1 {
            continue;
        }
        let safety_low = roof.min_height_over(seg.x.0.max(rx0), seg.x.1.min(rx1)) - loss.margin;
        if seg.upper_bound() + thickness - safety_low <= best.0 {
            continue;
        }
        let consider = |t: f64, best: &mut (f64, f64)| {
            let (x, y) = seg.at(t);
            let safety = roof.height_at(x) - loss.margin;
            if safety.is_finite() && y + thickness - safety > best.0 {
                *best = (y + thickness - safety, x);
            }
        };
        consider(0.0, &mut best);
        consider(1.0, &mut best);
        let (y, dy) = (seg.y, seg.dy);
        for t in hermite_stationary(y.0, y.1, dy.0, dy.1).into_iter().flatten() {
            consider(t, &mut best);
        }
        let vertices = roof.vertices();
        let mut k = vertices.partition_point(|v| v.0 < seg.x.0).saturating_sub(1);
        while k < vertices.len() && vertices[k].0 <= seg.x.1 {
            let (x0, y0) = vertices[k];
            if x0 >= seg.x.0 && x0 <= seg.x.1 {
                let (_, y) = seg.at(seg.under(x0));
                let dy = y + thickness - (y0 - loss.margin);
                if dy > best.0 {
                    best = (dy, x0);
                }
            }
            if let Some(&(x1, y1)) = vertices.get(k + 1) {
                if x1 > x0 && x1 >= seg.x.0 && x0 <= seg.x.1 && y1 != y0 {
                    // The maxima of y − m x: the stationary points of that Hermite cubic.
                    let m = (y1 - y0) / (x1 - x0);
                    let (a, b) = (seg.y.0 - m * seg.x.0, seg.y.1 - m * seg.x.1);
                    let (da, db) = (seg.dy.0 - m * seg.dx.0, seg.dy.1 - m * seg.dx.1);
                    for t in hermite_stationary(a, b, da, db).into_iter().flatten() {
                        let x = seg.at(t).0;
                        if x >= x0 && x <= x1 {
                            consider(t, &mut best);
                        }
                    }
                }
            }
            k += 1;
        }
    }
    let (delta, x_at) = best;
    if !delta.is_finite() {
        return Clearance::unconstrained();
    }
    Clearance { delta_max: delta, x_at, collided: delta > 0.0, loss: loss.loss_of(delta) }
}

/// One segment's Hermite data in world x: `(a, b, da, db)` per unit `τ` for x and for y.
struct Segment {
    x: (f64, f64),
    dx: (f64, f64),
    y: (f64, f64),
    dy: (f64, f64),
}

impl Segment {
    fn of(shape: &ElasticaShape, e: usize, back_x: f64) -> Segment {
        let h = shape.s[e + 1] - shape.s[e];
        let (t0, t1) = (shape.theta[e], shape.theta[e + 1]);
        Segment {
            x: (back_x + shape.x[e], back_x + shape.x[e + 1]),
            dx: (h * t0.cos(), h * t1.cos()),
            y: (shape.y[e], shape.y[e + 1]),
            dy: (h * t0.sin(), h * t1.sin()),
        }
    }

    /// The point at `τ`.
    fn at(&self, t: f64) -> (f64, f64) {
        let t = t.clamp(0.0, 1.0);
        (hermite(self.x.0, self.x.1, self.dx.0, self.dx.1, t), hermite(self.y.0, self.y.1, self.dy.0, self.dy.1, t))
    }

    /// The largest Bernstein control value of the height: an upper bound on the segment.
    fn upper_bound(&self) -> f64 {
        let (a, b) = self.y;
        (a.max(b)).max(a + self.dy.0 / 3.0).max(b - self.dy.1 / 3.0)
    }

    /// `τ` of world `x` on the segment (Newton from the linear guess, clamped).
    fn under(&self, x: f64) -> f64 {
        let span = self.x.1 - self.x.0;
        let mut t = if span > 0.0 { ((x - self.x.0) / span).clamp(0.0, 1.0) } else { 0.0 };
        for _ in 0..VERTEX_NEWTON_STEPS {
            let slope = hermite_slope(self.x.0, self.x.1, self.dx.0, self.dx.1, t);
            if !(slope > 0.0) {
                break;
            }
            t = (t - (self.at(t).0 - x) / slope).clamp(0.0, 1.0);
        }
        t
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::elastica::{solve_elastica, ElasticaOptions};
    use crate::robot::Robot;

    /// The exact clearance is the largest Δy of a dense sampling of the curve (never below
    /// it, and above it by no more than the sampling misses: at a roof step over a slope of
    /// up to 0.8 rad, the height change over one sample spacing `L/200 000`, 2.5 µm).
    #[test]
    fn matches_a_dense_sampling_under_sloped_and_stepped_roofs() {
        let robot = Robot::default_robot();
        let v = [-950.0, -1500.0, -1430.0, -1290.0, -1380.0];
        let shape = solve_elastica(&robot.problem(&v).unwrap(), &ElasticaOptions::default(), None).unwrap();
        let loss = RoofLoss { margin: 0.001, ..RoofLoss::default() };
        let roofs = [
            Roof::step(0.1, 0.3, 0.6, 0.09, 0.085).unwrap(),
            Roof::new("slant", vec![(0.0, 0.12), (0.6, 0.07)]).unwrap(),
        ];
        for roof in &roofs {
            let c = exact_clearance(&shape, 0.02, robot.thickness(), roof, &loss);
            let mut sampled = f64::NEG_INFINITY;
            for k in 0..=200_000 {
                let s = shape.length() * k as f64 / 200_000.0;
                let x = 0.02 + shape.x_of(s);
                let safety = roof.height_at(x) - loss.margin;
                if safety.is_finite() {
                    sampled = sampled.max(shape.height(s) + robot.thickness() - safety);
                }
            }
            assert!(c.delta_max >= sampled - 1e-12, "{} < {sampled}", c.delta_max);
            assert!(
                c.delta_max - sampled < 2.5e-6,
                "{} vs {sampled} at x {} under {}",
                c.delta_max,
                c.x_at,
                roof.name()
            );
        }
    }
}
