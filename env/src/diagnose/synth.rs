//! Synthetic measurements: the model with chosen effects, sampled the way a camera would
//! (about 100 edge points per frame at jittered x), with Gaussian noise, under a realistic
//! voltage protocol — random-walk commands, 0 V shots, immediate repeats, ±V pairs, up/down
//! staircases of one actuator and dwell times from a second to minutes. The test file is a
//! later time block of the same session (so drift, creep and hysteresis carry over).

use super::dataset::Dataset;
use super::predict::Predictor;
use crate::effects::EffectStack;
use crate::error::{Error, Result};
use crate::math::rng::Rng;
use crate::measure::{Measurements, Point, Session, Shot};
use crate::robot::Robot;

/// Settings of a synthetic data set.
#[derive(Clone, Debug, PartialEq)]
pub struct SynthOptions {
    /// Shots in each of the train and test files.
    pub shots: usize,
    /// Measured points per shot (about).
    pub points: usize,
    /// Noise standard deviation (m).
    pub noise: f64,
    /// Seed of the protocol and the noise.
    pub seed: u64,
}

impl Default for SynthOptions {
    /// 60 shots of 100 points per file, 0.3 mm noise, seed 7.
    fn default() -> Self {
        SynthOptions { shots: 60, points: 100, noise: 3e-4, seed: 7 }
    }
}

/// One commanded shot: voltages and how long they are held before the frame.
#[derive(Clone, Debug, PartialEq)]
struct Command {
    volts: Vec<f64>,
    dwell_s: f64,
}

/// The voltage protocol of `shots` shots for `robot`.
fn protocol(robot: &Robot, shots: usize, rng: &mut Rng) -> Vec<Command> {
    let n = robot.actuator_count();
    let (lo, hi) = (robot.limits.min, robot.limits.max);
    let dwell = |rng: &mut Rng| if rng.below(6) == 0 { rng.range(60.0, 300.0) } else { rng.range(1.0, 20.0) };
    let mut walk = vec![0.0; n];
    let mut out: Vec<Command> = Vec::with_capacity(shots);
    while out.len() < shots {
        match rng.below(10) {
            0 => out.push(Command { volts: vec![0.0; n], dwell_s: dwell(rng) }),
            1 => {
                // An immediate repeat of the last command (same held state): the noise floor.
                let last = out.last().map_or(vec![0.0; n], |c| c.volts.clone());
                out.push(Command { volts: last, dwell_s: rng.range(0.5, 2.0) });
            }
            2 => {
                // A ±V pair within the range both polarities allow.
                let m = hi.min(-lo);
                let v: Vec<f64> = (0..n).map(|_| rng.range(-m, m)).collect();
                out.push(Command { volts: v.clone(), dwell_s: dwell(rng) });
                out.push(Command { volts: v.iter().map(|x| -x).collect(), dwell_s: dwell(rng) });
            }
            3 => {
                // An up-and-down staircase of one actuator (others at the walk's values).
                let k = rng.below(n as u64) as usize;
                let steps = [-0.25, -0.5, -0.75, -0.5, -0.25];
                for f in steps {
                    let mut v = walk.clone();
                    v[k] = f * -lo;
                    out.push(Command { volts: v, dwell_s: rng.range(2.0, 10.0) });
                }
            }
            _ => {
                for w in walk.iter_mut() {
                    *w = (*w + rng.normal() * 0.2 * (hi - lo)).clamp(lo, hi);
                }
                out.push(Command { volts: walk.clone(), dwell_s: dwell(rng) });
            }
        }
    }
    out.truncate(shots);
    out
}

/// Writes a synthetic train and test set: the model under `effects` at the protocol's shots,
/// with noise. Returns `(train, test)`.
pub fn synthesize(
    robot: &Robot,
    effects: &EffectStack,
    options: &SynthOptions,
) -> Result<(Measurements, Measurements)> {
    if options.shots == 0 || options.points < 2 {
        return Err(Error::invalid("synth", "needs at least 1 shot and 2 points per shot"));
    }
    if !(options.noise.is_finite() && options.noise >= 0.0) {
        return Err(Error::invalid("synth noise", format!("{} must be a non-negative number", options.noise)));
    }
    let mut rng = Rng::seed_from_u64(options.seed);
    let commands = protocol(robot, 2 * options.shots, &mut rng);
    // One session: the test file is its later half.
    let mut t = 0.0;
    let mut shots = Vec::with_capacity(commands.len());
    for (i, c) in commands.iter().enumerate() {
        t += c.dwell_s;
        shots.push(Shot {
            shot: i as i64 + 1,
            time_s: t,
            volts: c.volts.clone(),
            temperature_c: None,
            points: Vec::new(),
        });
    }
    // Exact model heights at jittered x positions, then noise.
    let l = robot.length();
    for shot in shots.iter_mut() {
        let dx = l / (options.points - 1) as f64;
        shot.points = (0..options.points)
            .map(|k| {
                let x = (k as f64 * dx + rng.range(-0.3, 0.3) * dx).clamp(0.0, l * 0.995);
                Point { x, y: 0.0, sigma: None }
            })
            .collect();
    }
    let all = Measurements { sessions: vec![Session { name: "synthetic".into(), shots }], warnings: Vec::new() };
    let data = Dataset::new(&all, robot.actuator_count())?;
    let mut predictor = Predictor::new(robot)?;
    let mut y = Vec::new();
    predictor.predict(&data, effects, &mut y)?;
    let mut all = all;
    let mut i = 0;
    for shot in all.sessions[0].shots.iter_mut() {
        // Points beyond the robot's span (it contracts) are not seen by the camera.
        let span = predictor.shapes()[(shot.shot - 1) as usize].span();
        for p in shot.points.iter_mut() {
            p.y = y[i] + options.noise * rng.normal();
            i += 1;
        }
        shot.points.retain(|p| p.x <= span);
    }
    let mut shots = std::mem::take(&mut all.sessions[0].shots);
    let test = shots.split_off(options.shots);
    let session =
        |shots| Measurements { sessions: vec![Session { name: "synthetic".into(), shots }], warnings: Vec::new() };
    Ok((session(shots), session(test)))
}
