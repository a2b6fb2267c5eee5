//! Measurements of the robot's profile: the data model and the CSV format of
//! `../shared/data/FORMAT.md`.
//!
//! A measurement file holds *sessions* (continuous runs whose voltage history starts at 0 V),
//! each a time-ordered list of *shots* (camera frames at held voltages) with the measured
//! points of the underside profile.

pub(crate) mod csv;

pub use csv::{parse as parse_csv, read_file, write as write_csv};

use serde::{Deserialize, Serialize};

/// One measured point of a profile.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Point {
    /// Horizontal distance from the robot's back end (m).
    pub x: f64,
    /// Height of the underside above the nominal flat ground (m).
    pub y: f64,
    /// Measurement standard deviation (m), if given.
    pub sigma: Option<f64>,
}

/// One camera frame at held voltages.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Shot {
    /// Frame number (increasing with time in its session).
    pub shot: i64,
    /// Seconds since the session started.
    pub time_s: f64,
    /// The actuator voltages held (V).
    pub volts: Vec<f64>,
    /// Ambient temperature (°C), if given.
    pub temperature_c: Option<f64>,
    /// The measured points.
    pub points: Vec<Point>,
}

/// A continuous run of the robot.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Session {
    /// Its name in the file.
    pub name: String,
    /// Shots in time order.
    pub shots: Vec<Shot>,
}

/// A measurement file's content.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Measurements {
    /// Sessions in order of first appearance.
    pub sessions: Vec<Session>,
    /// Non-fatal remarks (e.g. ignored extra columns).
    pub warnings: Vec<String>,
}

impl Measurements {
    /// Number of shots over all sessions.
    pub fn shot_count(&self) -> usize {
        self.sessions.iter().map(|s| s.shots.len()).sum()
    }

    /// Number of points over all shots.
    pub fn point_count(&self) -> usize {
        self.shots().map(|(_, s)| s.points.len()).sum()
    }

    /// Every shot with its session index, in file order.
    pub fn shots(&self) -> impl Iterator<Item = (usize, &Shot)> {
        self.sessions.iter().enumerate().flat_map(|(i, s)| s.shots.iter().map(move |shot| (i, shot)))
    }

    /// Number of actuators the voltages address (0 for an empty file).
    pub fn actuator_count(&self) -> usize {
        self.shots().next().map_or(0, |(_, s)| s.volts.len())
    }
}
