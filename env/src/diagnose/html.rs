//! The self-contained HTML report of a diagnosis (`--report DIR` writes `DIR/index.html`):
//! measured vs model overlays, residual heatmaps (shots × x) before and after, a parity plot,
//! the ranking table, before/after bars with the noise-floor line, and the top effect's
//! signature beside the base residual. Everything inline (SVG), no scripts, no fetches.

use super::dataset::Dataset;
use super::noise::NoiseSource;
use super::plots::{chart, errors, heatmap, parity, Bar, Heatmap, Labels, Series, AFTER, BASE, MEASURED};
use super::predict::Predictor;
use super::report::Diagnosis;
use crate::effects::{by_name, AppliedEffect, Effect, EffectStack};
use crate::error::{Error, Result};
use crate::measure::Measurements;
use crate::render::chart::Mark;
use crate::robot::Robot;
use std::fmt::Write;
use std::path::Path;
use std::sync::Arc;

/// Bins of x in the heatmaps.
const HEAT_BINS: usize = 50;

/// The stack of the named effects at the parameters the diagnosis fitted; effects are looked
/// up among `user` (effects from outside the library), then the library.
fn fitted_stack(d: &Diagnosis, names: &[String], user: &[Arc<dyn Effect>]) -> Result<EffectStack> {
    let mut out = Vec::new();
    for r in d.fitted.iter().chain(d.ranking.iter()).filter(|r| names.contains(&r.effect)) {
        if out.iter().any(|e: &AppliedEffect| e.name() == r.effect) {
            continue;
        }
        let effect = match user.iter().find(|e| e.info().name == r.effect) {
            Some(e) => e.clone(),
            None => by_name(&r.effect)?,
        };
        let params = effect.info().params.iter().map(|p| r.params.get(&p.name).copied().unwrap_or(0.0)).collect();
        out.push(AppliedEffect::new(effect, params)?);
    }
    Ok(EffectStack::new(out))
}

/// Per shot, the mean of `values` in each of the equal x bins over `0..length`.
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

/// How the noise floor was found, in words.
fn noise_source_text(source: NoiseSource) -> &'static str {
    match source {
        NoiseSource::Repeats => "from immediately repeated shots",
        NoiseSource::Roughness => "from profile roughness, an upper bound",
        NoiseSource::Stated => "the file's \u{3C3} column",
    }
}

/// What every section of the report draws from: the data and the three predictions.
struct ReportInputs<'a> {
    diagnosis: &'a Diagnosis,
    data: Dataset,
    /// The base model's prediction, the prediction with the selected (forced, tentative)
    /// effects, and with the top-ranked effect alone (empty without a ranking).
    base: Vec<f64>,
    after: Vec<f64>,
    top: Vec<f64>,
    top_name: Option<String>,
}

impl ReportInputs<'_> {
    fn residual(&self, prediction: &[f64]) -> Vec<f64> {
        self.data.y.iter().zip(prediction).map(|(y, p)| y - p).collect()
    }
}

/// Writes `dir/index.html`.
pub fn write_report(
    dir: &Path,
    robot: &Robot,
    train: &Measurements,
    d: &Diagnosis,
    user: &[Arc<dyn Effect>],
) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| Error::file(dir.display(), format!("cannot create: {e}")))?;
    let data = Dataset::new(train, robot.actuator_count())?;
    let mut pred = Predictor::new(robot)?;
    let (mut base, mut after, mut top) = (Vec::new(), Vec::new(), Vec::new());
    pred.predict(&data, &EffectStack::default(), &mut base)?;
    let chosen: Vec<String> = d.selected.iter().chain(&d.forced).chain(&d.tentative).cloned().collect();
    pred.predict(&data, &fitted_stack(d, &chosen, user)?, &mut after)?;
    let top_name = d.ranking.first().map(|r| r.effect.clone());
    if let Some(name) = &top_name {
        pred.predict(&data, &fitted_stack(d, std::slice::from_ref(name), user)?, &mut top)?;
    }
    let inputs = ReportInputs { diagnosis: d, data, base, after, top, top_name };
    let mut html = String::from("<!DOCTYPE html><html><head><meta charset=\"utf-8\"><title>inchworm diagnosis</title>");
    html.push_str("<style>body{font-family:sans-serif;max-width:1300px;margin:20px auto;color:#222}table{border-collapse:collapse}td,th{border:1px solid #ccc;padding:3px 7px;font-size:13px}th{background:#eee}.row{display:flex;flex-wrap:wrap;gap:10px}</style></head><body>");
    html.push_str("<h1>Model vs measurement</h1>");
    write_summary(&mut html, d);
    write_overlays(&mut html, &inputs)?;
    write_heatmaps(&mut html, &inputs, robot.length())?;
    write_parity_and_errors(&mut html, &inputs)?;
    write_ranking(&mut html, d);
    write_symptoms(&mut html, d);
    html.push_str("</body></html>");
    let path = dir.join("index.html");
    crate::error::write_file(&path, html)
}

