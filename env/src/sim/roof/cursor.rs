//! Roof queries along a sweep: heights and interval minima at non-decreasing x, each in
//! amortised O(1) instead of a binary search over the vertices (what the roof clearance of a
//! shape and the observation's roof samples ask, element after element, cell after cell).
//!
//! The answers are the very values of [`Roof::height_at`] and [`Roof::min_height_over`]
//! (the same vertices, the same interpolation, the lower height at a vertical step). A query
//! left of the previous one is still right, only not amortised (the cursor searches again).

use super::{lerp, Roof};

/// Vertices a query walks past before it searches the rest instead.
const WALK: usize = 8;

/// A position in a roof's vertices that moves forward with the queries.
#[derive(Clone, Debug)]
pub struct RoofCursor<'a> {
    vertices: &'a [(f64, f64)],
    /// The number of vertices with `x ≤` the last query's x.
    right: usize,
}

impl<'a> RoofCursor<'a> {
    /// A cursor at the roof's left end.
    pub fn new(roof: &'a Roof) -> RoofCursor<'a> {
        RoofCursor { vertices: roof.vertices(), right: 0 }
    }

    /// Moves to `x`: afterwards `right` counts the vertices with `x_i ≤ x`.
    #[inline]
    fn seek(&mut self, x: f64) {
        let v = self.vertices;
        if self.right > 0 && v[self.right - 1].0 > x {
            self.right = v.partition_point(|p| p.0 <= x);
            return;
        }
        // A few steps on; a longer way (the first query on a long roof) by binary search.
        for _ in 0..WALK {
            if self.right == v.len() || v[self.right].0 > x {
                return;
            }
            self.right += 1;
        }
        self.right += v[self.right..].partition_point(|p| p.0 <= x);
    }

    /// [`Roof::height_at`] of `x`.
    #[inline]
    pub fn height_at(&mut self, x: f64) -> f64 {
        if x.is_nan() {
            return f64::NAN;
        }
        self.seek(x);
        height_left_of(self.vertices, self.right, x)
    }

    /// [`Roof::min_height_over`] of `[lo, hi]` (`lo ≤ hi`; the cursor moves to `lo`).
    #[inline]
    pub fn min_over(&mut self, lo: f64, hi: f64) -> f64 {
        if lo.is_nan() || hi.is_nan() {
            return f64::NAN;
        }
        let mut low = self.height_at(lo);
        let v = self.vertices;
        let mut end = self.right;
        while end < v.len() && v[end].0 <= hi {
            low = low.min(v[end].1);
            end += 1;
        }
        low.min(height_left_of(v, end, hi))
    }
}

/// The roof height at `x` given `right`, the number of vertices with `x_i ≤ x`: `+∞` outside
/// the extent, the lower height at a step, linear between vertices.
#[inline]
fn height_left_of(v: &[(f64, f64)], right: usize, x: f64) -> f64 {
    if right == 0 {
        return f64::INFINITY;
    }
    let left = v[right - 1];
    if left.0 == x {
        if right >= 2 && v[right - 2].0 == x {
            return left.1.min(v[right - 2].1);
        }
        return left.1;
    }
    match v.get(right) {
        Some(&next) => lerp(left, next, x),
        None => f64::INFINITY,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Rng;

    /// Every sweep answer is the binary-search answer, bit for bit, on roofs with steps,
    /// slopes and many vertices, at vertices, between them and outside the roof, forward,
    /// backward (not amortised) and in jumps over many vertices.
    #[test]
    fn sweeps_answer_as_the_roof_does() {
        let roofs = [
            Roof::step(0.1, 0.3, 0.6, 0.09, 0.085).unwrap(),
            Roof::new("wall", vec![(0.0, 0.02), (0.0, 0.01), (0.4, 0.012), (0.4, 0.02), (1.0, 0.018)]).unwrap(),
            Roof::sinusoidal(0.05, 0.9, 0.014, 0.003, 0.07, 0.4).unwrap(),
            Roof::open(),
        ];
        let mut rng = Rng::seed_from_u64(5);
        for roof in &roofs {
            let mut xs: Vec<f64> = (0..400).map(|_| rng.range(-0.1, 1.1)).collect();
            xs.extend(roof.vertices().iter().map(|v| v.0));
            xs.sort_by(f64::total_cmp);
            // Forward and backward, query after query and in long jumps (the binary search).
            for stride in [1, 1, 37, 37] {
                let queries: Vec<f64> = xs.iter().step_by(stride).copied().collect();
                let mut cursor = RoofCursor::new(roof);
                for w in queries.windows(2) {
                    let (lo, hi) = (w[0].min(w[1]), w[0].max(w[1]));
                    let x = w[0];
                    assert_eq!(cursor.height_at(x).to_bits(), roof.height_at(x).to_bits(), "{} at {x}", roof.name());
                    assert_eq!(
                        cursor.min_over(lo, hi).to_bits(),
                        roof.min_height_over(lo, hi).to_bits(),
                        "{} over {lo}..{hi}",
                        roof.name()
                    );
                }
                xs.reverse();
            }
        }
    }
}
