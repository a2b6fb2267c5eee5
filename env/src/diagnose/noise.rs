//! The noise floor: how well the camera repeats itself, before any model is judged.
//!
//! From immediate repeats (consecutive shots of a session at identical voltages) the profile
//! difference is noise: each point of the second shot against the first shot's profile
//! interpolated at its x, `d = y_b − (t y_a,j + (1 − t) y_a,j+1)`, has variance
//! `σ² (1 + t² + (1 − t)² + 2 t (1 − t) ρ)`, where ρ is the noise's correlation between
//! neighbouring points (a camera's edge detector smooths along x). ρ itself comes from the
//! lag-1 products of the differences, matched to what they would be for that ρ (the two
//! interpolations share points, which correlates even white differences). A pair whose
//! variance is over [`PAIR_REJECT`] times the median pair's (an outlier shot in it, creep
//! between the two) is left out (against the lower median). The floor's standard error is
//! `σ² √(2/n_eff)` over the differences' effective number ([`NoiseFloor::effective`]), or the
//! scatter of the pairs' own variances over √pairs where that is larger; every threshold
//! that compares with the floor uses it, and counts a mean square over `n` points as
//! `n / (1 + 2 Σₖ rₖ²)` independent values, the `rₖ` the differences' own autocorrelation at
//! every lag ([`NoiseFloor::effective`]). Without repeats the floor is estimated from the
//! profiles' roughness —
//! the scatter of each point about a local quadratic through its neighbours — which is an
//! upper bound for white noise (it includes unresolved shape detail) but misses noise
//! correlated over several points: its uncertainty is stated as 100 %, and the report says so. The spatial
//! correlation length of the noise sets the effective number of independent points used by
//! the selection rule.

use super::dataset::Dataset;

/// How the noise floor was found.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum NoiseSource {
    /// Immediate repeats.
    Repeats,
    /// Profile roughness (no repeats in the data): an upper bound.
    Roughness,
    /// The σ column of the file.
    Stated,
}

/// The noise floor.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct NoiseFloor {
    /// Noise variance (m²).
    pub variance: f64,
    /// Its standard error (m²): `variance · √(2 / n_eff)` over the effective number of
    /// independent differences it rests on ([`NoiseFloor::effective`]), or the pairs' own
    /// scatter where that is larger (0 where unknown).
    pub variance_se: f64,
    /// How it was found.
    pub source: NoiseSource,
    /// Number of point differences or residuals it rests on.
    pub samples: usize,
    /// Spatial correlation length of the noise along x (m); 0 for white noise.
    pub correlation_length: f64,
    /// Lag-1 autocorrelation of the noise between neighbouring points of a shot (0: white or
    /// unknown): what a residual that is pure noise shows.
    pub lag1: f64,
    /// Repeat pairs used, and left out as not pure noise (an outlier shot, creep between the
    /// two: a variance over [`PAIR_REJECT`] times the median pair's).
    pub pairs: (usize, usize),
    /// Points per independent value for a mean square of the noise, `1 + 2 Σₖ rₖ²` over the
    /// repeat differences' own autocorrelation `rₖ` at lags `k = 1, 2, …` ([`variance_inflation`]),
    /// at least the first-order `(1 + ρ²)/(1 − ρ²)` of the measured lag-1 ρ; 1 for white or
    /// unknown noise.
    pub inflation: f64,
}

impl NoiseFloor {
    /// The relative uncertainty of the variance (`se / variance`; 0 where unknown).
    pub fn relative_se(&self) -> f64 {
        if self.variance > 0.0 {
            self.variance_se / self.variance
        } else {
            0.0
        }
    }

    /// The effective number of independent values among `n` neighbouring points of noise for
    /// a mean square (`n / inflation`, at least 1): what every threshold on a mean square
    /// over the floor counts.
    pub fn effective(&self, n: f64) -> f64 {
        (n / self.inflation.max(1.0)).max(1.0)
    }

    fn unknown(source: NoiseSource) -> NoiseFloor {
        NoiseFloor {
            variance: 0.0,
            variance_se: 0.0,
            source,
            samples: 0,
            correlation_length: 0.0,
            lag1: 0.0,
            pairs: (0, 0),
            inflation: 1.0,
        }
    }
}

