//! The median, smallest and largest of a benchmark's repeated figures.

/// The middle of `values` in numeric order (the upper of the two middle ones for an even
/// count); NaN when empty.
pub(super) fn median(values: &[f64]) -> f64 {
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    v.get(v.len() / 2).copied().unwrap_or(f64::NAN)
}

/// (median, min, max) of `values`.
pub(super) fn median_min_max(values: &[f64]) -> (f64, f64, f64) {
    let min = values.iter().copied().fold(f64::INFINITY, f64::min);
    let max = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    (median(values), min, max)
}
