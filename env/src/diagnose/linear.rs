//! Linear least squares on effect columns: the screening's one-step fits of [`super::select`].

/// The sum of squares over the points `keep` marks of `r` less `Σₖ coefficients[k] columns[k]`.
pub(crate) fn remaining_sse(columns: &[Vec<f64>], coefficients: &[f64], r: &[f64], keep: &[bool]) -> f64 {
    (0..r.len())
        .filter(|&i| keep[i])
        .map(|i| {
            let fit: f64 = columns.iter().zip(coefficients).map(|(c, b)| b * c[i]).sum();
            (r[i] - fit) * (r[i] - fit)
        })
        .sum()
}

/// Least squares of `r` on the columns over the points `keep` marks (all if `None`):
/// coefficients and the remaining sum of squares.
pub(crate) fn least_squares(columns: &[Vec<f64>], r: &[f64], keep: Option<&[bool]>) -> (Vec<f64>, f64) {
    let p = columns.len();
    let kept: Vec<usize> = (0..r.len()).filter(|&i| keep.is_none_or(|k| k[i])).collect();
    let dot = |a: &[f64], b: &[f64]| kept.iter().map(|&i| a[i] * b[i]).sum::<f64>();
    let mut a = vec![0.0; p * p];
    let mut b = vec![0.0; p];
    for i in 0..p {
        b[i] = dot(&columns[i], r);
        for j in 0..p {
            a[i * p + j] = dot(&columns[i], &columns[j]);
        }
        a[i * p + i] *= 1.0 + 1e-9;
    }
    let total = dot(r, r);
    if p == 0 || !crate::math::dense::solve_in_place(&mut a, &mut b, p) {
        return (vec![0.0; p], total);
    }
    let sse = kept
        .iter()
        .map(|&i| {
            let fit: f64 = (0..p).map(|k| b[k] * columns[k][i]).sum();
            (r[i] - fit) * (r[i] - fit)
        })
        .sum();
    (b, sse)
}
