//! The roof file: a TOML description of one roof. Every key carries its unit; unknown keys,
//! missing keys and implausible values (wrong units) are errors that name the key.
//!
//! ```toml
//! name = "paper step"
//! description = "optional free text"
//! kind = "step"            # step | slanted | sinusoidal | piecewise | open
//! x_start_m = 0.55
//! x_step_m = 0.95
//! x_end_m = 1.6
//! high_m = 0.014
//! low_m = 0.009
//! ```
//!
//! Kind-specific keys: `slanted`: `x_start_m, y_start_m, x_end_m, y_end_m`; `sinusoidal`:
//! `x_start_m, x_end_m, mean_m, amplitude_m, wavelength_m, phase_rad`; `piecewise`: either
//! `points_m = [[x, y], …]` or `points_csv = "file.csv"` (relative to the TOML file, header
//! `x_m,y_m`, one vertex a line, blank lines and `#` comments allowed); `open`: none.

use super::{check_vertices, Roof};
use crate::error::{Error, Result};
use serde::de::DeserializeOwned;
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::Path;
use toml::de::{DeTable, DeValue};

/// `kind = "step"`: [`Roof::step`].
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StepSpec {
    /// Start of the roof (m).
    pub x_start_m: f64,
    /// Where the height changes (m).
    pub x_step_m: f64,
    /// End of the roof (m).
    pub x_end_m: f64,
    /// Height before the step (m).
    pub high_m: f64,
    /// Height after the step (m).
    pub low_m: f64,
}

/// `kind = "slanted"`: [`Roof::slanted`].
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SlantedSpec {
    /// Start of the roof (m).
    pub x_start_m: f64,
    /// Height at the start (m).
    pub y_start_m: f64,
    /// End of the roof (m).
    pub x_end_m: f64,
    /// Height at the end (m).
    pub y_end_m: f64,
}

/// `kind = "sinusoidal"`: [`Roof::sinusoidal`].
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SinusoidalSpec {
    /// Start of the roof (m).
    pub x_start_m: f64,
    /// End of the roof (m).
    pub x_end_m: f64,
    /// Mean height (m).
    pub mean_m: f64,
    /// Amplitude (m), below the mean.
    pub amplitude_m: f64,
    /// Wavelength (m).
    pub wavelength_m: f64,
    /// Phase at `x_start_m` (rad).
    pub phase_rad: f64,
}

/// `kind = "piecewise"`: [`Roof::new`] from inline points or a CSV file (exactly one).
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PiecewiseSpec {
    /// Inline vertices `[[x_m, y_m], …]`, sorted by x.
    pub points_m: Option<Vec<Vec<f64>>>,
    /// A CSV file of vertices, relative to the TOML file.
    pub points_csv: Option<String>,
}

/// `kind = "open"`: no keys.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OpenSpec {}

/// The kind-specific part of a roof file, selected by its `kind` key. As a serde type it
/// reads a table holding `kind` and that kind's keys (e.g. a roof embedded in another file).
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum RoofSpec {
    /// A step roof.
    Step(StepSpec),
    /// A straight slope.
    Slanted(SlantedSpec),
    /// A sinusoidal roof.
    Sinusoidal(SinusoidalSpec),
    /// A piecewise-linear roof.
    Piecewise(PiecewiseSpec),
    /// No roof.
    Open(OpenSpec),
}

/// The `kind` names, for messages.
const KINDS: &str = "\"step\", \"slanted\", \"sinusoidal\", \"piecewise\" or \"open\"";

/// A whole roof file: the common keys and the kind-specific [`RoofSpec`].
#[derive(Clone, Debug, PartialEq)]
pub struct RoofFile {
    /// `name`: the roof's name (non-empty).
    pub name: String,
    /// `description`: optional free text.
    pub description: String,
    /// `kind` and its keys.
    pub spec: RoofSpec,
    /// Line (1-based) of every top-level key, for messages.
    lines: BTreeMap<String, usize>,
}

/// 1-based line of byte `offset` in `text`.
fn line_of(text: &str, offset: usize) -> usize {
    1 + text.as_bytes()[..offset.min(text.len())].iter().filter(|&&b| b == b'\n').count()
}

/// A top-level string key, removed from `table`; `None` if absent.
fn take_string(table: &mut DeTable<'_>, key: &str, text: &str) -> std::result::Result<Option<String>, String> {
    match table.remove(key) {
        None => Ok(None),
        Some(v) => {
            let line = line_of(text, v.span().start);
            match v.into_inner() {
                DeValue::String(s) => Ok(Some(s.into_owned())),
                other => Err(format!("line {line}: key `{key}` must be a string, got {}", other.type_str())),
            }
        }
    }
}

