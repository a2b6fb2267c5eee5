//! Observation and action spaces: finite float32 boxes with a label per entry, so that the
//! Python side can build `gymnasium.spaces.Box` and users can read what each entry means.

/// A float32 box `[low, high]` with one label per entry.
#[derive(Clone, Debug, PartialEq)]
pub struct BoxSpace {
    /// Lower bounds.
    pub low: Vec<f32>,
    /// Upper bounds.
    pub high: Vec<f32>,
    /// What each entry is, e.g. `safety_line_cm[3]`.
    pub labels: Vec<String>,
}

impl BoxSpace {
    /// An empty box, to be filled with [`BoxSpace::push`] and [`BoxSpace::push_n`].
    pub fn new() -> BoxSpace {
        BoxSpace { low: Vec::new(), high: Vec::new(), labels: Vec::new() }
    }

    /// Number of entries.
    pub fn len(&self) -> usize {
        self.low.len()
    }

    /// True if the box has no entries.
    pub fn is_empty(&self) -> bool {
        self.low.is_empty()
    }

    /// Appends one entry.
    pub fn push(&mut self, label: &str, low: f32, high: f32) -> &mut Self {
        self.low.push(low);
        self.high.push(high);
        self.labels.push(label.to_string());
        self
    }

    /// Appends `n` entries labelled `label[0]`, …, `label[n−1]`.
    pub fn push_n(&mut self, label: &str, n: usize, low: f32, high: f32) -> &mut Self {
        for k in 0..n {
            self.push(&format!("{label}[{k}]"), low, high);
        }
        self
    }

    /// Clamps `values` into the box (observations are kept inside it whatever the physics
    /// does) and replaces NaN by the lower bound; returns true if any entry was not finite.
    pub fn clamp(&self, values: &mut [f32]) -> bool {
        let mut bad = false;
        for ((v, &lo), &hi) in values.iter_mut().zip(&self.low).zip(&self.high) {
            if v.is_nan() {
                bad = true;
                *v = lo;
            } else {
                *v = v.clamp(lo, hi);
            }
        }
        bad
    }
}

impl Default for BoxSpace {
    fn default() -> Self {
        BoxSpace::new()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clamping_keeps_values_inside_and_flags_nan() {
        let mut b = BoxSpace::new();
        b.push("a", -1.0, 1.0).push_n("b", 2, 0.0, 5.0);
        assert_eq!(b.len(), 3);
        assert_eq!(b.labels[2], "b[1]");
        let mut v = [2.0, f32::NAN, -1.0];
        assert!(b.clamp(&mut v));
        assert_eq!(v, [1.0, 0.0, 0.0]);
    }
}
