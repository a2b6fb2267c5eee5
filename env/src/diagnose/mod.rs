//! Model versus measurement: find the missing physical effect, add it, watch the error fall.
//!
//! The diagnosis of a measurement file runs: the noise floor (from repeats, robust to outlier
//! pairs and to the noise's own correlation along x, with its uncertainty; or an estimate
//! stated as such); the base model's error on train and held-out data, localised along the
//! body and by contact, and symptoms across shots; a ranking of the library's effects by
//! their signatures (both signs) through the solver, a nonlinear refit of every candidate the
//! screening does not find irrelevant (prewhitened by the noise's correlation, [`fit`]) and a
//! BIC-on-effective-sample-size rule with a held-out veto that tolerates noise, with a repeated
//! backward pass, then one over the selected effects' parameters ([`prune`]) — all on robust
//! residuals, outlier shots left out ([`robust`]); the selected effects refit, with
//! before/after errors; the paper's `α(x)ᵀV` calibration as the generic baseline; and whether
//! structure remains unexplained, judged against the noise's own statistics ([`verdict`]).

pub(crate) mod dataset;
pub(crate) mod fit;
pub(crate) mod html;
pub(crate) mod linear;
pub(crate) mod lms;
pub(crate) mod noise;
pub(crate) mod plots;
pub(crate) mod predict;
pub(crate) mod prune;
pub(crate) mod report;
pub(crate) mod robust;
pub(crate) mod select;
pub(crate) mod symptoms;
pub(crate) mod synth;
pub(crate) mod verdict;

use crate::effects::{AppliedEffect, Effect, EffectStack};
use crate::error::Result;
use crate::measure::Measurements;
use crate::robot::Robot;
use dataset::Dataset;
use predict::Predictor;
use std::sync::Arc;

pub use html::write_report;
pub use noise::NoiseSource;
pub use predict::{elastica_height_at_x, s_at_x};
pub use report::{Diagnosis, Errors, RankedEffect};
pub use select::SelectOptions;
pub use synth::{synthesize, SynthOptions};

/// What to diagnose with.
#[derive(Clone, Debug, Default)]
pub struct DiagnoseOptions {
    /// Candidate effects (default: the whole library).
    pub library: Option<Vec<Arc<dyn Effect>>>,
    /// Effects forced in from the start (`--add`), refit.
    pub forced: Vec<AppliedEffect>,
    /// The selection's settings.
    pub select: SelectOptions,
}

/// The held-out data with each session's train shots prepended when the held-out session
/// continues a train session (same name, later times): history effects carry over. Returns
/// the combined data set and the mask of its held-out points.
pub fn with_history(train: &Measurements, test: &Measurements, actuators: usize) -> Result<(Dataset, Vec<bool>)> {
    let mut combined = Measurements::default();
    let mut held_out_shots = Vec::new();
    for s in &test.sessions {
        let mut session = s.clone();
        let earlier = train.sessions.iter().find(|t| {
            t.name == s.name && t.shots.last().zip(s.shots.first()).is_some_and(|(a, b)| a.time_s <= b.time_s)
        });
        let prefix = earlier.map_or(Vec::new(), |t| t.shots.clone());
        held_out_shots.push((prefix.len(), s.shots.len()));
        session.shots = prefix.into_iter().chain(s.shots.iter().cloned()).collect();
        combined.sessions.push(session);
    }
    let data = Dataset::new(&combined, actuators)?;
    let mut mask = vec![false; data.len()];
    for (si, &(skip, _)) in held_out_shots.iter().enumerate() {
        for shot in data.sessions[si].clone().skip(skip) {
            for i in data.points[shot].clone() {
                mask[i] = true;
            }
        }
    }
    Ok((data, mask))
}

/// The model's predictions of every measured point (all arrays one entry per point, m).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Predictions {
    /// Point x (m from the back end, the camera view).
    pub x: Vec<f64>,
    /// Measured height (m).
    pub measured: Vec<f64>,
    /// The model's height at the point (m).
    pub model: Vec<f64>,
    /// Shot of each point (0-based, in file order).
    pub shot: Vec<usize>,
}

/// Predicts every point of `measurements` with `robot`'s model under `effects` (each shot
/// solved at its voltages, with the effects' history where they need one).
pub fn predict_measurements(robot: &Robot, measurements: &Measurements, effects: &EffectStack) -> Result<Predictions> {
    let data = Dataset::new(measurements, robot.actuator_count())?;
    let mut model = Vec::new();
    Predictor::new(robot)?.predict(&data, effects, &mut model)?;
    Ok(Predictions { x: data.x, measured: data.y, model, shot: data.shot_of })
}

/// Diagnoses `train` (and `test`, a held-out file) against `robot`'s model; `progress`
/// hears what is being done.
pub fn diagnose(
    robot: &Robot,
    train: &Measurements,
    test: Option<&Measurements>,
    options: &DiagnoseOptions,
    progress: impl FnMut(&str),
) -> Result<Diagnosis> {
    let started = std::time::Instant::now();
    let n_act = robot.actuator_count();
    let train_data = Dataset::new(train, n_act)?;
    let test_data = match test {
        Some(t) => Some(with_history(train, t, n_act)?),
        None => None,
    };
    let floor = match test {
        Some(t) => noise::noise_floor_pooled(&[&train_data, &Dataset::new(t, n_act)?]),
        None => noise::noise_floor(&train_data),
    };
    let mut train_pred = Predictor::new(robot)?;
    let mut test_pred = Predictor::new(robot)?;
    let dx = robot.length() / (train_data.len() as f64 / train_data.shots() as f64).max(1.0);
    let n_eff = train_data.len() as f64 / (2.5 * floor.correlation_length / dx).max(1.0);
    let library = options.library.clone().unwrap_or_else(crate::effects::library);
    let mut pb = select::Problem {
        train: &train_data,
        test: test_data.as_ref().map(|(d, m)| (d, m.as_slice())),
        train_pred: &mut train_pred,
        test_pred: &mut test_pred,
        n_eff,
        floor,
    };
    let base = EffectStack::default();
    let (base_r, _) = fit::residuals(pb.train_pred, &train_data, &base, None)?;
    let in_contact: Vec<bool> = (0..train_data.len())
        .map(|i| {
            let shape = &pb.train_pred.shapes()[train_data.shot_of[i]];
            shape.height(predict::s_at_x(shape, train_data.x[i])) < 2e-5
        })
        .collect();
    let localisation = symptoms::localise(&train_data, &base_r, &in_contact, robot.length(), n_act);
    let symptom_list = symptoms::symptoms(&train_data, &base_r, &floor, &localisation);
    let start = EffectStack::new(options.forced.clone());
    let selection = select::select(&mut pb, &start, &library, &options.select, progress)?;
    report::assemble(report::Inputs {
        robot,
        train: &train_data,
        test: test_data.as_ref().map(|(d, m)| (d, m.as_slice())),
        train_pred: pb.train_pred,
        test_pred: pb.test_pred,
        floor,
        n_eff,
        localisation,
        symptoms: symptom_list,
        selection,
        forced: &options.forced,
        seconds: started.elapsed().as_secs_f64(),
    })
}
