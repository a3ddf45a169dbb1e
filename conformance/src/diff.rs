//! Comparing an image (or a list of samples) against the gold reference.

use glam::{DVec4, Vec4};
use meshcolors::Error;
use serde::Serialize;

use crate::Tolerance;

/// The measured difference of `actual` from `expected`.
///
/// Errors are absolute, per channel, over all four channels (RGBA, linear), in `f64` (the
/// gold's precision). A non-finite actual channel is an infinite error (a pixel over any
/// tolerance; `max_abs_error` is then `inf`, written as `null` in JSON).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DiffStats {
    /// The largest absolute error of any channel of any compared pixel.
    pub max_abs_error: f64,
    /// The largest absolute error per channel, R, G, B, A.
    pub max_abs_error_channel: [f64; 4],
    /// `sqrt(mean(error^2))` over every channel of every compared pixel; 0 when none.
    pub rms_error: f64,
    /// Pixels compared (not excluded).
    pub pixels_compared: usize,
    /// Compared pixels with some channel over the tolerance's `max_diff`.
    pub pixels_over: usize,
    /// The range of the expected values compared: per channel the largest minus the smallest
    /// value of any compared pixel, and of those the widest; 0 when none. A tolerance not below
    /// it passes any result within every channel's range, so it compares nothing (see
    /// [`crate::RunRecord::nothing_compared`]). Per channel, not pooled: colors in `[0, 0.1]`
    /// under an alpha of 1 have range 0.1, not 1.
    pub value_range: f64,
    /// Pixels excluded from the comparison (the silhouette allowance of a render run).
    pub pixels_excluded: usize,
    /// Excluded pixels that would have been over: reported, never failing.
    pub excluded_over: usize,
    /// Per pixel, whether it is over (excluded pixels included, for the mask image).
    #[serde(skip)]
    pub over: Vec<bool>,
    /// Per pixel, its largest channel error (for the mask image).
    #[serde(skip)]
    pub error: Vec<f64>,
}

impl DiffStats {
    /// Whether the run meets `tolerance`: at most [`Tolerance::allowed`] of the compared
    /// pixels over. This alone does not make a run pass: see [`DiffStats::nothing_compared`].
    pub fn passes(&self, tolerance: &Tolerance) -> bool {
        self.pixels_over <= tolerance.allowed(self.pixels_compared)
    }

    /// Why a comparison under `tolerance` could not have failed, if it could not: no pixel
    /// compared; a `max_diff` not below [`DiffStats::value_range`] (any result within the
    /// range of the expected values passes); or an allowance not below the pixels compared
    /// (every pixel may be wrong). `None` when the comparison tests something.
    pub fn nothing_compared(&self, tolerance: &Tolerance) -> Option<String> {
        if self.pixels_compared == 0 {
            return Some(
                "0 pixels compared: the view covers no pixel of the mesh (degenerate or \
                 out-of-view geometry)"
                    .into(),
            );
        }
        let max_diff = f64::from(tolerance.max_diff);
        if max_diff >= self.value_range {
            return Some(format!(
                "the tolerance {max_diff:e} is not below the value range {:e} of the {} pixels \
                 compared: any result within that range would pass",
                self.value_range, self.pixels_compared
            ));
        }
        let allowed = tolerance.allowed(self.pixels_compared);
        if allowed >= self.pixels_compared {
            return Some(format!(
                "{allowed} pixels are allowed over the tolerance, of {} compared: every pixel \
                 could be wrong",
                self.pixels_compared
            ));
        }
        None
    }
}

/// Compares `actual` with `expected` pixel by pixel, a pixel being over when any channel
/// differs by more than `max_diff`. Pixels where `exclude` is true are left out of the
/// statistics and counted separately.
///
/// Errors: [`Error::LengthMismatch`] when the lengths differ.
pub fn diff(
    expected: &[DVec4],
    actual: &[Vec4],
    max_diff: f32,
    exclude: Option<&[bool]>,
) -> Result<DiffStats, Error> {
    if actual.len() != expected.len() {
        return Err(Error::LengthMismatch {
            what: "actual image",
            expected: expected.len(),
            actual: actual.len(),
        });
    }
    if let Some(m) = exclude
        && m.len() != expected.len()
    {
        return Err(Error::LengthMismatch {
            what: "exclusion mask",
            expected: expected.len(),
            actual: m.len(),
        });
    }
    let limit = f64::from(max_diff);
    let mut s = DiffStats {
        max_abs_error: 0.0,
        max_abs_error_channel: [0.0; 4],
        rms_error: 0.0,
        pixels_compared: 0,
        pixels_over: 0,
        value_range: 0.0,
        pixels_excluded: 0,
        excluded_over: 0,
        over: vec![false; expected.len()],
        error: vec![0.0; expected.len()],
    };
    let mut sum_sq = 0.0f64;
    let (mut lo, mut hi) = ([f64::INFINITY; 4], [f64::NEG_INFINITY; 4]);
    for (n, (e, a)) in expected.iter().zip(actual).enumerate() {
        let d: [f64; 4] = core::array::from_fn(|c| {
            let av = f64::from(a[c]);
            if av.is_finite() {
                (av - e[c]).abs()
            } else {
                f64::INFINITY
            }
        });
        let m = d.iter().copied().fold(0.0, f64::max);
        let over = m > limit;
        s.over[n] = over;
        s.error[n] = m;
        if exclude.is_some_and(|x| x[n]) {
            s.pixels_excluded += 1;
            s.excluded_over += usize::from(over);
            continue;
        }
        s.pixels_compared += 1;
        s.pixels_over += usize::from(over);
        for c in 0..4 {
            lo[c] = lo[c].min(e[c]);
            hi[c] = hi[c].max(e[c]);
        }
        for (m, &dc) in s.max_abs_error_channel.iter_mut().zip(&d) {
            *m = m.max(dc);
            sum_sq += dc * dc;
        }
        s.max_abs_error = s.max_abs_error.max(m);
    }
    if s.pixels_compared > 0 {
        s.rms_error = (sum_sq / (4 * s.pixels_compared) as f64).sqrt();
        s.value_range = (0..4).map(|c| hi[c] - lo[c]).fold(0.0, f64::max);
    }
    Ok(s)
}