/// A repeat pair whose difference variance is over this many times the median pair's is not
/// pure noise (with three or more pairs): it is left out of the floor.
pub const PAIR_REJECT: f64 = 2.5;

/// The effective number of independent values among `n` of a first-order autoregressive
/// sequence with lag-1 correlation `rho`, for a variance estimate: `n (1 − ρ²) / (1 + ρ²)`.
pub fn effective_count(n: f64, rho: f64) -> f64 {
    let r = rho.clamp(0.0, 0.99);
    n * (1.0 - r * r) / (1.0 + r * r)
}

/// Points per independent value for a mean square of the differences of `pairs`: `1 + 2 Σₖ rₖ²`
/// (the variance of a Gaussian sequence's mean square over that of white noise) with `rₖ` the
/// differences' pooled autocorrelation at lag `k` within a pair (`Σ dᵢ dᵢ₊ₖ / Σ dᵢ²`), summed
/// from lag 1 up to the first lag where it is no longer positive (at most a quarter of a
/// pair's points). Unlike the first-order formula of [`effective_count`], this counts noise
/// whose correlation decays slower than its lag-1 value suggests (a correlated part on top
/// of a white one).
fn variance_inflation(pairs: &[PairDifferences]) -> f64 {
    let energy: f64 = pairs.iter().map(PairDifferences::sum_sq).sum();
    let longest = pairs.iter().map(|p| p.d.len()).max().unwrap_or(0);
    if !(energy > 0.0) {
        return 1.0;
    }
    let mut sum = 0.0;
    for k in 1..=longest / 4 {
        let lagged: f64 =
            pairs.iter().map(|p| p.d.iter().zip(p.d.iter().skip(k)).map(|(a, b)| a * b).sum::<f64>()).sum();
        let r = lagged / energy;
        if !(r > 0.0) {
            break;
        }
        sum += r * r;
    }
    1.0 + 2.0 * sum
}

/// Pairs of consecutive shots with identical voltages (the first, the second).
pub fn repeat_pairs(data: &Dataset) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    for range in &data.sessions {
        for i in range.start + 1..range.end {
            if data.volts[i] == data.volts[i - 1] {
                out.push((i - 1, i));
            }
        }
    }
    out
}

/// Interpolates shot `a`'s profile at `x`: `(value, weight t of the left point, index of the
/// left point within the shot)`.
fn interpolate(data: &Dataset, a: usize, x: f64) -> Option<(f64, f64, usize)> {
    let r = data.points[a].clone();
    let xs = &data.x[r.clone()];
    let j = xs.partition_point(|&v| v <= x);
    if j == 0 || j >= xs.len() {
        return None;
    }
    let (x0, x1) = (xs[j - 1], xs[j]);
    if x1 <= x0 {
        return None;
    }
    let t = (x1 - x) / (x1 - x0);
    Some((t * data.y[r.start + j - 1] + (1.0 - t) * data.y[r.start + j], t, j - 1))
}

/// The noise floor of `data`.
pub fn noise_floor(data: &Dataset) -> NoiseFloor {
    noise_floor_pooled(&[data])
}

/// One repeat pair's differences: `y_b − interpolated y_a` at the points of the second shot,
/// with the left interpolation weight `t` and the left point's index in shot `a` of each, and
/// the mean point spacing. Consecutive differences are neighbours in `b`.
struct PairDifferences {
    d: Vec<f64>,
    t: Vec<f64>,
    left: Vec<usize>,
    spacing: Option<f64>,
}

impl PairDifferences {
    fn of(data: &Dataset, a: usize, b: usize) -> PairDifferences {
        let (mut d, mut t, mut left) = (Vec::new(), Vec::new(), Vec::new());
        for i in data.points[b].clone() {
            if let Some((v, w, j)) = interpolate(data, a, data.x[i]) {
                d.push(data.y[i] - v);
                t.push(w);
                left.push(j);
            }
        }
        let xs = &data.x[data.points[b].clone()];
        let spacing = (xs.len() > 1).then(|| (xs[xs.len() - 1] - xs[0]) / (xs.len() - 1) as f64);
        PairDifferences { d, t, left, spacing }
    }

