//! Synthetic measurements: the model with chosen effects, sampled the way a camera would
//! (about 100 edge points per frame at jittered x), with Gaussian noise, under a realistic
//! voltage protocol — random-walk commands, 0 V shots, immediate repeats, ±V pairs, up/down
//! staircases of one actuator and dwell times from a second to minutes. The test file is a
//! later time block of the same session (so drift, creep and hysteresis carry over), or a new
//! session. On request the noise has a spatially correlated part, some shots carry an outlier
//! run and the repeats are sparse ([`SynthOptions`]).

use super::dataset::Dataset;
use super::predict::Predictor;
use crate::effects::EffectStack;
use crate::error::{Error, Result};
use crate::math::rng::Rng;
use crate::measure::{Measurements, Point, Session, Shot};
use crate::robot::Robot;

/// Settings of a synthetic data set. The defaults are the clean laboratory case (white noise,
/// frequent repeats, the test file a later block of the same session); the other fields make
/// the conditions real camera data has: spatially correlated noise, outlier shots, sparse
/// repeats, a held-out block from a new session. The conditions draw from their own random
/// stream, so turning one on leaves the protocol and the white noise of a seed unchanged.
#[derive(Clone, Debug, PartialEq)]
pub struct SynthOptions {
    /// Shots in each of the train and test files.
    pub shots: usize,
    /// Measured points per shot (about).
    pub points: usize,
    /// White noise standard deviation (m).
    pub noise: f64,
    /// Seed of the protocol and the noise.
    pub seed: u64,
    /// Standard deviation (m) of a noise component correlated along x (exponential
    /// correlation, an edge detector's smoothing); 0: none. Adds to the white part.
    pub correlated_noise: f64,
    /// Correlation length of that component (m).
    pub correlation_length: f64,
    /// Shots per file with an outlier run: a contiguous run of 10–25 % of its points off by
    /// ±`outlier_size` (a reflection, an edge-detector jump).
    pub outlier_shots: usize,
    /// Offset of an outlier run (m).
    pub outlier_size: f64,
    /// Share of the protocol's immediate repeats kept (1: all, about one shot in ten; 0.3:
    /// sparse).
    pub repeat_share: f64,
    /// The test file is a new session (its voltage history and clock restart), not a later
    /// block of the train session.
    pub new_session: bool,
}

impl Default for SynthOptions {
    /// 60 shots of 100 points per file, 0.3 mm white noise, seed 7, no other condition.
    fn default() -> Self {
        SynthOptions {
            shots: 60,
            points: 100,
            noise: 3e-4,
            seed: 7,
            correlated_noise: 0.0,
            correlation_length: 0.0,
            outlier_shots: 0,
            outlier_size: 0.0,
            repeat_share: 1.0,
            new_session: false,
        }
    }
}

impl SynthOptions {
    /// The conditions of real camera data at noise `sigma` (m): 15 % of the variance white,
    /// 85 % correlated over 30 mm (a lag-1 autocorrelation of about 0.7 at 100 points per
    /// shot), two outlier shots per file off by 2 mm, a third of the repeats, the test file a
    /// new session.
    pub fn realistic(sigma: f64, seed: u64) -> SynthOptions {
        SynthOptions {
            noise: sigma * 0.15f64.sqrt(),
            correlated_noise: sigma * 0.85f64.sqrt(),
            correlation_length: 30e-3,
            outlier_shots: 2,
            outlier_size: 2e-3,
            repeat_share: 0.35,
            new_session: true,
            seed,
            ..SynthOptions::default()
        }
    }

    fn check(&self) -> Result<()> {
        if self.shots == 0 || self.points < 2 {
            return Err(Error::invalid("synth", "needs at least 1 shot and 2 points per shot"));
        }
        let non_negative = [
            ("synth noise", self.noise),
            ("synth correlated noise", self.correlated_noise),
            ("synth correlation length", self.correlation_length),
            ("synth outlier size", self.outlier_size),
        ];
        for (what, v) in non_negative {
            if !(v.is_finite() && v >= 0.0) {
                return Err(Error::invalid(what, format!("{v} must be a non-negative number")));
            }
        }
        if self.correlated_noise > 0.0 && !(self.correlation_length > 0.0) {
            return Err(Error::invalid("synth correlation length", "must be positive with correlated noise"));
        }
        if !(0.0..=1.0).contains(&self.repeat_share) {
            return Err(Error::invalid("synth repeat share", format!("{} must be in [0, 1]", self.repeat_share)));
        }
        if self.outlier_shots > self.shots {
            return Err(Error::invalid(
                "synth outlier shots",
                format!("{} is more than the {} shots per file", self.outlier_shots, self.shots),
            ));
        }
        Ok(())
    }
}

/// One commanded shot: voltages and how long they are held before the frame.
#[derive(Clone, Debug, PartialEq)]
struct Command {
    volts: Vec<f64>,
    dwell_s: f64,
}

