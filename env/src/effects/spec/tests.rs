//! The effect-spec grammar in one table: valid specs and their round trip, every malformed
//! form with its exact error, ranges, the defaults of omitted parameters, and unknown
//! effects and parameters.

use super::*;
use crate::effects::library;
use SpecValue::{Fixed, Range};

fn spec(effect: &str, params: &[(&str, SpecValue)]) -> EffectSpec {
    EffectSpec { effect: effect.into(), params: params.iter().map(|(k, v)| (k.to_string(), *v)).collect() }
}

#[test]
fn valid_specs_parse_and_round_trip() {
    let cases = [
        ("precurvature", spec("precurvature", &[]), "precurvature"),
        ("precurvature:kappa0_per_m=0.3", spec("precurvature", &[("kappa0_per_m", Fixed(0.3))]), ""),
        ("actuator_gain:gain_3=-0.15", spec("actuator_gain", &[("gain_3", Fixed(-0.15))]), ""),
        (
            "point_mass:mass_kg=0..0.002,s_m=0.1..0.4",
            spec("point_mass", &[("mass_kg", Range(0.0, 0.002)), ("s_m", Range(0.1, 0.4))]),
            "",
        ),
        (
            " point_mass : mass_kg = 1e-3 , s_m = 0 ",
            spec("point_mass", &[("mass_kg", Fixed(0.001)), ("s_m", Fixed(0.0))]),
            "point_mass:mass_kg=0.001,s_m=0",
        ),
        ("precurvature:kappa0_per_m=0.3..0.3", spec("precurvature", &[("kappa0_per_m", Range(0.3, 0.3))]), ""),
        ("precurvature:kappa0_per_m=-0.5..-0.1", spec("precurvature", &[("kappa0_per_m", Range(-0.5, -0.1))]), ""),
        (
            "end_load:couple_nm=2e-4,force_n=0.005",
            spec("end_load", &[("couple_nm", Fixed(2e-4)), ("force_n", Fixed(0.005))]),
            "end_load:couple_nm=0.0002,force_n=0.005",
        ),
        ("my-effect:x=1", spec("my-effect", &[("x", Fixed(1.0))]), ""),
    ];
    for (text, want, canonical) in cases {
        let got: EffectSpec = text.parse().unwrap_or_else(|e| panic!("{text}: {e}"));
        assert_eq!(got, want, "{text}");
        let shown = got.to_string();
        assert_eq!(shown, if canonical.is_empty() { text } else { canonical }, "{text}");
        assert_eq!(shown.parse::<EffectSpec>().unwrap(), got, "{text}: round trip");
    }
    // Values written by Display parse back bit for bit.
    for v in [0.1 + 0.2, 1e-300, -7.25e12, f64::MIN_POSITIVE, 1.0 / 3.0] {
        let s = spec("precurvature", &[("kappa0_per_m", Fixed(v)), ("x", Range(-v.abs(), v.abs()))]);
        assert_eq!(s.to_string().parse::<EffectSpec>().unwrap(), s, "{v}");
    }
}

#[test]
fn every_malformed_form_is_named_with_its_column() {
    let cases = [
        ("", "invalid effect spec '': is empty: expected NAME or NAME:param=value,…"),
        ("  ", "invalid effect spec '  ': is empty: expected NAME or NAME:param=value,…"),
        (":kappa0_per_m=1", "invalid effect spec ':kappa0_per_m=1': at column 1: expected an effect name"),
        ("pre curvature", "invalid effect spec 'pre curvature': at column 4: ' ' cannot be part of an effect name"),
        (
            "precurvature=0.3",
            "invalid effect spec 'precurvature=0.3': at column 13: '=' cannot be part of an effect name (write NAME:param=value)",
        ),
        ("precurvature:", "invalid effect spec 'precurvature:': at column 14: expected param=value after ':'"),
        (
            "precurvature:kappa0_per_m",
            "invalid effect spec 'precurvature:kappa0_per_m': at column 14: 'kappa0_per_m' is not param=value or param=lo..hi",
        ),
        ("precurvature:=0.3", "invalid effect spec 'precurvature:=0.3': at column 14: expected a parameter name"),
        (
            "precurvature:kappa0_per_m=",
            "invalid effect spec 'precurvature:kappa0_per_m=': at column 27: missing the value",
        ),
        (
            "precurvature:kappa0_per_m=x",
            "invalid effect spec 'precurvature:kappa0_per_m=x': at column 27: 'x' is not a number (the value)",
        ),
        (
            "precurvature:kappa0_per_m=NaN",
            "invalid effect spec 'precurvature:kappa0_per_m=NaN': at column 27: 'NaN' is not a finite number (the value)",
        ),
        (
            "precurvature:kappa0_per_m=-inf",
            "invalid effect spec 'precurvature:kappa0_per_m=-inf': at column 27: '-inf' is not a finite number (the value)",
        ),
        (
            "actuator_gain:gain_1=0.1,,gain_2=0.2",
            "invalid effect spec 'actuator_gain:gain_1=0.1,,gain_2=0.2': at column 26: expected param=value (an empty item between commas)",
        ),
        (
            "actuator_gain:gain_1=0.1,",
            "invalid effect spec 'actuator_gain:gain_1=0.1,': at column 26: expected param=value (an empty item between commas)",
        ),
        (
            "actuator_gain:gain_1=0.1, gain_1=0.2",
            "invalid effect spec 'actuator_gain:gain_1=0.1, gain_1=0.2': at column 27: parameter 'gain_1' is given twice",
        ),
        (
            "point_mass:mass_kg=..0.002",
            "invalid effect spec 'point_mass:mass_kg=..0.002': at column 20: missing the low end of the range",
        ),
        (
            "point_mass:mass_kg=0..",
            "invalid effect spec 'point_mass:mass_kg=0..': at column 23: missing the high end of the range",
        ),
        (
            "point_mass:mass_kg=0..y",
            "invalid effect spec 'point_mass:mass_kg=0..y': at column 23: 'y' is not a number (the high end of the range)",
        ),
        (
            "point_mass:mass_kg=0.002..0",
            "invalid effect spec 'point_mass:mass_kg=0.002..0': at column 20: the range 0.002..0 is reversed (write lo..hi, lo ≤ hi)",
        ),
        (
            "point_mass:mass kg=1",
            "invalid effect spec 'point_mass:mass kg=1': at column 16: ' ' cannot be part of a parameter name",
        ),
        ("a:b:c=1", "invalid effect spec 'a:b:c=1': at column 4: ':' cannot be part of a parameter name"),
        // Columns count characters, not bytes.
        ("κ:x=y", "invalid effect spec 'κ:x=y': at column 5: 'y' is not a number (the value)"),
    ];
    for (text, want) in cases {
        let got = text.parse::<EffectSpec>().expect_err(text).to_string();
        assert_eq!(got, want, "{text}");
    }
}

