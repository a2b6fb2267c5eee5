//! The measurement CSV reader and writer (UTF-8, a header row, commas, one row per measured
//! point), on the `csv` crate with `serde` rows. Every error names the file, the line and the
//! column.
//!
//! Required columns: `session`, `shot`, `time_s`, `v1`…`v5`, `x_mm`, `y_mm`; optional:
//! `sigma_mm`, `temperature_c`. Unknown extra columns are ignored with a warning. Rows of one
//! shot (same `session` and `shot`) must agree on time and voltages; time must not go
//! backwards inside a session. Fields may be double-quoted (`"a,b"`, `""` for a quote) and are
//! trimmed; blank lines are skipped. A header separated by `;`, tabs or `|` is named as such.

use super::{Measurements, Point, Session, Shot};
use crate::error::{Error, Result};
use csv::{DeserializeErrorKind, StringRecord};
use serde::Deserialize;
use std::collections::HashMap;
use std::path::Path;

/// Number of voltage columns (`v1`…`v5`).
pub const VOLTAGE_COLUMNS: usize = 5;

/// The columns every file has, in the order the writer puts them.
const REQUIRED: [&str; 10] = ["session", "shot", "time_s", "v1", "v2", "v3", "v4", "v5", "x_mm", "y_mm"];

/// The columns a file may have.
const OPTIONAL: [&str; 2] = ["sigma_mm", "temperature_c"];

/// Field separators people use instead of commas, with their names for messages.
const OTHER_DELIMITERS: [(char, &str); 3] = [(';', "';' (semicolons)"), ('\t', "tabs"), ('|', "'|' (bars)")];

/// One data row as the file spells it (mm, V, s).
#[derive(Debug, Deserialize)]
struct Row {
    session: String,
    shot: i64,
    time_s: f64,
    v1: f64,
    v2: f64,
    v3: f64,
    v4: f64,
    v5: f64,
    x_mm: f64,
    y_mm: f64,
    #[serde(default)]
    sigma_mm: Option<f64>,
    #[serde(default)]
    temperature_c: Option<f64>,
}

impl Row {
    fn volts(&self) -> [f64; VOLTAGE_COLUMNS] {
        [self.v1, self.v2, self.v3, self.v4, self.v5]
    }

    /// The numeric fields with their column names (optional ones only when given).
    fn numbers(&self) -> impl Iterator<Item = (&'static str, f64)> + '_ {
        let volts = ["v1", "v2", "v3", "v4", "v5"].into_iter().zip(self.volts());
        [("time_s", self.time_s)]
            .into_iter()
            .chain(volts)
            .chain([("x_mm", self.x_mm), ("y_mm", self.y_mm)])
            .chain(self.sigma_mm.map(|v| ("sigma_mm", v)))
            .chain(self.temperature_c.map(|v| ("temperature_c", v)))
    }
}

/// Reads a measurement file.
pub fn read_file(path: &Path) -> Result<Measurements> {
    let text = crate::error::read_text(path)?;
    parse(&text, &path.display().to_string())
}

/// The header: where each column is, and the file name for messages.
struct Header<'a> {
    path: &'a str,
    names: StringRecord,
    index: HashMap<String, usize>,
}

impl Header<'_> {
    /// `line L, column C (name)` of a known column.
    fn at(&self, line: u64, name: &str) -> String {
        let column = self.index.get(name).map_or(0, |c| c + 1);
        format!("line {line}, column {column} ({name})")
    }

    fn error(&self, detail: impl std::fmt::Display) -> Error {
        Error::file(self.path, detail)
    }
}

