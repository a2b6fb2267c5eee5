//! What each observation entry is: one structured description per task, from which the
//! observation space is built, so the Python side, the baselines, the controllers and the
//! hardware replay read names, indices, units, bounds and sample positions from one place
//! instead of copying constants.

use super::spaces::BoxSpace;
use crate::plant::Profile;
use serde::Serialize;

/// Height (cm) at which observed roof samples are clipped; also what "no roof" reads as.
pub const ROOF_CLIP_CM: f32 = 3.0;

/// Height (cm) at which observed profile samples are clipped.
pub const PROFILE_CLIP_CM: f32 = 5.0;

/// Where the entries of a field sample the robot or its world.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Positions {
    /// Not a sampled quantity.
    None,
    /// Along the floor, x (m) from the robot's back end.
    FloorX(Vec<f64>),
    /// Along the strip, arc length s (m) from the back end.
    ArcLength(Vec<f64>),
}

/// One named group of observation entries.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ObsField {
    /// The field's name (`safety_line_cm`, `previous_action`, …).
    pub name: String,
    /// Index of its first entry.
    pub start: usize,
    /// Number of entries.
    pub len: usize,
    /// Unit of the entries (`cm`, `action`, `1`, `cm²`).
    pub unit: &'static str,
    /// Lower bound (entries are clipped to it).
    pub low: f32,
    /// Upper bound (entries are clipped to it).
    pub high: f32,
    /// What the entries are.
    pub description: String,
    /// Where the entries sample.
    pub positions: Positions,
}

/// The observation's layout: its fields in order, and the space they make.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ObservationLayout {
    fields: Vec<ObsField>,
    space: BoxSpace,
}

impl ObservationLayout {
    /// An empty layout.
    pub fn new() -> ObservationLayout {
        ObservationLayout::default()
    }

    /// Appends a field of `len` entries (labelled `name[k]`) in `[low, high]`.
    pub fn vector(
        &mut self,
        name: &str,
        len: usize,
        (low, high): (f32, f32),
        unit: &'static str,
        description: &str,
    ) -> &mut Self {
        self.space.push_n(name, len, low, high);
        self.add(name, len, (low, high), unit, description)
    }

    /// Appends a field of one entry (labelled `name`) in `[low, high]`.
    pub fn scalar(&mut self, name: &str, (low, high): (f32, f32), unit: &'static str, description: &str) -> &mut Self {
        self.space.push(name, low, high);
        self.add(name, 1, (low, high), unit, description)
    }

    fn add(
        &mut self,
        name: &str,
        len: usize,
        (low, high): (f32, f32),
        unit: &'static str,
        description: &str,
    ) -> &mut Self {
        let start = self.fields.last().map_or(0, |f| f.start + f.len);
        self.fields.push(ObsField {
            name: name.to_string(),
            start,
            len,
            unit,
            low,
            high,
            description: description.to_string(),
            positions: Positions::None,
        });
        self
    }

    /// Sets where the entries of the last field sample.
    pub fn at(&mut self, positions: Positions) -> &mut Self {
        if let Some(f) = self.fields.last_mut() {
            f.positions = positions;
        }
        self
    }

    /// The fields in order.
    pub fn fields(&self) -> &[ObsField] {
        &self.fields
    }

    /// The field called `name`.
    pub fn field(&self, name: &str) -> Option<&ObsField> {
        self.fields.iter().find(|f| f.name == name)
    }

    /// The index range of the field called `name` (panics if there is none: a task's own
    /// fields are fixed at construction).
    pub(crate) fn range(&self, name: &str) -> std::ops::Range<usize> {
        let f = self.field(name).unwrap_or_else(|| panic!("observation field {name} is defined"));
        f.start..f.start + f.len
    }

    /// The observation space.
    pub fn space(&self) -> &BoxSpace {
        &self.space
    }

    /// The layout as JSON: a list of fields (what the Python `observation_layout()` returns).
    pub fn to_json(&self) -> String {
        serde_json::to_string(&self.fields).unwrap_or_else(|_| "[]".into())
    }
}

/// `n ≥ 2` evenly spaced arc lengths along a strip of `length` (m).
pub fn profile_positions(length: f64, n: usize) -> Vec<f64> {
    (0..n).map(|k| length * k as f64 / (n - 1).max(1) as f64).collect()
}

/// Heights (cm) of `profile` at `n` evenly spaced arc lengths into `out`.
pub fn write_profile(profile: &dyn Profile, n: usize, out: &mut [f32]) {
    let l = profile.length();
    for (k, o) in out.iter_mut().take(n).enumerate() {
        *o = (100.0 * profile.height(l * k as f64 / (n - 1) as f64)) as f32;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fields_follow_each_other_and_make_the_space() {
        let mut l = ObservationLayout::new();
        l.vector("a", 3, (0.0, 1.0), "cm", "three").at(Positions::FloorX(vec![0.0, 0.1, 0.2])).scalar(
            "b",
            (-1.0, 1.0),
            "1",
            "one",
        );
        assert_eq!(l.space().len(), 4);
        assert_eq!(l.space().labels, vec!["a[0]", "a[1]", "a[2]", "b"]);
        assert_eq!(l.range("b"), 3..4);
        assert_eq!(l.field("a").unwrap().positions, Positions::FloorX(vec![0.0, 0.1, 0.2]));
        let json: serde_json::Value = serde_json::from_str(&l.to_json()).unwrap();
        assert_eq!(json[1]["start"], 3);
        assert_eq!(json[0]["positions"]["floor_x"][2], 0.2);
    }
}
