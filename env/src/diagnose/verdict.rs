//! Is something still missing? The residual after the selection, judged against the noise's
//! own statistics rather than fixed numbers.
//!
//! - **χ²**: the held-out (and the train) mean square over the noise floor, against
//!   `exp(3 s)` where `s = √((se_floor/floor)² + 2/n_eff)` combines the floor's own uncertainty
//!   (from the repeats) with the sampling scatter of the mean square on `n_eff` effectively
//!   independent points ([`NoiseFloor::effective`]: the noise's autocorrelation at every lag
//!   counted). Both are variance estimates, whose logarithms scatter by `√(2/n)`
//!   symmetrically — a floor 30 % low raises the ratio by 43 %, one 30 % high lowers it by
//!   23 % — so the test is on the logarithm of the ratio: `ln χ² > 3 s`.
//! - **Per region**: the same test on each actuator span, on the points in contact and on the
//!   lifted ones (an effect outside the library is usually local: it stands out in one region
//!   long before it moves the whole χ²).
//! - **Against the rest**: each actuator span's, the contact's and the lifted points' mean
//!   square over that of the other train points, against `exp(3 √(2/n_eff,in + 2/n_eff,rest))`.
//!   The floor cancels from this ratio, so its uncertainty (15–20 % from a few sparse
//!   repeats of correlated noise) does not hide a local leftover 30 % above the noise that
//!   the χ² tests cannot tell from a low floor; stationary noise gives every region the same
//!   mean square.
//! - **Held-out against train**: the held-out mean square over the train one, against the
//!   same kind of limit: the floor cancels again, and a model whose stand-ins fit the train
//!   block but not a new session shows it.
//! - **Whiteness**: the lag-1 autocorrelation of the residual along x against the noise's own
//!   (which the repeat differences measure), with a margin of three standard errors of both
//!   and [`LAG1_BIAS`] for the difference between the residual's point spacing and the
//!   repeats' interpolation.
//!
//! Outlier shots are left out throughout.

use super::dataset::Dataset;
use super::noise::{effective_count, NoiseFloor};
use serde::Serialize;

/// Standard errors a statistic must exceed its noise value by to count as structure.
pub const Z: f64 = 3.0;

/// Allowance (in lag-1 correlation) for the small bias between the residual's lag-1 and the
/// noise's as the repeats measure it.
pub const LAG1_BIAS: f64 = 0.02;

/// One region's test.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RegionChi2 {
    /// The region (`span 1`…, `contact`, `lifted`, `held-out`, `train`; `… against the rest`:
    /// its mean square over the other train points', not over the floor).
    pub region: String,
    /// Its mean square over the noise floor (over the rest's, for `… against the rest`).
    pub chi2: f64,
    /// The limit `exp(3 s)` it is judged against.
    pub limit: f64,
    /// Points it holds.
    pub points: usize,
}

/// The verdict on what remains.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Verdict {
    /// The overall and per-region χ² tests.
    pub regions: Vec<RegionChi2>,
    /// Lag-1 autocorrelation of the train residual along x.
    pub lag1: f64,
    /// The limit it is judged against (the noise's lag-1 plus the margin).
    pub lag1_limit: f64,
    /// What is above the noise (region names, `whiteness`); empty: nothing.
    pub reasons: Vec<String>,
}

impl Verdict {
    /// True when something remains above the noise or structured.
    pub fn unexplained(&self) -> bool {
        !self.reasons.is_empty()
    }
}

/// The points of the residual the verdict judges: the residual, which points count, and a
/// per-point contact flag of the model.
pub struct Residual<'a> {
    /// The data.
    pub data: &'a Dataset,
    /// Residual (m).
    pub r: &'a [f64],
    /// Points that count (held out, not in outlier shots).
    pub keep: &'a [bool],
}

/// Lag-1 autocorrelation along x within shots over the kept points (`Σ rᵢ rᵢ₊₁ / Σ rᵢ²`).
fn lag1(res: &Residual) -> (f64, usize) {
    let (mut num, mut den, mut n) = (0.0, 0.0, 0usize);
    for p in &res.data.points {
        let idx: Vec<usize> = p.clone().filter(|&i| res.keep[i]).collect();
        for w in idx.windows(2) {
            num += res.r[w[0]] * res.r[w[1]];
        }
        den += idx.iter().map(|&i| res.r[i] * res.r[i]).sum::<f64>();
        n += idx.len();
    }
    (if den > 0.0 { num / den } else { 0.0 }, n)
}

/// The χ² test of the points `which` selects among the kept ones.
fn region(name: &str, res: &Residual, floor: &NoiseFloor, which: impl Fn(usize) -> bool) -> Option<RegionChi2> {
    let idx: Vec<usize> = (0..res.r.len()).filter(|&i| res.keep[i] && which(i)).collect();
    if idx.len() < 20 || !(floor.variance > 0.0) {
        return None;
    }
    let mse = idx.iter().map(|&i| res.r[i] * res.r[i]).sum::<f64>() / idx.len() as f64;
    let n_eff = floor.effective(idx.len() as f64);
    let s = (floor.relative_se().powi(2) + 2.0 / n_eff).sqrt();
    Some(RegionChi2 { region: name.into(), chi2: mse / floor.variance, limit: (Z * s).exp(), points: idx.len() })
}

