//! The measurement CSV reader (`../shared/data/FORMAT.md`): UTF-8, a header row, commas,
//! one row per measured point. Every error names the file, the line and the column.
//!
//! Required columns: `session`, `shot`, `time_s`, `v1`…`v5`, `x_mm`, `y_mm`; optional:
//! `sigma_mm`, `temperature_c`. Unknown extra columns are ignored with a warning. Rows of one
//! shot (same `session` and `shot`) must agree on time and voltages; time must not go
//! backwards inside a session. Fields may be double-quoted (`"a,b"`, `""` for a quote).

use super::{Measurements, Point, Session, Shot};
use crate::error::{Error, Result};
use std::collections::HashMap;
use std::path::Path;

/// Number of voltage columns (`v1`…`v5`).
pub const VOLTAGE_COLUMNS: usize = 5;

/// Reads a measurement file.
pub fn read_file(path: &Path) -> Result<Measurements> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::file(path.display(), format!("cannot read: {e}")))?;
    parse(&text, &path.display().to_string())
}

/// Splits one CSV line into fields (commas, optional double quotes).
fn fields(line: &str) -> std::result::Result<Vec<String>, String> {
    let mut out = Vec::new();
    let mut cur = String::new();
    let mut chars = line.chars().peekable();
    let mut quoted = false;
    let mut at_start = true;
    while let Some(c) = chars.next() {
        match (quoted, c) {
            (false, '"') if at_start => {
                quoted = true;
                at_start = false;
            }
            (true, '"') => {
                if chars.peek() == Some(&'"') {
                    chars.next();
                    cur.push('"');
                } else {
                    quoted = false;
                }
            }
            (false, ',') => {
                out.push(std::mem::take(&mut cur));
                at_start = true;
            }
            (_, c) => {
                cur.push(c);
                if !c.is_whitespace() {
                    at_start = false;
                }
            }
        }
    }
    if quoted {
        return Err("a quoted field is not closed".into());
    }
    out.push(cur);
    Ok(out.into_iter().map(|f| f.trim().to_string()).collect())
}

/// Where the columns are.
struct Columns {
    session: usize,
    shot: usize,
    time: usize,
    volts: [usize; VOLTAGE_COLUMNS],
    x: usize,
    y: usize,
    sigma: Option<usize>,
    temperature: Option<usize>,
    count: usize,
}

fn columns(header: &[String], path: &str, warnings: &mut Vec<String>) -> Result<Columns> {
    let mut index: HashMap<&str, usize> = HashMap::new();
    for (i, name) in header.iter().enumerate() {
        let name = name.trim_start_matches('\u{feff}');
        if index.insert(name, i).is_some() {
            return Err(Error::file(path, format!("line 1, column {}: column '{name}' appears twice", i + 1)));
        }
    }
    let need = |name: &str| {
        index
            .get(name)
            .copied()
            .ok_or_else(|| Error::file(path, format!("line 1: the required column '{name}' is missing")))
    };
    let mut volts = [0; VOLTAGE_COLUMNS];
    for (k, v) in volts.iter_mut().enumerate() {
        *v = need(&format!("v{}", k + 1))?;
    }
    let known =
        ["session", "shot", "time_s", "v1", "v2", "v3", "v4", "v5", "x_mm", "y_mm", "sigma_mm", "temperature_c"];
    for (i, name) in header.iter().enumerate() {
        let name = name.trim_start_matches('\u{feff}');
        if !known.contains(&name) {
            warnings.push(format!("{path}: line 1, column {}: unknown column '{name}' ignored", i + 1));
        }
    }
    Ok(Columns {
        session: need("session")?,
        shot: need("shot")?,
        time: need("time_s")?,
        volts,
        x: need("x_mm")?,
        y: need("y_mm")?,
        sigma: index.get("sigma_mm").copied(),
        temperature: index.get("temperature_c").copied(),
        count: header.len(),
    })
}

/// A shot being collected, with the line it was first seen on.
struct Pending {
    shot: Shot,
    line: usize,
}

