//! Shared by the diagnosis-rate tests: the synthetic cases under real-camera conditions
//! (correlated noise with a white part, outlier shots, sparse repeats, the held-out block a new
//! session), effects outside the library, and the scoring of one diagnosis.

#![allow(dead_code)] // each test binary uses part of it

use inchworm::beam::{Cell, ObstacleProfile, ShapeProblem};
use inchworm::diagnose::{diagnose, predict_measurements, DiagnoseOptions, Diagnosis};
use inchworm::diagnose::{synthesize, SynthOptions};
use inchworm::effects::{library, AppliedEffect, Channel, Effect, EffectInfo, EffectStack, ParamInfo, ShotContext};
use inchworm::robot::Robot;
use rayon::prelude::*;
use std::sync::Arc;

/// The noise of every case (m): 0.3 mm in all, most of its variance correlated along x.
pub const SIGMA: f64 = 3e-4;

/// Each canonical effect at a plausible magnitude, both signs where its prior has both. The
/// end load is 10 mN (the clean test's 5 mN moves the profile by 0.06–0.24 mm, which noise
/// correlated over 30 mm, six times fewer independent points, hides in some seeds).
pub const SINGLE: &[&str] = &[
    "actuator_gain:gain_3=-0.15",
    "actuator_gain:gain_3=0.15",
    "voltage_nonlinearity:beta=0.1",
    "voltage_nonlinearity:beta=-0.1",
    "hysteresis:width_v=250,weight=0.15",
    "creep:per_decade=0.02",
    "creep:per_decade=-0.02",
    "precurvature:kappa0_per_m=0.3",
    "precurvature:kappa0_per_m=-0.3",
    "segment_stiffness:stiffness_2=0.3",
    "segment_stiffness:stiffness_2=-0.3",
    "point_mass:mass_kg=0.0015,s_m=0.3",
    "end_load:force_n=0.01",
    "end_load:force_n=-0.01",
    "end_load:force_n=0.01,end=0",
    "end_load:force_n=-0.01,end=0",
    "ground_shape:bowl_per_m=0.03",
    "ground_shape:bowl_per_m=-0.03",
    "camera:tilt_rad=0.005,scale=0.02",
    "camera:tilt_rad=-0.005,scale=-0.02",
    "drift:gain_per_hour=0.2",
    "drift:gain_per_hour=-0.2",
    "large_deflection:blend=1",
    "adhesion:energy_j_per_m2=0.02",
];

/// Pairs of effects the library declares separable (neither lists the other as confusable).
pub const PAIRS: &[(&str, &str)] = &[
    ("precurvature:kappa0_per_m=0.3", "actuator_gain:gain_3=-0.15"),
    ("camera:tilt_rad=0.005,scale=0.02", "hysteresis:width_v=250,weight=0.15"),
    ("point_mass:mass_kg=0.0015,s_m=0.3", "creep:per_decade=0.02"),
    ("ground_shape:bowl_per_m=0.03", "voltage_nonlinearity:beta=0.1"),
];

