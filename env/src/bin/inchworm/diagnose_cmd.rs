//! `inchworm diagnose`: model vs measurement — the noise floor, where the model fails, which
//! effect is missing, and the error with it added.

use crate::{robot_of, write_file};
use clap::Args;
use inchworm::diagnose::{diagnose, DiagnoseOptions, Diagnosis};
use inchworm::effects::{by_name, AppliedEffect};
use indicatif::{ProgressBar, ProgressStyle};
use std::path::PathBuf;

/// Arguments of `inchworm diagnose`.
#[derive(Args, Debug)]
pub struct DiagnoseArgs {
    /// Measurement file to fit (CSV, see FORMAT.md)
    pub train: PathBuf,
    /// Held-out measurement file (a later time block) that confirms the selection
    #[arg(long, value_name = "TEST.csv")]
    pub test: Option<PathBuf>,
    /// Robot file (TOML); default: the embedded robot of MODEL.md
    #[arg(long, value_name = "FILE")]
    pub robot: Option<PathBuf>,
    /// Write the diagnosis as JSON (FORMAT.md) to this file
    #[arg(long, value_name = "OUT")]
    pub json: Option<PathBuf>,
    /// Write a self-contained HTML report with SVG plots into this directory
    #[arg(long, value_name = "DIR")]
    pub report: Option<PathBuf>,
    /// Effects to force into the model (refit), comma-separated: NAME or NAME:param=value
    #[arg(long, value_name = "EFFECT,..", value_delimiter = ',')]
    pub add: Vec<String>,
    /// Only these library effects are candidates (comma-separated); default: all
    #[arg(long, value_name = "LIST", value_delimiter = ',')]
    pub effects: Vec<String>,
}

/// Parses `--add` items: a bare name starts at 0 (absent) with locations at their plausible
/// values; `name:param=value` sets starting values.
fn forced(items: &[String]) -> inchworm::Result<Vec<AppliedEffect>> {
    let mut out = Vec::new();
    let mut i = 0;
    while i < items.len() {
        // `name:a=1,b=2` arrives split at the commas: re-join the parameter items.
        let mut spec = items[i].clone();
        while i + 1 < items.len() && items[i + 1].contains('=') && !items[i + 1].contains(':') {
            i += 1;
            spec = format!("{spec},{}", items[i]);
        }
        let mut e = AppliedEffect::parse(&spec)?;
        for (k, p) in e.effect.info().params.iter().enumerate() {
            if !p.is_magnitude() && !spec.contains(&format!("{}=", p.name)) {
                e.params[k] = p.plausible;
            }
        }
        out.push(e);
        i += 1;
    }
    Ok(out)
}

/// Runs `inchworm diagnose`.
pub fn run(a: DiagnoseArgs) -> inchworm::Result<()> {
    // The cheap checks first: effect names, then the robot, then the data files.
    let library = if a.effects.is_empty() {
        None
    } else {
        Some(a.effects.iter().map(|n| by_name(n.trim())).collect::<inchworm::Result<Vec<_>>>()?)
    };
    let options = DiagnoseOptions { library, forced: forced(&a.add)?, ..DiagnoseOptions::default() };
    let robot = robot_of(a.robot.as_deref())?;
    let train = inchworm::measure::csv::read_file(&a.train)?;
    let test = a.test.as_deref().map(inchworm::measure::csv::read_file).transpose()?;
    for w in train.warnings.iter().chain(test.iter().flat_map(|t| t.warnings.iter())) {
        eprintln!("warning: {w}");
    }
    let bar = ProgressBar::new_spinner();
    bar.set_style(ProgressStyle::with_template("{spinner} {elapsed} {msg}").expect("valid template"));
    let d = diagnose(&robot, &train, test.as_ref(), &options, |msg| {
        bar.set_message(msg.to_string());
        bar.tick();
    })?;
    bar.finish_and_clear();
    if let Some(path) = &a.json {
        write_file(path, &serde_json::to_string_pretty(&d).expect("diagnosis serialises"))?;
    }
    if let Some(dir) = &a.report {
        inchworm::diagnose::html::write_report(dir, &robot, &train, test.as_ref(), &d)?;
    }
    print_summary(&d);
    Ok(())
}