/// Parses measurement CSV text; `path` names it in errors.
pub fn parse(text: &str, path: &str) -> Result<Measurements> {
    let mut warnings = Vec::new();
    let mut lines = text.lines().enumerate().filter(|(_, l)| !l.trim().is_empty());
    let (_, header_line) = lines.next().ok_or_else(|| Error::file(path, "is empty: no header row"))?;
    let header = fields(header_line).map_err(|e| Error::file(path, format!("line 1: {e}")))?;
    let cols = columns(&header, path, &mut warnings)?;
    let mut session_order: Vec<String> = Vec::new();
    let mut shots: HashMap<(String, i64), Pending> = HashMap::new();
    let mut rows = 0usize;
    for (i, line) in lines {
        let line_no = i + 1;
        let f = fields(line).map_err(|e| Error::file(path, format!("line {line_no}: {e}")))?;
        if f.len() != cols.count {
            return Err(Error::file(
                path,
                format!("line {line_no}: {} fields, the header has {}", f.len(), cols.count),
            ));
        }
        let number = |c: usize| -> Result<f64> {
            let v: f64 = f[c].parse().map_err(|_| {
                Error::file(
                    path,
                    format!("line {line_no}, column {} ({}): '{}' is not a number", c + 1, header[c], f[c]),
                )
            })?;
            if !v.is_finite() {
                return Err(Error::file(
                    path,
                    format!("line {line_no}, column {} ({}): {v} is not finite", c + 1, header[c]),
                ));
            }
            Ok(v)
        };
        let optional = |c: Option<usize>| -> Result<Option<f64>> {
            match c {
                Some(c) if !f[c].is_empty() => number(c).map(Some),
                _ => Ok(None),
            }
        };
        let session = f[cols.session].clone();
        if session.is_empty() {
            return Err(Error::file(path, format!("line {line_no}, column {} (session): empty", cols.session + 1)));
        }
        let shot_no: i64 = f[cols.shot].parse().map_err(|_| {
            Error::file(
                path,
                format!("line {line_no}, column {} (shot): '{}' is not an integer", cols.shot + 1, f[cols.shot]),
            )
        })?;
        let time_s = number(cols.time)?;
        let volts: Vec<f64> = cols.volts.iter().map(|&c| number(c)).collect::<Result<_>>()?;
        let sigma = optional(cols.sigma)?.map(|s| s * 1e-3);
        if let Some(s) = sigma {
            if s <= 0.0 {
                let c = cols.sigma.unwrap_or(0);
                return Err(Error::file(
                    path,
                    format!("line {line_no}, column {} (sigma_mm): must be positive", c + 1),
                ));
            }
        }
        let point = Point { x: number(cols.x)? * 1e-3, y: number(cols.y)? * 1e-3, sigma };
        let temperature_c = optional(cols.temperature)?;
        if !session_order.contains(&session) {
            session_order.push(session.clone());
        }
        match shots.get_mut(&(session.clone(), shot_no)) {
            Some(p) => {
                if p.shot.time_s != time_s {
                    return Err(Error::file(
                        path,
                        format!(
                            "line {line_no}, column {} (time_s): shot {shot_no} of session '{session}' has time {time_s} here but {} on line {}",
                            cols.time + 1, p.shot.time_s, p.line
                        ),
                    ));
                }
                if let Some(k) = (0..VOLTAGE_COLUMNS).find(|&k| p.shot.volts[k] != volts[k]) {
                    return Err(Error::file(
                        path,
                        format!(
                            "line {line_no}, column {} (v{}): shot {shot_no} of session '{session}' has {} V here but {} V on line {}",
                            cols.volts[k] + 1, k + 1, volts[k], p.shot.volts[k], p.line
                        ),
                    ));
                }
                p.shot.points.push(point);
            }
            None => {
                let shot = Shot { shot: shot_no, time_s, volts, temperature_c, points: vec![point] };
                shots.insert((session.clone(), shot_no), Pending { shot, line: line_no });
            }
        }
        rows += 1;
    }
    if rows == 0 {
        return Err(Error::file(path, "has a header but no data rows"));
    }
    let mut by_session: HashMap<String, Vec<Pending>> = HashMap::new();
    for ((name, _), p) in shots {
        by_session.entry(name).or_default().push(p);
    }
    let mut sessions = Vec::with_capacity(session_order.len());
    for name in session_order {
        let mut list = by_session.remove(&name).unwrap_or_default();
        list.sort_by_key(|p| p.shot.shot);
        for w in list.windows(2) {
            if w[1].shot.time_s < w[0].shot.time_s {
                return Err(Error::file(
                    path,
                    format!(
                        "line {}, column {} (time_s): time goes backwards in session '{name}': shot {} at {} s after shot {} at {} s",
                        w[1].line,
                        cols.time + 1,
                        w[1].shot.shot,
                        w[1].shot.time_s,
                        w[0].shot.shot,
                        w[0].shot.time_s
                    ),
                ));
            }
        }
        sessions.push(Session { name, shots: list.into_iter().map(|p| p.shot).collect() });
    }
    Ok(Measurements { sessions, warnings })
}

