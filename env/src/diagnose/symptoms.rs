//! Where the base model fails and how: the error per actuator span and in contact vs lifted
//! regions, and symptoms across shots — error at 0 V, the even part in V from ±V pairs,
//! up-vs-down approach, dwell time, clock time, residual whiteness — each with a verdict
//! against the noise floor and the suspects it points to.

use super::dataset::Dataset;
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

/// The symptoms of residual `r` (m) with noise variance `noise` (m²).
pub fn symptoms(data: &Dataset, r: &[f64], noise: f64, loc: &Localisation) -> Vec<Symptom> {
    let mut out = Vec::new();
    let floor_mm2 = 1e6 * noise;
    let mut push = |name: &str, value: f64, unit: &str, present: bool, suspects: &str| {
        out.push(Symptom { name: name.into(), value, unit: unit.into(), present, suspects: suspects.into() });
    };
    if let Some(z) = loc.zero_volt_mse_mm2 {
        push(
            "error_at_zero_volts",
            z,
            "mm²",
            z > 2.0 * floor_mm2,
            "precurvature, camera offset or tilt, non-flat ground",
        );
    }
    push(
        "error_in_contact",
        loc.contact_mse_mm2,
        "mm²",
        loc.contact_mse_mm2 > 2.0 * floor_mm2,
        "camera (offset, tilt), ground shape — the robot lies on the floor there",
    );
    // Even part in V from ±V pairs.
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
    if even + odd > 0.0 {
        let share = even / (even + odd);
        push(
            "even_part_in_voltage",
            share,
            "share",
            share > 0.5,
            "voltage nonlinearity, large deflection — or a voltage-independent effect (loads, precurvature, ground, camera)",
        );
    }
    // Per-shot signed mean residual against history and time.
    let mean: Vec<f64> = (0..data.shots())
        .map(|s| {
            let p = data.points[s].clone();
            r[p.clone()].iter().sum::<f64>() / p.len().max(1) as f64
        })
        .collect();
    let mut up = Vec::new();
    let mut down = Vec::new();
    let mut dwell = Vec::new();
    let mut dwell_r = Vec::new();
    for range in &data.sessions {
        for s in range.clone() {
            let prev = if s > range.start { data.volts[s - 1].clone() } else { vec![0.0; data.volts[s].len()] };
            let dv: f64 = data.volts[s].iter().zip(&prev).map(|(a, b)| a - b).sum();
            if dv > 0.0 {
                up.push(mean[s]);
            } else if dv < 0.0 {
                down.push(mean[s]);
            }
            if dv != 0.0 {
                let t_prev = if s > range.start { data.time_s[s - 1] } else { 0.0 };
                dwell.push((data.time_s[s] - t_prev).max(0.1).log10());
                dwell_r.push(mean[s] * dv.signum());
            }
        }
    }
    if up.len() >= 3 && down.len() >= 3 {
        let m = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
        let var = |v: &[f64]| {
            let mv = m(v);
            v.iter().map(|x| (x - mv) * (x - mv)).sum::<f64>() / (v.len() - 1) as f64
        };
        let d = 1e3 * (m(&up) - m(&down));
        // Standard error of the difference of the two groups' means (shot to shot scatter).
        let se = 1e3 * (var(&up) / up.len() as f64 + var(&down) / down.len() as f64).sqrt();
        push("up_vs_down_mean_mm", d, "mm", d.abs() > 3.0 * se.max(1e-9), "hysteresis, adhesion (direction-dependent)");
    }
    let c = correlation(&dwell, &dwell_r);
    push("dwell_time_correlation", c, "r", c.abs() > 0.4 && dwell.len() > 10, "creep (grows with log dwell time)");
    let c = correlation(&data.time_s, &mean);
    push("clock_time_correlation", c, "r", c.abs() > 0.4 && data.shots() > 10, "drift (grows with clock time)");
    // Whiteness along x: lag-1 autocorrelation of the residual within shots.
    let (mut num, mut den) = (0.0, 0.0);
    for p in &data.points {
        let v = &r[p.clone()];
        for w in v.windows(2) {
            num += w[0] * w[1];
        }
        den += v.iter().map(|x| x * x).sum::<f64>();
    }
    let rho = if den > 0.0 { num / den } else { 0.0 };
    push("residual_lag1_along_x", rho, "r", rho > 0.3, "structured residual: a missing effect (white noise gives ≈ 0)");
    let total = 1e6 * r.iter().map(|v| v * v).sum::<f64>() / r.len().max(1) as f64;
    push(
        "chi2_per_point",
        total / floor_mm2.max(1e-12),
        "MSE/σ²",
        total > 1.2 * floor_mm2,
        "anything above 1 is missing physics",
    );
    out
}
