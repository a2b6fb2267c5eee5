//! Small self-contained SVG charts for the diagnosis report: line/point charts with axes, a
//! diverging heatmap and a bar chart. Plain strings, no dependencies, robust to NaN.

use std::fmt::Write;

/// A series of a chart.
pub struct Series<'a> {
    /// Points `(x, y)`.
    pub points: &'a [(f64, f64)],
    /// SVG colour.
    pub color: &'a str,
    /// Draw as dots (true) or a line.
    pub dots: bool,
    /// Legend label (empty: none).
    pub label: &'a str,
}

const W: f64 = 420.0;
const H: f64 = 240.0;
const M: (f64, f64, f64, f64) = (52.0, 14.0, 30.0, 36.0); // left, right, top, bottom

fn range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) =
        values.filter(|v| v.is_finite()).fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    if hi - lo < 1e-12 {
        return (lo - 0.5, hi + 0.5);
    }
    let pad = 0.04 * (hi - lo);
    (lo - pad, hi + pad)
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;")
}

/// A chart of `series` with axis labels.
pub fn chart(title: &str, x_label: &str, y_label: &str, series: &[Series]) -> String {
    let (x0, x1) = range(series.iter().flat_map(|s| s.points.iter().map(|p| p.0)));
    let (y0, y1) = range(series.iter().flat_map(|s| s.points.iter().map(|p| p.1)));
    let px = |x: f64| M.0 + (x - x0) / (x1 - x0) * (W - M.0 - M.1);
    let py = |y: f64| H - M.3 - (y - y0) / (y1 - y0) * (H - M.2 - M.3);
    let mut s = format!(
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{W}" height="{H}" viewBox="0 0 {W} {H}" font-family="sans-serif" font-size="10">"#
    );
    let _ = write!(s, r#"<text x="{}" y="16" font-size="12" font-weight="bold">{}</text>"#, M.0, esc(title));
    let _ = write!(
        s,
        r##"<rect x="{}" y="{}" width="{}" height="{}" fill="none" stroke="#999"/>"##,
        M.0,
        M.2,
        W - M.0 - M.1,
        H - M.2 - M.3
    );
    for k in 0..=4 {
        let (fx, fy) = (x0 + (x1 - x0) * k as f64 / 4.0, y0 + (y1 - y0) * k as f64 / 4.0);
        let _ = write!(s, r#"<text x="{:.1}" y="{:.1}" text-anchor="middle">{:.3}</text>"#, px(fx), H - M.3 + 13.0, fx);
        let _ = write!(s, r#"<text x="{:.1}" y="{:.1}" text-anchor="end">{:.3}</text>"#, M.0 - 4.0, py(fy) + 3.0, fy);
    }
    axis_labels(&mut s, W, H, x_label, y_label);
    for (k, se) in series.iter().enumerate() {
        let finite: Vec<&(f64, f64)> = se.points.iter().filter(|p| p.0.is_finite() && p.1.is_finite()).collect();
        if se.dots {
            for p in finite {
                let _ = write!(s, r#"<circle cx="{:.1}" cy="{:.1}" r="1.6" fill="{}"/>"#, px(p.0), py(p.1), se.color);
            }
        } else if !finite.is_empty() {
            let pts: Vec<String> = finite.iter().map(|p| format!("{:.1},{:.1}", px(p.0), py(p.1))).collect();
            let _ = write!(
                s,
                r#"<polyline points="{}" fill="none" stroke="{}" stroke-width="1.5"/>"#,
                pts.join(" "),
                se.color
            );
        }
        if !se.label.is_empty() {
            let y = M.2 + 12.0 + 12.0 * k as f64;
            let _ = write!(
                s,
                r#"<text x="{:.1}" y="{y:.1}" fill="{}">{}</text>"#,
                W - M.1 - 120.0,
                se.color,
                esc(se.label)
            );
        }
    }
    s.push_str("</svg>");
    s
}

/// A diverging heatmap of `rows` (each a row of values), clipped at ±`clip`: blue below 0,
/// red above.
pub fn heatmap(title: &str, rows: &[Vec<f64>], clip: f64, x_label: &str, y_label: &str) -> String {
    let (w, h) = (W, H);
    let n = rows.len().max(1);
    let m = rows.iter().map(|r| r.len()).max().unwrap_or(1).max(1);
    let (cw, ch) = ((w - M.0 - M.1) / m as f64, (h - M.2 - M.3) / n as f64);
    let mut s = format!(
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}" font-family="sans-serif" font-size="10">"#
    );
    let _ = write!(s, r#"<text x="{}" y="16" font-size="12" font-weight="bold">{}</text>"#, M.0, esc(title));
    for (i, row) in rows.iter().enumerate() {
        for (j, v) in row.iter().enumerate() {
            let t = if v.is_finite() && clip > 0.0 { (v / clip).clamp(-1.0, 1.0) } else { 0.0 };
            let (r, g, b) = if t >= 0.0 {
                (255.0, 255.0 * (1.0 - t), 255.0 * (1.0 - t))
            } else {
                (255.0 * (1.0 + t), 255.0 * (1.0 + t), 255.0)
            };
            let _ = write!(
                s,
                r#"<rect x="{:.2}" y="{:.2}" width="{:.2}" height="{:.2}" fill="rgb({:.0},{:.0},{:.0})"/>"#,
                M.0 + j as f64 * cw,
                M.2 + i as f64 * ch,
                cw + 0.3,
                ch + 0.3,
                r,
                g,
                b
            );
        }
    }
    axis_labels(&mut s, w, h, x_label, y_label);
    let _ = write!(
        s,
        r#"<text x="{:.1}" y="{:.1}" text-anchor="end">±{:.3} mm</text>"#,
        w - M.1,
        h - M.3 + 13.0,
        clip * 1e3
    );
    s.push_str("</svg>");
    s
}

/// A bar chart of `(label, value)` with a horizontal reference line at `line` (e.g. the
/// noise floor).
pub fn bars(title: &str, bars: &[(String, f64)], line: f64, y_label: &str) -> String {
    let top = bars.iter().map(|b| b.1).chain([line]).filter(|v| v.is_finite()).fold(0.0f64, f64::max).max(1e-12) * 1.1;
    let n = bars.len().max(1) as f64;
    let bw = (W - M.0 - M.1) / n;
    let py = |v: f64| H - M.3 - v / top * (H - M.2 - M.3);
    let mut s = format!(
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{W}" height="{H}" viewBox="0 0 {W} {H}" font-family="sans-serif" font-size="10">"#
    );
    let _ = write!(s, r#"<text x="{}" y="16" font-size="12" font-weight="bold">{}</text>"#, M.0, esc(title));
    for (k, (label, v)) in bars.iter().enumerate() {
        let x = M.0 + k as f64 * bw;
        let v = if v.is_finite() { *v } else { 0.0 };
        let _ = write!(
            s,
            r##"<rect x="{:.1}" y="{:.1}" width="{:.1}" height="{:.1}" fill="#4a7ab0"/>"##,
            x + 0.15 * bw,
            py(v),
            0.7 * bw,
            H - M.3 - py(v)
        );
        let _ =
            write!(s, r#"<text x="{:.1}" y="{:.1}" text-anchor="middle">{:.3}</text>"#, x + 0.5 * bw, py(v) - 3.0, v);
        let _ = write!(
            s,
            r#"<text x="{:.1}" y="{:.1}" text-anchor="middle">{}</text>"#,
            x + 0.5 * bw,
            H - M.3 + 13.0,
            esc(label)
        );
    }
    let _ = write!(
        s,
        r##"<line x1="{}" x2="{}" y1="{:.1}" y2="{:.1}" stroke="#c33" stroke-dasharray="4 3"/>"##,
        M.0,
        W - M.1,
        py(line),
        py(line)
    );
    let _ = write!(
        s,
        r##"<text x="{:.1}" y="{:.1}" fill="#c33" text-anchor="end">noise floor</text>"##,
        W - M.1,
        py(line) - 3.0
    );
    let _ = write!(
        s,
        r#"<text x="12" y="{:.1}" transform="rotate(-90 12 {:.1})" text-anchor="middle">{}</text>"#,
        0.5 * H,
        0.5 * H,
        esc(y_label)
    );
    s.push_str("</svg>");
    s
}

/// Writes the x label under and the y label (rotated) left of a `w` × `h` plot.
fn axis_labels(s: &mut String, w: f64, h: f64, x_label: &str, y_label: &str) {
    let _ = write!(
        s,
        r#"<text x="{:.1}" y="{}" text-anchor="middle">{}</text>"#,
        0.5 * (M.0 + w - M.1),
        h - 4.0,
        esc(x_label)
    );
    let _ = write!(
        s,
        r#"<text x="12" y="{:.1}" transform="rotate(-90 12 {:.1})" text-anchor="middle">{}</text>"#,
        0.5 * h,
        0.5 * h,
        esc(y_label)
    );
}