    /// The covariance of consecutive differences over σ², summed, when the noise correlates by
    /// `rho^k` between points `k` apart in a shot: the second shot's neighbours correlate by ρ,
    /// and the two interpolations share or neighbour points of the first shot.
    fn lag1_covariance(&self, rho: f64) -> f64 {
        let corr = |p: usize, q: usize| rho.powi(p.abs_diff(q) as i32);
        (1..self.d.len())
            .map(|i| {
                let (wa, wb) = ([self.t[i - 1], 1.0 - self.t[i - 1]], [self.t[i], 1.0 - self.t[i]]);
                let (ja, jb) = (self.left[i - 1], self.left[i]);
                let mut c = rho;
                for (p, w) in wa.iter().enumerate() {
                    for (q, v) in wb.iter().enumerate() {
                        c += w * v * corr(ja + p, jb + q);
                    }
                }
                c
            })
            .sum()
    }

    fn lag1_product(&self) -> f64 {
        self.d.windows(2).map(|w| w[0] * w[1]).sum()
    }

    /// The variance of the difference at weight `t` over σ² when neighbouring points of a shot
    /// correlate by `rho`: `1 + t² + (1 − t)² + 2 t (1 − t) ρ`.
    fn weight(&self, rho: f64) -> f64 {
        self.t.iter().map(|&t| 1.0 + t * t + (1.0 - t) * (1.0 - t) + 2.0 * t * (1.0 - t) * rho).sum()
    }

    fn sum_sq(&self) -> f64 {
        self.d.iter().map(|d| d * d).sum()
    }
}

/// The standard error of the pooled variance from the scatter of the pairs' own variances
/// (their standard deviation over √pairs; 0 with fewer than three pairs): noise correlated
/// over many points leaves each pair few independent values, more scatter than the
/// first-order formula of [`effective_count`] predicts from the lag-1 correlation alone.
fn scatter_se(pairs: &[PairDifferences], rho: f64) -> f64 {
    if pairs.len() < 3 {
        return 0.0;
    }
    let v: Vec<f64> = pairs.iter().map(|p| p.sum_sq() / p.weight(rho).max(1e-300)).collect();
    let mean = v.iter().sum::<f64>() / v.len() as f64;
    let var = v.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / (v.len() - 1) as f64;
    (var / v.len() as f64).sqrt()
}

