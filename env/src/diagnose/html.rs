//! The self-contained HTML report of a diagnosis (`--report DIR` writes `DIR/index.html`):
//! measured vs model overlays, residual heatmaps (shots × x) before and after, a parity plot,
//! the ranking table, before/after bars with the noise-floor line, and the top effect's
//! signature beside the base residual. Everything inline (SVG), no scripts, no fetches.

use super::dataset::Dataset;
use super::plots::{bars, chart, heatmap, Series};
use super::predict::Predictor;
use super::report::Diagnosis;
use crate::effects::{by_name, AppliedEffect, EffectStack};
use crate::error::{Error, Result};
use crate::measure::Measurements;
use crate::robot::Robot;
use std::fmt::Write;
use std::path::Path;

/// Bins of x in the heatmaps.
const HEAT_BINS: usize = 50;

/// The stack of the named effects at the parameters the diagnosis fitted.
fn fitted_stack(d: &Diagnosis, names: &[String]) -> Result<EffectStack> {
    let mut out = Vec::new();
    for r in d.fitted.iter().chain(d.ranking.iter()).filter(|r| names.contains(&r.effect)) {
        if out.iter().any(|e: &AppliedEffect| e.name() == r.effect) {
            continue;
        }
        let effect = by_name(&r.effect)?;
        let params = effect.info().params.iter().map(|p| r.params.get(&p.name).copied().unwrap_or(0.0)).collect();
        out.push(AppliedEffect::new(effect, params)?);
    }
    Ok(EffectStack::new(out))
}

/// Per shot, the mean of `values` in each x bin.
fn binned(data: &Dataset, values: &[f64], length: f64) -> Vec<Vec<f64>> {
    (0..data.shots())
        .map(|s| {
            let mut sum = vec![0.0; HEAT_BINS];
            let mut count = vec![0usize; HEAT_BINS];
            for i in data.points[s].clone() {
                let b = ((data.x[i] / length * HEAT_BINS as f64) as usize).min(HEAT_BINS - 1);
                sum[b] += values[i];
                count[b] += 1;
            }
            sum.iter().zip(&count).map(|(s, &c)| if c > 0 { s / c as f64 } else { f64::NAN }).collect()
        })
        .collect()
}

