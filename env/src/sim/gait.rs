//! Gaits: cyclic sequences of voltage states. Each transition between consecutive states is a
//! quasi-static phase, ramped linearly in sub-steps by the simulator.

use crate::error::{Error, Result};
use serde::Deserialize;

/// A cyclic sequence of actuator voltage states (V, back actuator first). A cycle runs every
/// transition `states[k] → states[k+1]` and back from the last state to the first.
#[derive(Clone, Debug, PartialEq)]
pub struct Gait {
    /// Name for reports.
    pub name: String,
    /// The states, each one voltage per actuator.
    pub states: Vec<Vec<f64>>,
}

/// The five states of the forward gait of arch voltages `v` (see [`Gait::forward`]): the one
/// definition of that gait.
pub fn forward_states(v: [f64; 5]) -> [[f64; 5]; 5] {
    let [v1, v2, v3, v4, v5] = v;
    [[0.0; 5], [v1, 0.0, 0.0, 0.0, 0.0], [v1, v2, v3, v4, 0.0], [0.0, v2, v3, v4, v5], [0.0, 0.0, 0.0, 0.0, v5]]
}

/// `name = …`, `states_v = [[…], …]` — a custom gait file.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct GaitFile {
    name: String,
    #[serde(default)]
    description: String,
    states_v: Vec<Vec<f64>>,
}

impl Gait {
    /// A custom gait; states must share one length and be finite.
    pub fn custom(name: impl Into<String>, states: Vec<Vec<f64>>) -> Result<Self> {
        let name = name.into();
        if states.len() < 2 {
            return Err(Error::invalid(format!("gait '{name}'"), "needs at least two states"));
        }
        let n = states[0].len();
        for (k, s) in states.iter().enumerate() {
            if s.len() != n || n == 0 {
                return Err(Error::invalid(
                    format!("gait '{name}' state {k}"),
                    format!("has {} voltages, the first state has {n}", s.len()),
                ));
            }
            if let Some(i) = s.iter().position(|v| !v.is_finite()) {
                return Err(Error::invalid(format!("gait '{name}' state {k} V{}", i + 1), "is not a finite number"));
            }
        }
        Ok(Self { name, states })
    }

    /// The forward inchworm gait of MODEL.md for peak voltages `v` (five actuators):
    /// flat → (V1,0,0,0,0) → (V1,V2,V3,V4,0) → (0,V2,V3,V4,V5) → (0,0,0,0,V5) → flat.
    /// Curling actuator 1 lifts the back film so the front anchors; arching pulls the back
    /// forward; swapping the end curls anchors the back; relaxing pushes the front forward.
    pub fn forward(v: &[f64]) -> Result<Self> {
        let states = forward_states(five(v)?);
        Self::custom("forward", states.iter().map(|s| s.to_vec()).collect())
    }

    /// Makes this gait the forward gait of `v` in place (no allocation; the hot path of a
    /// task that sets a new arch every cycle). Errors, leaving the gait as it was, unless it
    /// is a five-state gait of five actuators and `v` five finite voltages.
    pub fn set_forward(&mut self, v: &[f64]) -> Result<()> {
        let v = five(v)?;
        if self.states.len() != 5 || self.actuators() != 5 {
            return Err(Error::invalid(format!("gait '{}'", self.name), "is not a five-state gait of 5 actuators"));
        }
        for (dst, src) in self.states.iter_mut().zip(forward_states(v)) {
            dst.copy_from_slice(&src);
        }
        if self.name != "forward" {
            self.name = "forward".into();
        }
        Ok(())
    }

    /// The backward gait: the forward gait mirrored along the robot (the front end curls
    /// first), which crawls towards the back.
    pub fn backward(v: &[f64]) -> Result<Self> {
        let [v1, v2, v3, v4, v5] = five(v)?;
        Self::custom(
            "backward",
            vec![
                vec![0.0; 5],
                vec![0.0, 0.0, 0.0, 0.0, v5],
                vec![0.0, v2, v3, v4, v5],
                vec![v1, v2, v3, v4, 0.0],
                vec![v1, 0.0, 0.0, 0.0, 0.0],
            ],
        )
    }

    /// Reads a gait file (`name`, optional `description`, `states_v`).
    pub fn from_file(path: &std::path::Path) -> Result<Self> {
        let text = crate::error::read_text(path)?;
        Self::from_toml(&text, &path.display().to_string())
    }

    /// Parses gait-file text; `path` names it in errors.
    pub fn from_toml(text: &str, path: &str) -> Result<Self> {
        let f: GaitFile = toml::from_str(text).map_err(|e| Error::file(path, format!("not a valid gait file: {e}")))?;
        let _ = f.description;
        Self::custom(f.name, f.states_v).map_err(|e| Error::file(path, e))
    }

    /// Number of phases per cycle (transitions, including the one back to the start).
    pub fn phases(&self) -> usize {
        self.states.len()
    }

    /// Number of actuators the states address.
    pub fn actuators(&self) -> usize {
        self.states[0].len()
    }

    /// Start and end state of phase `k`.
    pub fn phase(&self, k: usize) -> (&[f64], &[f64]) {
        let n = self.states.len();
        (&self.states[k % n], &self.states[(k + 1) % n])
    }
}

fn five(v: &[f64]) -> Result<[f64; 5]> {
    if v.len() != 5 {
        return Err(Error::invalid("gait voltages", format!("the built-in gaits need 5 voltages, got {}", v.len())));
    }
    if let Some(i) = v.iter().position(|x| !x.is_finite()) {
        return Err(Error::invalid(format!("gait voltage V{}", i + 1), "is not a finite number"));
    }
    Ok([v[0], v[1], v[2], v[3], v[4]])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn forward_and_backward_are_mirrors() {
        let v = [520.0, 510.0, -1500.0, 490.0, 480.0];
        let f = Gait::forward(&v).unwrap();
        let mirrored: Vec<f64> = v.iter().rev().copied().collect();
        let b = Gait::backward(&mirrored).unwrap();
        for k in 0..f.phases() {
            let mut fs = f.states[k].clone();
            fs.reverse();
            assert_eq!(fs, b.states[k]);
        }
        assert_eq!(f.phase(4), (&f.states[4][..], &f.states[0][..]));
    }

    #[test]
    fn gait_files_parse_and_errors_name_the_problem() {
        let g = Gait::from_toml("name = \"two\"\nstates_v = [[0,0,0,0,0],[0,0,-500,0,0]]\n", "g.toml").unwrap();
        assert_eq!(g.phases(), 2);
        let e = Gait::from_toml("name = \"x\"\nstates_v = [[0,0],[1]]\n", "g.toml").unwrap_err().to_string();
        assert!(e.contains("g.toml") && e.contains("state 1"), "{e}");
        let e = Gait::from_toml("name = \"x\"\nstates = [[0]]\n", "g.toml").unwrap_err().to_string();
        assert!(e.contains("g.toml") && e.contains("states"), "{e}");
        assert!(Gait::forward(&[1.0, 2.0]).is_err());
        assert!(Gait::forward(&[1.0, 2.0, f64::NAN, 0.0, 0.0]).unwrap_err().to_string().contains("V3"));
    }
}