/// Writes measurements in the file format (mm, with `sigma_mm` when every point has one).
pub fn write(m: &Measurements) -> String {
    let all_sigma = m.shots().all(|(_, s)| s.points.iter().all(|p| p.sigma.is_some()));
    let mut out = String::from("session,shot,time_s,v1,v2,v3,v4,v5,x_mm,y_mm");
    if all_sigma {
        out.push_str(",sigma_mm");
    }
    out.push('\n');
    for session in &m.sessions {
        let name = if session.name.contains([',', '"']) {
            format!("\"{}\"", session.name.replace('"', "\"\""))
        } else {
            session.name.clone()
        };
        for shot in &session.shots {
            let volts: Vec<String> = shot.volts.iter().map(|v| format!("{v}")).collect();
            for p in &shot.points {
                out.push_str(&format!(
                    "{name},{},{},{},{:.5},{:.5}",
                    shot.shot,
                    shot.time_s,
                    volts.join(","),
                    p.x * 1e3,
                    p.y * 1e3
                ));
                if all_sigma {
                    out.push_str(&format!(",{}", p.sigma.unwrap_or(0.0) * 1e3));
                }
                out.push('\n');
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    const HEADER: &str = "session,shot,time_s,v1,v2,v3,v4,v5,x_mm,y_mm";

    #[test]
    fn reads_sessions_shots_and_points_in_si() {
        let text = format!(
            "{HEADER},sigma_mm,camera_id\nA,1,0.5,0,0,-500,0,0,0,0,0.3,c1\nA,1,0.5,0,0,-500,0,0,100,2.5,0.3,c1\n\
             A,2,3,10,0,0,0,0,0,0.1,,c1\n\"B,2\",1,0,0,0,0,0,0,5,0,0.2,c1\n"
        );
        let m = parse(&text, "t.csv").unwrap();
        assert_eq!(m.sessions.len(), 2);
        assert_eq!(m.sessions[1].name, "B,2");
        assert_eq!(m.shot_count(), 3);
        assert_eq!(m.point_count(), 4);
        let p = m.sessions[0].shots[0].points[1];
        assert!((p.x - 0.1).abs() < 1e-12 && (p.y - 0.0025).abs() < 1e-12 && p.sigma == Some(0.0003));
        assert_eq!(m.sessions[0].shots[1].points[0].sigma, None);
        assert!(m.warnings.iter().any(|w| w.contains("camera_id")), "{:?}", m.warnings);
    }

    fn err(text: &str) -> String {
        parse(text, "bad.csv").unwrap_err().to_string()
    }

    #[test]
    fn errors_name_file_line_and_column() {
        let e = err("session,shot,time_s,v1,v2,v3,v4,x_mm,y_mm\nA,1,0,0,0,0,0,0,0\n");
        assert!(e.contains("bad.csv") && e.contains("'v5' is missing"), "{e}");
        let e = err(&format!("{HEADER}\nA,1,0,0,0,zero,0,0,0,0\n"));
        assert!(e.contains("line 2") && e.contains("column 6 (v3)") && e.contains("'zero'"), "{e}");
        let e = err(&format!("{HEADER}\nA,1,0,0,0,0,0,0,0,0\nA,1,0,0,0,5,0,0,1,0\n"));
        assert!(e.contains("line 3") && e.contains("(v3)") && e.contains("line 2"), "{e}");
        let e = err(&format!("{HEADER}\nA,1,0,0,0,0,0,0,0,0\nA,1,2,0,0,0,0,0,1,0\n"));
        assert!(e.contains("line 3") && e.contains("time_s"), "{e}");
        let e = err(&format!("{HEADER}\nA,1,5,0,0,0,0,0,0,0\nA,2,4,0,0,0,0,0,0,0\n"));
        assert!(e.contains("backwards") && e.contains("line 3"), "{e}");
        let e = err(&format!("{HEADER}\nA,1.5,0,0,0,0,0,0,0,0\n"));
        assert!(e.contains("(shot)") && e.contains("integer"), "{e}");
        let e = err(&format!("{HEADER}\nA,1,0,0,0,0,0\n"));
        assert!(e.contains("line 2") && e.contains("7 fields"), "{e}");
        let e = err(&format!("{HEADER}\nA,1,0,0,0,0,0,0,NaN,0\n"));
        assert!(e.contains("x_mm") && e.contains("finite"), "{e}");
        assert!(err("").contains("empty"));
        assert!(err(HEADER).contains("no data rows"));
        assert!(err(&format!("{HEADER},x_mm\nA,1,0,0,0,0,0,0,0,0,0\n")).contains("twice"));
        assert!(err(&format!("{HEADER}\n\"A,1,0,0,0,0,0,0,0,0\n")).contains("not closed"));
    }
}
