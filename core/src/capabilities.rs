//! What a backend can do, and what a scene needs.

use alloc::format;
use alloc::vec::Vec;
use core::fmt;

use crate::{Error, Filter, Resolution};

/// Texel formats of the 2D texture layout (hardware path).
///
/// | format | [`TexelFormat::range`] | step |
/// |---|---|---|
/// | `Rgba8Unorm` | `[0, 1]` | 1/255 |
/// | `Rgba16Float` | `+-65504` | 11 significant bits |
/// | `Rgba32Float` | `+-f32::MAX` (every color the data model stores, `+-2^64`) | 24 bits |
///
/// A layout clamps what its format cannot hold to this range and counts it
/// ([`crate::layout::LayoutStats`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum TexelFormat {
    /// 8-bit unsigned normalised: `[0, 1]` only, quantised to 1/255.
    Rgba8Unorm,
    /// IEEE half floats: HDR up to 65504, 11 significant bits.
    Rgba16Float,
    /// IEEE single floats: HDR, 24 significant bits.
    Rgba32Float,
}

impl TexelFormat {
    /// All formats.
    pub const ALL: [TexelFormat; 3] = [
        TexelFormat::Rgba8Unorm,
        TexelFormat::Rgba16Float,
        TexelFormat::Rgba32Float,
    ];

    /// Bytes of one texel.
    pub const fn bytes_per_texel(self) -> u32 {
        match self {
            TexelFormat::Rgba8Unorm => 4,
            TexelFormat::Rgba16Float => 8,
            TexelFormat::Rgba32Float => 16,
        }
    }

    /// Whether values outside `[0, 1]` survive (within [`TexelFormat::range`]).
    pub const fn holds_hdr(self) -> bool {
        !matches!(self, TexelFormat::Rgba8Unorm)
    }

    /// The values a texel holds, `[lowest, highest]`; anything outside is clamped to it.
    pub const fn range(self) -> [f32; 2] {
        match self {
            TexelFormat::Rgba8Unorm => [0.0, 1.0],
            TexelFormat::Rgba16Float => [-crate::layout::F16_MAX, crate::layout::F16_MAX],
            TexelFormat::Rgba32Float => [f32::MIN, f32::MAX],
        }
    }

    /// The name, as wgpu spells it.
    pub const fn name(self) -> &'static str {
        match self {
            TexelFormat::Rgba8Unorm => "Rgba8Unorm",
            TexelFormat::Rgba16Float => "Rgba16Float",
            TexelFormat::Rgba32Float => "Rgba32Float",
        }
    }
}

impl fmt::Display for TexelFormat {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A set of [`Filter`]s.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Hash)]
pub struct FilterSet(u8);

impl FilterSet {
    /// No filter.
    pub const EMPTY: FilterSet = FilterSet(0);
    /// Every filter.
    pub const ALL: FilterSet = FilterSet(0b111);

    const fn bit(f: Filter) -> u8 {
        match f {
            Filter::Nearest => 1,
            Filter::Linear => 2,
            Filter::Trilinear => 4,
        }
    }

    /// The set holding `filters`.
    pub const fn of(filters: &[Filter]) -> FilterSet {
        let mut s = 0;
        let mut n = 0;
        while n < filters.len() {
            s |= Self::bit(filters[n]);
            n += 1;
        }
        FilterSet(s)
    }

    /// Whether `f` is in the set.
    pub const fn contains(self, f: Filter) -> bool {
        self.0 & Self::bit(f) != 0
    }

    /// Whether every filter of `other` is in the set.
    pub const fn contains_all(self, other: FilterSet) -> bool {
        self.0 & other.0 == other.0
    }

    /// The filters in the set, in the order nearest, linear, trilinear.
    pub fn iter(self) -> impl Iterator<Item = Filter> {
        Filter::ALL.into_iter().filter(move |&f| self.contains(f))
    }
}

