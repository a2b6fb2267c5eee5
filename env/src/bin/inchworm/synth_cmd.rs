//! `inchworm synth`: synthetic measurements of the model with chosen effects.

use crate::{robot_of, write_file};
use clap::Args;
use inchworm::diagnose::{synthesize, SynthOptions};
use inchworm::effects::{AppliedEffect, EffectStack};
use std::path::PathBuf;

/// Arguments of `inchworm synth`.
#[derive(Args, Debug)]
pub struct SynthArgs {
    /// An effect and its parameters, `NAME:param=value[,param=value]` (repeatable), e.g.
    /// `precurvature:kappa0_per_m=0.3`; none gives the base model (null data). The effects and
    /// the grammar: docs/effects.md
    #[arg(long = "effect", value_name = "NAME:param=value,..")]
    pub effects: Vec<String>,
    /// Measurement noise, standard deviation (mm): the white part
    #[arg(long, default_value_t = 0.3, value_name = "MM")]
    pub noise_mm: f64,
    /// Standard deviation of a noise part correlated along x (mm), added to the white part
    #[arg(long, default_value_t = 0.0, value_name = "MM")]
    pub correlated_noise_mm: f64,
    /// Correlation length of that part (mm)
    #[arg(long, default_value_t = 6.0, value_name = "MM")]
    pub correlation_mm: f64,
    /// Shots per file with an outlier run (10-25 % of the points off by --outlier-mm)
    #[arg(long, default_value_t = 0)]
    pub outlier_shots: usize,
    /// Offset of an outlier run (mm)
    #[arg(long, default_value_t = 2.0, value_name = "MM")]
    pub outlier_mm: f64,
    /// Share of the protocol's immediate repeats kept (1: all; 0.3: sparse)
    #[arg(long, default_value_t = 1.0, value_name = "SHARE")]
    pub repeat_share: f64,
    /// Make test.csv a new session (its history and clock restart), not a later block
    #[arg(long)]
    pub new_session: bool,
    /// Shots in each of train.csv and test.csv
    #[arg(long, default_value_t = 60)]
    pub shots: usize,
    /// Points per shot (about; points beyond the contracted robot are dropped)
    #[arg(long, default_value_t = 100)]
    pub points: usize,
    /// Seed of the voltage protocol and the noise
    #[arg(long, default_value_t = 7)]
    pub seed: u64,
    /// Output directory (created): train.csv, test.csv and truth.json
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Robot file (TOML, docs/files.md); default: the embedded default robot (docs/model.md)
    #[arg(long, value_name = "FILE")]
    pub robot: Option<PathBuf>,
}

/// The synthesis settings of the arguments (millimetres checked and turned into metres).
fn options_of(a: &SynthArgs) -> inchworm::Result<SynthOptions> {
    let mm = |flag: &str, v: f64| inchworm::error::finite(flag, v).map(|v| v * 1e-3);
    Ok(SynthOptions {
        shots: a.shots,
        points: a.points,
        noise: mm("--noise-mm", a.noise_mm)?,
        seed: a.seed,
        correlated_noise: mm("--correlated-noise-mm", a.correlated_noise_mm)?,
        correlation_length: mm("--correlation-mm", a.correlation_mm)?,
        outlier_shots: a.outlier_shots,
        outlier_size: mm("--outlier-mm", a.outlier_mm)?,
        repeat_share: inchworm::error::finite("--repeat-share", a.repeat_share)?,
        new_session: a.new_session,
    })
}

/// Runs `inchworm synth`.
pub fn run(a: SynthArgs) -> inchworm::Result<()> {
    let robot = robot_of(a.robot.as_deref())?;
    let effects = EffectStack::new(a.effects.iter().map(|s| AppliedEffect::parse(s)).collect::<inchworm::Result<_>>()?);
    let options = options_of(&a)?;
    let (train, test) = synthesize(&robot, &effects, &options)?;
    std::fs::create_dir_all(&a.out)
        .map_err(|e| inchworm::Error::file(a.out.display(), format!("cannot create: {e}")))?;
    write_file(&a.out.join("train.csv"), &inchworm::measure::write_csv(&train))?;
    write_file(&a.out.join("test.csv"), &inchworm::measure::write_csv(&test))?;
    let truth: Vec<serde_json::Value> = effects
        .effects
        .iter()
        .map(|e| {
            let params: serde_json::Map<String, serde_json::Value> = e
                .effect
                .info()
                .params
                .iter()
                .zip(&e.params)
                .map(|(p, v)| (p.name.clone(), serde_json::json!(v)))
                .collect();
            serde_json::json!({"effect": e.name(), "params": params})
        })
        .collect();
    let doc = serde_json::json!({
        "effects": truth, "noise_mm": a.noise_mm, "seed": a.seed, "shots": a.shots,
        "correlated_noise_mm": a.correlated_noise_mm, "correlation_mm": a.correlation_mm,
        "outlier_shots": a.outlier_shots, "outlier_mm": a.outlier_mm,
        "repeat_share": a.repeat_share, "new_session": a.new_session,
    });
    write_file(&a.out.join("truth.json"), &serde_json::to_string_pretty(&doc).expect("json"))?;
    outln!(
        "wrote {} and {} ({} + {} shots, {} + {} points) and truth.json to {}",
        "train.csv",
        "test.csv",
        train.shot_count(),
        test.shot_count(),
        train.point_count(),
        test.point_count(),
        a.out.display()
    );
    Ok(())
}