/// Writes `dir/index.html`.
pub fn write_report(
    dir: &Path,
    robot: &Robot,
    train: &Measurements,
    _test: Option<&Measurements>,
    d: &Diagnosis,
) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| Error::file(dir.display(), format!("cannot create: {e}")))?;
    let data = Dataset::new(train, robot.actuator_count())?;
    let mut pred = Predictor::new(robot)?;
    let (mut base, mut after, mut top) = (Vec::new(), Vec::new(), Vec::new());
    pred.predict(&data, &EffectStack::default(), &mut base)?;
    let chosen: Vec<String> = d.selected.iter().chain(&d.forced).chain(&d.tentative).cloned().collect();
    pred.predict(&data, &fitted_stack(d, &chosen)?, &mut after)?;
    let top_name = d.ranking.first().map(|r| r.effect.clone());
    if let Some(name) = &top_name {
        pred.predict(&data, &fitted_stack(d, std::slice::from_ref(name))?, &mut top)?;
    }
    let r0: Vec<f64> = data.y.iter().zip(&base).map(|(y, p)| y - p).collect();
    let r1: Vec<f64> = data.y.iter().zip(&after).map(|(y, p)| y - p).collect();
    let sig: Vec<f64> = top.iter().zip(&base).map(|(a, b)| a - b).collect();
    let clip = 3.0 * (d.noise_floor_mm2 * 1e-6).sqrt().max(1e-6);
    let length = robot.length();
    let mut html = String::from("<!DOCTYPE html><html><head><meta charset=\"utf-8\"><title>inchworm diagnosis</title>");
    html.push_str("<style>body{font-family:sans-serif;max-width:1300px;margin:20px auto;color:#222}table{border-collapse:collapse}td,th{border:1px solid #ccc;padding:3px 7px;font-size:13px}th{background:#eee}.row{display:flex;flex-wrap:wrap;gap:10px}</style></head><body>");
    html.push_str("<h1>Model vs measurement</h1>");
    let _ = write!(
        html,
        "<p>Noise floor {:.4} mm² ({:?}); base model: train {:.4} mm²{}; after: train {:.4} mm²{}. Selected: <b>{}</b>{}. Unexplained structure: <b>{}</b> (χ² {:.2}).</p>",
        d.noise_floor_mm2,
        d.noise_source,
        d.base.train_mse_mm2,
        d.base.test_mse_mm2.map_or(String::new(), |t| format!(", held-out {t:.4} mm²")),
        d.after.train_mse_mm2,
        d.after.test_mse_mm2.map_or(String::new(), |t| format!(", held-out {t:.4} mm²")),
        if d.selected.is_empty() { "nothing".to_string() } else { d.selected.join(", ") },
        if d.tentative.is_empty() { String::new() } else { format!(" (tentative: {})", d.tentative.join(", ")) },
        d.unexplained_structure,
        d.chi2_after
    );
    // Overlays: the six shots where the base model is worst.
    let mut worst: Vec<(f64, usize)> = (0..data.shots())
        .map(|s| (data.points[s].clone().map(|i| r0[i] * r0[i]).sum::<f64>() / data.points[s].len().max(1) as f64, s))
        .collect();
    worst.sort_by(|a, b| b.0.total_cmp(&a.0));
    html.push_str("<h2>Measured vs model (worst shots of the base model)</h2><div class=\"row\">");
    for &(_, s) in worst.iter().take(6) {
        let pts = |v: &[f64]| data.points[s].clone().map(|i| (1e3 * data.x[i], 1e3 * v[i])).collect::<Vec<_>>();
        let (m, b, a) = (pts(&data.y), pts(&base), pts(&after));
        let title =
            format!("shot {} V={:?}", s + 1, data.volts[s].iter().map(|v| v.round() as i64).collect::<Vec<_>>());
        html.push_str(&chart(
            &title,
            "x (mm)",
            "y (mm)",
            &[
                Series { points: &m, color: "#222", dots: true, label: "measured" },
                Series { points: &b, color: "#999", dots: false, label: "base model" },
                Series { points: &a, color: "#1f77b4", dots: false, label: "with selected effects" },
            ],
        ));
    }
    html.push_str("</div><h2>Residual heatmaps (shots × x, clipped at ±3σ)</h2><div class=\"row\">");
    html.push_str(&heatmap("base residual", &binned(&data, &r0, length), clip, "x (bins of L/50)", "shot"));
    if let Some(name) = &top_name {
        html.push_str(&heatmap(
            &format!("signature of {name} (fitted)"),
            &binned(&data, &sig, length),
            clip,
            "x",
            "shot",
        ));
    }
    html.push_str(&heatmap("residual after", &binned(&data, &r1, length), clip, "x", "shot"));
    html.push_str("</div><h2>Parity and errors</h2><div class=\"row\">");
    let parity: Vec<(f64, f64)> = after.iter().zip(&data.y).map(|(p, y)| (1e3 * p, 1e3 * y)).collect();
    let (lo, hi) = parity.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| (a.min(p.0), b.max(p.0)));
    let diagonal = [(lo, lo), (hi, hi)];
    html.push_str(&chart(
        "parity (after)",
        "predicted y (mm)",
        "measured y (mm)",
        &[
            Series { points: &parity, color: "#1f77b4", dots: true, label: "" },
            Series { points: &diagonal, color: "#c33", dots: false, label: "1:1" },
        ],
    ));
    let mut b = vec![
        ("base".to_string(), d.base.train_mse_mm2),
        ("base+α".to_string(), d.lms.base_plus_lms.train_mse_mm2),
        ("after".to_string(), d.after.train_mse_mm2),
        ("after+α".to_string(), d.lms.after_plus_lms.train_mse_mm2),
    ];
    if let (Some(t0), Some(t1)) = (d.base.test_mse_mm2, d.after.test_mse_mm2) {
        b.push(("base (held-out)".to_string(), t0));
        b.push(("after (held-out)".to_string(), t1));
    }
    html.push_str(&bars("MSE (mm²)", &b, d.noise_floor_mm2, "mm²"));
    html.push_str("</div><h2>Ranking</h2><table><tr><th>rank</th><th>effect</th><th>parameters ± 1σ</th><th>ΔBIC</th><th>explained</th><th>held-out MSE</th><th>confusable with</th><th>to separate</th></tr>");
    for (k, r) in d.ranking.iter().enumerate() {
        let params: Vec<String> = r
            .params
            .iter()
            .map(|(n, v)| format!("{n} = {v:.4} ± {:.1e}", r.std_errors.get(n).copied().unwrap_or(f64::NAN)))
            .collect();
        let _ = write!(
            html,
            "<tr><td>{}</td><td>{}</td><td>{}</td><td>{:.1}</td><td>{:.1} %</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            k + 1,
            r.effect,
            params.join("<br>"),
            r.delta_bic,
            100.0 * r.explained_fraction,
            r.after.test_mse_mm2.map_or("-".into(), |t| format!("{t:.4}")),
            r.confusable_with.join(", "),
            r.separating_experiment
        );
    }
    html.push_str("</table><h2>Symptoms of the base residual</h2><table><tr><th>symptom</th><th>value</th><th>present</th><th>points to</th></tr>");
    for s in &d.symptoms {
        let _ = write!(
            html,
            "<tr><td>{}</td><td>{:.4} {}</td><td>{}</td><td>{}</td></tr>",
            s.name, s.value, s.unit, s.present, s.suspects
        );
    }
    html.push_str("</table></body></html>");
    let path = dir.join("index.html");
    std::fs::write(&path, html).map_err(|e| Error::file(path.display(), format!("cannot write: {e}")))
}
