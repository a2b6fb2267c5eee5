//! `inchworm synth`: synthetic measurements of the model with chosen effects.

use crate::{robot_of, write_file};
use clap::Args;
use inchworm::diagnose::synth::{synthesize, SynthOptions};
use inchworm::effects::{AppliedEffect, EffectStack};
use std::path::PathBuf;

/// Arguments of `inchworm synth`.
#[derive(Args, Debug)]
pub struct SynthArgs {
    /// An effect and its parameters, `NAME:param=value[,param=value]` (repeatable), e.g.
    /// `precurvature:kappa0_per_m=0.3`; none gives the base model (null data)
    #[arg(long = "effect", value_name = "NAME:param=value,..")]
    pub effects: Vec<String>,
    /// Measurement noise, standard deviation (mm)
    #[arg(long, default_value_t = 0.3, value_name = "MM")]
    pub noise_mm: f64,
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
    /// Robot file (TOML); default: the embedded robot of MODEL.md
    #[arg(long, value_name = "FILE")]
    pub robot: Option<PathBuf>,
}

/// Runs `inchworm synth`.
pub fn run(a: SynthArgs) -> inchworm::Result<()> {
    let robot = robot_of(a.robot.as_deref())?;
    let effects = EffectStack::new(a.effects.iter().map(|s| AppliedEffect::parse(s)).collect::<inchworm::Result<_>>()?);
    inchworm::error::finite("--noise-mm", a.noise_mm)?;
    let options = SynthOptions { shots: a.shots, points: a.points, noise: a.noise_mm * 1e-3, seed: a.seed };
    let (train, test) = synthesize(&robot, &effects, &options)?;
    std::fs::create_dir_all(&a.out)
        .map_err(|e| inchworm::Error::file(a.out.display(), format!("cannot create: {e}")))?;
    write_file(&a.out.join("train.csv"), &inchworm::measure::csv::write(&train))?;
    write_file(&a.out.join("test.csv"), &inchworm::measure::csv::write(&test))?;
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
    let doc = serde_json::json!({"effects": truth, "noise_mm": a.noise_mm, "seed": a.seed, "shots": a.shots});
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