/// The noise's correlation between neighbouring points of a shot, from the repeat differences:
/// the ρ at which the expected ratio of the lag-1 products of the differences to their squares
/// (the interpolation's shared points included, which correlate even white noise) matches the
/// observed one, by bisection on [0, 0.99].
fn neighbour_correlation(pairs: &[PairDifferences]) -> f64 {
    let observed = pairs.iter().map(PairDifferences::lag1_product).sum::<f64>()
        / pairs.iter().map(PairDifferences::sum_sq).sum::<f64>().max(1e-300);
    let expected = |rho: f64| {
        pairs.iter().map(|p| p.lag1_covariance(rho)).sum::<f64>() / pairs.iter().map(|p| p.weight(rho)).sum::<f64>()
    };
    let (mut lo, mut hi) = (0.0, 0.99);
    if expected(lo) >= observed {
        return 0.0;
    }
    for _ in 0..40 {
        let mid = 0.5 * (lo + hi);
        if expected(mid) < observed {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// The noise floor of one camera seen in several files (train and held-out): the repeats of
/// all of them are pooled — they measure the camera, not the model, so the held-out file
/// stays untouched by any fit. Each pair gives a variance; with three or more pairs, pairs
/// over [`PAIR_REJECT`] times the median are left out (an outlier shot in the pair, creep
/// between the two). The interpolation's weight counts the noise's own correlation between
/// neighbours (measured on the differences). Stated σ and roughness fall back to the first
/// file.
pub fn noise_floor_pooled(files: &[&Dataset]) -> NoiseFloor {
    let Some(&first) = files.first() else {
        return NoiseFloor::unknown(NoiseSource::Roughness);
    };
    let stated: Vec<f64> = first.sigma.iter().flatten().map(|s| s * s).collect();
    let mut pairs: Vec<PairDifferences> = files
        .iter()
        .flat_map(|d| repeat_pairs(d).into_iter().map(move |(a, b)| PairDifferences::of(d, a, b)))
        .filter(|p| p.d.len() >= 3)
        .collect();
    let all_pairs = pairs.len();
    if pairs.len() >= 3 {
        let per_pair = |p: &PairDifferences| p.sum_sq() / p.weight(0.0).max(1e-300);
        let mut v: Vec<f64> = pairs.iter().map(per_pair).collect();
        v.sort_by(f64::total_cmp);
        let median = v[(v.len() - 1) / 2];
        pairs.retain(|p| per_pair(p) <= PAIR_REJECT * median);
    }
    let count: usize = pairs.iter().map(|p| p.d.len()).sum();
    if count >= 20 {
        let rho = neighbour_correlation(&pairs);
        let spacings: Vec<f64> = pairs.iter().filter_map(|p| p.spacing).collect();
        let dx = spacings.iter().sum::<f64>() / spacings.len().max(1) as f64;
        // A lag-1 correlation ρ of an exponentially correlated noise: ℓ = −Δx / ln ρ.
        let length = if rho > 0.2 { -dx / rho.ln() } else { 0.0 };
        let sum: f64 = pairs.iter().map(PairDifferences::sum_sq).sum();
        let weight: f64 = pairs.iter().map(|p| p.weight(rho)).sum();
        let variance = sum / weight;
        // The sample autocorrelations of a few pairs scatter and can end the sum early (a
        // floor from five pairs of noise correlated over 30 mm came out with half the true
        // inflation): it is at least that of first-order noise with the measured lag-1.
        let first_order = count as f64 / effective_count(count as f64, rho).max(1e-300);
        let inflation = variance_inflation(&pairs).max(first_order);
        let n_eff = (count as f64 / inflation).max(1.0);
        let se = (variance * (2.0 / n_eff).sqrt()).max(scatter_se(&pairs, rho));
        return NoiseFloor {
            variance,
            variance_se: se,
            source: NoiseSource::Repeats,
            samples: count,
            correlation_length: length,
            lag1: rho,
            pairs: (pairs.len(), all_pairs - pairs.len()),
            inflation,
        };
    }
    if !stated.is_empty() {
        let v = stated.iter().sum::<f64>() / stated.len() as f64;
        return NoiseFloor { variance: v, samples: stated.len(), ..NoiseFloor::unknown(NoiseSource::Stated) };
    }
    roughness(first)
}

/// σ² from the scatter of each point about the least-squares quadratic through its two
/// neighbours on each side (robust: the median of the squared residuals, scaled).
fn roughness(data: &Dataset) -> NoiseFloor {
    let mut r2 = Vec::new();
    for range in &data.points {
        let (xs, ys) = (&data.x[range.clone()], &data.y[range.clone()]);
        for c in 2..xs.len().saturating_sub(2) {
            let w = c - 2..c + 3;
            // Fit y = a + b u + c u² on the 5 points (u = x − x_c), leave-one-out at the centre.
            let h = ((xs[c + 2] - xs[c - 2]) / 4.0).max(1e-12);
            let (mut s, mut rhs) = ([0.0; 9], [0.0; 3]);
            for k in w.clone().filter(|&k| k != c) {
                let u = (xs[k] - xs[c]) / h;
                let basis = [1.0, u, u * u];
                for i in 0..3 {
                    for j in 0..3 {
                        s[3 * i + j] += basis[i] * basis[j];
                    }
                    rhs[i] += basis[i] * ys[k];
                }
            }
            if crate::math::dense::solve_in_place(&mut s, &mut rhs, 3) {
                let d = ys[c] - rhs[0];
                r2.push(d * d);
            }
        }
    }
    if r2.is_empty() {
        return NoiseFloor::unknown(NoiseSource::Roughness);
    }
    let n = r2.len();
    r2.sort_by(f64::total_cmp);
    // For Gaussian noise the median of d² is 0.455 var(d); the leave-one-out prediction of a
    // quadratic through four evenly spaced points adds 0.944 σ² of its own: var(d) ≈ 1.944 σ².
    let variance = r2[n / 2] / 0.455 / 1.944;
    // An upper bound for white noise, but noise correlated over several points looks like shape
    // and escapes it: the floor is known to a factor, stated as a 100 % uncertainty.
    NoiseFloor { variance, variance_se: variance, samples: n, ..NoiseFloor::unknown(NoiseSource::Roughness) }
}