/// What one case hides.
#[derive(Clone, Debug)]
pub enum Truth {
    /// Nothing: the base model.
    Null,
    /// Library effects (specs).
    Library(Vec<&'static str>),
    /// An effect outside the library.
    Outside(&'static str),
}

/// The score of one diagnosis.
#[derive(Clone, Debug)]
pub struct Outcome {
    /// The case's label.
    pub case: String,
    /// The seed.
    pub seed: u64,
    /// The first selected (or, without a selection, top-ranked) effect is a true one or one
    /// the library declares confusable with a true one.
    pub first_right: bool,
    /// Every true effect (or a declared-confusable stand-in) is selected, confidently.
    pub all_selected: bool,
    /// Something was selected or flagged tentative.
    pub labelled: bool,
    /// A confident label that is neither true nor a declared-confusable stand-in.
    pub confident_wrong: bool,
    /// `unexplained_structure`.
    pub unexplained: bool,
    /// Held-out MSE after the fit over the estimated noise floor.
    pub chi2: f64,
    /// Held-out MSE after the fit over the true model's held-out MSE (the noise this file
    /// really has: the floor's estimation error left out).
    pub chi2_true: f64,
    /// The diagnosis's summary line (for failures).
    pub summary: String,
}

/// The effect named `name` of the library.
fn library_effect(name: &str) -> Arc<dyn Effect> {
    library().into_iter().find(|e| e.info().name == name).expect("a library effect")
}

/// True if the library declares `a` and `b` confusable (either way) or they are one effect.
pub fn confusable(a: &str, b: &str) -> bool {
    let lists = |x: &str, y: &str| library_effect(x).info().confusable_with.iter().any(|c| c == y);
    a == b || lists(a, b) || lists(b, a)
}

fn effect_info(name: &str, summary: &str, params: Vec<ParamInfo>, changes: &[Channel]) -> EffectInfo {
    EffectInfo {
        name: name.into(),
        summary: summary.into(),
        params,
        needs: Vec::new(),
        changes: changes.to_vec(),
        confusable_with: Vec::new(),
        separating_experiment: String::new(),
    }
}

/// Voltage cross-talk `V_k ← V_k + leak (V_{k−1} + V_{k+1})` (the Python example's effect).
#[derive(Debug)]
pub struct CrossTalk(EffectInfo);

impl CrossTalk {
    /// The effect.
    pub fn new() -> CrossTalk {
        let leak = ParamInfo::new("leak", "1", (-0.5, 0.5), 0.05);
        CrossTalk(effect_info("cross_talk", "neighbours' voltages leak in", vec![leak], &[Channel::Voltage]))
    }
}

impl Effect for CrossTalk {
    fn info(&self) -> &EffectInfo {
        &self.0
    }

    fn voltages(&self, p: &[f64], _times: &[f64], volts: &mut [Vec<f64>]) -> inchworm::Result<()> {
        for v in volts.iter_mut() {
            let orig = v.clone();
            for k in 0..v.len() {
                let left = if k > 0 { orig[k - 1] } else { 0.0 };
                let right = orig.get(k + 1).copied().unwrap_or(0.0);
                v[k] = orig[k] + p[0] * (left + right);
            }
        }
        Ok(())
    }
}

/// A local bump in the floor: a raised cosine of height `height_m` and width `width_m`
/// centred at `at_m` (ground coordinates along the strip).
#[derive(Debug)]
pub struct FloorBump(EffectInfo);

impl FloorBump {
    /// The effect.
    pub fn new() -> FloorBump {
        let params = vec![
            ParamInfo::new("height_m", "m", (-0.01, 0.01), 0.001),
            ParamInfo::located("at_m", "m", (0.0, 0.5), 0.12, &[0.12]),
            ParamInfo::located("width_m", "m", (0.005, 0.2), 0.04, &[0.04]),
        ];
        FloorBump(effect_info("floor_bump", "a local bump in the floor", params, &[Channel::Ground]))
    }
}

impl Effect for FloorBump {
    fn info(&self) -> &EffectInfo {
        &self.0
    }

    fn problem(&self, p: &[f64], _r: &Robot, _s: &ShotContext, problem: &mut ShapeProblem) -> inchworm::Result<()> {
        let (h, at, w) = (p[0], p[1], p[2]);
        let l = problem.length;
        let knots: Vec<f64> = (0..=200).map(|i| l * i as f64 / 200.0).collect();
        let values = knots
            .iter()
            .map(|&s| {
                let u = (s - at) / (0.5 * w);
                if u.abs() < 1.0 {
                    0.5 * h * (1.0 + (std::f64::consts::PI * u).cos())
                } else {
                    0.0
                }
            })
            .collect();
        problem.ground = Some(ObstacleProfile::from_samples(knots, values)?);
        Ok(())
    }
}

/// Actuator 3 bonded `shift_m` off its place: its free curvature acts on the shifted span, the
/// span it left is passive (a dipole at the span ends ∝ V₃).
#[derive(Debug)]
pub struct PlacementOffset(EffectInfo);

impl PlacementOffset {
    /// The effect.
    pub fn new() -> PlacementOffset {
        let shift = ParamInfo::new("shift_m", "m", (-0.02, 0.02), 0.004);
        PlacementOffset(effect_info(
            "placement_offset",
            "actuator 3 is off its place",
            vec![shift],
            &[Channel::Curvature],
        ))
    }
}

impl Effect for PlacementOffset {
    fn info(&self) -> &EffectInfo {
        &self.0
    }

    fn problem(&self, p: &[f64], robot: &Robot, _s: &ShotContext, problem: &mut ShapeProblem) -> inchworm::Result<()> {
        let shift = p[0];
        let of3: Vec<&Cell> =
            problem.cells.iter().filter(|c| robot.actuator_at(0.5 * (c.start + c.end)) == 2).collect();
        let (Some(first), Some(last)) = (of3.first(), of3.last()) else { return Ok(()) };
        let (a, b, kappa) = (first.start, last.end, first.curvature);
        let (a2, b2) = (a + shift, b + shift);
        let mut cuts: Vec<f64> = problem.cells.iter().map(|c| c.end).collect();
        cuts.extend([a2, b2].into_iter().filter(|&s| s > 0.0 && s < problem.length));
        cuts.sort_by(f64::total_cmp);
        cuts.dedup_by(|x, y| (*x - *y).abs() < 1e-9);
        let old = std::mem::take(&mut problem.cells);
        let mut start = 0.0;
        for end in cuts {
            let mid = 0.5 * (start + end);
            let host = old.iter().find(|c| c.start <= mid && mid <= c.end).expect("the cells tile the strip");
            let curvature = if (a2..b2).contains(&mid) {
                kappa
            } else if (a..b).contains(&mid) {
                0.0
            } else {
                host.curvature
            };
            problem.cells.push(Cell { start, end, curvature, ..*host });
            start = end;
        }
        Ok(())
    }
}

/// The out-of-library effects and their specs.
pub const OUTSIDE: &[&str] = &["cross_talk:leak=0.05", "floor_bump:height_m=0.001", "placement_offset:shift_m=0.008"];

fn outside_effect(spec: &str) -> AppliedEffect {
    let effects: Vec<Arc<dyn Effect>> =
        vec![Arc::new(CrossTalk::new()), Arc::new(FloorBump::new()), Arc::new(PlacementOffset::new())];
    spec.parse::<inchworm::effects::EffectSpec>().unwrap().applied(&effects).unwrap()
}

/// The synthetic data of `truth` under the real-camera conditions, diagnosed, and the
/// held-out MSE of the true model (mm²): the noise the held-out file really has.
pub fn run(truth: &Truth, seed: u64, shots: usize) -> (Diagnosis, f64) {
    let robot = Robot::default_robot();
    let effects = match truth {
        Truth::Null => EffectStack::default(),
        Truth::Library(specs) => EffectStack::new(specs.iter().map(|s| AppliedEffect::parse(s).unwrap()).collect()),
        Truth::Outside(spec) => EffectStack::new(vec![outside_effect(spec)]),
    };
    let options = SynthOptions { shots, ..SynthOptions::realistic(SIGMA, seed) };
    let (train, test) = synthesize(&robot, &effects, &options).unwrap();
    let d = diagnose(&robot, &train, Some(&test), &DiagnoseOptions::default(), |_| {}).unwrap();
    // The noise this held-out file really has: the true model's MSE on it, outlier shots left
    // out as the diagnosis left them out.
    let truth = predict_measurements(&robot, &test, &effects).unwrap();
    let session = &test.sessions[0].name;
    let kept: Vec<usize> = (0..truth.x.len())
        .filter(|&i| !d.held_out_outlier_shots.contains(&format!("{session}#{}", truth.shot[i] + 1)))
        .collect();
    let sq: f64 = kept.iter().map(|&i| (truth.measured[i] - truth.model[i]).powi(2)).sum();
    (d, 1e6 * sq / kept.len() as f64)
}

/// Scores the diagnosis `d` of `truth`; `noise_mm2` is the held-out MSE of the true model.
pub fn score(truth: &Truth, seed: u64, d: &Diagnosis, noise_mm2: f64) -> Outcome {
    let names: Vec<String> = match truth {
        Truth::Library(specs) => specs.iter().map(|s| s.split(':').next().unwrap().to_string()).collect(),
        _ => Vec::new(),
    };
    let stands_for = |label: &str| names.iter().any(|n| confusable(n, label));
    let first = d.selected.first().or(d.tentative.first()).or(d.ranking.first().map(|r| &r.effect));
    let covered = |n: &String| d.selected.iter().any(|s| s == n || confusable(n, s));
    Outcome {
        case: match truth {
            Truth::Null => "null".into(),
            Truth::Library(specs) => specs.join(" + "),
            Truth::Outside(spec) => format!("outside {spec}"),
        },
        seed,
        first_right: first.is_some_and(|f| stands_for(f)),
        all_selected: !names.is_empty() && names.iter().all(covered),
        labelled: !(d.selected.is_empty() && d.tentative.is_empty()),
        confident_wrong: d.selected.iter().any(|s| !stands_for(s)),
        unexplained: d.unexplained_structure,
        chi2: d.chi2_after,
        chi2_true: d.after.test_mse_mm2.unwrap_or(f64::NAN) / noise_mm2,
        summary: format!(
            "selected {:?} tentative {:?} vetoed {:?} top {:?} unexplained {} {:?} χ² {:.3} floor {:.4} ± {:.4} mm² pairs {:?} outliers {:?} {:?}",
            d.selected,
            d.tentative,
            d.ranking.iter().filter(|r| r.vetoed).map(|r| &r.effect).collect::<Vec<_>>(),
            d.ranking.first().map(|r| &r.effect),
            d.unexplained_structure,
            d.verdict.reasons,
            d.chi2_after,
            d.noise_floor_mm2,
            d.noise_floor_se_mm2,
            d.noise_pairs,
            d.outlier_shots,
            d.held_out_outlier_shots,
        ),
    }
}

/// Runs every `(truth, seed)` in parallel and scores it.
pub fn run_all(cases: &[(Truth, u64)], shots: usize) -> Vec<Outcome> {
    cases
        .par_iter()
        .map(|(truth, seed)| {
            let (d, noise) = run(truth, *seed, shots);
            score(truth, *seed, &d, noise)
        })
        .collect()
}

/// `(count, total)` of the outcomes satisfying `f`, and the failing ones' lines.
pub fn rate(outcomes: &[&Outcome], f: impl Fn(&Outcome) -> bool) -> (usize, usize, Vec<String>) {
    let failing = outcomes.iter().filter(|o| !f(o)).map(|o| format!("  {} seed {}: {}", o.case, o.seed, o.summary));
    let failing: Vec<String> = failing.collect();
    (outcomes.len() - failing.len(), outcomes.len(), failing)
}
