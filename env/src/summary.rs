//! Plain, serialisable summaries of shapes and crawls in the paper's units (cm), for the
//! command-line tool, JSON outputs and the Python bindings.

use crate::beam::{ContactKind, Shape, Side};
use crate::robot::Robot;
use crate::sim::crawl::CycleReport;
use serde::Serialize;

/// One contact, in cm.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct ContactSummary {
    /// `"point"` or `"zone"`.
    pub kind: &'static str,
    /// `"ground"` or `"roof"`.
    pub side: &'static str,
    /// Arc length where it starts (cm).
    pub start_cm: f64,
    /// Arc length where it ends (cm).
    pub end_cm: f64,
    /// Total normal force (N).
    #[serde(rename = "force_N")]
    pub force_n: f64,
}

/// A solved shape, summarised.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct ShapeSummary {
    /// Robot name.
    pub robot: String,
    /// The voltages (V).
    pub voltages_v: Vec<f64>,
    /// Actuators (1-based) whose voltage is outside the robot's command limits.
    pub outside_limits: Vec<usize>,
    /// Highest point of the underside (cm).
    pub peak_height_cm: f64,
    /// Its arc length (cm).
    pub peak_s_cm: f64,
    /// Contraction `L − X(L)` (cm).
    pub contraction_cm: f64,
    /// Horizontal span `X(L)` (cm).
    pub span_cm: f64,
    /// Heights of the back and front tips (cm).
    pub tip_heights_cm: [f64; 2],
    /// Steepest slope (rad).
    pub max_slope_rad: f64,
    /// Contact intervals `[s_start_cm, s_end_cm]`.
    pub contacts: Vec<[f64; 2]>,
    /// The contacts in detail.
    pub contact_details: Vec<ContactSummary>,
    /// Sum of the obstacle reactions (N).
    #[serde(rename = "total_reaction_N")]
    pub total_reaction_n: f64,
    /// Robot weight (N).
    #[serde(rename = "weight_N")]
    pub weight_n: f64,
    /// Factorisations the solve took.
    pub factorizations: u32,
    /// True if the shape comes from the solver's last-resort nodal solve.
    pub approximate: bool,
    /// How far a contact may still be from its exact place (m).
    pub residual_shift_m: f64,
}

impl ShapeSummary {
    /// Summarises `shape`, solved for `robot` at `voltages`.
    pub fn of(shape: &Shape, robot: &Robot, voltages: &[f64]) -> Self {
        let (peak, peak_s) = shape.peak();
        let contacts = shape.contacts();
        let details: Vec<ContactSummary> = contacts
            .iter()
            .map(|c| ContactSummary {
                kind: match c.kind {
                    ContactKind::Point => "point",
                    ContactKind::Zone => "zone",
                },
                side: match c.side {
                    Side::Ground => "ground",
                    Side::Roof => "roof",
                },
                start_cm: c.start * 100.0,
                end_cm: c.end * 100.0,
                force_n: c.force,
            })
            .collect();
        let stats = shape.stats();
        Self {
            robot: robot.name.clone(),
            voltages_v: voltages.to_vec(),
            outside_limits: robot.outside_limits(voltages).into_iter().map(|i| i + 1).collect(),
            peak_height_cm: peak * 100.0,
            peak_s_cm: peak_s * 100.0,
            contraction_cm: shape.contraction() * 100.0,
            span_cm: shape.span() * 100.0,
            tip_heights_cm: [shape.height(0.0) * 100.0, shape.height(shape.length()) * 100.0],
            max_slope_rad: shape.max_slope(),
            contacts: contacts.iter().map(|c| [c.start * 100.0, c.end * 100.0]).collect(),
            contact_details: details,
            total_reaction_n: contacts.iter().map(|c| c.force * c.side.sign()).sum(),
            weight_n: robot.weight(),
            factorizations: stats.factorizations,
            approximate: stats.approximate,
            residual_shift_m: stats.residual_shift,
        }
    }
}

/// One crawl cycle, summarised.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct CycleSummary {
    /// Cycle number (1-based).
    pub cycle: usize,
    /// Back-end displacement (cm).
    pub displacement_cm: f64,
    /// Front-end displacement (cm).
    pub front_displacement_cm: f64,
    /// Which friction zones anchored in each phase.
    pub anchors: Vec<Vec<String>>,
    /// True if an anchor was a near-tie.
    pub ambiguous: bool,
    /// How much the displacement would change if the near-ties went the other way (cm).
    pub ambiguity_cm: f64,
    /// Smallest clearance to the safety line (cm), if under a roof; negative on a collision.
    pub min_clearance_cm: Option<f64>,
    /// True if the robot crossed the safety line.
    pub collided: bool,
    /// Largest roof loss of the cycle (cm), if under a roof.
    pub worst_loss_cm: Option<f64>,
}

impl CycleSummary {
    /// Summarises cycle number `cycle` (1-based).
    pub fn of(cycle: usize, r: &CycleReport) -> Self {
        Self {
            cycle,
            displacement_cm: r.displacement * 100.0,
            front_displacement_cm: r.front_displacement * 100.0,
            anchors: r.phases.iter().map(|p| p.anchors.iter().map(|z| z.name().to_string()).collect()).collect(),
            ambiguous: r.ambiguous,
            ambiguity_cm: r.ambiguity * 100.0,
            min_clearance_cm: r.worst_delta.map(|d| -d * 100.0),
            collided: r.collided,
            worst_loss_cm: r.worst_loss.map(|l| l * 100.0),
        }
    }
}