/// The mean square of the points `which` selects among the kept ones over that of the other
/// kept points (both on at least 20 points), as a test whose limit is `exp(3 s)` with
/// `s = √(2/n_eff,in + 2/n_eff,rest)`; named `<name> against the rest`.
fn against_rest(name: &str, res: &Residual, floor: &NoiseFloor, which: impl Fn(usize) -> bool) -> Option<RegionChi2> {
    let (mut inside, mut rest) = ((0.0, 0usize), (0.0, 0usize));
    for i in (0..res.r.len()).filter(|&i| res.keep[i]) {
        let side = if which(i) { &mut inside } else { &mut rest };
        side.0 += res.r[i] * res.r[i];
        side.1 += 1;
    }
    if inside.1 < 20 || rest.1 < 20 || !(rest.0 > 0.0) {
        return None;
    }
    let ratio = (inside.0 / inside.1 as f64) / (rest.0 / rest.1 as f64);
    let s = (2.0 / floor.effective(inside.1 as f64) + 2.0 / floor.effective(rest.1 as f64)).sqrt();
    Some(RegionChi2 { region: format!("{name} against the rest"), chi2: ratio, limit: (Z * s).exp(), points: inside.1 })
}

/// The held-out mean square over the train one, as a test whose limit is `exp(3 s)` with
/// `s = √(2/n_eff,held-out + 2/n_eff,train)`: the floor cancels, so a model whose stand-ins
/// fit the train block but do not carry over to a new session shows it even when the floor
/// is uncertain.
fn held_out_against_train(held_out: &Residual, train: &Residual, floor: &NoiseFloor) -> Option<RegionChi2> {
    let mean_square = |res: &Residual| {
        let kept: Vec<usize> = (0..res.r.len()).filter(|&i| res.keep[i]).collect();
        (kept.iter().map(|&i| res.r[i] * res.r[i]).sum::<f64>() / kept.len().max(1) as f64, kept.len())
    };
    let ((h, nh), (t, nt)) = (mean_square(held_out), mean_square(train));
    if nh < 20 || nt < 20 || !(t > 0.0) {
        return None;
    }
    let s = (2.0 / floor.effective(nh as f64) + 2.0 / floor.effective(nt as f64)).sqrt();
    Some(RegionChi2 { region: "held-out against train".into(), chi2: h / t, limit: (Z * s).exp(), points: nh })
}

/// Judges the train residual (regions, whiteness) and the held-out one (overall χ²).
/// `in_contact` flags the train points the model puts on the ground; `span_of` gives a
/// point's actuator span (0-based).
pub fn judge(
    train: &Residual,
    held_out: Option<&Residual>,
    floor: &NoiseFloor,
    in_contact: &[bool],
    span_of: impl Fn(f64) -> usize,
    spans: usize,
) -> Verdict {
    let mut regions: Vec<RegionChi2> = Vec::new();
    regions.extend(held_out.and_then(|h| region("held-out", h, floor, |_| true)));
    regions.extend(region("train", train, floor, |_| true));
    for k in 0..spans {
        regions.extend(region(&format!("span {}", k + 1), train, floor, |i| span_of(train.data.x[i]) == k));
    }
    regions.extend(region("contact", train, floor, |i| in_contact[i]));
    regions.extend(region("lifted", train, floor, |i| !in_contact[i]));
    for k in 0..spans {
        regions.extend(against_rest(&format!("span {}", k + 1), train, floor, |i| span_of(train.data.x[i]) == k));
    }
    regions.extend(against_rest("contact", train, floor, |i| in_contact[i]));
    regions.extend(against_rest("lifted", train, floor, |i| !in_contact[i]));
    regions.extend(held_out.and_then(|h| held_out_against_train(h, train, floor)));
    let mut reasons: Vec<String> = regions.iter().filter(|r| r.chi2 > r.limit).map(|r| r.region.clone()).collect();
    let (rho, n) = lag1(train);
    let noise_rho = floor.lag1.clamp(0.0, 0.99);
    // Standard errors of a lag-1 estimate on n points of an AR(1) sequence, √((1 − ρ²)/n_eff),
    // for the residual and for the repeat differences the noise's value comes from.
    let se = |count: f64| ((1.0 - noise_rho * noise_rho) / effective_count(count, noise_rho).max(1.0)).sqrt();
    let lag1_limit = noise_rho + Z * (se(n as f64).powi(2) + se(floor.samples as f64).powi(2)).sqrt() + LAG1_BIAS;
    if rho > lag1_limit {
        reasons.push("whiteness".into());
    }
    Verdict { regions, lag1: rho, lag1_limit, reasons }
}
