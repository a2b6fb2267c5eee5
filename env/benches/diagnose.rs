//! Diagnosis benchmark, one core: a whole-library diagnosis of 60 + 60 shots × 100 points
//! (`cargo bench -p inchworm --no-default-features --bench diagnose`). Target: ≤ 10 s.
//!
//! Three data sets under the clean laboratory conditions: null data (nothing to find), one
//! hidden effect (precurvature) and the geometrically exact shape (`large_deflection`, whose
//! refit runs the elastica solver); and three under real-camera conditions
//! (`SynthOptions::realistic`: correlated noise, outlier shots, sparse repeats, a new session
//! held out): null data, precurvature and a pair (precurvature + actuator gain).

use criterion::{criterion_group, criterion_main, Criterion};
use inchworm::diagnose::{diagnose, DiagnoseOptions};
use inchworm::diagnose::{synthesize, SynthOptions};
use inchworm::effects::{AppliedEffect, EffectStack};
use inchworm::robot::Robot;
use std::hint::black_box;
use std::time::Duration;

fn diagnose_benches(c: &mut Criterion) {
    // The diagnosis is serial: it runs on one core.
    let robot = Robot::default_robot();
    let mut group = c.benchmark_group("diagnosis, 60+60 shots x 100 points, whole library");
    group.sample_size(10).measurement_time(Duration::from_secs(20)).warm_up_time(Duration::from_secs(1));
    let clean = SynthOptions::default();
    let real = SynthOptions::realistic(3e-4, 7);
    for (name, specs, options) in [
        ("null data", vec![], &clean),
        ("precurvature", vec!["precurvature:kappa0_per_m=0.3"], &clean),
        ("large_deflection", vec!["large_deflection:blend=1"], &clean),
        ("real camera, null data", vec![], &real),
        ("real camera, precurvature", vec!["precurvature:kappa0_per_m=0.3"], &real),
        (
            "real camera, precurvature + gain",
            vec!["precurvature:kappa0_per_m=0.3", "actuator_gain:gain_3=-0.15"],
            &real,
        ),
    ] {
        let effects = EffectStack::new(specs.iter().map(|s| AppliedEffect::parse(s).unwrap()).collect());
        let (train, test) = synthesize(&robot, &effects, options).unwrap();
        group.bench_function(name, |b| {
            b.iter(|| {
                let d = diagnose(&robot, &train, Some(&test), &DiagnoseOptions::default(), |_| {}).unwrap();
                black_box(d.selected.len())
            })
        });
    }
    group.finish();
}

criterion_group!(benches, diagnose_benches);
criterion_main!(benches);
