//! Actions: `Box(−1, 1, (5,), float32)`, one entry per actuator, mapped onto the robot's
//! command limits so that 0 is 0 V: `a ∈ [0, 1]` scales up to the highest voltage, `a ∈ [−1, 0]`
//! down to the lowest (with the default limits, +1 → +500 V, −1 → −1500 V). A policy that
//! starts at zero mean starts with the robot flat.

use crate::error::{Error, Result};
use crate::robot::VoltageLimits;

/// The voltage (V) of action entry `a` (already checked to lie in [−1, 1]).
pub fn voltage_of(limits: &VoltageLimits, a: f64) -> f64 {
    if limits.min < 0.0 && limits.max > 0.0 {
        if a >= 0.0 {
            a * limits.max
        } else {
            -a * limits.min
        }
    } else {
        limits.from_unit(a)
    }
}

/// The action entry of voltage `v` (the inverse of [`voltage_of`], clamped to [−1, 1]).
pub fn action_of(limits: &VoltageLimits, v: f64) -> f64 {
    let a = if limits.min < 0.0 && limits.max > 0.0 {
        if v >= 0.0 {
            v / limits.max
        } else {
            -v / limits.min
        }
    } else {
        limits.to_unit(v)
    };
    a.clamp(-1.0, 1.0)
}

/// Checks an action (length, finiteness) and writes its voltages into `out`; entries outside
/// [−1, 1] are clipped to it, as the actuators' drivers saturate (and as MuJoCo clamps its
/// controls). Errors name the entry.
pub fn voltages_of(limits: &VoltageLimits, action: &[f32], expected: usize, out: &mut Vec<f64>) -> Result<()> {
    if action.len() != expected {
        return Err(Error::invalid("action", format!("has {} entries, the action space has {expected}", action.len())));
    }
    out.clear();
    for (i, &a) in action.iter().enumerate() {
        if !a.is_finite() {
            return Err(Error::invalid(format!("action[{i}]"), format!("{a} is not a finite number")));
        }
        out.push(voltage_of(limits, (a as f64).clamp(-1.0, 1.0)));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zero_is_zero_volts_and_the_ends_are_the_limits() {
        let l = VoltageLimits { min: -1500.0, max: 500.0 };
        assert_eq!(voltage_of(&l, 0.0), 0.0);
        assert_eq!(voltage_of(&l, 1.0), 500.0);
        assert_eq!(voltage_of(&l, -1.0), -1500.0);
        for v in [-1500.0, -700.0, 0.0, 250.0, 500.0] {
            assert!((voltage_of(&l, action_of(&l, v)) - v).abs() < 1e-9);
        }
    }

    #[test]
    fn bad_actions_are_named() {
        let l = VoltageLimits { min: -1500.0, max: 500.0 };
        let mut out = Vec::new();
        let e = voltages_of(&l, &[0.0, f32::NAN, 0.0, 0.0, 0.0], 5, &mut out).unwrap_err().to_string();
        assert!(e.contains("action[1]"), "{e}");
        voltages_of(&l, &[0.0, 0.0, 2.0, -3.0, 0.0], 5, &mut out).unwrap();
        assert_eq!((out[2], out[3]), (500.0, -1500.0));
        assert!(voltages_of(&l, &[0.0; 4], 5, &mut out).unwrap_err().to_string().contains("4 entries"));
        voltages_of(&l, &[1.0, -1.0, 0.5, 0.0, -0.5], 5, &mut out).unwrap();
        assert_eq!(out, vec![500.0, -1500.0, 250.0, 0.0, -750.0]);
    }
}
