//! Tolerances: how far a backend may be from the gold reference.
//!
//! Two knobs, as in vello's image tests: the largest per-channel difference a pixel may have,
//! and the number of pixels allowed over it. A backend declares a named default per
//! configuration and filter; a scene may *add* to it for one backend/path/format/filter, with
//! a reason that goes into the report. Limits are never loosened silently: every run logs its
//! measured error, so a limit well above what is measured can be tightened.

use meshcolors::{Filter, Path, SamplerInfo, TexelFormat};
use serde::Serialize;

/// Per-channel maximum difference, and the number of pixels allowed over it: a count, plus a
/// fraction of the pixels the run compares (so an allowance derived as "this share of the
/// surface may differ" holds for any image size or coverage, and never reaches every pixel).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct Tolerance {
    /// The largest absolute difference of any channel (RGBA, linear) that still counts as
    /// equal.
    pub max_diff: f32,
    /// How many pixels may exceed `max_diff`, besides `fraction` of those compared.
    pub max_pixels: u32,
    /// The share of the pixels compared that may exceed `max_diff`, in `[0, 1)`.
    pub fraction: f32,
}

impl Tolerance {
    /// Bit-exact: no difference, no pixel over.
    pub const EXACT: Tolerance = Tolerance {
        max_diff: 0.0,
        max_pixels: 0,
        fraction: 0.0,
    };

    /// A tolerance with a count of pixels allowed over it.
    pub const fn new(max_diff: f32, max_pixels: u32) -> Tolerance {
        Tolerance {
            max_diff,
            max_pixels,
            fraction: 0.0,
        }
    }

    /// A tolerance with a share of the pixels compared allowed over it.
    pub const fn share(max_diff: f32, fraction: f32) -> Tolerance {
        Tolerance {
            max_diff,
            max_pixels: 0,
            fraction,
        }
    }

    /// The pixels allowed over `max_diff` when `compared` pixels are compared:
    /// `max_pixels + ceil(fraction * compared)`.
    pub fn allowed(&self, compared: usize) -> usize {
        let share = (f64::from(self.fraction) * compared as f64).ceil();
        (self.max_pixels as usize).saturating_add(share as usize)
    }
}

impl core::ops::Add for Tolerance {
    type Output = Tolerance;
    fn add(self, o: Tolerance) -> Tolerance {
        Tolerance {
            max_diff: self.max_diff + o.max_diff,
            max_pixels: self.max_pixels.saturating_add(o.max_pixels),
            fraction: self.fraction + o.fraction,
        }
    }
}

/// The error bound of an exact filter in `f32` against the `f64` gold, for faces up to
/// resolution `max_resolution` and colors up to `max_abs` in magnitude (at least 1 is assumed).
///
/// Why this shape: the filter locates `x = R b1 / s` in `f32`, off by up to about 2 ulps of
/// `x < R`, so each of the two fractions is off by `2^-23 R`, times a color difference up to
/// `2 max_abs`; the interpolation and the trilinear blend add a few ulps of the color. Bound:
/// `2^-24 (4 R + 6) max_abs`. It is `8.0e-6` at `R = 32`, `|c| <= 1`.
pub fn exact_f32_bound(max_resolution: u32, max_abs: f32) -> f32 {
    let eps = f32::EPSILON / 2.0;
    eps * (4.0 * max_resolution as f32 + 6.0) * max_abs.max(1.0)
}

/// A backend's default tolerance for one configuration and filter, with a name that says
/// where it comes from.
#[derive(Debug, Clone, PartialEq)]
pub struct NamedTolerance {
    /// Why this much: `"f32 rounding"`, `"8-bit weights"`, ...
    pub name: &'static str,
    /// The limit.
    pub tolerance: Tolerance,
}

/// A scene's addition to a backend's default, for the runs it matches. `None` matches any.
#[derive(Debug, Clone, PartialEq)]
pub struct ToleranceOverride {
    /// The backend name ([`SamplerInfo::backend`]).
    pub backend: Option<&'static str>,
    /// The path.
    pub path: Option<Path>,
    /// The texel format; `Some(None)` matches only samplers without one.
    pub format: Option<Option<TexelFormat>>,
    /// The filter.
    pub filter: Option<Filter>,
    /// Added to the default.
    pub add: Tolerance,
    /// Why: printed in the report next to the limit.
    pub reason: String,
}

impl ToleranceOverride {
    /// Whether it applies to a run of `info` with `filter`.
    pub fn matches(&self, info: &SamplerInfo, filter: Filter) -> bool {
        self.backend.is_none_or(|b| b == info.backend)
            && self.path.is_none_or(|p| p == info.path)
            && self.format.is_none_or(|f| f == info.format)
            && self.filter.is_none_or(|f| f == filter)
    }
}

/// The tolerance a run is held to: the default plus every matching override.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AppliedTolerance {
    /// The default's name.
    pub name: String,
    /// The sum.
    #[serde(flatten)]
    pub tolerance: Tolerance,
    /// The reasons of the overrides that were added.
    pub reasons: Vec<String>,
}

impl AppliedTolerance {
    /// `default` plus the `overrides` that match `info` and `filter`.
    pub fn resolve(
        default: &NamedTolerance,
        overrides: &[ToleranceOverride],
        info: &SamplerInfo,
        filter: Filter,
    ) -> AppliedTolerance {
        let mut t = default.tolerance;
        let mut reasons = Vec::new();
        for o in overrides.iter().filter(|o| o.matches(info, filter)) {
            t = t + o.add;
            reasons.push(o.reason.clone());
        }
        AppliedTolerance {
            name: default.name.to_string(),
            tolerance: t,
            reasons,
        }
    }
}

/// The seed's hardware path on one scene, linear or trilinear, derived from the scene's colors
/// ([`crate::scene::HardwareBounds`]): the bilinear cell bound, or the clamped corrections'
/// where `unorm_clamp` (an `Rgba8Unorm` layout with the `Clamp` strategy), plus `quantisation`
/// (the backend's bound of texel and result rounding). No pixel allowance: the bound holds at
/// every pixel.
pub fn bilinear_cells(
    bounds: &crate::scene::HardwareBounds,
    unorm_clamp: bool,
    quantisation: f32,
) -> NamedTolerance {
    let (name, bound) = if unorm_clamp {
        (
            "this scene's bilinear cells and clamped corrections, derived from its colors \
             (max |c00 + c11 - c10 - c01| / 4, max clamp / 4), plus quantisation",
            bounds.cell.max(bounds.unorm_clamp),
        )
    } else {
        (
            "this scene's bilinear cells, derived from its colors \
             (max |c00 + c11 - c10 - c01| / 4), plus quantisation",
            bounds.cell,
        )
    };
    NamedTolerance {
        name,
        tolerance: Tolerance::new(bound + quantisation, 0),
    }
}