/// Deserializes the kind-specific keys in `table`; errors name the line and the key.
fn kind_spec<T: DeserializeOwned>(
    table: DeTable<'_>,
    span: std::ops::Range<usize>,
    text: &str,
) -> std::result::Result<T, String> {
    let whole = span.clone();
    T::deserialize(toml::de::Deserializer::from(toml::Spanned::new(span, table))).map_err(|e| {
        let msg = e.message().trim_end().to_string();
        match e.span() {
            Some(s) if s != whole => format!("line {}: {msg}", line_of(text, s.start)),
            _ => msg,
        }
    })
}

impl RoofFile {
    /// Parses TOML text; `path` is only used in messages. Values are checked by [`Self::build`].
    pub fn parse(text: &str, path: &str) -> Result<RoofFile> {
        Self::parse_inner(text).map_err(|d| Error::file(path, d))
    }

    fn parse_inner(text: &str) -> std::result::Result<RoofFile, String> {
        let doc = DeTable::parse(text).map_err(|e| format!("not a valid roof file: {}", e.to_string().trim_end()))?;
        let span = doc.span();
        let mut table = doc.into_inner();
        let lines = table.iter().map(|(k, v)| (k.get_ref().to_string(), line_of(text, v.span().start))).collect();
        let name = take_string(&mut table, "name", text)?.ok_or("missing key `name`")?;
        if name.trim().is_empty() {
            return Err(format!("line {}: key `name` must not be empty", lines_get(&lines, "name")));
        }
        let description = take_string(&mut table, "description", text)?.unwrap_or_default();
        let kind = take_string(&mut table, "kind", text)?.ok_or_else(|| format!("missing key `kind` ({KINDS})"))?;
        let bad = |d: String| format!("roof '{name}' ({kind}): {d}");
        let spec = match kind.as_str() {
            "step" => RoofSpec::Step(kind_spec(table, span, text).map_err(bad)?),
            "slanted" => RoofSpec::Slanted(kind_spec(table, span, text).map_err(bad)?),
            "sinusoidal" => RoofSpec::Sinusoidal(kind_spec(table, span, text).map_err(bad)?),
            "piecewise" => RoofSpec::Piecewise(kind_spec(table, span, text).map_err(bad)?),
            "open" => RoofSpec::Open(kind_spec(table, span, text).map_err(bad)?),
            other => {
                return Err(format!("line {}: unknown kind \"{other}\", expected {KINDS}", lines_get(&lines, "kind")))
            }
        };
        Ok(RoofFile { name, description, spec, lines })
    }

    /// A roof file from its parts (no line numbers for messages).
    pub fn new(name: impl Into<String>, description: impl Into<String>, spec: RoofSpec) -> RoofFile {
        RoofFile { name: name.into(), description: description.into(), spec, lines: BTreeMap::new() }
    }

    /// Builds the roof; `path` names the file in messages, `base_dir` resolves `points_csv`.
    pub fn build(&self, path: &str, base_dir: &Path) -> Result<Roof> {
        let in_file = |e: Error| match e {
            Error::File { .. } => e,
            Error::InvalidInput { ref what, .. } => {
                // Point at the key's line when the message names a top-level key.
                let key = what.split([' ', '[']).next().unwrap_or("");
                match self.lines.get(key) {
                    Some(line) => Error::file(path, format!("line {line}: {e}")),
                    None => Error::file(path, e),
                }
            }
            other => Error::file(path, other),
        };
        let roof = match &self.spec {
            RoofSpec::Step(s) => Roof::step(s.x_start_m, s.x_step_m, s.x_end_m, s.high_m, s.low_m),
            RoofSpec::Slanted(s) => Roof::slanted(s.x_start_m, s.y_start_m, s.x_end_m, s.y_end_m),
            RoofSpec::Sinusoidal(s) => {
                Roof::sinusoidal(s.x_start_m, s.x_end_m, s.mean_m, s.amplitude_m, s.wavelength_m, s.phase_rad)
            }
            RoofSpec::Piecewise(PiecewiseSpec { points_m: Some(_), points_csv: Some(_) }) => {
                Err(Error::invalid("piecewise roof", "give either `points_m` or `points_csv`, not both"))
            }
            RoofSpec::Piecewise(PiecewiseSpec { points_m: None, points_csv: None }) => {
                Err(Error::invalid("piecewise roof", "needs `points_m = [[x, y], ...]` or `points_csv = \"file.csv\"`"))
            }
            RoofSpec::Piecewise(PiecewiseSpec { points_m: Some(points), points_csv: None }) => inline_points(points),
            RoofSpec::Piecewise(PiecewiseSpec { points_m: None, points_csv: Some(csv) }) => {
                read_csv(&base_dir.join(csv), path)
            }
            RoofSpec::Open(_) => Ok(Roof::open()),
        };
        Ok(roof.map_err(in_file)?.with_name(self.name.clone()))
    }
}

