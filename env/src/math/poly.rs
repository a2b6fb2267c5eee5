//! Polynomials of degree ≤ 4 on the unit interval, as the shape of one beam element is.
//!
//! The extrema finder is exact up to root-finding tolerance: the derivative's roots are
//! bracketed between the roots of the second derivative and polished by bisection-Newton,
//! so a minimum inside an element (a penetration, a peak) is never missed by sampling.

/// A coefficient of the second derivative (the quadratic whose roots split the unit interval
/// for the derivative's roots) below this fraction of the largest is zero: it is solved as the
/// linear or constant it then is (no root at infinity).
const NEGLIGIBLE_COEFFICIENT: f64 = 1e-14;

/// A polynomial `c[0] + c[1] t + … + c[4] t⁴` in the local coordinate `t ∈ [0, 1]`.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Quartic(pub [f64; 5]);

impl Quartic {
    /// Value at `t` (Horner).
    #[inline]
    pub fn eval(&self, t: f64) -> f64 {
        let c = &self.0;
        (((c[4] * t + c[3]) * t + c[2]) * t + c[1]) * t + c[0]
    }

    /// First derivative with respect to `t` at `t`.
    #[inline]
    pub fn d1(&self, t: f64) -> f64 {
        let c = &self.0;
        ((4.0 * c[4] * t + 3.0 * c[3]) * t + 2.0 * c[2]) * t + c[1]
    }

    /// Second derivative with respect to `t` at `t`.
    #[inline]
    pub fn d2(&self, t: f64) -> f64 {
        let c = &self.0;
        (12.0 * c[4] * t + 6.0 * c[3]) * t + 2.0 * c[2]
    }

    /// Third derivative with respect to `t` at `t`.
    #[inline]
    pub fn d3(&self, t: f64) -> f64 {
        let c = &self.0;
        24.0 * c[4] * t + 6.0 * c[3]
    }

    /// `self - other`.
    #[inline]
    pub fn sub(&self, other: &Quartic) -> Quartic {
        let mut c = self.0;
        for (a, b) in c.iter_mut().zip(other.0.iter()) {
            *a -= b;
        }
        Quartic(c)
    }

    /// A lower bound of the polynomial over `[0, 1]`: the least of its Bernstein
    /// coefficients (the curve lies in their convex hull). Cheap; exact at the ends.
    #[inline]
    pub fn lower_bound_on_unit(&self) -> f64 {
        let c = &self.0;
        // Bernstein coefficients of degree 4 from the monomial ones.
        let b0 = c[0];
        let b1 = c[0] + c[1] / 4.0;
        let b2 = c[0] + c[1] / 2.0 + c[2] / 6.0;
        let b3 = c[0] + 0.75 * c[1] + 0.5 * c[2] + 0.25 * c[3];
        let b4 = c[0] + c[1] + c[2] + c[3] + c[4];
        b0.min(b1).min(b2).min(b3).min(b4)
    }

    /// An upper bound of the polynomial over `[0, 1]` (the largest Bernstein coefficient).
    #[inline]
    pub fn upper_bound_on_unit(&self) -> f64 {
        let c = &self.0;
        let b0 = c[0];
        let b1 = c[0] + c[1] / 4.0;
        let b2 = c[0] + c[1] / 2.0 + c[2] / 6.0;
        let b3 = c[0] + 0.75 * c[1] + 0.5 * c[2] + 0.25 * c[3];
        let b4 = c[0] + c[1] + c[2] + c[3] + c[4];
        b0.max(b1).max(b2).max(b3).max(b4)
    }

    /// The minimum over `[0, 1]`: `(t, value)`.
    pub fn min_on_unit(&self) -> (f64, f64) {
        self.extremum(|a, b| a < b)
    }

    /// The maximum over `[0, 1]`: `(t, value)`.
    pub fn max_on_unit(&self) -> (f64, f64) {
        self.extremum(|a, b| a > b)
    }

    fn extremum(&self, better: impl Fn(f64, f64) -> bool) -> (f64, f64) {
        let mut best = (0.0, self.eval(0.0));
        let end = (1.0, self.eval(1.0));
        if better(end.1, best.1) {
            best = end;
        }
        let mut roots = [0.0; 3];
        let n = self.derivative_roots(&mut roots);
        for &t in &roots[..n] {
            let v = self.eval(t);
            if better(v, best.1) {
                best = (t, v);
            }
        }
        best
    }