#[test]
fn omitted_parameters_take_their_defaults_and_written_ones_are_kept() {
    let lib = library();
    let cases: [(&str, &[f64]); 7] = [
        ("precurvature", &[0.0]),
        ("actuator_gain:gain_3=-0.15", &[0.0, 0.0, -0.15, 0.0, 0.0]),
        // A location: omitted → plausible (0.25 m), an explicit 0 (the back end) stays 0.
        ("point_mass:mass_kg=0.001", &[0.001, 0.25]),
        ("point_mass:mass_kg=0.001,s_m=0", &[0.001, 0.0]),
        ("point_mass:s_m=0.4,mass_kg=0.002", &[0.002, 0.4]),
        ("hysteresis", &[250.0, 0.0]),
        ("hysteresis:width_v=0,weight=0.1", &[0.0, 0.1]),
    ];
    for (text, want) in cases {
        let applied = text.parse::<EffectSpec>().unwrap().applied(&lib).unwrap();
        assert_eq!(applied.params, want, "{text}");
        assert_eq!(AppliedEffect::parse(text).unwrap().params, want, "{text}: AppliedEffect::parse");
    }
}

#[test]
fn ranges_resolve_to_their_ends_and_are_refused_where_a_value_is_needed() {
    let lib = library();
    let r = "point_mass:mass_kg=0..0.002".parse::<EffectSpec>().unwrap().resolve(&lib).unwrap();
    assert_eq!(r.ranges(), vec![(0.0, 0.002), (0.25, 0.25)]);
    assert_eq!(r.low().unwrap().params, vec![0.0, 0.25]);
    let e = AppliedEffect::parse("precurvature:kappa0_per_m=0.1..0.3").unwrap_err().to_string();
    assert_eq!(
        e,
        "invalid effect spec 'precurvature:kappa0_per_m=0.1..0.3': parameter 'kappa0_per_m' is a range (0.1..0.3); \
         ranges are drawn at every reset by the environments' `effects` option only: give one value"
    );
}

#[test]
fn unknown_effects_and_parameters_list_the_valid_ones() {
    let lib = library();
    let names: Vec<String> = lib.iter().map(|e| e.info().name.clone()).collect();
    let e = "gravity:g=1".parse::<EffectSpec>().unwrap().resolve(&lib).unwrap_err().to_string();
    assert_eq!(
        e,
        format!(
            "invalid effect spec 'gravity:g=1': there is no effect 'gravity' (the effects are: {})",
            names.join(", ")
        )
    );
    let e = AppliedEffect::parse("precurvature:k=1").unwrap_err().to_string();
    assert_eq!(
        e,
        "invalid effect spec 'precurvature:k=1': effect 'precurvature' has no parameter 'k' (its parameters are: kappa0_per_m)"
    );
    let e = AppliedEffect::parse("point_mass:mass=1").unwrap_err().to_string();
    assert!(e.ends_with("(its parameters are: mass_kg, s_m)"), "{e}");
    // Only the candidates given count: an empty list knows no effect.
    let e = "precurvature".parse::<EffectSpec>().unwrap().resolve(&[]).unwrap_err().to_string();
    assert!(e.ends_with("there is no effect 'precurvature' (the effects are: none)"), "{e}");
}

#[test]
fn a_command_line_list_splits_between_specs_not_within_them() {
    let got = EffectSpec::parse_list("precurvature,end_load:force_n=0.001,couple_nm=0,point_mass").unwrap();
    let shown: Vec<String> = got.iter().map(|s| s.to_string()).collect();
    assert_eq!(shown, ["precurvature", "end_load:force_n=0.001,couple_nm=0", "point_mass"]);
    let e = EffectSpec::parse_list("precurvature,end_load:force_n=x").unwrap_err().to_string();
    assert_eq!(e, "invalid effect spec 'end_load:force_n=x': at column 18: 'x' is not a number (the value)");
    let e = EffectSpec::parse_list("force_n=1").unwrap_err().to_string();
    assert!(e.contains("at column 8: '=' cannot be part of an effect name"), "{e}");
}
