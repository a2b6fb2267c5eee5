//! Frame and picture cost (`cargo bench -p inchworm --no-default-features --bench render`):
//! the environments' `rgb_array` frame (400 × 240, scene built from the current state and
//! rasterised), the rasterisation alone, and the CLI's SVG picture.
//!
//! Wall times vary by ±20 % on a shared machine; for a stable number count instructions:
//! `valgrind --tool=callgrind --toggle-collect='*one_frame*' target/release/examples/render_frames`.

use criterion::{criterion_group, criterion_main, Criterion};
use inchworm::render::raster::{render_rgb, RasterOptions};
use inchworm::render::svg::{render_svg, SvgOptions};
use inchworm::rl::{Env, EnvConfig, TaskKind};
use std::hint::black_box;

/// Each task's environment after a reset and one step of a fixed action.
fn stepped_envs() -> Vec<(&'static str, Env)> {
    let tasks = [("RoofCrawl", TaskKind::RoofCrawl), ("Gait", TaskKind::Gait), ("TargetShape", TaskKind::TargetShape)];
    tasks
        .into_iter()
        .map(|(name, kind)| {
            let mut env = Env::new(kind, &EnvConfig::from_json("{}").expect("default config")).expect("env");
            let mut obs = vec![0.0; env.observation_space().len()];
            env.reset(Some(1), &mut obs).expect("reset");
            let action = vec![0.5; env.action_len()];
            env.step(&action, &mut obs).expect("step");
            (name, env)
        })
        .collect()
}

fn render_benches(c: &mut Criterion) {
    let envs = stepped_envs();
    let mut group = c.benchmark_group("render");
    let mut frame = Vec::new();
    for (name, env) in &envs {
        group.bench_function(format!("{name} frame 400x240 (scene + raster)"), |b| {
            b.iter(|| black_box(env.render_rgb(400, 240, &mut frame)))
        });
    }
    let (_, roof) = &envs[0];
    let scene = roof.scene();
    group.bench_function("RoofCrawl raster only 400x240", |b| {
        b.iter(|| black_box(render_rgb(&scene, &RasterOptions::default(), &mut frame).width))
    });
    group.bench_function("RoofCrawl SVG 1000x360", |b| {
        b.iter(|| black_box(render_svg(&scene, &SvgOptions::default()).len()))
    });
    group.finish();
}

criterion_group!(benches, render_benches);
criterion_main!(benches);
