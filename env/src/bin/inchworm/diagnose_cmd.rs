//! `inchworm diagnose`: model vs measurement — the noise floor, where the model fails, which
//! effect is missing, and the error with it added.

use crate::{robot_of, write_file};
use clap::Args;
use inchworm::diagnose::RankedEffect;
use inchworm::diagnose::{diagnose, DiagnoseOptions, Diagnosis};
use inchworm::effects::{by_name, AppliedEffect, EffectSpec};
use indicatif::{ProgressBar, ProgressStyle};
use std::path::PathBuf;

/// Arguments of `inchworm diagnose`.
#[derive(Args, Debug)]
pub struct DiagnoseArgs {
    /// Measurement file to fit (CSV, described in docs/measurements.md)
    pub train: PathBuf,
    /// Held-out measurement file (a later time block) that confirms the selection
    #[arg(long, value_name = "TEST.csv")]
    pub test: Option<PathBuf>,
    /// Robot file (TOML, docs/files.md); default: the embedded default robot (docs/model.md)
    #[arg(long, value_name = "FILE")]
    pub robot: Option<PathBuf>,
    /// Write the diagnosis as JSON (described in docs/diagnosis.md) to this file
    #[arg(long, value_name = "OUT")]
    pub json: Option<PathBuf>,
    /// Write a self-contained HTML report with SVG plots into this directory
    #[arg(long, value_name = "DIR")]
    pub report: Option<PathBuf>,
    /// Effects to force into the model (refit), comma-separated (repeatable): NAME or
    /// NAME:param=value,.. giving starting values; omitted magnitudes start at 0, omitted
    /// locations at their plausible values (docs/effects.md)
    #[arg(long, value_name = "EFFECT,..")]
    pub add: Vec<String>,
    /// Only these library effects are candidates (comma-separated, docs/effects.md); default: all
    #[arg(long, value_name = "LIST", value_delimiter = ',')]
    pub effects: Vec<String>,
}

/// The effects of the `--add` lists, at their starting values (omitted magnitudes 0,
/// omitted locations plausible: the effect-spec rule).
fn forced(lists: &[String]) -> inchworm::Result<Vec<AppliedEffect>> {
    let library = inchworm::effects::library();
    let mut out = Vec::new();
    for list in lists {
        for spec in EffectSpec::parse_list(list)? {
            out.push(spec.applied(&library)?);
        }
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
    let train = inchworm::measure::read_file(&a.train)?;
    let test = a.test.as_deref().map(inchworm::measure::read_file).transpose()?;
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
        inchworm::diagnose::write_report(dir, &robot, &train, &d, &[])?;
    }
    print_summary(&d);
    Ok(())
}

fn mse(e: &inchworm::diagnose::Errors) -> String {
    match e.test_mse_mm2 {
        Some(t) => format!("train {:.4} mm², held-out {:.4} mm²", e.train_mse_mm2, t),
        None => format!("train {:.4} mm²", e.train_mse_mm2),
    }
}

/// The short readable summary on stdout.
fn print_summary(d: &Diagnosis) {
    print_base(d);
    outln!("");
    print_ranking(d);
    outln!("");
    print_outcome(d);
}

/// The noise floor and where and how the base model fails.
fn print_base(d: &Diagnosis) {
    let source = match d.noise_source {
        inchworm::diagnose::NoiseSource::Repeats => "from repeated shots",
        inchworm::diagnose::NoiseSource::Stated => "from the file's sigma_mm",
        inchworm::diagnose::NoiseSource::Roughness => "estimated from profile roughness (no repeats): an upper bound",
    };
    outln!(
        "noise floor   {:.4} ± {:.4} mm² ({source}; lag-1 {:.2}, {} repeat pairs, {} left out); {} points, {:.0} effectively independent",
        d.noise_floor_mm2,
        d.noise_floor_se_mm2,
        d.noise_lag1,
        d.noise_pairs.0,
        d.noise_pairs.1,
        d.points.0,
        d.points.1
    );
    if !(d.outlier_shots.is_empty() && d.held_out_outlier_shots.is_empty()) {
        outln!(
            "outlier shots train {}; held-out {} (a run of points off by a step: left out)",
            list_or_none(&d.outlier_shots),
            list_or_none(&d.held_out_outlier_shots)
        );
    }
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
}

fn list_or_none(items: &[String]) -> String {
    if items.is_empty() {
        "none".into()
    } else {
        items.join(", ")
    }
}

/// The parameters of a ranked or fitted effect with their 1σ errors (those that are nonzero
/// or have a finite error).
fn params_text(r: &RankedEffect) -> String {
    let params: Vec<String> = r
        .params
        .iter()
        .filter(|(k, v)| **v != 0.0 || r.std_errors.get(*k).is_some_and(|s| s.is_finite()))
        .map(|(k, v)| format!("{k}={v:.4} ± {:.2e}", r.std_errors.get(k).copied().unwrap_or(f64::NAN)))
        .collect();
    params.join(", ")
}

/// The first round's ranking and what the top effect is confusable with.
fn print_ranking(d: &Diagnosis) {
    outln!("rank effect                  ΔBIC    explained  held-out mm²  parameters (± 1σ)");
    for (i, r) in d.ranking.iter().enumerate() {
        outln!(
            "{:>4} {:22} {:>9.1} {:>9.1}%  {:>12}  {}",
            i + 1,
            r.effect,
            r.delta_bic,
            100.0 * r.explained_fraction,
            r.after.test_mse_mm2.map_or("-".to_string(), |t| format!("{t:.4}")),
            params_text(r)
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
}

/// The selection, the errors after it and what remains.
fn print_outcome(d: &Diagnosis) {
    if d.selected.is_empty() {
        outln!("selected      nothing: no effect beats the noise (ΔBIC < −10, no held-out rise beyond the noise)");
    } else {
        outln!("selected      {}", d.selected.join(", "));
    }
    for f in d.fitted.iter().filter(|f| f.forced) {
        outln!("forced        {}: {} (refit; ΔBIC {:.1} over the base model)", f.effect, params_text(f), f.delta_bic);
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
        if d.unexplained_structure {
            format!(": something is still missing ({})", d.verdict.reasons.join(", "))
        } else {
            String::new()
        }
    );
    for (name, why) in &d.skipped {
        outln!("skipped       {name}: {why}");
    }
    if d.solver_fallbacks > 0 {
        outln!("fallbacks     {} shot solves fell back to the small-slope shape", d.solver_fallbacks);
    }
    outln!("({} model evaluations, {:.1} s)", d.evaluations, d.seconds);
}
