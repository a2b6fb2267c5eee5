//! Clipping in pixel space, so that far-away or huge coordinates never reach a document or
//! a rasteriser and lines keep their true direction up to the picture's edge. Used by the
//! SVG writer and the raster frames.

/// A point in pixels.
pub(crate) type P = (f64, f64);

/// A pixel rectangle.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Rect {
    /// Left edge.
    pub(crate) x0: f64,
    /// Top edge.
    pub(crate) y0: f64,
    /// Right edge.
    pub(crate) x1: f64,
    /// Bottom edge.
    pub(crate) y1: f64,
}

impl Rect {
    /// `true` if `p` is inside or on the edge.
    pub(crate) fn contains(&self, p: P) -> bool {
        p.0 >= self.x0 && p.0 <= self.x1 && p.1 >= self.y0 && p.1 <= self.y1
    }
}

/// Clips the segment `a`–`b` to `r` (Cohen–Sutherland). Each cut pins one coordinate to
/// the edge and interpolates the other from the opposite end, which is the nearer one when
/// only one end is far away, so a huge coordinate does not swamp the result.
pub(crate) fn clip_segment(mut a: P, mut b: P, r: &Rect) -> Option<(P, P)> {
    let code =
        |p: P| u8::from(p.0 < r.x0) | u8::from(p.0 > r.x1) << 1 | u8::from(p.1 < r.y0) << 2 | u8::from(p.1 > r.y1) << 3;
    for _ in 0..8 {
        let (ca, cb) = (code(a), code(b));
        if ca | cb == 0 {
            return Some((a, b));
        }
        if ca & cb != 0 {
            return None;
        }
        let (out, other, c) = if ca != 0 { (&mut a, b, ca) } else { (&mut b, a, cb) };
        *out = if c & 3 != 0 {
            let x = if c & 1 != 0 { r.x0 } else { r.x1 };
            (x, other.1 + (x - other.0) * ((out.1 - other.1) / (out.0 - other.0)))
        } else {
            let y = if c & 4 != 0 { r.y0 } else { r.y1 };
            (other.0 + (y - other.1) * ((out.0 - other.0) / (out.1 - other.1)), y)
        };
    }
    None
}

/// Clips a pixel polyline to `r`, returning the pieces inside.
pub(crate) fn clip_polyline(points: &[P], r: &Rect) -> Vec<Vec<P>> {
    let mut pieces: Vec<Vec<P>> = Vec::new();
    for w in points.windows(2) {
        if let Some((p, q)) = clip_segment(w[0], w[1], r) {
            match pieces.last_mut() {
                Some(piece) if piece.last() == Some(&p) => piece.push(q),
                _ => pieces.push(vec![p, q]),
            }
        }
    }
    pieces
}

/// Clips a pixel polygon to `r` (Sutherland–Hodgman).
pub(crate) fn clip_polygon(mut poly: Vec<P>, r: &Rect) -> Vec<P> {
    for edge in 0..4 {
        let inside = |p: P| [p.0 >= r.x0, p.0 <= r.x1, p.1 >= r.y0, p.1 <= r.y1][edge];
        // Where `a`–`b` crosses the edge, interpolated from the end inside it.
        let cross = |a: P, b: P| {
            let (i, o) = if inside(a) { (a, b) } else { (b, a) };
            match edge {
                0 | 1 => {
                    let x = if edge == 0 { r.x0 } else { r.x1 };
                    (x, i.1 + (x - i.0) * ((o.1 - i.1) / (o.0 - i.0)))
                }
                _ => {
                    let y = if edge == 2 { r.y0 } else { r.y1 };
                    (i.0 + (y - i.1) * ((o.0 - i.0) / (o.1 - i.1)), y)
                }
            }
        };
        let input = std::mem::take(&mut poly);
        let Some(&last) = input.last() else { return poly };
        let mut prev = last;
        for &cur in &input {
            if inside(prev) != inside(cur) {
                poly.push(cross(prev, cur));
            }
            if inside(cur) {
                poly.push(cur);
            }
            prev = cur;
        }
    }
    poly
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clipping_keeps_only_the_inside() {
        let r = Rect { x0: 0.0, y0: 0.0, x1: 10.0, y1: 10.0 };
        assert_eq!(clip_segment((-5.0, 5.0), (15.0, 5.0), &r), Some(((0.0, 5.0), (10.0, 5.0))));
        assert_eq!(clip_segment((-5.0, -5.0), (-1.0, 20.0), &r), None);
        let pieces = clip_polyline(&[(-1e24, 5.0), (5.0, 5.0), (5.0, 1e24), (6.0, 1e24), (6.0, 5.0)], &r);
        assert_eq!(pieces, vec![vec![(0.0, 5.0), (5.0, 5.0), (5.0, 10.0)], vec![(6.0, 10.0), (6.0, 5.0)]]);
        let poly = clip_polygon(vec![(-10.0, -10.0), (20.0, -10.0), (20.0, 20.0), (-10.0, 20.0)], &r);
        assert_eq!(poly.len(), 4);
        assert!(poly.iter().all(|&p| r.contains(p)));
        assert!(clip_polygon(vec![(20.0, 20.0), (30.0, 20.0), (30.0, 30.0)], &r).is_empty());
    }
}
