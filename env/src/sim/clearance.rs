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

/// The clearance of `shape` (back end at world `back_x`, top surface `thickness` above the
/// underside) under `roof` with the loss parameters `loss`.
pub fn shape_clearance(shape: &Shape, back_x: f64, thickness: f64, roof: &Roof, loss: &RoofLoss) -> Clearance {
    let Some((rx0, rx1)) = roof.extent() else {
        return Clearance::unconstrained();
    };
    let nodes = shape.nodes();
    let mut best = f64::NEG_INFINITY;
    let mut best_x = f64::NAN;
    // Start from the peak: a value the answer cannot be below, so the bound skips most
    // elements from the first one on.
    let (peak, peak_s) = shape.peak();
    let x = back_x + shape.x_of(peak_s);
    let safety = roof.height_at(x) - loss.margin;
    if safety.is_finite() && x >= rx0 && x <= rx1 {
        (best, best_x) = (peak + thickness - safety, x);
    }
    let vertices = roof.vertices();
    let mut roots = [0.0; 3];
    for (e, d) in shape.elements().iter().enumerate() {
        let (sa, sb) = (nodes[e].s, nodes[e + 1].s);
        let (xa, xb) = (back_x + shape.x_at_node(e), back_x + shape.x_at_node(e + 1));
        if xb < rx0 || xa > rx1 {
            continue;
        }
        let poly = shape.element_polynomial(e);
        let safety_low = roof.min_height_over(xa.max(rx0), xb.min(rx1)) - loss.margin;
        if poly.upper_bound_on_unit() + thickness - safety_low <= best {
            continue;
        }
        let consider = |t: f64, best: &mut f64, best_x: &mut f64| {
            let s = sa + t.clamp(0.0, 1.0) * d.h;
            let x = back_x + shape.x_of(s);
            let safety = roof.height_at(x) - loss.margin;
            if !safety.is_finite() {
                return;
            }
            let dy = shape.height(s) + thickness - safety;
            if dy > *best {
                *best = dy;
                *best_x = x;
            }
        };
        consider(0.0, &mut best, &mut best_x);
        consider(1.0, &mut best, &mut best_x);
        let (tm, _) = poly.max_on_unit();
        consider(tm, &mut best, &mut best_x);
        // Roof vertices above the element, and slope-matching points of sloping stretches.
        let to_t = |x: f64| ((x - xa) / (xb - xa)).clamp(0.0, 1.0);
        let first = vertices.partition_point(|v| v.0 < xa);
        let mut k = first.saturating_sub(1);
        while k < vertices.len() && vertices[k].0 <= xb {
            let (x0, y0) = vertices[k];
            if x0 >= xa && x0 <= xb {
                // The robot exactly under the vertex: invert x(s) by Newton from the linear guess.
                let mut s = sa + to_t(x0) * d.h;
                for _ in 0..4 {
                    let slope = shape.slope(s);
                    s -= (back_x + shape.x_of(s) - x0) / (1.0 - 0.5 * slope * slope);
                    s = s.clamp(sa, sb);
                }
                let dy = shape.height(s) + thickness - (y0 - loss.margin);
                if dy > best {
                    best = dy;
                    best_x = x0;
                }
            }
            if let Some(&(x1, y1)) = vertices.get(k + 1) {
                if x1 > x0 && x1 >= xa && x0 <= xb && y1 != y0 {
                    // Maximise w − m x on the overlap, x ≈ linear in t over the element.
                    let m = (y1 - y0) / (x1 - x0);
                    let mut q = poly;
                    q.0[1] -= m * (xb - xa);
                    let (t0, t1) = (to_t(x0), to_t(x1));
                    let n = q.derivative_roots(&mut roots);
                    for &t in &roots[..n] {
                        if t >= t0 && t <= t1 {
                            consider(t, &mut best, &mut best_x);
                        }
                    }
                }
            }
            k += 1;
        }
    }
    if !best.is_finite() {
        return Clearance::unconstrained();
    }
    Clearance { delta_max: best, x_at: best_x, collided: best > 0.0, loss: loss.loss_of(best) }
}