/// Checks the header row: no column twice, every required column present (a header that is
/// written with another separator is named as such); unknown columns become warnings.
fn header<'a>(names: StringRecord, path: &'a str, warnings: &mut Vec<String>) -> Result<Header<'a>> {
    let line = names.position().map_or(1, |p| p.line());
    let mut index = HashMap::new();
    for (i, name) in names.iter().enumerate() {
        if index.insert(name.to_string(), i).is_some() {
            return Err(Error::file(path, format!("line {line}, column {}: column '{name}' appears twice", i + 1)));
        }
    }
    if let Some(missing) = REQUIRED.iter().find(|name| !index.contains_key(**name)) {
        return Err(Error::file(path, missing_column_detail(&names, line, missing)));
    }
    for (i, name) in names.iter().enumerate() {
        if !REQUIRED.contains(&name) && !OPTIONAL.contains(&name) {
            warnings.push(format!("{path}: line {line}, column {}: unknown column '{name}' ignored", i + 1));
        }
    }
    Ok(Header { path, names, index })
}

/// Why a required column is missing: another separator than commas (the header is one field
/// holding it, or splitting at it finds every required column), or just missing.
fn missing_column_detail(names: &StringRecord, line: u64, missing: &str) -> String {
    for (delimiter, what) in OTHER_DELIMITERS {
        let split: Vec<&str> = names.iter().flat_map(|n| n.split(delimiter)).map(str::trim).collect();
        let one_field = names.len() == 1 && names[0].contains(delimiter);
        if one_field || REQUIRED.iter().all(|r| split.contains(r)) {
            return format!(
                "line {line}: the columns are separated by {what}; a measurement file separates them by commas \
                 (header `{}`)",
                REQUIRED.join(",")
            );
        }
    }
    format!("line {line}: the required column '{missing}' is missing")
}

/// The detail of a row that does not deserialise: the column and what is wrong with it.
fn row_error(header: &Header, record: &StringRecord, line: u64, e: &csv::Error) -> Error {
    let csv::ErrorKind::Deserialize { err, .. } = e.kind() else {
        return header.error(format!("line {line}: {e}"));
    };
    let Some(column) = err.field().map(|f| f as usize) else {
        return header.error(format!("line {line}: {err}"));
    };
    let name = header.names.get(column).unwrap_or("?");
    let value = record.get(column).unwrap_or("");
    let what = match err.kind() {
        DeserializeErrorKind::ParseInt(_) => "is not an integer",
        DeserializeErrorKind::ParseFloat(_) => "is not a number",
        _ => "cannot be read",
    };
    header.error(format!("line {line}, column {} ({name}): '{value}' {what}", column + 1))
}

/// The detail of a record whose field count differs from the header's.
fn count_error(header: &Header, record: &StringRecord, line: u64, raw: &str) -> Error {
    if !raw.matches('"').count().is_multiple_of(2) {
        return header.error(format!("line {line}: a quoted field is not closed"));
    }
    header.error(format!("line {line}: {} fields, the header has {}", record.len(), header.names.len()))
}

/// Checks one row's values and converts its point to SI.
fn point_of(row: &Row, header: &Header, line: u64) -> Result<Point> {
    if let Some((name, v)) = row.numbers().find(|(_, v)| !v.is_finite()) {
        return Err(header.error(format!("{}: {v} is not finite", header.at(line, name))));
    }
    if row.session.is_empty() {
        return Err(header.error(format!("{}: empty", header.at(line, "session"))));
    }
    if row.sigma_mm.is_some_and(|s| s <= 0.0) {
        return Err(header.error(format!("{}: must be positive", header.at(line, "sigma_mm"))));
    }
    Ok(Point { x: row.x_mm * 1e-3, y: row.y_mm * 1e-3, sigma: row.sigma_mm.map(|s| s * 1e-3) })
}

/// Parses measurement CSV text; `path` names it in errors.
pub fn parse(text: &str, path: &str) -> Result<Measurements> {
    let mut warnings = Vec::new();
    let mut records = Records::new(text);
    let (names, _) = records.next(path)?.ok_or_else(|| Error::file(path, "is empty: no header row"))?;
    let header = header(names, path, &mut warnings)?;
    let mut shots = Collector::default();
    while let Some((record, raw)) = records.next(path)? {
        let line = record.position().map_or(0, |p| p.line());
        if record.len() != header.names.len() {
            return Err(count_error(&header, &record, line, raw));
        }
        let row: Row = record.deserialize(Some(&header.names)).map_err(|e| row_error(&header, &record, line, &e))?;
        let point = point_of(&row, &header, line)?;
        shots.add(row, point, line, &header)?;
    }
    if shots.rows == 0 {
        return Err(Error::file(path, "has a header but no data rows"));
    }
    Ok(Measurements { sessions: shots.sessions(&header)?, warnings })
}

