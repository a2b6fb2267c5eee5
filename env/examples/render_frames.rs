//! Renders `render_frames [frames] [task]` rgb_array frames (400 × 240) of each task (or of
//! the one named: RoofCrawl, Gait, TargetShape) and prints the wall time per frame. Under callgrind it gives a stable instruction count per frame:
//! `valgrind --tool=callgrind --toggle-collect='*one_frame*' target/release/examples/render_frames 100`
//! (the total `Ir` divided by the frames drawn).
use inchworm::rl::{Env, EnvConfig, TaskKind};
use std::time::Instant;

fn main() {
    let frames: usize = std::env::args().nth(1).and_then(|a| a.parse().ok()).unwrap_or(300);
    let mut frame = Vec::new();
    let only = std::env::args().nth(2);
    for kind in [TaskKind::RoofCrawl, TaskKind::Gait, TaskKind::TargetShape] {
        if only.as_ref().is_some_and(|name| *name != format!("{kind:?}")) {
            continue;
        }
        let mut env = Env::new(kind, &EnvConfig::from_json("{}").expect("default config")).expect("env");
        let mut obs = vec![0.0; env.observation_space().len()];
        env.reset(Some(1), &mut obs).expect("reset");
        env.step(&vec![0.5; env.action_len()], &mut obs).expect("step");
        let start = Instant::now();
        for _ in 0..frames {
            std::hint::black_box(one_frame(&env, &mut frame));
        }
        let us = start.elapsed().as_secs_f64() * 1e6 / frames as f64;
        println!("{kind:?}: {us:.1} us per frame ({:.0} frames/s)", 1e6 / us);
    }
}

/// One frame, kept out of line so callgrind can count it alone.
#[inline(never)]
fn one_frame(env: &Env, frame: &mut Vec<u8>) -> (u32, u32) {
    env.render_rgb(400, 240, frame)
}