/// The voltage protocol of `shots` shots for `robot`; `keep_repeat` says whether an
/// immediate repeat the protocol draws is kept (sparse repeats).
fn protocol(robot: &Robot, shots: usize, rng: &mut Rng, keep_repeat: &mut dyn FnMut() -> bool) -> Vec<Command> {
    let n = robot.actuator_count();
    let (lo, hi) = (robot.limits.min, robot.limits.max);
    let dwell = |rng: &mut Rng| if rng.below(6) == 0 { rng.range(60.0, 300.0) } else { rng.range(1.0, 20.0) };
    let mut walk = vec![0.0; n];
    let mut out: Vec<Command> = Vec::with_capacity(shots);
    while out.len() < shots {
        match rng.below(10) {
            0 => out.push(Command { volts: vec![0.0; n], dwell_s: dwell(rng) }),
            1 if !keep_repeat() => {}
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
/// with noise, outliers and the held-out block as `options` say. Returns `(train, test)`.
pub fn synthesize(
    robot: &Robot,
    effects: &EffectStack,
    options: &SynthOptions,
) -> Result<(Measurements, Measurements)> {
    options.check()?;
    let mut rng = Rng::seed_from_u64(options.seed);
    // The conditions' own stream (a fixed odd offset of the seed).
    let mut conditions = Rng::seed_from_u64(options.seed ^ 0x9e37_79b9_7f4a_7c15);
    // Sparse repeats keep the protocol's repeats evenly: repeat k (from 0) is kept when
    // ⌈(k + 1)·share⌉ > ⌈k·share⌉ (the first always), about `share` of them.
    let share = options.repeat_share;
    let mut drawn = 0.0;
    let mut keep = || {
        drawn += 1.0;
        (drawn * share).ceil() > ((drawn - 1.0) * share).ceil()
    };
    let commands = protocol(robot, 2 * options.shots, &mut rng, &mut keep);
    let mut all = sessions(&commands, options);
    // Exact model heights at jittered x positions, then noise.
    let l = robot.length();
    let dx = l / (options.points - 1) as f64;
    for shot in all.sessions.iter_mut().flat_map(|s| s.shots.iter_mut()) {
        shot.points = (0..options.points)
            .map(|k| {
                let x = (k as f64 * dx + rng.range(-0.3, 0.3) * dx).clamp(0.0, l * 0.995);
                Point { x, y: 0.0, sigma: None }
            })
            .collect();
    }
    let data = Dataset::new(&all, robot.actuator_count())?;
    let mut predictor = Predictor::new(robot)?;
    let mut y = Vec::new();
    predictor.predict(&data, effects, &mut y)?;
    let mut i = 0;
    for (index, shot) in all.sessions.iter_mut().flat_map(|s| s.shots.iter_mut()).enumerate() {
        for p in shot.points.iter_mut() {
            p.y = y[i] + options.noise * rng.normal();
            i += 1;
        }
        if options.correlated_noise > 0.0 {
            add_correlated_noise(&mut shot.points, options, &mut conditions);
        }
        // Points beyond the robot's span (it contracts) are not seen by the camera.
        let span = predictor.shapes()[index].span();
        shot.points.retain(|p| p.x <= span);
    }
    let (mut train, mut test) = split(all, options);
    for file in [&mut train, &mut test] {
        add_outliers(file, options, &mut conditions);
    }
    Ok((train, test))
}

/// The shots of the commands with their times: one session, or two when the test block is a
/// new session (its clock restarts).
fn sessions(commands: &[Command], options: &SynthOptions) -> Measurements {
    let mut out = Measurements::default();
    let (mut t, mut number) = (0.0, 0);
    for (i, c) in commands.iter().enumerate() {
        if i == 0 || (options.new_session && i == options.shots) {
            let name = if i == 0 { "synthetic" } else { "synthetic-2" };
            out.sessions.push(Session { name: name.into(), shots: Vec::new() });
            (t, number) = (0.0, 0);
        }
        t += c.dwell_s;
        number += 1;
        let shot = Shot { shot: number, time_s: t, volts: c.volts.clone(), temperature_c: None, points: Vec::new() };
        out.sessions.last_mut().expect("a session").shots.push(shot);
    }
    out
}

/// The train file (the first `options.shots` shots) and the test file (the rest).
fn split(mut all: Measurements, options: &SynthOptions) -> (Measurements, Measurements) {
    let file = |session: Session| Measurements { sessions: vec![session], warnings: Vec::new() };
    if all.sessions.len() == 2 {
        let test = all.sessions.pop().expect("two sessions");
        let train = all.sessions.pop().expect("two sessions");
        return (file(train), file(test));
    }
    let mut train = all.sessions.pop().expect("one session");
    let test = Session { name: train.name.clone(), shots: train.shots.split_off(options.shots) };
    (file(train), file(test))
}

/// Adds the correlated component to a shot's points (in x order): a stationary first-order
/// autoregression along x, correlation `exp(−Δx/ℓ)` between points `Δx` apart.
fn add_correlated_noise(points: &mut [Point], options: &SynthOptions, rng: &mut Rng) {
    let sigma = options.correlated_noise;
    let mut e = sigma * rng.normal();
    let mut last_x = points.first().map_or(0.0, |p| p.x);
    for p in points.iter_mut() {
        let rho = (-(p.x - last_x).abs() / options.correlation_length).exp();
        e = rho * e + (1.0 - rho * rho).sqrt() * sigma * rng.normal();
        p.y += e;
        last_x = p.x;
    }
}

/// Puts an outlier run into `options.outlier_shots` distinct shots of `file`.
fn add_outliers(file: &mut Measurements, options: &SynthOptions, rng: &mut Rng) {
    let mut shots: Vec<&mut Shot> = file.sessions.iter_mut().flat_map(|s| s.shots.iter_mut()).collect();
    let mut order: Vec<usize> = (0..shots.len()).collect();
    for k in 0..options.outlier_shots.min(order.len()) {
        let j = k + rng.below((order.len() - k) as u64) as usize;
        order.swap(k, j);
    }
    for &s in &order[..options.outlier_shots.min(order.len())] {
        let points = &mut shots[s].points;
        let n = points.len();
        if n == 0 {
            continue;
        }
        let run = ((n as f64 * rng.range(0.10, 0.25)).round() as usize).clamp(1, n.max(1));
        let start = rng.below((n - run + 1) as u64) as usize;
        let offset = if rng.below(2) == 0 { options.outlier_size } else { -options.outlier_size };
        for p in &mut points[start..start + run] {
            p.y += offset;
        }
    }
}
