//! The effect-spec grammar, parsed in one place: `NAME` or `NAME:param=value,param=value`,
//! where a value may be a range `lo..hi` (drawn at every reset by the environments' `effects`
//! option; elsewhere a range is an error). Examples: `precurvature:kappa0_per_m=0.3`,
//! `point_mass:mass_kg=0..0.002,s_m=0.1..0.4`, `hysteresis`.
//!
//! Parsing ([`EffectSpec`]'s `FromStr`) checks the syntax only and names the spec and the
//! column of every mistake; [`EffectSpec::resolve`] then looks the effect and its parameters
//! up among the candidates (the library, plus user-defined effects) and fills what the spec
//! omits with one rule, [`ParamInfo::default_value`]: an omitted magnitude is 0 (absent), an
//! omitted location or shape parameter takes its plausible value; a value the spec writes,
//! 0 included, is kept. `Display` writes a spec that parses back to the same value.

use super::{AppliedEffect, Effect, ParamInfo};
use crate::error::{Error, Result};
use std::fmt;
use std::str::FromStr;
use std::sync::Arc;

/// The value a spec gives a parameter.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SpecValue {
    /// `param=value`.
    Fixed(f64),
    /// `param=lo..hi` (`lo ≤ hi`): drawn uniformly from the range at every reset.
    Range(f64, f64),
}

impl SpecValue {
    /// The fixed value, or the low end of the range.
    pub fn low(self) -> f64 {
        match self {
            SpecValue::Fixed(v) | SpecValue::Range(v, _) => v,
        }
    }

    /// The range it spans (`(v, v)` for a fixed value).
    pub fn range(self) -> (f64, f64) {
        match self {
            SpecValue::Fixed(v) => (v, v),
            SpecValue::Range(lo, hi) => (lo, hi),
        }
    }
}

impl fmt::Display for SpecValue {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SpecValue::Fixed(v) => write!(f, "{v}"),
            SpecValue::Range(lo, hi) => write!(f, "{lo}..{hi}"),
        }
    }
}

/// An effect spec as written: the effect's name and the parameters it sets, in the order
/// written (each at most once). Not yet checked against an effect: see [`EffectSpec::resolve`].
#[derive(Clone, Debug, PartialEq)]
pub struct EffectSpec {
    /// The effect's name.
    pub effect: String,
    /// `(parameter name, value)` in the order written.
    pub params: Vec<(String, SpecValue)>,
}

/// A spec resolved against its effect: one value per parameter of the effect, in the order
/// of [`super::EffectInfo::params`], the omitted ones at their [`ParamInfo::default_value`].
#[derive(Clone, Debug)]
pub struct ResolvedSpec {
    /// The effect.
    pub effect: Arc<dyn Effect>,
    /// Its parameters' values.
    pub values: Vec<SpecValue>,
}

impl ParamInfo {
    /// The value of this parameter when a spec omits it: 0 (absent) for a magnitude, the
    /// plausible value for a location or shape parameter (where 0 would be a place, not
    /// "absent").
    pub fn default_value(&self) -> f64 {
        if self.is_magnitude() {
            0.0
        } else {
            self.plausible
        }
    }
}

/// Characters that cannot be part of an effect or parameter name.
fn is_separator(c: char) -> bool {
    c.is_whitespace() || matches!(c, ':' | ',' | '=')
}

/// A parse of one spec's text, which every error names with the column (1-based, in
/// characters) where it is.
struct Parser<'t> {
    text: &'t str,
}

impl Parser<'_> {
    fn error(&self, byte: usize, detail: impl fmt::Display) -> Error {
        let column = self.text[..byte].chars().count() + 1;
        Error::invalid(format!("effect spec '{}'", self.text), format!("at column {column}: {detail}"))
    }

    /// The name in `text[start..start + len]`, surrounding spaces allowed; `what` says
    /// what it names.
    fn name(&self, start: usize, len: usize, what: &str) -> Result<String> {
        let raw = &self.text[start..start + len];
        let lead = raw.len() - raw.trim_start().len();
        let name = raw.trim();
        if name.is_empty() {
            return Err(self.error(start + lead, format!("expected {what}")));
        }
        if let Some((i, c)) = name.char_indices().find(|&(_, c)| is_separator(c)) {
            let hint = if c == '=' { " (write NAME:param=value)" } else { "" };
            return Err(self.error(start + lead + i, format!("'{c}' cannot be part of {what}{hint}")));
        }
        Ok(name.to_string())
    }

    /// The number in `text[start..start + len]`; `what` says which number it is.
    fn number(&self, start: usize, len: usize, what: &str) -> Result<f64> {
        let raw = &self.text[start..start + len];
        let lead = raw.len() - raw.trim_start().len();
        let t = raw.trim();
        if t.is_empty() {
            return Err(self.error(start + lead, format!("missing {what}")));
        }
        match t.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(v),
            Ok(_) => Err(self.error(start + lead, format!("'{t}' is not a finite number ({what})"))),
            Err(_) => Err(self.error(start + lead, format!("'{t}' is not a number ({what})"))),
        }
    }

    /// The value `text[start..start + len]` of a `param=value` item.
    fn value(&self, start: usize, len: usize) -> Result<SpecValue> {
        let raw = &self.text[start..start + len];
        let Some(dots) = raw.find("..") else {
            return Ok(SpecValue::Fixed(self.number(start, len, "the value")?));
        };
        let lo = self.number(start, dots, "the low end of the range")?;
        let hi = self.number(start + dots + 2, len - dots - 2, "the high end of the range")?;
        if lo > hi {
            let lead = raw.len() - raw.trim_start().len();
            return Err(self.error(start + lead, format!("the range {lo}..{hi} is reversed (write lo..hi, lo ≤ hi)")));
        }
        Ok(SpecValue::Range(lo, hi))
    }

    /// The `param=value` items from byte `start` to the end.
    fn params(&self, start: usize) -> Result<Vec<(String, SpecValue)>> {
        if self.text[start..].trim().is_empty() {
            return Err(self.error(start, "expected param=value after ':'"));
        }
        let mut params: Vec<(String, SpecValue)> = Vec::new();
        let mut at = start;
        for item in self.text[start..].split(',') {
            let lead = item.len() - item.trim_start().len();
            if item.trim().is_empty() {
                return Err(self.error(at + lead, "expected param=value (an empty item between commas)"));
            }
            let Some(eq) = item.find('=') else {
                return Err(self.error(at + lead, format!("'{}' is not param=value or param=lo..hi", item.trim())));
            };
            let key = self.name(at, eq, "a parameter name")?;
            if params.iter().any(|(k, _)| *k == key) {
                return Err(self.error(at + lead, format!("parameter '{key}' is given twice")));
            }
            let value = self.value(at + eq + 1, item.len() - eq - 1)?;
            params.push((key, value));
            at += item.len() + 1;
        }
        Ok(params)
    }

    fn spec(&self) -> Result<EffectSpec> {
        if self.text.trim().is_empty() {
            return Err(Error::invalid(
                format!("effect spec '{}'", self.text),
                "is empty: expected NAME or NAME:param=value,…",
            ));
        }
        match self.text.find(':') {
            None => Ok(EffectSpec { effect: self.name(0, self.text.len(), "an effect name")?, params: Vec::new() }),
            Some(colon) => {
                let effect = self.name(0, colon, "an effect name")?;
                Ok(EffectSpec { effect, params: self.params(colon + 1)? })
            }
        }
    }
}

