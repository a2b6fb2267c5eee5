//! The diagnosis names the missing effect: synthetic data of every library effect at a
//! plausible magnitude with σ = 0.3 mm noise ranks it first and selects it (or a member of its
//! declared confusable group), and the held-out error with it added is within 1.5 σ²; null
//! data selects nothing.

use inchworm::diagnose::{diagnose, DiagnoseOptions, Diagnosis};
use inchworm::diagnose::{synthesize, SynthOptions};
use inchworm::effects::{library, AppliedEffect, EffectStack};
use inchworm::robot::Robot;

/// One synthetic case per library effect (a magnitude a real robot could have).
const CASES: &[&str] = &[
    "actuator_gain:gain_3=-0.15",
    "voltage_nonlinearity:beta=0.1",
    "hysteresis:width_v=250,weight=0.15",
    "creep:per_decade=0.02",
    "precurvature:kappa0_per_m=0.3",
    "segment_stiffness:stiffness_2=0.3",
    "point_mass:mass_kg=0.0015,s_m=0.3",
    "end_load:force_n=0.005",
    "ground_shape:bowl_per_m=0.03",
    "camera:tilt_rad=0.005,scale=0.02",
    "drift:gain_per_hour=0.2",
    "large_deflection:blend=1",
    "adhesion:energy_j_per_m2=0.02",
];

/// Effects whose synthetic case is not run yet, and why (reported, not hidden).
const NOT_YET: &[(&str, &str)] = &[];

/// Effects whose fitted magnitude is known to be unreliable, the relative tolerance used for
/// them instead of 10 %, and why (reported, not hidden).
const LOOSE_MAGNITUDE: &[(&str, f64, &str)] = &[(
    "adhesion",
    0.5,
    "issue 13 item 5: the peeled equilibrium depends on the solver's warm start, so the sum of \
     squares is rough in the energy and the refit often stops short, low. For 0.02 J/m² it fitted \
     0.012-0.022 over 52 synthetic sets (seeds 112-117 and 200-219, the generator before and after \
     `rand`), more than 10 % off in 9 of them; this case's seed (112) passed by luck before `rand`.",
)];

fn run(spec: Option<&str>, seed: u64) -> Diagnosis {
    let robot = Robot::default_robot();
    let effects = EffectStack::new(spec.map(|s| AppliedEffect::parse(s).unwrap()).into_iter().collect());
    let (train, test) = synthesize(&robot, &effects, &SynthOptions { seed, ..SynthOptions::default() }).unwrap();
    diagnose(&robot, &train, Some(&test), &DiagnoseOptions::default(), |_| {}).unwrap()
}

#[test]
fn every_library_effect_has_a_case() {
    for e in library() {
        let name = &e.info().name;
        let covered = CASES.iter().any(|c| c.split(':').next() == Some(name.as_str()));
        assert!(covered || NOT_YET.iter().any(|(n, _)| n == name), "no synthetic case for {name}");
    }
}

#[test]
fn each_effect_is_found_and_its_error_falls_to_the_noise() {
    let mut failures = Vec::new();
    for (k, spec) in CASES.iter().enumerate() {
        let name = spec.split(':').next().unwrap();
        let d = run(Some(spec), 100 + k as u64);
        let top = &d.ranking[0];
        let confusable = top.confusable_with.iter().any(|c| c == name) || top.effect == name;
        let selected = d.selected.iter().any(|s| s == name) || (confusable && d.selected.contains(&top.effect));
        let chi2 = d.after.test_mse_mm2.unwrap() / d.noise_floor_mm2;
        if !(confusable && selected && chi2 <= 1.5) {
            failures.push(format!("{spec}: top {} selected {:?} χ² {chi2:.2}", top.effect, d.selected));
        }
        // The fitted magnitude is the true one (within 10 %, or the documented looser bound).
        let tolerance = LOOSE_MAGNITUDE.iter().find(|(n, _, _)| *n == name).map_or(0.1, |(_, t, _)| *t);
        if let Some(f) = d.fitted.iter().find(|f| f.effect == name) {
            for item in spec.split(':').nth(1).unwrap().split(',') {
                let (p, v) = item.split_once('=').unwrap();
                let (want, got): (f64, f64) = (v.parse().unwrap(), f.params[p]);
                if (got - want).abs() > tolerance * want.abs() {
                    failures.push(format!("{spec}: {p} fitted {got}, true {want}"));
                }
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn null_data_selects_nothing() {
    for seed in [1, 2] {
        let d = run(None, seed);
        assert!(d.selected.is_empty() && d.tentative.is_empty(), "seed {seed}: selected {:?}", d.selected);
        assert!(!d.unexplained_structure, "seed {seed}: χ² {}", d.chi2_after);
        assert!((d.noise_floor_mm2 - 0.09).abs() < 0.015, "noise floor {}", d.noise_floor_mm2);
    }
}

#[test]
fn forced_effects_are_refit_and_lower_the_error() {
    let robot = Robot::default_robot();
    let effects = EffectStack::new(vec![AppliedEffect::parse("precurvature:kappa0_per_m=0.3").unwrap()]);
    let (train, test) = synthesize(&robot, &effects, &SynthOptions::default()).unwrap();
    let forced = vec![AppliedEffect::parse("precurvature").unwrap()];
    let options = DiagnoseOptions { forced, library: Some(vec![]), ..DiagnoseOptions::default() };
    let d = diagnose(&robot, &train, Some(&test), &options, |_| {}).unwrap();
    assert_eq!(d.forced, vec!["precurvature".to_string()]);
    assert!(d.after.train_mse_mm2 < 1.2 * d.noise_floor_mm2, "{:?}", d.after);
    assert!(d.base.train_mse_mm2 > 10.0 * d.after.train_mse_mm2);
    // Reported like a selected effect, marked forced: its fitted value with an uncertainty,
    // the ΔBIC and errors of its refit over the base model.
    assert!(d.selected.is_empty(), "{:?}", d.selected);
    let [f] = d.fitted.as_slice() else { panic!("fitted {:?}", d.fitted) };
    assert!(f.forced && f.effect == "precurvature");
    let (k, se) = (f.params["kappa0_per_m"], f.std_errors["kappa0_per_m"]);
    assert!((k - 0.3).abs() < 0.01 && se > 0.0 && se < 0.005, "{k} ± {se}");
    assert!(f.delta_bic < -1000.0 && f.explained_fraction > 0.95, "{f:?}");
    assert!((f.after.train_mse_mm2 - d.after.train_mse_mm2).abs() < 1e-3 * d.after.train_mse_mm2, "{:?}", f.after);
}