fn mse(e: &inchworm::diagnose::report::Errors) -> String {
    match e.test_mse_mm2 {
        Some(t) => format!("train {:.4} mm², held-out {:.4} mm²", e.train_mse_mm2, t),
        None => format!("train {:.4} mm²", e.train_mse_mm2),
    }
}

/// The short readable summary on stdout.
fn print_summary(d: &Diagnosis) {
    let source = match d.noise_source {
        inchworm::diagnose::noise::NoiseSource::Repeats => "from repeated shots",
        inchworm::diagnose::noise::NoiseSource::Stated => "from the file's sigma_mm",
        inchworm::diagnose::noise::NoiseSource::Roughness => {
            "estimated from profile roughness (no repeats): an upper bound"
        }
    };
    outln!(
        "noise floor   {:.4} mm² ({source}); {} points, {:.0} effectively independent",
        d.noise_floor_mm2,
        d.points.0,
        d.points.1
    );
    outln!("base model    {}", mse(&d.base));
    let spans: Vec<String> = d.localisation.per_actuator_span_mse_mm2.iter().map(|v| format!("{v:.3}")).collect();
    outln!(
        "  per actuator span (mm²): {}; in contact {:.3}, lifted {:.3}",
        spans.join(" "),
        d.localisation.contact_mse_mm2,
        d.localisation.lifted_mse_mm2
    );
    for s in d.symptoms.iter().filter(|s| s.present) {
        outln!("  symptom: {} = {:.3} {} → {}", s.name, s.value, s.unit, s.suspects);
    }
    outln!("");
    outln!("rank effect                  ΔBIC    explained  held-out mm²  parameters (± 1σ)");
    for (i, r) in d.ranking.iter().enumerate() {
        let params: Vec<String> = r
            .params
            .iter()
            .filter(|(k, v)| **v != 0.0 || r.std_errors.get(*k).is_some_and(|s| s.is_finite()))
            .map(|(k, v)| format!("{k}={v:.4} ± {:.2e}", r.std_errors.get(k).copied().unwrap_or(f64::NAN)))
            .collect();
        outln!(
            "{:>4} {:22} {:>9.1} {:>9.1}%  {:>12}  {}",
            i + 1,
            r.effect,
            r.delta_bic,
            100.0 * r.explained_fraction,
            r.after.test_mse_mm2.map_or("-".to_string(), |t| format!("{t:.4}")),
            params.join(", ")
        );
    }
    if let Some(top) = d.ranking.first() {
        outln!(
            "  {} is confusable with {}; to separate: {}",
            top.effect,
            top.confusable_with.join(", "),
            top.separating_experiment
        );
    }
    outln!("");
    if d.selected.is_empty() && d.forced.is_empty() {
        outln!("selected      nothing: no effect beats the noise (ΔBIC < −10 and a lower held-out error)");
    } else {
        outln!(
            "selected      {}{}",
            d.selected.join(", "),
            if d.forced.is_empty() { String::new() } else { format!(" (forced: {})", d.forced.join(", ")) }
        );
    }
    if !d.tentative.is_empty() {
        outln!("tentative     {} (explains under half of what remains: not a confident label)", d.tentative.join(", "));
    }
    outln!("after         {}", mse(&d.after));
    outln!(
        "α(x)ᵀV        base + calibration {}; physics + calibration {}",
        mse(&d.lms.base_plus_lms),
        mse(&d.lms.after_plus_lms)
    );
    outln!(
        "unexplained   {} (χ² = {:.2} of the noise floor){}",
        d.unexplained_structure,
        d.chi2_after,
        if d.unexplained_structure { ": something is still missing" } else { "" }
    );
    for (name, why) in &d.skipped {
        outln!("skipped       {name}: {why}");
    }
    outln!("({} model evaluations, {:.1} s)", d.evaluations, d.seconds);
}