impl FromStr for EffectSpec {
    type Err = Error;

    /// Parses `NAME` or `NAME:param=value[..hi],…` (spaces around names and numbers allowed).
    fn from_str(text: &str) -> Result<EffectSpec> {
        Parser { text }.spec()
    }
}

impl fmt::Display for EffectSpec {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.effect)?;
        for (k, (name, value)) in self.params.iter().enumerate() {
            write!(f, "{}{name}={value}", if k == 0 { ':' } else { ',' })?;
        }
        Ok(())
    }
}

impl EffectSpec {
    /// Parses a comma-separated list of specs as a command line writes them
    /// (`precurvature,end_load:force_n=0.001,couple_nm=0`): an item with `=` but no `:`
    /// continues the spec before it.
    pub fn parse_list(text: &str) -> Result<Vec<EffectSpec>> {
        let mut texts: Vec<String> = Vec::new();
        for item in text.split(',') {
            match texts.last_mut() {
                Some(last) if item.contains('=') && !item.contains(':') => {
                    last.push(',');
                    last.push_str(item);
                }
                _ => texts.push(item.to_string()),
            }
        }
        texts.iter().map(|t| t.parse()).collect()
    }

    /// Looks the effect up among `candidates` (the first of that name) and gives every one
    /// of its parameters a value: the spec's, or its [`ParamInfo::default_value`]. Errors
    /// list the candidates' names, or the effect's parameters.
    pub fn resolve(&self, candidates: &[Arc<dyn Effect>]) -> Result<ResolvedSpec> {
        let what = || format!("effect spec '{self}'");
        let Some(effect) = candidates.iter().find(|e| e.info().name == self.effect) else {
            let mut names: Vec<&str> = candidates.iter().map(|e| e.info().name.as_str()).collect();
            if names.is_empty() {
                names.push("none");
            }
            return Err(Error::invalid(
                what(),
                format!("there is no effect '{}' (the effects are: {})", self.effect, names.join(", ")),
            ));
        };
        let info = effect.info();
        let mut values: Vec<SpecValue> = info.params.iter().map(|p| SpecValue::Fixed(p.default_value())).collect();
        for (key, value) in &self.params {
            let Some(i) = info.params.iter().position(|p| p.name == *key) else {
                let names: Vec<&str> = info.params.iter().map(|p| p.name.as_str()).collect();
                return Err(Error::invalid(
                    what(),
                    format!(
                        "effect '{}' has no parameter '{key}' (its parameters are: {})",
                        info.name,
                        names.join(", ")
                    ),
                ));
            };
            values[i] = *value;
        }
        Ok(ResolvedSpec { effect: effect.clone(), values })
    }

    /// The effect with the spec's fixed values (resolved as [`EffectSpec::resolve`] does);
    /// a range is an error here.
    pub fn applied(&self, candidates: &[Arc<dyn Effect>]) -> Result<AppliedEffect> {
        if let Some((key, value)) = self.params.iter().find(|(_, v)| matches!(v, SpecValue::Range(..))) {
            return Err(Error::invalid(
                format!("effect spec '{self}'"),
                format!(
                    "parameter '{key}' is a range ({value}); ranges are drawn at every reset by the \
                     environments' `effects` option only: give one value"
                ),
            ));
        }
        self.resolve(candidates)?.low()
    }
}

impl ResolvedSpec {
    /// The effect with every parameter at its fixed value or at the low end of its range.
    pub fn low(&self) -> Result<AppliedEffect> {
        AppliedEffect::new(self.effect.clone(), self.values.iter().map(|v| v.low()).collect())
    }

    /// Per parameter the range it is drawn from (`lo == hi`: fixed).
    pub fn ranges(&self) -> Vec<(f64, f64)> {
        self.values.iter().map(|v| v.range()).collect()
    }
}

#[cfg(test)]
mod tests;
