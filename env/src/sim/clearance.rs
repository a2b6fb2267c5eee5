//! How close a solved shape comes to a roof's safety line — exactly, not on a sampled
//! outline.
//!
//! `Δy = y_top − y_safety` is largest where the top surface peaks under a flat stretch of
//! roof, at a roof vertex (a step or a kink) above the robot, or where the robot's slope
//! matches a sloping stretch. Those candidates are found per element and per stretch of
//! roof over it from the element's exact polynomial. Cheap bounds skip what cannot beat the
//! best value found so far (from the peak on): a flat roof over the whole body needs the
//! peak alone; an element whose Bernstein bound stays below it is skipped; so is a stretch
//! of roof over an element where the element's exact height range under it does.

use super::roof::{Clearance, Roof, RoofCursor, RoofLoss};
use crate::beam::Shape;
use crate::math::poly::Quartic;

/// Newton iterations that put the robot exactly under a roof vertex (inverting `x(t)` on the
/// element from the linear guess; the small-slope `x` is nearly linear, so a few are exact).
const VERTEX_NEWTON_STEPS: usize = 4;

/// The clearance of `shape` (back end at world `back_x`, top surface `thickness` above the
/// underside) under `roof` with the loss parameters `loss`.
pub fn shape_clearance(shape: &Shape, back_x: f64, thickness: f64, roof: &Roof, loss: &RoofLoss) -> Clearance {
    let (Some((rx0, rx1)), true) = (roof.extent(), shape.nodes().len() >= 2) else {
        return Clearance::unconstrained();
    };
    let last = shape.nodes().len() - 1;
    let (body0, body1) = (back_x + shape.x_at_node(0), back_x + shape.x_at_node(last));
    if body1 < rx0 || body0 > rx1 {
        return Clearance::unconstrained();
    }
    let mut search =
        Search { shape, back_x, thickness, roof, margin: loss.margin, best: f64::NEG_INFINITY, best_x: f64::NAN };
    let (peak, peak_s) = shape.peak();
    let x = back_x + shape.x_of(peak_s);
    if x >= rx0 && x <= rx1 {
        (search.best, search.best_x) = (peak + thickness - (roof.height_at(x) - loss.margin), x);
    }
    // No safety line over the body below the one over the peak: the peak is the answer.
    let mut cursor = RoofCursor::new(roof);
    let lowest = cursor.min_over(body0.max(rx0), body1.min(rx1)) - loss.margin;
    if peak + thickness - lowest > search.best {
        for e in 0..last {
            search.element(e, (rx0, rx1), lowest, &mut cursor);
        }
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
    margin: f64,
    best: f64,
    best_x: f64,
}

/// One element of the shape: its index, world x at both ends, length, polynomial, how far
/// its `x(t)` may stray from the chord `xa + t (xb − xa)` (in `t`), and its stationary points.
struct Element {
    e: usize,
    xa: f64,
    xb: f64,
    h: f64,
    poly: Quartic,
    bow: f64,
    /// The roots of `w'` inside the element, found when a stretch first needs them.
    stationary: Option<([f64; 3], usize)>,
}

impl Element {
    /// The element parameter of world `x` on the chord (clamped to the element).
    #[inline]
    fn t_of(&self, x: f64) -> f64 {
        ((x - self.xa) / (self.xb - self.xa)).clamp(0.0, 1.0)
    }

    /// The exact maximum height over `[t0, t1]`: the larger end or a stationary point inside.
    #[inline]
    fn max_height(&mut self, t0: f64, t1: f64) -> f64 {
        let poly = self.poly;
        let (roots, n) = *self.stationary.get_or_insert_with(|| {
            let mut roots = [0.0; 3];
            let n = poly.derivative_roots(&mut roots);
            (roots, n)
        });
        let inside = roots[..n].iter().filter(|&&t| t > t0 && t < t1);
        inside.fold(poly.eval(t0).max(poly.eval(t1)), |m, &t| m.max(poly.eval(t)))
    }
}

impl Search<'_> {
    /// The candidates of element `e` (under the roof's `extent`), unless its Bernstein bound
    /// over `lowest` (the lowest safety line over the body) cannot beat the best value found
    /// so far; then stretch by stretch of the roof over it.
    #[inline]
    fn element(&mut self, e: usize, (rx0, rx1): (f64, f64), lowest: f64, cursor: &mut RoofCursor<'_>) {
        let shape = self.shape;
        let (xa, xb) = (self.back_x + shape.x_at_node(e), self.back_x + shape.x_at_node(e + 1));
        if xb < rx0 || xa > rx1 {
            return;
        }
        let poly = shape.element_polynomial(e);
        let top = poly.upper_bound_on_unit() + self.thickness;
        if top - lowest <= self.best {
            return;
        }
        let (lo, hi) = (xa.max(rx0), xb.min(rx1));
        if top - (cursor.min_over(lo, hi) - self.margin) <= self.best {
            return;
        }
        // x(t) lies between the chord and the chord shifted by the element's contraction.
        let contraction = shape.contraction_at_node[e + 1] - shape.contraction_at_node[e];
        let bow = contraction / (xb - xa) + 1e-12;
        let mut el = Element { e, xa, xb, h: shape.elements()[e].h, poly, bow, stationary: None };
        if lo == xa {
            self.consider(&el, 0.0);
        }
        if hi == xb {
            self.consider(&el, 1.0);
        }
        let vertices = self.roof.vertices();
        let mut k = vertices.partition_point(|v| v.0 < lo).saturating_sub(1);
        while k < vertices.len() && vertices[k].0 <= hi {
            let a = vertices[k];
            if a.0 >= lo {
                self.vertex(&mut el, a, top);
            }
            if let Some(&b) = vertices.get(k + 1) {
                if b.0 > a.0 && b.0 >= lo {
                    self.stretch(&mut el, a, b, (lo, hi), top);
                }
            }
            k += 1;
        }
    }

    /// The roof vertex `(x0, y0)` above the element, unless the element's height range near
    /// it cannot beat the best value.
    #[inline]
    fn vertex(&mut self, el: &mut Element, (x0, y0): (f64, f64), top: f64) {
        let safety = y0 - self.margin;
        if top - safety <= self.best {
            return;
        }
        let t = el.t_of(x0);
        if el.max_height((t - el.bow).max(0.0), (t + el.bow).min(1.0)) + self.thickness - safety <= self.best {
            return;
        }
        self.under_vertex(el, (x0, y0));
    }

    /// The candidates of the element under the roof stretch `a`–`b` (clipped to the element's
    /// `lo..hi` under the roof), unless the element's height range over it cannot beat the
    /// best value: the maxima of `w − m x` inside it (its ends are the vertices').
    #[inline]
    fn stretch(&mut self, el: &mut Element, a: (f64, f64), b: (f64, f64), (lo, hi): (f64, f64), top: f64) {
        let (pa, pb) = (a.0.max(lo), b.0.min(hi));
        let m = (b.1 - a.1) / (b.0 - a.0);
        let roof_low = (a.1 + m * (pa - a.0)).min(a.1 + m * (pb - a.0)) - self.margin;
        if top - roof_low <= self.best {
            return;
        }
        let (t0, t1) = (el.t_of(pa), el.t_of(pb));
        let reach = el.max_height((t0 - el.bow).max(0.0), (t1 + el.bow).min(1.0)) + self.thickness;
        if reach - roof_low <= self.best {
            return;
        }
        let mut q = el.poly;
        q.0[1] -= m * (el.xb - el.xa);
        let mut roots = [0.0; 3];
        let n = q.derivative_roots(&mut roots);
        for &t in &roots[..n] {
            if t >= t0 && t <= t1 {
                // One Newton step on the exact condition w' = m x' (x' = h (1 − ½ w'²/h²)).
                let (d1, d2) = (el.poly.d1(t), el.poly.d2(t));
                let residual = d1 - m * el.h * (1.0 - 0.5 * (d1 / el.h).powi(2));
                let derivative = d2 * (1.0 + m * d1 / el.h);
                let polished = if derivative != 0.0 { t - residual / derivative } else { t };
                self.consider(el, if polished.is_finite() { polished } else { t });
            }
        }
    }

    /// World x of the element's point at `t`, exactly (`s − ∫ ½ w'²`).
    #[inline]
    fn x_at(&self, el: &Element, t: f64) -> f64 {
        let shape = self.shape;
        let c = &shape.contraction_polys[el.e];
        let inner = c.iter().rev().fold(0.0, |acc, &ck| acc * t + ck) * t;
        self.back_x + shape.nodes()[el.e].s + t * el.h - shape.contraction_at_node[el.e] - inner
    }

    /// The point at parameter `t` of the element (clamped to it).
    #[inline]
    fn consider(&mut self, el: &Element, t: f64) {
        let t = t.clamp(0.0, 1.0);
        let x = self.x_at(el, t);
        let safety = self.roof.height_at(x) - self.margin;
        if !safety.is_finite() {
            return;
        }
        let dy = el.poly.eval(t) + self.thickness - safety;
        if dy > self.best {
            self.best = dy;
            self.best_x = x;
        }
    }

    /// The robot exactly under the roof vertex `(x0, y0)`: `x(t)` inverted by Newton from the
    /// chord's guess (`dx/dt = h (1 − ½ w'²)`).
    #[inline]
    fn under_vertex(&mut self, el: &Element, (x0, y0): (f64, f64)) {
        let mut t = el.t_of(x0);
        for _ in 0..VERTEX_NEWTON_STEPS {
            let slope = el.poly.d1(t) / el.h;
            t = (t - (self.x_at(el, t) - x0) / (el.h * (1.0 - 0.5 * slope * slope))).clamp(0.0, 1.0);
        }
        let dy = el.poly.eval(t) + self.thickness - (y0 - self.margin);
        if dy > self.best {
            self.best = dy;
            self.best_x = x0;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::beam::{ShapeSolver, SolverOptions};
    use crate::math::Rng;
    use crate::robot::Robot;

    /// Arc-length samples of the dense check per shape.
    const DENSE_SAMPLES: usize = 20_000;

    /// `Δy` of the top surface at arc length `s` under the safety line, or `None` off the roof.
    fn delta_at(shape: &Shape, back_x: f64, thickness: f64, roof: &Roof, margin: f64, s: f64) -> Option<f64> {
        let safety = roof.height_at(back_x + shape.x_of(s)) - margin;
        safety.is_finite().then(|| shape.height(s) + thickness - safety)
    }

    /// The arc length whose `x(s)` is `x` (bisection; `x(s)` increases), if the body spans it.
    fn arc_length_at(shape: &Shape, x: f64) -> Option<f64> {
        let (mut lo, mut hi) = (0.0, shape.length());
        if x < shape.x_of(lo) || x > shape.x_of(hi) {
            return None;
        }
        for _ in 0..100 {
            let mid = 0.5 * (lo + hi);
            if shape.x_of(mid) < x {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        Some(hi)
    }

    /// A random roof whose safety line passes within ±3 mm of the shape's top over the
    /// body: a step (up or down), a slanted roof, a sinusoid, or a piecewise-linear profile
    /// with vertical steps; each covers the body, or only part of it.
    fn random_roof(rng: &mut Rng, (x0, x1): (f64, f64), top: f64, margin: f64) -> Roof {
        let mut y = || top + margin + rng.range(-0.003, 0.003);
        let (a, b) = (y(), y());
        let span = x1 - x0;
        let start = x0 + rng.range(-0.5, 0.4) * span;
        let end = x1 + rng.range(-0.4, 0.5) * span;
        let end = end.max(start + 0.05 * span);
        match rng.below(4) {
            0 => Roof::step(start, rng.range(start + 1e-4, end - 1e-4), end, a, b).unwrap(),
            1 => Roof::slanted(start, a, end, b).unwrap(),
            2 => {
                let amplitude = rng.range(0.0, 0.002).min(0.5 * a);
                let wavelength = span * rng.range(0.05, 1.5);
                Roof::sinusoidal(start, end, a, amplitude, wavelength, rng.range(0.0, 7.0)).unwrap()
            }
            _ => {
                let n = 3 + rng.below(10) as usize;
                let mut xs: Vec<f64> = (0..n).map(|_| rng.range(start, end)).collect();
                xs.sort_by(f64::total_cmp);
                let mut vertices = Vec::new();
                for (i, &x) in xs.iter().enumerate() {
                    vertices.push((x, top + margin + rng.range(-0.003, 0.003)));
                    if i % 3 == 1 {
                        vertices.push((x, top + margin + rng.range(-0.003, 0.003)));
                    }
                }
                Roof::new("piecewise", vertices).unwrap()
            }
        }
    }

    /// The clearance is never optimistic against a dense check, on random shapes under
    /// random step, slanted, sinusoidal and piecewise roofs near their tops: never below the
    /// densest sampled `Δy` (beyond round-off), never missing a collision the samples see,
    /// and above it by no more than the sampling can miss between two samples (the height
    /// change of the body and of the roof over one sample spacing, and the roof's vertices
    /// sampled exactly too).
    #[test]
    fn is_never_optimistic_against_a_dense_check() {
        let robot = Robot::default_robot();
        let mut solver = ShapeSolver::new(SolverOptions::default()).unwrap();
        let mut rng = Rng::seed_from_u64(15);
        let loss = RoofLoss::default();
        let thickness = robot.thickness();
        let (mut cases, mut collisions, mut worst_below, mut worst_above) = (0, 0, 0.0f64, 0.0f64);
        for _ in 0..40 {
            let limits = robot.limits;
            let v: Vec<f64> = (0..5).map(|_| limits.from_unit(rng.range(-1.0, 1.0))).collect();
            let mut shape = Shape::default();
            solver.solve_into(&robot.problem(&v).unwrap(), &mut shape).unwrap();
            let back_x = rng.range(-0.2, 0.2);
            let body = (back_x, back_x + shape.span());
            let top = shape.peak().0 + thickness;
            let spacing = shape.length() / DENSE_SAMPLES as f64;
            for _ in 0..25 {
                let roof = random_roof(&mut rng, body, top, loss.margin);
                let fast = shape_clearance(&shape, back_x, thickness, &roof, &loss);
                let mut dense = f64::NEG_INFINITY;
                for k in 0..=DENSE_SAMPLES {
                    let s = shape.length() * k as f64 / DENSE_SAMPLES as f64;
                    dense = dense.max(delta_at(&shape, back_x, thickness, &roof, loss.margin, s).unwrap_or(dense));
                }
                // The roof's vertices exactly too: at a vertical step the lower height holds
                // at one x only (where a roof ends in a step, nowhere else).
                for &(x0, _) in roof.vertices() {
                    if let Some(s) = arc_length_at(&shape, x0 - back_x) {
                        dense = dense.max(shape.height(s) + thickness - (roof.height_at(x0) - loss.margin));
                    }
                }
                let mut roof_slope = 0.0f64;
                for w in roof.vertices().windows(2) {
                    if w[1].0 > w[0].0 {
                        roof_slope = roof_slope.max(((w[1].1 - w[0].1) / (w[1].0 - w[0].0)).abs());
                    }
                }
                cases += 1;
                if !dense.is_finite() {
                    assert!(
                        !fast.collided && fast.delta_max <= -0.003,
                        "{fast:?} with no sample under {}",
                        roof.name()
                    );
                    continue;
                }
                collisions += usize::from(dense > 0.0);
                assert!(
                    !(dense > 0.0) || fast.collided,
                    "a collision missed under {}: {fast:?}, dense {dense}",
                    roof.name()
                );
                worst_below = worst_below.max(dense - fast.delta_max);
                assert!(
                    fast.delta_max >= dense - 1e-12,
                    "optimistic under {}: {} < {dense}",
                    roof.name(),
                    fast.delta_max
                );
                // Between two samples the top and the safety line each change by at most
                // their slope times the spacing (x advances no faster than s).
                let missable = spacing * (shape.max_slope() + roof_slope) + 1e-12;
                worst_above = worst_above.max(fast.delta_max - dense);
                assert!(
                    fast.delta_max - dense <= missable,
                    "{} above the dense {dense} by more than the samples can miss ({missable}) under {}",
                    fast.delta_max,
                    roof.name()
                );
            }
        }
        eprintln!("{cases} cases, {collisions} collisions, worst below {worst_below:e}, worst above {worst_above:e}");
        assert!(collisions > cases / 5 && collisions < cases * 4 / 5, "{collisions} collisions in {cases}");
    }
}
