//! Markup: XML escaping, pixel numbers, text width estimates and the element writer.

use crate::render::clip::P;
use std::fmt::{self, Write as _};

/// Escapes text for XML and HTML: markup characters and non-ASCII become references,
/// control characters become spaces.
pub(super) fn esc(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c if c.is_ascii_control() => out.push(' '),
            '\u{FFFE}' | '\u{FFFF}' => out.push('?'),
            c if c.is_ascii() => out.push(c),
            c => {
                let _ = write!(out, "&#{};", c as u32);
            }
        }
    }
    out
}

/// Estimated width (px) of `s` in a sans-serif font of `size` px.
pub(super) fn text_w(s: &str, size: f64) -> f64 {
    s.chars().count() as f64 * size * 0.56
}

/// `s` cut to fit `max_px` at `size` px, with an ellipsis if cut.
pub(super) fn fit_text(s: &str, max_px: f64, size: f64) -> String {
    let n = (max_px / (size * 0.56)).floor().max(1.0) as usize;
    if s.chars().count() <= n {
        s.to_string()
    } else {
        s.chars().take(n - 1).chain(['\u{2026}']).collect()
    }
}

/// A pixel number: two decimals, never NaN.
pub(super) struct N(pub(super) f64);

impl fmt::Display for N {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let v = if self.0.is_finite() { (self.0 * 100.0).round() / 100.0 } else { 0.0 };
        if v == 0.0 {
            f.write_str("0")
        } else {
            write!(f, "{v}")
        }
    }
}

/// The document being written, with one helper per element kind.
pub(super) struct Svg(pub(super) String);

impl Svg {
    /// One line of literal markup.
    pub(super) fn raw(&mut self, s: &str) {
        self.0.push_str(s);
        self.0.push('\n');
    }

    /// `<name k="v"… extra/>`.
    pub(super) fn el(&mut self, name: &str, nums: &[(&str, f64)], extra: &str) {
        let _ = write!(self.0, "<{name}");
        for (k, v) in nums {
            let _ = write!(self.0, " {k}=\"{}\"", N(*v));
        }
        let _ = writeln!(self.0, " {extra}/>");
    }

    /// A straight line from `a` to `b`.
    pub(super) fn seg(&mut self, a: P, b: P, style: &str) {
        self.el("line", &[("x1", a.0), ("y1", a.1), ("x2", b.0), ("y2", b.1)], style);
    }

    /// A rectangle (negative sizes become 0).
    pub(super) fn rect(&mut self, x: f64, y: f64, w: f64, h: f64, style: &str) {
        self.el("rect", &[("x", x), ("y", y), ("width", w.max(0.0)), ("height", h.max(0.0))], style);
    }

    /// A `polyline` or `polygon` element.
    pub(super) fn poly(&mut self, name: &str, points: &[P], style: &str) {
        let _ = write!(self.0, "<{name} points=\"");
        for (i, p) in points.iter().enumerate() {
            let _ = write!(self.0, "{}{},{}", if i == 0 { "" } else { " " }, N(p.0), N(p.1));
        }
        let _ = writeln!(self.0, "\" {style}/>");
    }

    /// A text element; `extra` holds further attributes, each with a leading space.
    pub(super) fn text(&mut self, (x, y): P, size: f64, fill: &str, anchor: &str, extra: &str, text: &str) {
        let (x, y, s, t) = (N(x), N(y), N(size), esc(text));
        let _ = writeln!(
            self.0,
            r#"<text x="{x}" y="{y}" font-size="{s}" fill="{fill}" text-anchor="{anchor}"{extra}>{t}</text>"#
        );
    }
}
