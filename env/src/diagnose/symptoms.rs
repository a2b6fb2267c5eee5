//! Where the base model fails and how: the error per actuator span and in contact vs lifted
//! regions, and symptoms across shots — error at 0 V, the even part in V from ±V pairs,
//! up-vs-down approach, dwell time, clock time, residual whiteness — each with a verdict
//! against the noise floor and the suspects it points to.

use super::dataset::Dataset;
use super::noise::NoiseFloor;

/// How far the base residual's lag-1 must exceed the noise's own to be a symptom (the
/// verdict after the fit uses the standard errors, [`super::verdict`]).
pub const WHITENESS_MARGIN: f64 = 0.1;
use serde::Serialize;

/// One symptom.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Symptom {
    /// Short name.
    pub name: String,
    /// Its value (unit in `unit`).
    pub value: f64,
    /// Unit of the value.
    pub unit: String,
    /// True when it stands out of the noise.
    pub present: bool,
    /// What it points to when present.
    pub suspects: String,
}

/// The error localised along the body and by contact.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Localisation {
    /// MSE per actuator span (mm²).
    pub per_actuator_span_mse_mm2: Vec<f64>,
    /// MSE where the base model lies on the ground (mm²).
    pub contact_mse_mm2: f64,
    /// MSE where it is lifted (mm²).
    pub lifted_mse_mm2: f64,
    /// MSE of the 0 V shots (mm²), if any.
    pub zero_volt_mse_mm2: Option<f64>,
}

fn mse(r: &[f64], idx: impl Iterator<Item = usize>) -> Option<f64> {
    let (mut s, mut n) = (0.0, 0usize);
    for i in idx {
        s += r[i] * r[i];
        n += 1;
    }
    (n > 0).then(|| s / n as f64)
}

fn correlation(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    if n < 3 {
        return 0.0;
    }
    let (ma, mb) = (a.iter().sum::<f64>() / n as f64, b.iter().sum::<f64>() / n as f64);
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for i in 0..n {
        sab += (a[i] - ma) * (b[i] - mb);
        saa += (a[i] - ma) * (a[i] - ma);
        sbb += (b[i] - mb) * (b[i] - mb);
    }
    if saa > 0.0 && sbb > 0.0 {
        sab / (saa * sbb).sqrt()
    } else {
        0.0
    }
}

/// Localises the residual `r` (m) of `data`; `in_contact[i]` marks points on the ground in
/// the base model.
pub fn localise(data: &Dataset, r: &[f64], in_contact: &[bool], length: f64, actuators: usize) -> Localisation {
    let span = length / actuators as f64;
    let per = (0..actuators)
        .map(|k| {
            1e6 * mse(r, (0..data.len()).filter(|&i| ((data.x[i] / span) as usize).min(actuators - 1) == k))
                .unwrap_or(0.0)
        })
        .collect();
    let zero: Vec<usize> = (0..data.shots()).filter(|&s| data.volts[s].iter().all(|v| *v == 0.0)).collect();
    Localisation {
        per_actuator_span_mse_mm2: per,
        contact_mse_mm2: 1e6 * mse(r, (0..data.len()).filter(|&i| in_contact[i])).unwrap_or(0.0),
        lifted_mse_mm2: 1e6 * mse(r, (0..data.len()).filter(|&i| !in_contact[i])).unwrap_or(0.0),
        zero_volt_mse_mm2: mse(r, zero.iter().flat_map(|&s| data.points[s].clone())).map(|v| 1e6 * v),
    }
}

/// Interpolated residual of shot `s` at `x` (None outside its points).
fn residual_at(data: &Dataset, r: &[f64], s: usize, x: f64) -> Option<f64> {
    let range = data.points[s].clone();
    let xs = &data.x[range.clone()];
    let j = xs.partition_point(|&v| v <= x);
    if j == 0 || j >= xs.len() || xs[j] <= xs[j - 1] {
        return None;
    }
    let t = (xs[j] - x) / (xs[j] - xs[j - 1]);
    Some(t * r[range.start + j - 1] + (1.0 - t) * r[range.start + j])
}

/// Collects symptoms: each is a value, its unit, whether it stands out, and its suspects.
#[derive(Default)]
struct Symptoms(Vec<Symptom>);

impl Symptoms {
    fn push(&mut self, name: &str, value: f64, unit: &str, present: bool, suspects: &str) {
        self.0.push(Symptom { name: name.into(), value, unit: unit.into(), present, suspects: suspects.into() });
    }
}

/// The share of the residual even in the voltage, from shot pairs at opposite nonzero
/// voltages (None without such pairs).
fn even_share(data: &Dataset, r: &[f64]) -> Option<f64> {
    let (mut even, mut odd) = (0.0, 0.0);
    for a in 0..data.shots() {
        for b in a + 1..data.shots() {
            let va = &data.volts[a];
            if va.iter().all(|v| *v == 0.0) || !va.iter().zip(&data.volts[b]).all(|(x, y)| *x == -*y) {
                continue;
            }
            for i in data.points[a].clone() {
                if let Some(rb) = residual_at(data, r, b, data.x[i]) {
                    even += 0.25 * (r[i] + rb) * (r[i] + rb);
                    odd += 0.25 * (r[i] - rb) * (r[i] - rb);
                }
            }
        }
    }
    (even + odd > 0.0).then(|| even / (even + odd))
}

