//! The renderers' demonstration pictures, to look at: the paper's second arch and a lower
//! arch of the model under a step roof, as an SVG (`render_demo.svg`) and as RGB frames of
//! four sizes (`render_demo_*.png`), written into the directory given (default: the temp
//! directory):
//!
//! `cargo run --release -p inchworm --example render_demo -- out/`

use inchworm::beam::{ShapeSolver, SolverOptions};
use inchworm::render::raster::{render_rgb, RasterOptions};
use inchworm::render::robot_scene::{profile, with_contacts, with_roof};
use inchworm::render::scene::{Curve, Scene};
use inchworm::render::svg::{render_svg, SvgOptions};
use inchworm::robot::Robot;
use inchworm::sim::Roof;
use std::path::{Path, PathBuf};

/// The paper's second arch, and the same gait at 60 % of its voltages.
const ARCH: [f64; 5] = [300.0, 232.0, -1160.0, 232.0, 300.0];

fn scene() -> Result<Scene, Box<dyn std::error::Error>> {
    let robot = Robot::default_robot();
    let mut solver = ShapeSolver::new(SolverOptions::default())?;
    let high = solver.solve(&robot.problem(&ARCH)?)?;
    let low = solver.solve(&robot.problem(&ARCH.map(|v| 0.6 * v))?)?;
    let roof = Roof::step(-0.05, 0.3, 0.9, 0.016, 0.011)?;
    let scene = Scene::new("The model under a step roof (demonstration)")
        .with_styled_curve(Curve::new("the paper's second arch", profile(&high, 0.0)).filled())
        .with_styled_curve(Curve::new("60 % of its voltages, 25 cm ahead", profile(&low, 0.25)).dashed())
        .with_note("Roof 16 mm, stepping down to 11 mm at x = 30 cm; safety line 1 mm below it.");
    Ok(with_roof(with_contacts(with_contacts(scene, &high, 0.0), &low, 0.25), &roof, 0.001))
}

fn write_png(path: &Path, width: u32, height: u32, rgb: &[u8]) -> Result<(), Box<dyn std::error::Error>> {
    let mut encoder = png::Encoder::new(std::io::BufWriter::new(std::fs::File::create(path)?), width, height);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    encoder.write_header()?.write_image_data(rgb)?;
    Ok(())
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dir = std::env::args_os().nth(1).map(PathBuf::from).unwrap_or_else(std::env::temp_dir);
    std::fs::create_dir_all(&dir)?;
    let scene = scene()?;
    let svg = dir.join("render_demo.svg");
    std::fs::write(&svg, render_svg(&scene, &SvgOptions::default()))?;
    println!("{}", svg.display());
    for (name, width, height) in [("default", 400, 240), ("big", 1200, 720), ("small", 84, 84), ("wide", 800, 160)] {
        let mut frame = Vec::new();
        let options = RasterOptions { width, height, ..RasterOptions::default() };
        let view = render_rgb(&scene, &options, &mut frame);
        let path = dir.join(format!("render_demo_{name}.png"));
        write_png(&path, view.width, view.height, &frame)?;
        println!("{} ({view:?})", path.display());
    }
    Ok(())
}