/// The line of `key`, or 1 if unknown.
fn lines_get(lines: &BTreeMap<String, usize>, key: &str) -> usize {
    lines.get(key).copied().unwrap_or(1)
}

/// `points_m` as a roof; errors name `points_m[i]`.
fn inline_points(points: &[Vec<f64>]) -> Result<Roof> {
    let mut vertices = Vec::with_capacity(points.len());
    for (i, p) in points.iter().enumerate() {
        match p.as_slice() {
            &[x, y] => vertices.push((x, y)),
            _ => {
                return Err(Error::invalid(
                    format!("points_m[{i}]"),
                    format!("has {} values; each point is [x_m, y_m]", p.len()),
                ))
            }
        }
    }
    check_vertices(&vertices, &|i| format!("points_m[{i}]"))?;
    Ok(Roof::from_trusted("piecewise", vertices))
}

/// Reads a `x_m,y_m` CSV file; errors name the CSV file, the line and the column.
fn read_csv(csv_path: &Path, referenced_by: &str) -> Result<Roof> {
    let shown = csv_path.display().to_string();
    let text = std::fs::read_to_string(csv_path)
        .map_err(|e| Error::file(&shown, format!("cannot read the points_csv of {referenced_by}: {e}")))?;
    parse_csv(&text, &shown)
}

/// Parses the CSV text of [`read_csv`]; `shown` names the file in messages.
fn parse_csv(text: &str, shown: &str) -> Result<Roof> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut lines_iter =
        text.lines().enumerate().map(|(i, l)| (i + 1, l.trim())).filter(|(_, l)| !l.is_empty() && !l.starts_with('#'));
    match lines_iter.next() {
        Some((line, header)) => {
            let cols: Vec<&str> = header.split(',').map(str::trim).collect();
            if cols != ["x_m", "y_m"] {
                return Err(Error::file(shown, format!("line {line}: the header must be `x_m,y_m`, got `{header}`")));
            }
        }
        None => return Err(Error::file(shown, "empty file: expected the header `x_m,y_m` and vertices")),
    }
    let mut vertices = Vec::new();
    let mut csv_lines = Vec::new();
    for (line, content) in lines_iter {
        let fields: Vec<&str> = content.split(',').map(str::trim).collect();
        if fields.len() != 2 {
            return Err(Error::file(
                shown,
                format!("line {line}: expected 2 columns (x_m,y_m), got {}: `{content}`", fields.len()),
            ));
        }
        let mut xy = [0.0; 2];
        for (col, (field, name)) in fields.iter().zip(["x_m", "y_m"]).enumerate() {
            xy[col] = field.parse::<f64>().map_err(|_| {
                Error::file(shown, format!("line {line}, column {} ({name}): `{field}` is not a number", col + 1))
            })?;
        }
        vertices.push((xy[0], xy[1]));
        csv_lines.push(line);
    }
    check_vertices(&vertices, &|i| format!("line {}", csv_lines.get(i).copied().unwrap_or(0)))
        .map_err(|e| Error::file(shown, e))?;
    Ok(Roof::from_trusted("piecewise", vertices))
}

