//! `inchworm shape`: solve one shape and report it.

use crate::{parse_voltages, warn_limits, write_file, Common};
use inchworm::beam::ShapeSolver;
use inchworm::render::robot_scene;
use inchworm::render::scene::Scene;
use inchworm::render::svg::{render_svg, SvgOptions};
use inchworm::summary::ShapeSummary;
use inchworm::Result;

/// Arguments of `inchworm shape`.
#[derive(clap::Args)]
pub struct ShapeArgs {
    /// The actuator voltages V1,…,V5 (volts; negative arches), e.g. 300,258,-1292,258,300.
    #[arg(long, value_name = "V1,..,V5", value_parser = parse_voltages, allow_hyphen_values = true)]
    voltages: crate::VoltageList,
    #[command(flatten)]
    common: Common,
}

/// Runs the subcommand.
pub fn run(a: ShapeArgs) -> Result<()> {
    let robot = a.common.robot()?;
    let v = a.voltages.0;
    robot.check_voltages(&v)?;
    warn_limits(&robot, &v);
    let mut solver = ShapeSolver::new(crate::solver_options())?;
    let shape = solver.solve(&robot.problem(&v)?)?;
    let summary = ShapeSummary::of(&shape, &robot, &v);
    if let Some(path) = &a.common.csv {
        let mut csv = String::from("s_cm,x_cm,height_cm,slope_rad,curvature_per_m,moment_nm\n");
        for [s, x, w] in shape.samples(201) {
            csv.push_str(&format!(
                "{:.4},{:.6},{:.6},{:.6e},{:.6e},{:.6e}\n",
                s * 100.0,
                x * 100.0,
                w * 100.0,
                shape.slope(s),
                shape.curvature(s),
                shape.moment(s)
            ));
        }
        write_file(path, &csv)?;
    }
    if let Some(path) = &a.common.svg {
        let title = format!("Shape at ({}) V", v.iter().map(|x| format!("{x}")).collect::<Vec<_>>().join(", "));
        let scene = Scene::new(title).with_curve("underside", robot_scene::profile(&shape, 0.0)).with_note(format!(
            "peak {:.3} cm at s = {:.2} cm, contraction {:.4} cm, {} contact(s); robot '{}'",
            summary.peak_height_cm,
            summary.peak_s_cm,
            summary.contraction_cm,
            summary.contacts.len(),
            robot.name
        ));
        let scene = robot_scene::with_contacts(scene, &shape, 0.0);
        write_file(path, &render_svg(&scene, &SvgOptions::default()))?;
    }
    if a.common.json {
        outln!("{}", serde_json::to_string_pretty(&summary).expect("summary serialises"));
        return Ok(());
    }
    outln!("robot         {}", summary.robot);
    outln!("voltages      {:?} V", summary.voltages_v);
    outln!("peak height   {:.4} cm at s = {:.2} cm", summary.peak_height_cm, summary.peak_s_cm);
    outln!("tips          back {:.4} cm, front {:.4} cm", summary.tip_heights_cm[0], summary.tip_heights_cm[1]);
    outln!("contraction   {:.4} cm (span {:.4} cm)", summary.contraction_cm, summary.span_cm);
    outln!("max slope     {:.3} rad", summary.max_slope_rad);
    outln!("contacts      {}", summary.contact_details.len());
    for c in &summary.contact_details {
        if c.kind == "zone" {
            outln!("  zone  s = {:6.2} … {:6.2} cm   {:.4} N", c.start_cm, c.end_cm, c.force_n);
        } else {
            outln!("  point s = {:6.2} cm            {:.4} N", c.start_cm, c.force_n);
        }
    }
    outln!("reactions     {:.6} N (weight {:.6} N)", summary.total_reaction_n, summary.weight_n);
    if summary.approximate {
        outln!("note          exact contact search did not settle; nodal solve on a 0.5 mm mesh");
    }
    Ok(())
}
