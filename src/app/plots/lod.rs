//! Level of detail for the plots against time: a 100 000-pose trial has far
//! more poses than a plot has pixel columns, so each curve is drawn through
//! the lowest and highest value of every column of the visible range (the
//! same picture as the whole curve, within a pixel), and the points are kept
//! until the data, the range or the width change.

/// The points of a curve to draw: `poses` (pose indices in time order) at
/// `t[p]`, `y(p)`, reduced to the first, the last, and the min and max of
/// each of `columns` columns over `range`, plus the nearest pose each side of
/// it (so the line leaves the plot's edge as the whole one would).
pub fn min_max_columns(
    poses: impl Iterator<Item = usize>,
    t: &[f64],
    y: impl Fn(usize) -> f64,
    range: (f64, f64),
    columns: usize,
) -> Vec<[f64; 2]> {
    let columns = columns.max(1);
    let (lo, hi) = range;
    let width = (hi - lo) / columns as f64;
    let mut out: Vec<[f64; 2]> = Vec::new();
    // The current column's (index, value) of its min and max.
    let mut column: Option<(usize, (usize, f64), (usize, f64))> = None;
    let mut before: Option<usize> = None;
    let mut after: Option<usize> = None;
    let mut first: Option<usize> = None;
    let mut last = None;
    let flush = |out: &mut Vec<[f64; 2]>, c: Option<(usize, (usize, f64), (usize, f64))>| {
        if let Some((_, min, max)) = c {
            let (a, b) = if min.0 <= max.0 { (min, max) } else { (max, min) };
            out.push([t[a.0], a.1]);
            if b.0 != a.0 {
                out.push([t[b.0], b.1]);
            }
        }
    };
    for p in poses {
        first.get_or_insert(p);
        last = Some(p);
        let (x, v) = (t[p], y(p));
        if !(x.is_finite() && v.is_finite()) {
            continue;
        }
        if x < lo {
            before = Some(p);
            continue;
        }
        if x > hi {
            after.get_or_insert(p);
            continue;
        }
        let c = if width > 0.0 { (((x - lo) / width) as usize).min(columns - 1) } else { 0 };
        match &mut column {
            Some((k, min, max)) if *k == c => {
                if v < min.1 {
                    *min = (p, v);
                }
                if v > max.1 {
                    *max = (p, v);
                }
            }
            _ => {
                flush(&mut out, column.take());
                column = Some((c, (p, v), (p, v)));
            }
        }
    }
    flush(&mut out, column);
    let point = |p: usize| [t[p], y(p)];
    // The first and last poses keep the plot's automatic bounds those of the whole trial.
    let mut edges_before: Vec<usize> = first.into_iter().chain(before).collect();
    edges_before.dedup();
    let mut edges_after: Vec<usize> = after.into_iter().chain(last).collect();
    edges_after.dedup();
    let mut all: Vec<[f64; 2]> = edges_before.into_iter().map(point).collect();
    all.append(&mut out);
    all.extend(edges_after.into_iter().map(point));
    all.dedup_by(|a, b| a == b);
    all.retain(|p| p[0].is_finite() && p[1].is_finite());
    all
}

/// The visible time range of a plot: its last bounds within the trial's
/// span, or the whole span on the plot's first frame or when they miss it.
pub fn visible_range(bounds: (f64, f64), span: (f64, f64), first_frame: bool) -> (f64, f64) {
    let (lo, hi) = (bounds.0.max(span.0), bounds.1.min(span.1));
    if first_frame || !(lo.is_finite() && hi.is_finite()) || hi <= lo {
        span
    } else {
        (lo, hi)
    }
}

/// What a plot's reduced points were computed for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LodKey {
    /// The calibration's revision and the app's trial revision.
    pub data: (u64, u64),
    pub range: (f64, f64),
    pub columns: usize,
}

/// A plot's reduced curves, kept while their key holds.
#[derive(Default)]
pub struct LodCache {
    key: Option<LodKey>,
    pub curves: Vec<Vec<[f64; 2]>>,
    /// Whether the plot has been drawn once (its bounds are then known).
    pub drawn: bool,
}

impl LodCache {
    /// The curves for `key`, built by `build` when it differs from the last one.
    pub fn get(&mut self, key: LodKey, build: impl FnOnce() -> Vec<Vec<[f64; 2]>>) -> &[Vec<[f64; 2]>] {
        if self.key != Some(key) {
            self.curves = build();
            self.key = Some(key);
        }
        &self.curves
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_long_curve_keeps_each_columns_extremes_and_its_ends() {
        let n = 100_000;
        let t: Vec<f64> = (0..n).map(|i| i as f64 * 0.01).collect();
        let y = |p: usize| (p as f64 * 0.001).sin() + if p == 54_321 { 5.0 } else { 0.0 };
        let pts = min_max_columns(0..n, &t, y, (0.0, t[n - 1]), 400);
        assert!(pts.len() <= 2 * 400 + 2, "{}", pts.len());
        // A one-pose spike survives, and so do both ends.
        assert!(pts.iter().any(|p| (p[1] - y(54_321)).abs() < 1e-12));
        assert_eq!(pts[0], [0.0, y(0)]);
        assert_eq!(*pts.last().unwrap(), [t[n - 1], y(n - 1)]);
        // In time order, so the line is drawn left to right.
        assert!(pts.windows(2).all(|w| w[0][0] < w[1][0]));
        // The extremes of the whole curve are those of the reduced one.
        let max = (0..n).map(y).fold(f64::MIN, f64::max);
        let min = (0..n).map(y).fold(f64::MAX, f64::min);
        assert_eq!(pts.iter().map(|p| p[1]).fold(f64::MIN, f64::max), max);
        assert_eq!(pts.iter().map(|p| p[1]).fold(f64::MAX, f64::min), min);
    }

    #[test]
    fn a_zoomed_range_keeps_the_neighbours_and_a_short_curve_stays_whole() {
        let t: Vec<f64> = (0..1000).map(|i| i as f64).collect();
        let pts = min_max_columns(0..1000, &t, |p| p as f64, (100.5, 200.5), 1000);
        // Poses 101..=200 whole, their neighbours 100 and 201, and the ends.
        assert_eq!(pts.len(), 100 + 2 + 2);
        assert_eq!((pts[1][0], pts[2][0], pts[pts.len() - 2][0]), (100.0, 101.0, 201.0));
        let short = min_max_columns(0..5, &t, |p| p as f64, (0.0, 4.0), 800);
        assert_eq!(short.len(), 5);
        // Non-finite values are left out, never drawn.
        let gaps = min_max_columns(0..5, &t, |p| if p == 2 { f64::NAN } else { 1.0 }, (0.0, 4.0), 800);
        assert!(gaps.iter().all(|p| p[1].is_finite()) && gaps.len() == 4);
    }

    #[test]
    fn the_first_frame_and_a_range_off_the_trial_show_the_whole_span() {
        assert_eq!(visible_range((-1.0, 1.0), (0.0, 60.0), true), (0.0, 60.0));
        assert_eq!(visible_range((70.0, 80.0), (0.0, 60.0), false), (0.0, 60.0));
        assert_eq!(visible_range((10.0, 20.0), (0.0, 60.0), false), (10.0, 20.0));
        assert_eq!(visible_range((-5.0, 20.0), (0.0, 60.0), false), (0.0, 20.0));
    }
}