/// The non-blank records of a file with their raw text: the header is read as a record, so
/// that its fields are checked like the rows'.
struct Records<'t> {
    reader: csv::Reader<&'t [u8]>,
    text: &'t str,
}

impl<'t> Records<'t> {
    /// The records of `text` (a leading byte-order mark dropped): fields trimmed, any count.
    fn new(text: &'t str) -> Records<'t> {
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        let reader = csv::ReaderBuilder::new()
            .has_headers(false)
            .flexible(true)
            .trim(csv::Trim::All)
            .from_reader(text.as_bytes());
        Records { reader, text }
    }

    /// The next record that is not a blank line, with the text it was read from.
    fn next(&mut self, path: &str) -> Result<Option<(StringRecord, &'t str)>> {
        loop {
            let mut record = StringRecord::new();
            let start = self.reader.position().byte() as usize;
            let more = self.reader.read_record(&mut record).map_err(|e| {
                let line = e.position().map_or(0, |p| p.line());
                Error::file(path, format!("line {line}: {e}"))
            })?;
            if !more {
                return Ok(None);
            }
            let end = self.reader.position().byte() as usize;
            if !(record.len() == 1 && record[0].is_empty()) {
                return Ok(Some((record, self.text.get(start..end).unwrap_or(""))));
            }
        }
    }
}

/// A shot being collected, with the line it was first seen on.
struct Pending {
    shot: Shot,
    line: u64,
}

/// Groups rows into shots and shots into sessions, checking that the rows of a shot agree.
#[derive(Default)]
struct Collector {
    session_order: Vec<String>,
    shots: HashMap<(String, i64), Pending>,
    rows: usize,
}

impl Collector {
    fn add(&mut self, row: Row, point: Point, line: u64, header: &Header) -> Result<()> {
        self.rows += 1;
        if !self.session_order.contains(&row.session) {
            self.session_order.push(row.session.clone());
        }
        let (session, shot_no, volts) = (row.session.as_str(), row.shot, row.volts());
        let Some(p) = self.shots.get_mut(&(row.session.clone(), row.shot)) else {
            let shot = Shot {
                shot: row.shot,
                time_s: row.time_s,
                volts: volts.to_vec(),
                temperature_c: row.temperature_c,
                points: vec![point],
            };
            self.shots.insert((row.session, row.shot), Pending { shot, line });
            return Ok(());
        };
        if p.shot.time_s != row.time_s {
            return Err(header.error(format!(
                "{}: shot {shot_no} of session '{session}' has time {} here but {} on line {}",
                header.at(line, "time_s"),
                row.time_s,
                p.shot.time_s,
                p.line
            )));
        }
        if let Some(k) = (0..VOLTAGE_COLUMNS).find(|&k| p.shot.volts[k] != volts[k]) {
            return Err(header.error(format!(
                "{}: shot {shot_no} of session '{session}' has {} V here but {} V on line {}",
                header.at(line, &format!("v{}", k + 1)),
                volts[k],
                p.shot.volts[k],
                p.line
            )));
        }
        p.shot.points.push(point);
        Ok(())
    }