/// The precision of a texture unit's filtering, as Vulkan reports it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct FilterPrecision {
    /// `subTexelPrecisionBits`: bits of the fractional texel position.
    pub sub_texel_bits: u8,
    /// `mipmapPrecisionBits`: bits of the blend between mip levels.
    pub mipmap_bits: u8,
}

impl Default for FilterPrecision {
    /// 8 and 8, what D3D requires and desktop GPUs report.
    fn default() -> Self {
        FilterPrecision {
            sub_texel_bits: 8,
            mipmap_bits: 8,
        }
    }
}

/// What a [`crate::Sampler`] can do, reported by the backend, never guessed.
#[derive(Debug, Clone, PartialEq)]
pub struct Capabilities {
    /// Filters it implements.
    pub filters: FilterSet,
    /// Texel formats it stores colors in; empty for a path that filters the shared storage
    /// directly (the exact software path).
    pub formats: Vec<TexelFormat>,
    /// Largest per-face resolution.
    pub max_resolution: Resolution,
    /// Largest number of faces.
    pub max_faces: u32,
    /// Whether it reads coarser levels (mipmaps).
    pub mips: bool,
    /// Whether values outside `[0, 1]` come back unclamped, within
    /// [`Capabilities::value_range`] (for `Rgba16Float`, `+-65504`).
    pub hdr: bool,
    /// Largest 2D texture dimension, for a path that builds textures; `None` otherwise.
    pub max_texture_dimension: Option<u32>,
    /// The texture unit's precision, for a path that uses one.
    pub precision: Option<FilterPrecision>,
}

/// What a scene needs from a sampler. A scene declares it; a backend that cannot meet it is
/// skipped with the reason [`Capabilities::check`] gives.
#[derive(Debug, Clone, PartialEq)]
pub struct Requirements {
    /// Filters the scene samples with.
    pub filters: FilterSet,
    /// Whether it reads coarser levels (minification, trilinear).
    pub mips: bool,
    /// Its largest per-face resolution.
    pub max_resolution: Resolution,
    /// Its number of faces.
    pub faces: u32,
    /// The range `[lowest, highest]` of its color channels, which must come back unclamped:
    /// [`Requirements::LDR`] (`[0, 1]`) for colors that fit 8-bit UNORM; anything wider is HDR
    /// and is checked against [`Capabilities::value_range`] (so `Rgba16Float` refuses a scene
    /// past `+-65504` instead of clamping it).
    pub values: [f32; 2],
}

/// The weakest scene: no filters, no coarser levels, `R = 1`, no faces, colors in `[0, 1]`
/// ([`Requirements::LDR`]); every sampler meets it. Add what a scene needs with the `with_`
/// methods, or take it from the colors with [`Requirements::for_colors`]:
///
/// ```
/// use meshcolors::{Filter, FilterSet, Requirements, Resolution};
/// let req = Requirements::default()
///     .with_filters(FilterSet::of(&[Filter::Linear]))
///     .with_max_resolution(Resolution::new(64).unwrap())
///     .with_faces(1000);
/// assert!(!req.mips && !req.hdr());
/// ```
impl Default for Requirements {
    fn default() -> Requirements {
        Requirements {
            filters: FilterSet::EMPTY,
            mips: false,
            max_resolution: Resolution::ONE,
            faces: 0,
            values: Requirements::LDR,
        }
    }
}

impl Requirements {
    /// The value range of colors in `[0, 1]`.
    pub const LDR: [f32; 2] = [0.0, 1.0];

    /// What sampling `colors` with `filters` needs: their face count, largest resolution and
    /// [`MeshColors::value_range`](crate::MeshColors::value_range); coarser levels only when
    /// `filters` has trilinear ([`Requirements::with_mips`] asks for them for nearest or linear
    /// at a level of detail past 0): a sampler of the finest level builds nothing more.
    pub fn for_colors(colors: &crate::MeshColors, filters: FilterSet) -> Requirements {
        let topo = colors.topology();
        let max_resolution = (0..topo.face_count())
            .map(|f| colors.resolution(f))
            .max()
            .unwrap_or(Resolution::ONE);
        Requirements {
            filters,
            mips: filters.contains(Filter::Trilinear),
            max_resolution,
            faces: topo.face_count(),
            values: colors.value_range(),
        }
    }