/// Per-shot signed mean residuals, and grouped by the voltage history: of shots after a rise
/// and after a fall of the summed voltage, and for every change the log10 dwell time with the
/// mean residual signed by the change's direction.
#[derive(Default)]
struct History {
    mean: Vec<f64>,
    up: Vec<f64>,
    down: Vec<f64>,
    log_dwell: Vec<f64>,
    signed_mean: Vec<f64>,
}

impl History {
    fn of(data: &Dataset, r: &[f64]) -> History {
        let mut h = History { mean: (0..data.shots()).map(|s| shot_mean(data, r, s)).collect(), ..History::default() };
        for range in &data.sessions {
            for s in range.clone() {
                let prev = if s > range.start { data.volts[s - 1].clone() } else { vec![0.0; data.volts[s].len()] };
                let dv: f64 = data.volts[s].iter().zip(&prev).map(|(a, b)| a - b).sum();
                if dv > 0.0 {
                    h.up.push(h.mean[s]);
                } else if dv < 0.0 {
                    h.down.push(h.mean[s]);
                }
                if dv != 0.0 {
                    let t_prev = if s > range.start { data.time_s[s - 1] } else { 0.0 };
                    h.log_dwell.push((data.time_s[s] - t_prev).max(0.1).log10());
                    h.signed_mean.push(h.mean[s] * dv.signum());
                }
            }
        }
        h
    }

    /// The up-minus-down difference of the mean residuals (mm) and its standard error (mm,
    /// from the shot-to-shot scatter), with at least three shots each way.
    fn up_vs_down_mm(&self) -> Option<(f64, f64)> {
        if self.up.len() < 3 || self.down.len() < 3 {
            return None;
        }
        let m = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
        let var = |v: &[f64]| {
            let mv = m(v);
            v.iter().map(|x| (x - mv) * (x - mv)).sum::<f64>() / (v.len() - 1) as f64
        };
        let d = 1e3 * (m(&self.up) - m(&self.down));
        let se = 1e3 * (var(&self.up) / self.up.len() as f64 + var(&self.down) / self.down.len() as f64).sqrt();
        Some((d, se))
    }
}

/// The signed mean residual of shot `s`.
fn shot_mean(data: &Dataset, r: &[f64], s: usize) -> f64 {
    let p = data.points[s].clone();
    r[p.clone()].iter().sum::<f64>() / p.len().max(1) as f64
}

/// The lag-1 autocorrelation of the residual `r` along x within shots (white noise gives ≈ 0,
/// a missing smooth effect ≈ 1).
pub(crate) fn lag1_along_x(data: &Dataset, r: &[f64]) -> f64 {
    let (mut num, mut den) = (0.0, 0.0);
    for p in &data.points {
        let v = &r[p.clone()];
        for w in v.windows(2) {
            num += w[0] * w[1];
        }
        den += v.iter().map(|x| x * x).sum::<f64>();
    }
    if den > 0.0 {
        num / den
    } else {
        0.0
    }
}

/// The symptoms of residual `r` (m) under the noise floor `floor`.
pub fn symptoms(data: &Dataset, r: &[f64], floor: &NoiseFloor, loc: &Localisation) -> Vec<Symptom> {
    let mut out = Symptoms::default();
    let floor_mm2 = 1e6 * floor.variance;
    if let Some(z) = loc.zero_volt_mse_mm2 {
        out.push(
            "error_at_zero_volts",
            z,
            "mm²",
            z > 2.0 * floor_mm2,
            "precurvature, camera offset or tilt, non-flat ground",
        );
    }
    out.push(
        "error_in_contact",
        loc.contact_mse_mm2,
        "mm²",
        loc.contact_mse_mm2 > 2.0 * floor_mm2,
        "camera (offset, tilt), ground shape — the robot lies on the floor there",
    );
    if let Some(share) = even_share(data, r) {
        out.push(
            "even_part_in_voltage",
            share,
            "share",
            share > 0.5,
            "voltage nonlinearity, large deflection — or a voltage-independent effect (loads, precurvature, ground, camera)",
        );
    }
    let history = History::of(data, r);
    if let Some((d, se)) = history.up_vs_down_mm() {
        out.push(
            "up_vs_down_mean_mm",
            d,
            "mm",
            d.abs() > 3.0 * se.max(1e-9),
            "hysteresis, adhesion (direction-dependent)",
        );
    }
    let c = correlation(&history.log_dwell, &history.signed_mean);
    let many_changes = history.log_dwell.len() > 10;
    out.push("dwell_time_correlation", c, "r", c.abs() > 0.4 && many_changes, "creep (grows with log dwell time)");
    let c = correlation(&data.time_s, &history.mean);
    out.push("clock_time_correlation", c, "r", c.abs() > 0.4 && data.shots() > 10, "drift (grows with clock time)");
    let rho = lag1_along_x(data, r);
    out.push(
        "residual_lag1_along_x",
        rho,
        "r",
        rho > floor.lag1 + WHITENESS_MARGIN,
        "structured residual: a missing effect (the noise alone gives its own lag-1, noise_lag1)",
    );
    let total = 1e6 * r.iter().map(|v| v * v).sum::<f64>() / r.len().max(1) as f64;
    out.push(
        "chi2_per_point",
        total / floor_mm2.max(1e-12),
        "MSE/σ²",
        total > 1.2 * floor_mm2,
        "anything above 1 is missing physics",
    );
    out.0
}