    /// The sessions in order of first appearance, shots sorted by number; time must not go
    /// backwards.
    fn sessions(self, header: &Header) -> Result<Vec<Session>> {
        let mut by_session: HashMap<String, Vec<Pending>> = HashMap::new();
        for ((name, _), p) in self.shots {
            by_session.entry(name).or_default().push(p);
        }
        let mut sessions = Vec::with_capacity(self.session_order.len());
        for name in self.session_order {
            let mut list = by_session.remove(&name).unwrap_or_default();
            list.sort_by_key(|p| p.shot.shot);
            if let Some(w) = list.windows(2).find(|w| w[1].shot.time_s < w[0].shot.time_s) {
                let (a, b) = (&w[0].shot, &w[1].shot);
                return Err(header.error(format!(
                    "{}: time goes backwards in session '{name}': shot {} at {} s after shot {} at {} s",
                    header.at(w[1].line, "time_s"),
                    b.shot,
                    b.time_s,
                    a.shot,
                    a.time_s
                )));
            }
            sessions.push(Session { name, shots: list.into_iter().map(|p| p.shot).collect() });
        }
        Ok(sessions)
    }
}

/// Writes measurements in the file format (mm, with `sigma_mm` when every point has one).
pub fn write(m: &Measurements) -> String {
    let all_sigma = m.shots().all(|(_, s)| s.points.iter().all(|p| p.sigma.is_some()));
    let mut out = csv::WriterBuilder::new().terminator(csv::Terminator::Any(b'\n')).from_writer(Vec::new());
    let mut fields: Vec<String> = REQUIRED.iter().map(|s| s.to_string()).collect();
    if all_sigma {
        fields.push("sigma_mm".into());
    }
    // Writing into a Vec cannot fail.
    let _ = out.write_record(&fields);
    for session in &m.sessions {
        for shot in &session.shots {
            for p in &shot.points {
                fields.clear();
                fields.extend([session.name.clone(), shot.shot.to_string(), shot.time_s.to_string()]);
                fields.extend(shot.volts.iter().map(f64::to_string));
                fields.extend([format!("{:.5}", p.x * 1e3), format!("{:.5}", p.y * 1e3)]);
                if all_sigma {
                    fields.push((p.sigma.unwrap_or(0.0) * 1e3).to_string());
                }
                let _ = out.write_record(&fields);
            }
        }
    }
    String::from_utf8(out.into_inner().unwrap_or_default()).unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::*;

    const HEADER: &str = "session,shot,time_s,v1,v2,v3,v4,v5,x_mm,y_mm";

    #[test]
    fn reads_sessions_shots_and_points_in_si() {
        let text = format!(
            "\u{feff}{HEADER},sigma_mm,camera_id\nA,1,0.5,0,0,-500,0,0,0,0,0.3,c1\nA,1,0.5,0,0,-500,0,0,100,2.5,0.3,c1\n\
             \n   \nA,2,3,10,0,0,0,0,0,0.1,,c1\n\"B,2\",1,0,0,0,0,0,0,5,0,0.2,c1\r\n"
        );
        let m = parse(&text, "t.csv").unwrap();
        assert_eq!(m.sessions.len(), 2);
        assert_eq!(m.sessions[1].name, "B,2");
        assert_eq!(m.shot_count(), 3);
        assert_eq!(m.point_count(), 4);
        let p = m.sessions[0].shots[0].points[1];
        assert!((p.x - 0.1).abs() < 1e-12 && (p.y - 0.0025).abs() < 1e-12 && p.sigma == Some(0.0003));
        assert_eq!(m.sessions[0].shots[1].points[0].sigma, None);
        assert_eq!(m.warnings.len(), 1, "{:?}", m.warnings);
        assert!(m.warnings[0].contains("column 12: unknown column 'camera_id'"), "{:?}", m.warnings);
    }

    fn err(text: &str) -> String {
        parse(text, "bad.csv").unwrap_err().to_string()
    }

    #[test]
    fn errors_name_file_line_and_column() {
        let e = err("session,shot,time_s,v1,v2,v3,v4,x_mm,y_mm\nA,1,0,0,0,0,0,0,0\n");
        assert!(e.contains("bad.csv") && e.contains("'v5' is missing"), "{e}");
        let e = err(&format!("{HEADER}\nA,1,0,0,0,zero,0,0,0,0\n"));
        assert!(e.contains("line 2, column 6 (v3): 'zero' is not a number"), "{e}");
        let e = err(&format!("{HEADER}\nA,1,0,0,0,0,0,0,0,0\nA,1,0,0,0,5,0,0,1,0\n"));
        assert!(e.contains("line 3, column 6 (v3)") && e.contains("5 V here but 0 V on line 2"), "{e}");
        let e = err(&format!("{HEADER}\nA,1,0,0,0,0,0,0,0,0\nA,1,2,0,0,0,0,0,1,0\n"));
        assert!(e.contains("line 3, column 3 (time_s)") && e.contains("time 2 here but 0 on line 2"), "{e}");
        let e = err(&format!("{HEADER}\nA,1,5,0,0,0,0,0,0,0\nA,2,4,0,0,0,0,0,0,0\n"));
        assert!(e.contains("backwards") && e.contains("line 3, column 3 (time_s)"), "{e}");
        let e = err(&format!("{HEADER}\nA,1.5,0,0,0,0,0,0,0,0\n"));
        assert!(e.contains("line 2, column 2 (shot): '1.5' is not an integer"), "{e}");
        let e = err(&format!("{HEADER}\nA,1,0,0,0,0,0\n"));
        assert!(e.contains("line 2") && e.contains("7 fields, the header has 10"), "{e}");
        let e = err(&format!("{HEADER}\nA,1,0,0,0,0,0,0,NaN,0\n"));
        assert!(e.contains("line 2, column 9 (x_mm): NaN is not finite"), "{e}");
        let e = err(&format!("{HEADER},sigma_mm\nA,1,0,0,0,0,0,0,0,0,-1\n"));
        assert!(e.contains("column 11 (sigma_mm): must be positive"), "{e}");
        let e = err(&format!("{HEADER},sigma_mm\nA,1,0,0,0,0,0,0,0,0,x\n"));
        assert!(e.contains("column 11 (sigma_mm): 'x' is not a number"), "{e}");
        let e = err(&format!("{HEADER}\n,1,0,0,0,0,0,0,0,0\n"));
        assert!(e.contains("line 2, column 1 (session): empty"), "{e}");
        assert!(err("").contains("empty"));
        assert!(err(HEADER).contains("no data rows"));
        assert!(
            err(&format!("{HEADER},x_mm\nA,1,0,0,0,0,0,0,0,0,0\n")).contains("column 11: column 'x_mm' appears twice")
        );
        let e = err(&format!("{HEADER}\n\"A,1,0,0,0,0,0,0,0,0\n"));
        assert!(e.contains("line 2: a quoted field is not closed"), "{e}");
    }

    #[test]
    fn other_separators_are_named() {
        for (sep, name) in [(";", "';' (semicolons)"), ("\t", "tabs"), ("|", "'|' (bars)")] {
            let text = format!("{}\n{}\n", HEADER.replace(',', sep), "A,1,0,0,0,0,0,0,0,0".replace(',', sep));
            let e = err(&text);
            assert!(e.contains("bad.csv") && e.contains("line 1") && e.contains(name), "{e}");
            assert!(!e.contains("'v1'"), "{e}");
        }
        // A header that merely lacks a column still says which.
        let e = err("session;note,shot,time_s,v1,v2,v3,v4,v5,x_mm\nA,1,0,0,0,0,0,0,0,0\n");
        assert!(e.contains("'session' is missing"), "{e}");
    }

    #[test]
    fn written_files_read_back_and_keep_their_bytes() {
        let text = format!(
            "{HEADER},sigma_mm\nA,1,0.5,0,0,-500,0,0,0.00000,0.10000,0.3\n\"B,\"\"2\"\"\",1,0,1.25,0,0,0,0,5.00000,0.00000,0.2\n"
        );
        let m = parse(&text, "t.csv").unwrap();
        assert_eq!(m.sessions[1].name, "B,\"2\"");
        assert_eq!(write(&m), text);
        assert_eq!(parse(&write(&m), "again.csv").unwrap(), m);
    }
}