    /// The same requirements, reading coarser levels (minification, trilinear) or not.
    pub fn with_mips(self, mips: bool) -> Requirements {
        Requirements { mips, ..self }
    }

    /// The same requirements with these filters (mips are not implied: see
    /// [`Requirements::with_mips`]).
    pub fn with_filters(self, filters: FilterSet) -> Requirements {
        Requirements { filters, ..self }
    }

    /// The same requirements up to this per-face resolution.
    pub fn with_max_resolution(self, max_resolution: Resolution) -> Requirements {
        Requirements {
            max_resolution,
            ..self
        }
    }

    /// The same requirements for this many faces.
    pub fn with_faces(self, faces: u32) -> Requirements {
        Requirements { faces, ..self }
    }

    /// The same requirements with colors in `[lo, hi]` (see [`Requirements::values`]).
    pub fn with_values(self, values: [f32; 2]) -> Requirements {
        Requirements { values, ..self }
    }

    /// Whether [`Requirements::values`] reaches outside `[0, 1]`.
    pub fn hdr(&self) -> bool {
        !(self.values[0] >= 0.0 && self.values[1] <= 1.0)
    }
}

impl Capabilities {
    /// The values that come back unclamped, `[lowest, highest]`: `[0, 1]` without
    /// [`Capabilities::hdr`]; with it, the narrowest [`TexelFormat::range`] of
    /// [`Capabilities::formats`] within `+-`[`crate::limits::MAX_COLOR`] (what the data model
    /// stores; an exact path with no formats holds all of that). `Rgba16Float`: `+-65504`.
    pub fn value_range(&self) -> [f32; 2] {
        if !self.hdr {
            return [0.0, 1.0];
        }
        let m = crate::limits::MAX_COLOR;
        self.formats.iter().fold([-m, m], |[lo, hi], f| {
            let [a, b] = f.range();
            [lo.max(a), hi.min(b)]
        })
    }

    /// `Ok` when every value in `[lo, hi]` (a scene's color range, all channels) comes back
    /// unclamped, else [`Error::Unsupported`] naming the range and what the sampler holds.
    pub fn check_values(&self, lo: f32, hi: f32) -> Result<(), Error> {
        let [a, b] = self.value_range();
        // Written so that a NaN bound fails too.
        if lo >= a && hi <= b {
            return Ok(());
        }
        Err(Error::Unsupported(format!(
            "values in [{lo:e}, {hi:e}] (this sampler holds [{a:e}, {b:e}])"
        )))
    }

    /// `Ok` when `req` can be met, else [`Error::Unsupported`] naming the first thing missing.
    pub fn check(&self, req: &Requirements) -> Result<(), Error> {
        if !self.filters.contains_all(req.filters) {
            let missing: Vec<&str> = req
                .filters
                .iter()
                .filter(|f| !self.filters.contains(*f))
                .map(Filter::name)
                .collect();
            return Err(Error::Unsupported(format!("filters {missing:?}")));
        }
        if req.mips && !self.mips {
            return Err(Error::Unsupported("mip levels".into()));
        }
        if req.max_resolution > self.max_resolution {
            return Err(Error::Unsupported(format!(
                "resolution {} (maximum {})",
                req.max_resolution.get(),
                self.max_resolution.get()
            )));
        }
        if req.faces > self.max_faces {
            return Err(Error::Unsupported(format!(
                "{} faces (maximum {})",
                req.faces, self.max_faces
            )));
        }
        if req.hdr() && !self.hdr {
            return Err(Error::Unsupported(format!(
                "HDR values (the scene holds [{:e}, {:e}], outside [0, 1])",
                req.values[0], req.values[1]
            )));
        }
        self.check_values(req.values[0], req.values[1])
    }
}
