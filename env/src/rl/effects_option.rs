//! The `effects` option: physical effects of the library acting in the simulator, fixed or
//! drawn at every reset (domain randomisation).
//!
//! Each entry is an effect spec (`name:param=value,…`, [`crate::effects::spec`]) as
//! `inchworm synth` and `inchworm diagnose --add` take; a value written `lo..hi` is drawn
//! uniformly from that range at every reset, from the environment's seeded RNG (so the draws
//! follow the reset seeds and are restored by snapshots). Omitted parameters take their
//! defaults (a magnitude 0: absent; a location its plausible value). Examples:
//! `["precurvature:kappa0_per_m=0.3"]`, `["actuator_gain:gain_3=-0.2..0.2",
//! "point_mass:mass_kg=0..0.002,s_m=0.1..0.4"]`.
//!
//! The simulator keeps no voltage history, clock or camera, and crawls over a floor in world
//! coordinates, so effects that need those — `hysteresis`, `creep`, `drift` (history, time),
//! `camera` (a measurement map), `ground_shape` (a floor attached to the body), and
//! `large_deflection` / `adhesion` (other solvers) — are refused with an error that says so.

use crate::effects::{AppliedEffect, Channel, EffectSpec, EffectStack};
use crate::error::{Error, Result};
use crate::math::rng::Rng;

/// The channels an effect may act through in the simulator.
const SIMULATED: [Channel; 4] = [Channel::Voltage, Channel::Curvature, Channel::Stiffness, Channel::Load];

/// One configured effect: per parameter the range it is drawn from (`lo == hi`: fixed).
#[derive(Clone, Debug)]
struct Entry {
    applied: AppliedEffect,
    ranges: Vec<(f64, f64)>,
}

/// The parsed `effects` option.
#[derive(Clone, Debug, Default)]
pub struct EffectsOption {
    entries: Vec<Entry>,
}

impl EffectsOption {
    /// Parses the option's entries; errors name the entry and what is wrong with it.
    pub fn parse(specs: &[String]) -> Result<EffectsOption> {
        let library = crate::effects::library();
        let mut entries = Vec::with_capacity(specs.len());
        for (k, spec) in specs.iter().enumerate() {
            let place = format!("option 'effects' entry {k} ('{spec}')");
            let resolved =
                spec.parse::<EffectSpec>().and_then(|s| s.resolve(&library)).map_err(|e| Error::invalid(&place, e))?;
            let info = resolved.effect.info();
            if !info.needs.is_empty() || info.changes.iter().any(|c| !SIMULATED.contains(c)) {
                return Err(Error::invalid(
                    &place,
                    format!(
                        "'{}' changes {:?} and needs {:?}; the simulator supports effects on voltages, curvature, \
                         stiffness and loads without history (it keeps no voltage history, clock or camera)",
                        info.name, info.changes, info.needs
                    ),
                ));
            }
            let applied = resolved.low().map_err(|e| Error::invalid(&place, e))?;
            entries.push(Entry { applied, ranges: resolved.ranges() });
        }
        Ok(EffectsOption { entries })
    }

    /// True without effects.
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    /// True if some parameter is drawn at every reset.
    pub fn is_random(&self) -> bool {
        self.entries.iter().any(|e| e.ranges.iter().any(|(lo, hi)| lo < hi))
    }

    /// The effects with every parameter at the low end of its range (the fixed values).
    pub fn fixed(&self) -> EffectStack {
        EffectStack::new(self.entries.iter().map(|e| e.applied.clone()).collect())
    }

    /// The effects of a new episode: ranged parameters drawn from `rng` (nothing is drawn,
    /// and `rng` is untouched, when nothing is ranged).
    pub fn draw(&self, rng: &mut Rng) -> EffectStack {
        let mut stack = self.fixed();
        for (applied, entry) in stack.effects.iter_mut().zip(&self.entries) {
            for (p, &(lo, hi)) in applied.params.iter_mut().zip(&entry.ranges) {
                if lo < hi {
                    *p = rng.range(lo, hi);
                }
            }
        }
        stack
    }

    /// Puts stored parameter values (see [`EffectsOption::params_of`]) back into a stack of
    /// these effects; errors if they do not fit.
    pub fn with_params(&self, params: &[Vec<f64>]) -> Result<EffectStack> {
        let mut stack = self.fixed();
        if params.len() != stack.effects.len() {
            return Err(Error::invalid(
                "snapshot effects",
                format!("hold {} effects, the environment has {}", params.len(), stack.effects.len()),
            ));
        }
        for (applied, p) in stack.effects.iter_mut().zip(params) {
            *applied = AppliedEffect::new(applied.effect.clone(), p.clone())
                .map_err(|e| Error::invalid("snapshot effects", e))?;
        }
        Ok(stack)
    }

    /// The parameter values of `stack`, for a snapshot.
    pub fn params_of(stack: &EffectStack) -> Vec<Vec<f64>> {
        stack.effects.iter().map(|e| e.params.clone()).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fixed_and_ranged_values() {
        let o =
            EffectsOption::parse(&["precurvature:kappa0_per_m=0.3".into(), "actuator_gain:gain_3=-0.2..0.2".into()])
                .unwrap();
        assert!(o.is_random());
        let mut rng = Rng::seed_from_u64(1);
        let a = o.draw(&mut rng);
        assert_eq!(a.effects[0].params, vec![0.3]);
        let g = a.effects[1].params[2];
        assert!((-0.2..0.2).contains(&g) && g != -0.2, "{g}");
        let b = o.draw(&mut rng);
        assert_ne!(b.effects[1].params[2], g);
        let back = o.with_params(&EffectsOption::params_of(&a)).unwrap();
        assert_eq!(back.effects[1].params, a.effects[1].params);
    }

    #[test]
    fn bad_entries_are_named() {
        for (spec, want) in [
            ("creep:per_decade=0.02", "history"),
            ("camera:tilt_rad=0.01", "camera"),
            ("nonsense", "nonsense"),
            ("precurvature:kappa0_per_m=0.3..0.1", "reversed"),
            ("precurvature:kappa0_per_m=x..1", "'x' is not a number"),
            ("precurvature:kappa0_per_m", "param=value"),
            ("precurvature:kappa0_per_m=inf", "not a finite number"),
            ("precurvature:wrong=1", "wrong"),
        ] {
            let e = EffectsOption::parse(&[spec.to_string()]).unwrap_err().to_string();
            assert!(e.contains("effects") && e.contains(want), "{spec}: {e}");
        }
    }
}
