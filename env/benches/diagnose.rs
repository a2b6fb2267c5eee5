//! Diagnosis benchmark, one core: a whole-library diagnosis of 60 + 60 shots × 100 points
//! (`cargo bench -p inchworm --no-default-features --bench diagnose`). Target: ≤ 10 s.
//!
//! Three data sets: null data (nothing to find), one hidden effect (precurvature) and the
//! geometrically exact shape (`large_deflection`, whose refit runs the elastica solver).

use criterion::{criterion_group, criterion_main, Criterion};
use inchworm::diagnose::synth::{synthesize, SynthOptions};
use inchworm::diagnose::{diagnose, DiagnoseOptions};
use inchworm::effects::{AppliedEffect, EffectStack};
use inchworm::robot::Robot;
use std::hint::black_box;
use std::time::Duration;

fn diagnose_benches(c: &mut Criterion) {
    // The diagnosis is serial: it runs on one core.
    let robot = Robot::default_robot();
    let mut group = c.benchmark_group("diagnosis, 60+60 shots x 100 points, whole library");
    group.sample_size(10).measurement_time(Duration::from_secs(20)).warm_up_time(Duration::from_secs(1));
    for (name, spec) in [
        ("null data", None),
        ("precurvature", Some("precurvature:kappa0_per_m=0.3")),
        ("large_deflection", Some("large_deflection:blend=1")),
    ] {
        let effects = EffectStack::new(spec.map(|s| AppliedEffect::parse(s).unwrap()).into_iter().collect());
        let (train, test) = synthesize(&robot, &effects, &SynthOptions::default()).unwrap();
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
