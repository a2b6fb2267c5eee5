//! Measurements flattened for fitting: one entry per measured point, with the shot it belongs
//! to, and per shot its session, time and commanded voltages.

use crate::error::{Error, Result};
use crate::measure::Measurements;

/// A measurement file prepared for fitting.
#[derive(Clone, Debug, Default)]
pub struct Dataset {
    /// Point x (m from the back end).
    pub x: Vec<f64>,
    /// Point y (m).
    pub y: Vec<f64>,
    /// Point σ (m) where the file gives one.
    pub sigma: Vec<Option<f64>>,
    /// Shot of each point (index into the shot arrays).
    pub shot_of: Vec<usize>,
    /// Per shot: its session index.
    pub session: Vec<usize>,
    /// Per shot: time since the session started (s).
    pub time_s: Vec<f64>,
    /// Per shot: commanded voltages (V).
    pub volts: Vec<Vec<f64>>,
    /// Per shot: temperature (°C), if measured.
    pub temperature_c: Vec<Option<f64>>,
    /// Per shot: the range of its points in the point arrays.
    pub points: Vec<std::ops::Range<usize>>,
    /// Per session: the range of its shots.
    pub sessions: Vec<std::ops::Range<usize>>,
    /// Session names.
    pub session_names: Vec<String>,
}

impl Dataset {
    /// Flattens `m`, checking that every shot addresses `actuators` actuators.
    pub fn new(m: &Measurements, actuators: usize) -> Result<Dataset> {
        let mut d = Dataset::default();
        for (si, session) in m.sessions.iter().enumerate() {
            let first = d.volts.len();
            for shot in &session.shots {
                if shot.volts.len() != actuators {
                    return Err(Error::invalid(
                        format!("session '{}' shot {}", session.name, shot.shot),
                        format!("has {} voltages, the robot has {actuators} actuators", shot.volts.len()),
                    ));
                }
                let i = d.volts.len();
                let start = d.x.len();
                for p in &shot.points {
                    d.x.push(p.x);
                    d.y.push(p.y);
                    d.sigma.push(p.sigma);
                    d.shot_of.push(i);
                }
                d.points.push(start..d.x.len());
                d.session.push(si);
                d.time_s.push(shot.time_s);
                d.volts.push(shot.volts.clone());
                d.temperature_c.push(shot.temperature_c);
            }
            d.sessions.push(first..d.volts.len());
            d.session_names.push(session.name.clone());
        }
        if d.x.is_empty() {
            return Err(Error::invalid("measurements", "hold no points"));
        }
        Ok(d)
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.x.len()
    }

    /// True without points.
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    /// Number of shots.
    pub fn shots(&self) -> usize {
        self.volts.len()
    }
}