    /// Roots of the first derivative inside `(0, 1)`, written to `out`; returns their count.
    pub fn derivative_roots(&self, out: &mut [f64; 3]) -> usize {
        // Split [0, 1] where the second derivative (a quadratic) vanishes: the first
        // derivative is monotone on each piece and has at most one root there.
        let c = &self.0;
        let (a, b, cc) = (12.0 * c[4], 6.0 * c[3], 2.0 * c[2]);
        let mut cuts = [0.0, 1.0, 1.0, 1.0];
        let mut ncut = 1;
        let add_cut = |t: f64, cuts: &mut [f64; 4], ncut: &mut usize| {
            if t > 0.0 && t < 1.0 {
                cuts[*ncut] = t;
                *ncut += 1;
            }
        };
        let scale = a.abs().max(b.abs()).max(cc.abs());
        if scale > 0.0 {
            if a.abs() > NEGLIGIBLE_COEFFICIENT * scale {
                let disc = b * b - 4.0 * a * cc;
                if disc >= 0.0 {
                    let sq = disc.sqrt();
                    // Numerically stable pair of roots.
                    let qq = -0.5 * (b + b.signum() * sq);
                    let (r1, r2) = if qq != 0.0 { (qq / a, cc / qq) } else { (0.0, 0.0) };
                    let (lo, hi) = if r1 < r2 { (r1, r2) } else { (r2, r1) };
                    add_cut(lo, &mut cuts, &mut ncut);
                    if hi != lo {
                        add_cut(hi, &mut cuts, &mut ncut);
                    }
                }
            } else if b.abs() > NEGLIGIBLE_COEFFICIENT * scale {
                add_cut(-cc / b, &mut cuts, &mut ncut);
            }
        }
        cuts[ncut] = 1.0;
        let pieces = &mut cuts[..=ncut];
        pieces.sort_by(|x, y| x.total_cmp(y));
        let mut n = 0;
        for w in 0..ncut {
            let (lo, hi) = (pieces[w], pieces[w + 1]);
            if hi <= lo {
                continue;
            }
            if let Some(t) = self.bracketed_d1_root(lo, hi) {
                if t > 0.0 && t < 1.0 && n < 3 {
                    out[n] = t;
                    n += 1;
                }
            }
        }
        n
    }

    /// Root of the first derivative on `[lo, hi]`, where it is monotone, if it changes sign.
    fn bracketed_d1_root(&self, mut lo: f64, mut hi: f64) -> Option<f64> {
        let mut flo = self.d1(lo);
        let fhi = self.d1(hi);
        if flo == 0.0 {
            return Some(lo);
        }
        if fhi == 0.0 {
            return Some(hi);
        }
        if flo.signum() == fhi.signum() {
            return None;
        }
        let mut t = 0.5 * (lo + hi);
        for _ in 0..100 {
            let f = self.d1(t);
            if f == 0.0 {
                return Some(t);
            }
            if f.signum() == flo.signum() {
                lo = t;
                flo = f;
            } else {
                hi = t;
            }
            // Newton step, kept inside the bracket; bisection otherwise.
            let df = self.d2(t);
            let newton = if df != 0.0 { t - f / df } else { f64::NAN };
            let next = if newton > lo && newton < hi { newton } else { 0.5 * (lo + hi) };
            let step = (next - t).abs();
            t = next;
            if hi - lo < 4.0 * f64::EPSILON || step < 4.0 * f64::EPSILON {
                break;
            }
        }
        Some(t)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn extrema_of_a_shifted_quartic() {
        // (t - 0.3)^2 (t - 0.8)^2 has minima 0 at 0.3 and 0.8 and a local max between.
        // Expanded: t^4 - 2.2 t^3 + 1.69 t^2 - 0.528 t + 0.0576 ... computed below.
        let r1: f64 = 0.3;
        let r2: f64 = 0.8;
        let p = Quartic([
            r1 * r1 * r2 * r2,
            -2.0 * r1 * r2 * (r1 + r2),
            r1 * r1 + r2 * r2 + 4.0 * r1 * r2,
            -2.0 * (r1 + r2),
            1.0,
        ]);
        assert!(p.eval(r1).abs() < 1e-14 && p.eval(r2).abs() < 1e-14);
        let mut roots = [0.0; 3];
        let n = p.derivative_roots(&mut roots);
        assert_eq!(n, 3, "roots {:?}", roots);
        assert!((roots[0] - 0.3).abs() < 1e-12, "roots {:?}", roots);
        assert!((roots[1] - 0.55).abs() < 1e-12);
        assert!((roots[2] - 0.8).abs() < 1e-12);
        let (tmax, vmax) = p.max_on_unit();
        assert_eq!(tmax, 0.0);
        assert!((vmax - p.eval(0.0)).abs() < 1e-15);
        let (tmin, vmin) = p.min_on_unit();
        assert!(vmin.abs() < 1e-14, "min {vmin} at {tmin}");
    }

    #[test]
    fn bernstein_bounds_enclose_the_polynomial() {
        let p = Quartic([0.3, -2.0, 5.0, -1.0, -2.5]);
        let (lo, hi) = (p.lower_bound_on_unit(), p.upper_bound_on_unit());
        for k in 0..=1000 {
            let v = p.eval(k as f64 / 1000.0);
            assert!(v >= lo - 1e-12 && v <= hi + 1e-12);
        }
        assert!(lo <= p.min_on_unit().1 && hi >= p.max_on_unit().1);
        // Degree elevation check: a constant has all coefficients equal.
        let c = Quartic([2.0, 0.0, 0.0, 0.0, 0.0]);
        assert_eq!((c.lower_bound_on_unit(), c.upper_bound_on_unit()), (2.0, 2.0));
    }

    #[test]
    fn monotone_polynomial_has_extrema_at_ends() {
        let p = Quartic([1.0, 2.0, 0.0, 0.0, 0.0]);
        assert_eq!(p.min_on_unit(), (0.0, 1.0));
        assert_eq!(p.max_on_unit(), (1.0, 3.0));
    }
}