/// The one-paragraph summary: floor, errors before and after, what was selected.
fn write_summary(html: &mut String, d: &Diagnosis) {
    let held_out = |t: Option<f64>| t.map_or(String::new(), |t| format!(", held-out {t:.4} mm²"));
    let _ = write!(
        html,
        "<p>Noise floor {:.4} mm² ({}); base model: train {:.4} mm²{}; after: train {:.4} mm²{}. Selected: <b>{}</b>{}{}. Unexplained structure: <b>{}</b> (χ² {:.2}).</p>",
        d.noise_floor_mm2,
        noise_source_text(d.noise_source),
        d.base.train_mse_mm2,
        held_out(d.base.test_mse_mm2),
        d.after.train_mse_mm2,
        held_out(d.after.test_mse_mm2),
        if d.selected.is_empty() { "nothing".to_string() } else { d.selected.join(", ") },
        if d.tentative.is_empty() { String::new() } else { format!(" (tentative: {})", d.tentative.join(", ")) },
        if d.forced.is_empty() { String::new() } else { format!("; forced in: <b>{}</b>", d.forced.join(", ")) },
        d.unexplained_structure,
        d.chi2_after
    );
}

/// Overlays of measured, base and fitted profiles for the six shots where the base model is worst.
fn write_overlays(html: &mut String, inputs: &ReportInputs) -> Result<()> {
    let data = &inputs.data;
    let r0 = inputs.residual(&inputs.base);
    let mut worst: Vec<(f64, usize)> = (0..data.shots())
        .map(|s| (data.points[s].clone().map(|i| r0[i] * r0[i]).sum::<f64>() / data.points[s].len().max(1) as f64, s))
        .collect();
    worst.sort_by(|a, b| b.0.total_cmp(&a.0));
    html.push_str("<h2>Measured vs model (worst shots of the base model)</h2><div class=\"row\">");
    for &(_, s) in worst.iter().take(6) {
        let pts = |v: &[f64]| data.points[s].clone().map(|i| (1e3 * data.x[i], 1e3 * v[i])).collect::<Vec<_>>();
        let (m, b, a) = (pts(&data.y), pts(&inputs.base), pts(&inputs.after));
        let volts: Vec<String> = data.volts[s].iter().map(|v| format!("{}", v.round() as i64)).collect();
        let title = format!("shot {}: V = ({}) V", s + 1, volts.join(", ")).replace('-', "\u{2212}");
        html.push_str(&chart(
            &Labels { title: &title, x: "x (mm)", y: "height (mm)" },
            &[
                Series { points: &m, color: MEASURED, mark: Mark::Dots, label: "measured" },
                Series { points: &b, color: BASE, mark: Mark::Line, label: "base model" },
                Series { points: &a, color: AFTER, mark: Mark::Line, label: "with selected effects" },
            ],
        )?);
    }
    html.push_str("</div>");
    Ok(())
}