impl Roof {
    /// Reads a roof file (format: [`crate::sim::roof::file`]).
    pub fn from_file(path: &Path) -> Result<Roof> {
        let shown = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(&shown, "read", e))?;
        let base = path.parent().unwrap_or_else(|| Path::new("."));
        Roof::from_toml(&text, &shown, base)
    }

    /// Parses roof-file text; `path_for_messages` names it in errors, `base_dir` resolves a
    /// relative `points_csv`.
    pub fn from_toml(text: &str, path_for_messages: &str, base_dir: &Path) -> Result<Roof> {
        RoofFile::parse(text, path_for_messages)?.build(path_for_messages, base_dir)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::fs;
    use std::path::PathBuf;

    fn parse(text: &str) -> Result<Roof> {
        Roof::from_toml(text, "test.toml", Path::new("."))
    }

    fn err(text: &str) -> String {
        parse(text).unwrap_err().to_string()
    }

    /// A fresh scratch directory for CSV tests.
    fn scratch(tag: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("inchworm-roof-{tag}-{}", std::process::id()));
        fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[test]
    fn every_kind_parses() {
        let step = parse(
            "name = \"s\"\nkind = \"step\"\nx_start_m = 0.55\nx_step_m = 0.95\nx_end_m = 1.6\nhigh_m = 0.014\nlow_m = 0.009",
        )
        .unwrap();
        assert_eq!(step.name(), "s");
        assert_eq!(step.vertices(), &[(0.55, 0.014), (0.95, 0.014), (0.95, 0.009), (1.6, 0.009)]);
        let sl = parse(
            "name = \"t\"\nkind = \"slanted\"\nx_start_m = 0.5\ny_start_m = 0.018\nx_end_m = 1.7\ny_end_m = 0.01",
        )
        .unwrap();
        assert_eq!(sl.vertices(), &[(0.5, 0.018), (1.7, 0.01)]);
        let sine = parse(
            "name = \"w\"\ndescription = \"wavy\"\nkind = \"sinusoidal\"\nx_start_m = 0.55\nx_end_m = 1.75\n\
             mean_m = 0.014\namplitude_m = 0.003\nwavelength_m = 0.4\nphase_rad = 0.0",
        )
        .unwrap();
        assert_eq!(sine.extent(), Some((0.55, 1.75)));
        let pw = parse(
            "name = \"p\"\nkind = \"piecewise\"\npoints_m = [[0.0, 0.01], [0.5, 0.01], [0.5, 0.008], [1.0, 0.012]]",
        )
        .unwrap();
        assert_eq!(pw.height_at(0.5), 0.008);
        let open = parse("name = \"o\"\nkind = \"open\"").unwrap();
        assert!(open.is_open() && open.name() == "o");
    }

    #[test]
    fn csv_points_relative_to_the_toml_file() {
        let dir = scratch("ok");
        fs::write(
            dir.join("p.csv"),
            "\u{feff}# a comment\r\nx_m, y_m\r\n0.0,0.012\n\n0.4,0.012\n0.4,0.009\n1.0,0.011\n",
        )
        .unwrap();
        let toml_path = dir.join("p.toml");
        fs::write(&toml_path, "name = \"c\"\nkind = \"piecewise\"\npoints_csv = \"p.csv\"\n").unwrap();
        let roof = Roof::from_file(&toml_path).unwrap();
        assert_eq!(roof.vertices().len(), 4);
        assert_eq!(roof.height_at(0.4), 0.009);
        assert_eq!(roof.name(), "c");
        fs::write(dir.join("p.csv"), "x_m,y_m\n0.0,0.012\n0.4,0.01x\n").unwrap();
        let e = Roof::from_file(&toml_path).unwrap_err().to_string();
        assert!(e.contains("p.csv") && e.contains("line 3, column 2 (y_m)") && e.contains("0.01x"), "{e}");
        fs::write(dir.join("p.csv"), "x_m,y_m\n0.0,0.012\n0.4\n").unwrap();
        let e = Roof::from_file(&toml_path).unwrap_err().to_string();
        assert!(e.contains("line 3") && e.contains("2 columns"), "{e}");
        fs::write(dir.join("p.csv"), "x,y\n0.0,0.012\n0.4,0.01\n").unwrap();
        let e = Roof::from_file(&toml_path).unwrap_err().to_string();
        assert!(e.contains("header"), "{e}");
        fs::write(dir.join("p.csv"), "x_m,y_m\n0.0,0.012\n\n0.4,12\n").unwrap();
        let e = Roof::from_file(&toml_path).unwrap_err().to_string();
        assert!(e.contains("p.csv") && e.contains("line 4 height") && e.contains("metres"), "{e}");
        fs::write(dir.join("p.csv"), "x_m,y_m\n0.5,0.012\n0.4,0.01\n").unwrap();
        let e = Roof::from_file(&toml_path).unwrap_err().to_string();
        assert!(e.contains("line 3") && e.contains("sorted"), "{e}");
        fs::remove_file(dir.join("p.csv")).unwrap();
        let e = Roof::from_file(&toml_path).unwrap_err().to_string();
        assert!(e.contains("p.csv") && e.contains("cannot read"), "{e}");
        let _ = fs::remove_dir_all(&dir);
    }

    #[test]
    fn malformed_files_give_clear_errors() {
        let step = "name = \"s\"\nkind = \"step\"\nx_start_m = 0.55\nx_step_m = 0.95\nx_end_m = 1.6\n";
        let e = err(&format!("{step}high_m = 0.014\nlow_m = 0.009\nheight_m = 0.01"));
        assert!(e.contains("test.toml") && e.contains("line 8") && e.contains("unknown field `height_m`"), "{e}");
        let e = err(&format!("{step}high_m = 0.014"));
        assert!(e.contains("roof 's' (step): missing field `low_m`"), "{e}");
        let e = err(&format!("{step}high_m = -0.014\nlow_m = 0.009"));
        assert!(e.contains("test.toml: line 6: invalid high_m") && e.contains("-0.014"), "{e}");
        let e = err(&format!("{step}high_m = nan\nlow_m = 0.009"));
        assert!(e.contains("line 6: invalid high_m") && e.contains("finite"), "{e}");
        let e = err(&format!("{step}high_m = 14\nlow_m = 9"));
        assert!(e.contains("high_m") && e.contains("is it in metres?"), "{e}");
        let e = err(&format!("{step}high_m = \"0.014\"\nlow_m = 0.009"));
        assert!(e.contains("line 6") && e.contains("string"), "{e}");
        assert!(err("kind = \"open\"").contains("missing key `name`"));
        assert!(err("name = \"\"\nkind = \"open\"").contains("empty"));
        assert!(err("name = 3\nkind = \"open\"").contains("`name` must be a string"));
        assert!(err("name = \"x\"").contains("missing key `kind`"));
        let e = err("name = \"x\"\nkind = \"stepped\"");
        assert!(e.contains("line 2: unknown kind \"stepped\""), "{e}");
        let e = err("name = \"x\"\nkind = \"open\"\nx_start_m = 0.0");
        assert!(e.contains("line 3") && e.contains("unknown field `x_start_m`"), "{e}");
        let e = err("name = \"x\"\nkind = \"piecewise\"");
        assert!(e.contains("points_m") && e.contains("points_csv"), "{e}");
        let e = err("name = \"x\"\nkind = \"piecewise\"\npoints_m = [[0.0, 0.01]]\npoints_csv = \"a.csv\"");
        assert!(e.contains("not both"), "{e}");
        let e = err("name = \"x\"\nkind = \"piecewise\"\npoints_m = [[0.0, 0.01], [1.0]]");
        assert!(e.contains("line 3: invalid points_m[1]"), "{e}");
        let e = err("name = \"x\"\nkind = \"piecewise\"\npoints_m = [[0.0, 0.01], [1.0, 0.0]]");
        assert!(e.contains("points_m[1] height"), "{e}");
        let e =
            err("name = \"x\"\nkind = \"slanted\"\nx_start_m = 0.5\ny_start_m = 0.018\nx_end_m = 250\ny_end_m = 0.01");
        assert!(e.contains("line 5: invalid x_end_m") && e.contains("metres"), "{e}");
        let e = err("name = \"x\"\nkind = [1");
        assert!(e.contains("not a valid roof file") && e.contains("line 2"), "{e}");
    }

    #[test]
    fn the_serde_enum_reads_an_embedded_roof() {
        let spec: RoofSpec =
            toml::from_str("kind = \"slanted\"\nx_start_m = 0.5\ny_start_m = 0.018\nx_end_m = 1.7\ny_end_m = 0.01")
                .unwrap();
        let file = RoofFile::new("embedded", "", spec);
        assert_eq!(file.build("cfg.toml", Path::new(".")).unwrap().vertices(), &[(0.5, 0.018), (1.7, 0.01)]);
        assert!(toml::from_str::<RoofSpec>("kind = \"open\"\nx = 1").is_err());
    }

    #[test]
    fn csv_parser_edge_cases() {
        assert!(parse_csv("", "f.csv").unwrap_err().to_string().contains("empty"));
        let e = parse_csv("x_m,y_m\n0.0,0.01\n", "f.csv").unwrap_err().to_string();
        assert!(e.contains("f.csv") && e.contains("at least 2"), "{e}");
        let e = parse_csv("x_m,y_m\n0.0,0.01\nabc,0.01\n", "f.csv").unwrap_err().to_string();
        assert!(e.contains("line 3, column 1 (x_m)"), "{e}");
        let e = parse_csv("x_m,y_m\n0.0,0.01\nNaN,0.01\n", "f.csv").unwrap_err().to_string();
        assert!(e.contains("line 3 x") && e.contains("finite"), "{e}");
    }
}
