//! Synthesises measurements with hidden effects and diagnoses them, printing the ranking.
//!
//! `cargo run --release -p inchworm --example diagnose_synthetic -- "precurvature:kappa0_per_m=0.3;end_load:force_n=0.005"`
//! (effects separated by `;`; none: null data).

use inchworm::diagnose::{diagnose, DiagnoseOptions};
use inchworm::diagnose::{synthesize, SynthOptions};
use inchworm::effects::{AppliedEffect, EffectStack};
use inchworm::robot::Robot;
/// Runs one synthetic diagnosis.
fn main() {
    let spec = std::env::args().nth(1).unwrap_or_default();
    let robot = Robot::default_robot();
    let effects = if spec.is_empty() {
        EffectStack::default()
    } else {
        EffectStack::new(spec.split(';').map(|s| AppliedEffect::parse(s).unwrap()).collect())
    };
    let t = std::time::Instant::now();
    let (train, test) = synthesize(&robot, &effects, &SynthOptions::default()).unwrap();
    println!("synth {:.2} s, {} + {} shots", t.elapsed().as_secs_f64(), train.shot_count(), test.shot_count());
    let d = diagnose(&robot, &train, Some(&test), &DiagnoseOptions::default(), |m| eprintln!("  {m}")).unwrap();
    println!("noise {:.4} mm2 ({:?}), base {:?}, after {:?}", d.noise_floor_mm2, d.noise_source, d.base, d.after);
    for r in &d.ranking {
        println!(
            "  {:22} dBIC {:10.1} lin {:10.1} expl {:.3} {:?}",
            r.effect, r.delta_bic, r.delta_bic_linear, r.explained_fraction, r.params
        );
    }
    for (k, round) in d.later_rounds.iter().enumerate() {
        for r in round.iter().take(3) {
            println!("  round {} {:22} dBIC {:10.1} expl {:.3}", k + 2, r.effect, r.delta_bic, r.explained_fraction);
        }
    }
    println!(
        "selected {:?} tentative {:?} unexplained {} chi2 {:.2}; {} evaluations, {:.1} s",
        d.selected, d.tentative, d.unexplained_structure, d.chi2_after, d.evaluations, d.seconds
    );
}