/// Residual heatmaps (shots × x) before and after, with the top effect's signature between.
fn write_heatmaps(html: &mut String, inputs: &ReportInputs, length: f64) -> Result<()> {
    let data = &inputs.data;
    let clip = 3.0 * (inputs.diagnosis.noise_floor_mm2 * 1e-6).sqrt().max(1e-6);
    html.push_str("<h2>Residual heatmaps (measured \u{2212} model, by shot and x; colours clipped at \u{B1}3\u{3C3})</h2><div class=\"row\">");
    // The bins cover the measured x range (the robot's horizontal extent, below its length).
    let x_max = data.x.iter().copied().filter(|x| x.is_finite()).fold(0.0f64, f64::max);
    let x_max = if x_max > 0.0 { x_max * (1.0 + 1e-9) } else { length };
    let x_mm = (0.0, 1e3 * x_max);
    let map = |title: &str, values: &[f64]| {
        let mm: Vec<f64> = values.iter().map(|v| 1e3 * v).collect();
        let rows = binned(data, &mm, x_max);
        heatmap(&Heatmap { title, rows: &rows, x_mm, clip_mm: 1e3 * clip })
    };
    html.push_str(&map("residual of the base model", &inputs.residual(&inputs.base))?);
    if let Some(name) = &inputs.top_name {
        let signature: Vec<f64> = inputs.top.iter().zip(&inputs.base).map(|(a, b)| a - b).collect();
        html.push_str(&map(&format!("signature of {name} (fitted)"), &signature)?);
    }
    html.push_str(&map("residual after the selected effects", &inputs.residual(&inputs.after))?);
    html.push_str("</div>");
    Ok(())
}

/// The parity plot and the before/after error bars with the noise-floor line.
fn write_parity_and_errors(html: &mut String, inputs: &ReportInputs) -> Result<()> {
    let d = inputs.diagnosis;
    html.push_str("<h2>Parity and errors</h2><div class=\"row\">");
    let points: Vec<(f64, f64)> = inputs.after.iter().zip(&inputs.data.y).map(|(p, y)| (1e3 * p, 1e3 * y)).collect();
    let labels = Labels { title: "parity (with selected effects)", x: "model height (mm)", y: "measured height (mm)" };
    html.push_str(&parity(&labels, &points, AFTER)?);
    let bar = |label: &str, value: f64, color| Bar { label: label.to_string(), value, color };
    let mut b = vec![
        bar("base", d.base.train_mse_mm2, BASE),
        bar("base + \u{3B1}", d.lms.base_plus_lms.train_mse_mm2, BASE),
        bar("after", d.after.train_mse_mm2, AFTER),
        bar("after + \u{3B1}", d.lms.after_plus_lms.train_mse_mm2, AFTER),
    ];
    if let (Some(t0), Some(t1)) = (d.base.test_mse_mm2, d.after.test_mse_mm2) {
        b.push(bar("base, held-out", t0, BASE));
        b.push(bar("after, held-out", t1, AFTER));
    }
    html.push_str(&errors("MSE (+ \u{3B1}: with the linear calibration \u{3B1}(x)\u{1D40}V)", &b, d.noise_floor_mm2)?);
    html.push_str("</div>");
    Ok(())
}

/// The ranking table, forced effects first.
fn write_ranking(html: &mut String, d: &Diagnosis) {
    html.push_str("<h2>Ranking</h2><table><tr><th>rank</th><th>effect</th><th>parameters ± 1σ</th><th>ΔBIC</th><th>explained</th><th>held-out MSE</th><th>confusable with</th><th>to separate</th></tr>");
    let forced = d.fitted.iter().filter(|r| r.forced).map(|r| ("forced".to_string(), r));
    for (rank, r) in forced.chain(d.ranking.iter().enumerate().map(|(k, r)| ((k + 1).to_string(), r))) {
        let params: Vec<String> = r
            .params
            .iter()
            .map(|(n, v)| format!("{n} = {v:.4} ± {:.1e}", r.std_errors.get(n).copied().unwrap_or(f64::NAN)))
            .collect();
        let _ = write!(
            html,
            "<tr><td>{}</td><td>{}</td><td>{}</td><td>{:.1}</td><td>{:.1} %</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            rank,
            r.effect,
            params.join("<br>"),
            r.delta_bic,
            100.0 * r.explained_fraction,
            r.after.test_mse_mm2.map_or("-".into(), |t| format!("{t:.4}")),
            r.confusable_with.join(", "),
            r.separating_experiment
        );
    }
    html.push_str("</table>");
}

/// The symptoms of the base residual.
fn write_symptoms(html: &mut String, d: &Diagnosis) {
    html.push_str("<h2>Symptoms of the base residual</h2><table><tr><th>symptom</th><th>value</th><th>present</th><th>points to</th></tr>");
    for s in &d.symptoms {
        let _ = write!(
            html,
            "<tr><td>{}</td><td>{:.4} {}</td><td>{}</td><td>{}</td></tr>",
            s.name, s.value, s.unit, s.present, s.suspects
        );
    }
    html.push_str("</table>");
}
