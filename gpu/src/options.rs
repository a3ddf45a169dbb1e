//! How a GPU sampler or renderer is built: path, format, layout options.

use alloc::format;

use meshcolors::TexelFormat;
use meshcolors::layout::{LayoutOptions, LevelPlacement, Packing, TextureLayout, UnormStrategy};
use meshcolors::{Error, Filter, MipChain, Path};

use crate::*;

/// How the hardware path lays the colors out (see [`meshcolors::layout`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct HardwareOptions {
    /// How faces share texel rectangles.
    pub packing: Packing,
    /// Where the mip levels go.
    pub placement: LevelPlacement,
    /// What `Rgba8Unorm` does with out-of-range corrections.
    pub unorm: UnormStrategy,
    /// Round the texture's width and height up to powers of two (within the device limit).
    /// The shader hands the texture unit `uv / size`, which the unit multiplies by `size`
    /// again: exact only for a power of two. Otherwise that round trip can move a coordinate
    /// by an ulp across a sub-texel rounding step or a texel edge (a different 8-bit weight,
    /// or a different nearest texel). Costs up to 4x the texture memory; the extra texels are
    /// zero and never read with a non-zero weight.
    pub pow2_extent: bool,
}

impl Default for HardwareOptions {
    /// The layout's defaults (paired, tight, clamp) and power-of-two extents.
    fn default() -> Self {
        let d = LayoutOptions::default();
        HardwareOptions {
            packing: d.packing,
            placement: d.placement,
            unorm: d.unorm,
            pow2_extent: true,
        }
    }
}

impl HardwareOptions {
    /// Builds the [`TextureLayout`] of `chain` with these options in `format`, for a device
    /// whose textures are at most `max_dimension` wide and high and `max_layers` layers deep.
    ///
    /// Errors: those of [`TextureLayout::build`], and [`Error::TooLarge`] (named `what`) when
    /// the layout has more pages than `max_layers`.
    pub fn build_layout(
        &self,
        chain: &MipChain,
        format: TexelFormat,
        max_dimension: u32,
        max_layers: u32,
        what: &'static str,
    ) -> Result<TextureLayout, Error> {
        let layout = TextureLayout::build(
            chain,
            LayoutOptions {
                packing: self.packing,
                placement: self.placement,
                format,
                unorm: self.unorm,
                max_dimension,
            },
        )?;
        let pages = layout.page_count();
        if pages > max_layers {
            return Err(Error::TooLarge {
                what,
                size: u64::from(pages),
                limit: u64::from(max_layers),
            });
        }
        Ok(layout)
    }

    /// A few words for a sampler's detail line: format, packing, placement and, for
    /// `Rgba8Unorm`, the UNORM strategy; `what` names the texture object ("texture", "image").
    pub fn describe(&self, format: TexelFormat, what: &str) -> alloc::string::String {
        let unorm = if format == TexelFormat::Rgba8Unorm {
            format!(", unorm {}", self.unorm.name())
        } else {
            alloc::string::String::new()
        };
        format!(
            "{format} {what}, {} packing, {} levels{unorm}",
            self.packing.name(),
            self.placement.name(),
        )
    }
}

/// Which path a GPU sampler or renderer takes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum GpuPath {
    /// Exact filtering in WGSL `f32` from storage buffers (the dense lattice).
    Exact,
    /// The core 2D texture layout in a texture of this format, filtered by the texture unit.
    Hardware(TexelFormat),
}

impl GpuPath {
    /// The core [`Path`].
    pub fn path(self) -> Path {
        match self {
            GpuPath::Exact => Path::Exact,
            GpuPath::Hardware(_) => Path::Hardware,
        }
    }

    /// The texel format of a hardware path.
    pub fn format(self) -> Option<TexelFormat> {
        match self {
            GpuPath::Exact => None,
            GpuPath::Hardware(f) => Some(f),
        }
    }
}

/// How to build a GPU sampler.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SamplerOptions {
    /// The path.
    pub path: GpuPath,
    /// Upload the coarser levels. Without them a query that would read one is refused
    /// ([`Error::Unsupported`]) rather than answered from the finest level.
    pub mips: bool,
    /// Layout choices of the hardware path (ignored by the software path).
    pub hardware: HardwareOptions,
}

impl Default for SamplerOptions {
    /// The software path with mips.
    fn default() -> Self {
        SamplerOptions {
            path: GpuPath::Exact,
            mips: true,
            hardware: HardwareOptions::default(),
        }
    }
}

/// The largest anisotropy clamp a renderer's `RenderOptions::anisotropic` takes (what wgpu and
/// Vulkan devices offer at most).
pub const MAX_ANISOTROPY: u16 = 16;

/// The checks of anisotropic rendering that need no device, the same in every backend
/// (`check_anisotropic` adds the device's): [`Error::Unsupported`] for a clamp outside 1 to
/// [`MAX_ANISOTROPY`], the exact path (the exact anisotropic kernel, walking across edges, is
/// `meshcolors::anisotropic` on the CPU), or a filter other than trilinear. `Ok` for `None`.
pub fn check_anisotropic_options(
    anisotropic: Option<u16>,
    path: GpuPath,
    filter: Filter,
) -> Result<(), Error> {
    let Some(n) = anisotropic else {
        return Ok(());
    };
    if !(1..=MAX_ANISOTROPY).contains(&n) {
        return Err(Error::Unsupported(format!(
            "max anisotropy {n} (1 to {MAX_ANISOTROPY})"
        )));
    }
    if !matches!(path, GpuPath::Hardware(_)) {
        return Err(Error::Unsupported(
            "anisotropic rendering on the exact path: the exact anisotropic kernel \
             (meshcolors::anisotropic, walking across edges) is CPU only"
                .into(),
        ));
    }
    if filter != Filter::Trilinear {
        return Err(Error::Unsupported(format!(
            "anisotropic rendering with {} filtering (it refines trilinear)",
            filter.name()
        )));
    }
    Ok(())
}
