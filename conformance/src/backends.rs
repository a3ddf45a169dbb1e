//! The backend registry: every backend the suite runs is one entry in [`registry`].
//!
//! Two kinds of entry:
//! - [`SamplerBackend`]: builds [`Sampler`]s for a mesh; the suite feeds them the rasterizer's
//!   per-pixel queries and diffs the colors against the gold reference ([`gold`]).
//! - [`RenderBackend`]: renders a whole scene itself (rasterization included) into an RGBA
//!   `f32` image; the suite diffs it against the CPU rasterizer's image sampled by the gold
//!   reference, with pixels within 1 px of a face-id change counted separately (the
//!   silhouette allowance: another rasterizer may pick the other face there).
//!
//! # Adding a backend
//! Implement one of the two traits (next to the backend's crate or in this crate behind a
//! feature) and add one line to [`registry`]. `probe` says why the backend cannot run on this
//! machine (no adapter, missing driver), and the suite lists it as unavailable with that
//! reason; `configs` lists every (path, format) configuration with its [`Capabilities`], and
//! the suite skips a (scene, configuration) pair whose requirements it does not meet, with the
//! reason [`Capabilities::check`] gives; `tolerance` names the default limit for one
//! configuration and filter.

use std::fmt;
use std::sync::Arc;

use glam::DVec4;
use meshcolors::{
    Capabilities, Color, Error, Filter, FilterSet, MipChain, Path, Query, Requirements, Resolution,
    Sampler, SamplerInfo, filter, validate_batch,
};

use meshcolors::anisotropic::AnisotropicOptions;
use meshcolors_cpu::{CpuSampler, Levels, Mode};

use crate::scene::{BACKGROUND, Scene};
use crate::tolerance::{NamedTolerance, Tolerance};

/// One configuration a backend can build: who it is and what it can do, known before it is
/// built, so that a scene it cannot run is skipped without building anything.
#[derive(Debug, Clone, PartialEq)]
pub struct SamplerConfig {
    /// Who the sampler will be.
    pub info: SamplerInfo,
    /// What it can do.
    pub capabilities: Capabilities,
}

/// A backend that filters batches of queries.
pub trait SamplerBackend: fmt::Debug {
    /// The name `--backend` matches, and [`SamplerInfo::backend`] of its samplers.
    fn name(&self) -> &'static str;
    /// `Ok` when the backend can run here, else why not and what would fix it.
    fn probe(&self) -> Result<(), String>;
    /// Every configuration it offers.
    fn configs(&self) -> Vec<SamplerConfig>;
    /// Builds the sampler of `config` for `chain`, holding what `requirements` need (a
    /// backend may leave out the coarser levels of a scene that never reads them).
    fn build<'a>(
        &self,
        config: &SamplerConfig,
        chain: &'a Arc<MipChain>,
        requirements: &Requirements,
    ) -> Result<Box<dyn Sampler + 'a>, Error>;
    /// The default tolerance of `config` with `filter`.
    fn tolerance(&self, config: &SamplerConfig, filter: Filter) -> NamedTolerance;
    /// The default tolerance of `config` with `filter` on `scene`: [`SamplerBackend::tolerance`]
    /// unless the backend derives a tighter one from the scene's own colors (the hardware
    /// paths: [`crate::scene::Scene::hardware_bounds`]).
    fn scene_tolerance(
        &self,
        config: &SamplerConfig,
        filter: Filter,
        _scene: &crate::Scene,
    ) -> NamedTolerance {
        self.tolerance(config, filter)
    }
    /// The second reference of a GPU hardware-path configuration: the CPU texture-unit model
    /// with the same configuration, and the tight limit of the difference from it
    /// ([`crate::model_reference`]). `None` (the default): diffed against the gold only.
    fn model_reference(
        &self,
        _config: &SamplerConfig,
    ) -> Option<crate::model_reference::ModelReference> {
        None
    }
    /// Why runs of `config` with `filter` cannot be checked against the gold, if so: the
    /// configuration has no error bound below the range of the colors a scene holds, so any
    /// tolerance for it would compare nothing. The runner lists such (scene, configuration,
    /// filter) triples as skipped, with this reason, instead of running them. `None` (the
    /// default): every run is checked.
    fn unchecked(&self, _config: &SamplerConfig, _filter: Filter) -> Option<String> {
        None
    }
    /// The anisotropic methods of `config` on `scene`, which needs anisotropic filtering with
    /// `options` ([`crate::anisotropic`]), or why it has none: the runner lists the
    /// configuration as skipped with that reason. The default:
    /// [`crate::anisotropic::NO_FOOTPRINTS`].
    fn anisotropic(
        &self,
        _config: &SamplerConfig,
        _scene: &Scene,
        _options: &AnisotropicOptions,
    ) -> Result<Vec<crate::anisotropic::Method>, String> {
        Err(crate::anisotropic::NO_FOOTPRINTS.into())
    }
}

/// A linear RGBA `f32` image, row-major, top row first.
#[derive(Debug, Clone, PartialEq)]
pub struct RenderedImage {
    /// Width.
    pub width: u32,
    /// Height.
    pub height: u32,
    /// `width * height` colors.
    pub pixels: Vec<Color>,
}

/// What a render's fragments filtered ([`RenderBackend::render_queries`]).
#[derive(Debug, Clone)]
pub enum RenderedQueries {
    /// The exact path: each fragment's barycentric query.
    Exact(Vec<Option<meshcolors::Query>>),
    /// The hardware path: each fragment's face, interpolated 4D coordinate and lod, and the
    /// texture-unit model of the device (calibrated there) that filters them.
    Hardware {
        /// Per pixel.
        coords: Vec<Option<meshcolors::CoordQuery>>,
        /// The model of the device's layout and filtering rule.
        model: crate::model_reference::ModelReference,
    },
}

/// A backend that renders a scene itself.
///
/// # Contract
/// The image is `scene.camera.width x scene.camera.height`, linear RGBA `f32`, straight alpha,
/// [`BACKGROUND`] where no face is, with the camera of [`crate::Camera::view_proj`] (y up in
/// NDC, depth in `[0, 1]`, pixel centres at half-integers), and each pixel's color the mesh
/// colors filtered with `filter` at the pixel centre's perspective-correct barycentrics and
/// the lod of [`filter::lod_from_footprint`] of the `dpdxFine`/`dpdyFine` derivatives of the
/// barycentrics (2x2-quad differences, [`crate::raster::Derivatives::QuadFine`]).
pub trait RenderBackend: fmt::Debug {
    /// The name `--backend` matches.
    fn name(&self) -> &'static str;
    /// `Ok` when the backend can run here, else why not.
    fn probe(&self) -> Result<(), String>;
    /// Every configuration it offers (what its sampling can do).
    fn configs(&self) -> Vec<SamplerConfig>;
    /// Renders `scene` with `config` and `filter`.
    fn render(
        &mut self,
        config: &SamplerConfig,
        scene: &Scene,
        filter: Filter,
    ) -> Result<RenderedImage, Error>;
    /// The default tolerance of `config` with `filter`, outside the silhouette allowance.
    fn tolerance(&self, config: &SamplerConfig, filter: Filter) -> NamedTolerance;
    /// What the backend's own rasterization filtered at each pixel of `scene` with `config`,
    /// row-major, `None` where it drew nothing: the exact path's queries (face, barycentrics,
    /// lod), or the hardware path's 4D coordinates with the texture-unit model to filter them;
    /// for checking the render's sampling apart from its rasterization
    /// ([`crate::raster_split`]). `None` (the default) when the backend cannot report them.
    fn render_queries(
        &mut self,
        _config: &SamplerConfig,
        _scene: &crate::Scene,
        _filter: Filter,
    ) -> Option<Result<RenderedQueries, Error>> {
        None
    }
    /// The device's sub-pixel precision bits when it reports them (Vulkan's
    /// `subPixelPrecisionBits`): the render split then holds its rasterization to that
    /// device's shift bound ([`meshcolors_cpu::render_split::shift_bound_px`]) instead of the
    /// APIs' minimum. `None` (the default; wgpu does not report it).
    fn subpixel_bits(&self) -> Option<u32> {
        None
    }
    /// The default tolerance on `scene`: [`RenderBackend::tolerance`] unless the backend
    /// derives a tighter one from the scene's colors (the hardware path).
    fn scene_tolerance(
        &self,
        config: &SamplerConfig,
        filter: Filter,
        _scene: &crate::Scene,
    ) -> NamedTolerance {
        self.tolerance(config, filter)
    }
    /// As [`SamplerBackend::anisotropic`]: the renderer's anisotropic methods of `config`
    /// (frames rendered with anisotropic filtering), or why it has none.
    fn anisotropic(
        &self,
        _config: &SamplerConfig,
        _scene: &Scene,
        _options: &AnisotropicOptions,
    ) -> Result<Vec<crate::anisotropic::Method>, String> {
        Err(crate::anisotropic::NO_FOOTPRINTS.into())
    }
}

/// One registry entry.
#[derive(Debug)]
pub enum Entry {
    /// A batch sampler.
    Sampler(Box<dyn SamplerBackend>),
    /// A renderer.
    Render(Box<dyn RenderBackend>),
}

impl Entry {
    /// The backend's name.
    pub fn name(&self) -> &'static str {
        match self {
            Entry::Sampler(b) => b.name(),
            Entry::Render(b) => b.name(),
        }
    }

    /// The backend's availability.
    pub fn probe(&self) -> Result<(), String> {
        match self {
            Entry::Sampler(b) => b.probe(),
            Entry::Render(b) => b.probe(),
        }
    }
}

/// Every backend the suite knows, available here or not. One line per backend.
pub fn registry() -> Vec<Entry> {
    let mut v = vec![
        Entry::Sampler(Box::new(CpuExact)),
        Entry::Render(Box::new(CpuRaster)),
    ];
    // The CPU texture-unit model of the hardware path: one backend per UNORM strategy and
    // trilinear mode.
    v.extend(
        crate::cpu_texture_unit::backends()
            .into_iter()
            .map(|b| Entry::Sampler(Box::new(b))),
    );
    #[cfg(feature = "wgpu")]
    v.extend([
        Entry::Sampler(Box::new(crate::wgpu_backend::WgpuSamplers)),
        Entry::Render(Box::new(crate::wgpu_backend::WgpuRender)),
    ]);
    #[cfg(feature = "vulkan")]
    v.extend([
        Entry::Sampler(Box::new(crate::vulkan_backend::VulkanSamplers)),
        Entry::Render(Box::new(crate::vulkan_backend::VulkanRender)),
    ]);
    v
}

/// The gold reference: the exact filter in `f64` arithmetic. Every run is diffed against it.
pub trait GoldReference: fmt::Debug {
    /// Who computes it, for the report.
    fn describe(&self) -> String;
    /// Filters `queries` into `out`, with the errors of [`Sampler::sample`].
    fn sample_f64(
        &mut self,
        filter: Filter,
        queries: &[Query],
        out: &mut [DVec4],
    ) -> Result<(), Error>;
}

/// The gold reference for `chain`, holding what `requirements` need: `meshcolors-cpu`'s
/// [`CpuSampler`] in [`Mode::Gold`], whose [`CpuSampler::sample_f64`] is the same bits as
/// [`meshcolors::filter::sample_f64`] (the core's definition).
///
/// Errors: those of [`CpuSampler::new`] (memory).
pub fn gold<'a>(
    chain: &'a Arc<MipChain>,
    requirements: &Requirements,
) -> Result<Box<dyn GoldReference + 'a>, Error> {
    Ok(Box::new(CpuGold(CpuSampler::new(
        chain,
        Levels::for_requirements(requirements),
        Mode::Gold,
    )?)))
}

/// The gold reference on `meshcolors-cpu`.
#[derive(Debug)]
struct CpuGold(CpuSampler);

impl GoldReference for CpuGold {
    fn describe(&self) -> String {
        format!(
            "meshcolors-cpu CpuSampler::sample_f64 ({})",
            self.0.info().detail
        )
    }

    fn sample_f64(
        &mut self,
        filter: Filter,
        queries: &[Query],
        out: &mut [DVec4],
    ) -> Result<(), Error> {
        self.0.sample_f64(filter, queries, out)
    }
}

/// The gold reference on [`meshcolors::filter::sample_f64`] directly, one query at a time:
/// the definition [`gold`] is checked against (see the tests).
pub fn core_gold<'a>(chain: &'a Arc<MipChain>) -> Box<dyn GoldReference + 'a> {
    Box::new(CoreGold {
        chain,
        caps: exact_capabilities(),
    })
}

/// What the exact software path can do: everything.
pub fn exact_capabilities() -> Capabilities {
    Capabilities {
        filters: FilterSet::ALL,
        formats: Vec::new(),
        max_resolution: Resolution::MAX,
        max_faces: u32::MAX,
        mips: true,
        hdr: true,
        max_texture_dimension: None,
        precision: None,
    }
}

/// The gold reference on [`meshcolors::filter::sample_f64`], one query at a time.
#[derive(Debug)]
struct CoreGold<'a> {
    chain: &'a MipChain,
    caps: Capabilities,
}

impl GoldReference for CoreGold<'_> {
    fn describe(&self) -> String {
        "meshcolors::filter::sample_f64".into()
    }

    fn sample_f64(
        &mut self,
        filter: Filter,
        queries: &[Query],
        out: &mut [DVec4],
    ) -> Result<(), Error> {
        if out.len() != queries.len() {
            return Err(Error::OutputLength {
                expected: queries.len(),
                actual: out.len(),
            });
        }
        let probe = vec![Color::ZERO; queries.len()];
        validate_batch(self.chain.topology(), &self.caps, filter, queries, &probe)?;
        for (q, o) in queries.iter().zip(out.iter_mut()) {
            *o = filter::sample_f64(self.chain, filter, q)?;
        }
        Ok(())
    }
}

/// The exact `f32` filter of the core, as a [`Sampler`].
#[derive(Debug)]
pub struct CoreExactSampler<'a> {
    chain: &'a MipChain,
    caps: Capabilities,
}

impl<'a> CoreExactSampler<'a> {
    /// A sampler over `chain`.
    pub fn new(chain: &'a MipChain) -> Self {
        CoreExactSampler {
            chain,
            caps: exact_capabilities(),
        }
    }
}

impl Sampler for CoreExactSampler<'_> {
    fn info(&self) -> SamplerInfo {
        cpu_exact_info()
    }

    fn capabilities(&self) -> &Capabilities {
        &self.caps
    }

    fn sample(
        &mut self,
        filter: Filter,
        queries: &[Query],
        out: &mut [Color],
    ) -> Result<(), Error> {
        validate_batch(self.chain.topology(), &self.caps, filter, queries, out)?;
        for (q, o) in queries.iter().zip(out.iter_mut()) {
            *o = filter::sample(self.chain, filter, q)?;
        }
        Ok(())
    }
}

fn cpu_exact_info() -> SamplerInfo {
    SamplerInfo {
        backend: "cpu".into(),
        path: Path::Exact,
        format: None,
        detail: "f32 exact filter".into(),
    }
}

/// The largest resolution [`EXACT_F32`] covers; a scene beyond it adds to it.
pub const EXACT_F32_RESOLUTION: u32 = 32;

/// Default tolerance of an exact `f32` path against the `f64` gold:
/// [`crate::tolerance::exact_f32_bound`] at `R = 32` and colors in `[0, 1]` (`8.0e-6`), no
/// pixel over. A scene with finer faces or HDR values adds the difference (see
/// [`crate::Scene::build`]).
pub const EXACT_F32: NamedTolerance = NamedTolerance {
    name: "f32 rounding (R <= 32, |c| <= 1)",
    tolerance: Tolerance::new(8.0e-6, 0),
};

/// The CPU backend (`meshcolors-cpu`): [`CpuSampler`] in [`Mode::Exact`] on rayon's pool and
/// on one thread (the same bits, two throughputs), and in [`Mode::Gold`] rounded to `f32`.
#[derive(Debug, Clone, Copy)]
pub struct CpuExact;

/// One configuration of [`CpuExact`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum CpuConfig {
    Parallel,
    Sequential,
    GoldRounded,
}

impl CpuConfig {
    const ALL: [CpuConfig; 3] = [
        CpuConfig::Parallel,
        CpuConfig::Sequential,
        CpuConfig::GoldRounded,
    ];

    fn detail(self) -> &'static str {
        match self {
            CpuConfig::Parallel => "exact-f32, parallel",
            CpuConfig::Sequential => "exact-f32, sequential",
            CpuConfig::GoldRounded => "gold-f64 rounded to f32, parallel",
        }
    }

    fn of(config: &SamplerConfig) -> Result<CpuConfig, Error> {
        CpuConfig::ALL
            .into_iter()
            .find(|c| c.detail() == config.info.detail)
            .ok_or_else(|| Error::Unsupported(format!("cpu config {:?}", config.info.detail)))
    }
}

impl SamplerBackend for CpuExact {
    fn name(&self) -> &'static str {
        "cpu"
    }

    fn probe(&self) -> Result<(), String> {
        Ok(())
    }

    fn configs(&self) -> Vec<SamplerConfig> {
        CpuConfig::ALL
            .into_iter()
            .map(|c| SamplerConfig {
                info: SamplerInfo {
                    detail: c.detail().into(),
                    ..cpu_exact_info()
                },
                capabilities: CpuSampler::capabilities_for(true),
            })
            .collect()
    }

    fn build<'a>(
        &self,
        config: &SamplerConfig,
        chain: &'a Arc<MipChain>,
        requirements: &Requirements,
    ) -> Result<Box<dyn Sampler + 'a>, Error> {
        let c = CpuConfig::of(config)?;
        let mode = if c == CpuConfig::GoldRounded {
            Mode::Gold
        } else {
            Mode::Exact
        };
        let mut s = CpuSampler::new(chain, Levels::for_requirements(requirements), mode)?;
        s.set_parallel(c != CpuConfig::Sequential);
        Ok(Box::new(s))
    }

    fn tolerance(&self, config: &SamplerConfig, _filter: Filter) -> NamedTolerance {
        match CpuConfig::of(config) {
            Ok(CpuConfig::GoldRounded) => GOLD_ROUNDED,
            _ => EXACT_F32,
        }
    }

    /// The exact anisotropic path ([`meshcolors::anisotropic`]): in `f32` on all threads or
    /// on one, or the gold rounded to `f32`, as the configuration's threading and mode; each
    /// with trilinear on the same pixels ([`crate::anisotropic::exact_methods`]).
    fn anisotropic(
        &self,
        config: &SamplerConfig,
        scene: &Scene,
        options: &AnisotropicOptions,
    ) -> Result<Vec<crate::anisotropic::Method>, String> {
        let c = CpuConfig::of(config).map_err(|e| e.to_string())?;
        let all = std::thread::available_parallelism().map_or(1, usize::from);
        let threads = if c == CpuConfig::Sequential { 1 } else { all };
        Ok(crate::anisotropic::exact_methods(
            scene,
            options,
            threads,
            c == CpuConfig::GoldRounded,
        ))
    }
}

/// Default tolerance of the gold reference rounded to `f32`: half an ulp at magnitude 1.
pub const GOLD_ROUNDED: NamedTolerance = NamedTolerance {
    name: "one f32 rounding",
    tolerance: Tolerance::new(f32::EPSILON / 2.0, 0),
};

/// A CPU "renderer": the suite's rasterizer plus the exact `f32` sampler. It exercises the
/// render comparison (and is what a GPU renderer is held to).
#[derive(Debug, Clone, Copy)]
pub struct CpuRaster;

/// Renders `scene` with the suite's rasterizer and `sampler`.
pub fn render_with(
    scene: &Scene,
    sampler: &mut dyn Sampler,
    filter: Filter,
) -> Result<RenderedImage, Error> {
    let mut out = vec![Color::ZERO; scene.queries.len()];
    sampler.sample(filter, &scene.queries, &mut out)?;
    Ok(RenderedImage {
        width: scene.gbuffer.width,
        height: scene.gbuffer.height,
        pixels: scene.to_image(&out, BACKGROUND),
    })
}

impl RenderBackend for CpuRaster {
    fn name(&self) -> &'static str {
        "cpu-raster"
    }

    fn probe(&self) -> Result<(), String> {
        Ok(())
    }

    fn configs(&self) -> Vec<SamplerConfig> {
        let mut info = cpu_exact_info();
        info.backend = self.name().into();
        info.detail = "suite rasterizer + f32 exact filter".into();
        vec![SamplerConfig {
            info,
            capabilities: exact_capabilities(),
        }]
    }

    fn render(
        &mut self,
        _config: &SamplerConfig,
        scene: &Scene,
        filter: Filter,
    ) -> Result<RenderedImage, Error> {
        // Rasterize afresh (not the scene's cached buffer) so the whole render path runs.
        let gb = crate::raster::rasterize(
            &scene.mesh.positions,
            &scene.mesh.faces,
            &scene.camera.view_proj(),
            scene.camera.width,
            scene.camera.height,
        )?;
        let (queries, pixels) = gb.queries(&scene.chain)?;
        let mut out = vec![Color::ZERO; queries.len()];
        CoreExactSampler::new(&scene.chain).sample(filter, &queries, &mut out)?;
        let mut img = vec![BACKGROUND; gb.len()];
        for (&p, c) in pixels.iter().zip(out) {
            img[p as usize] = c;
        }
        Ok(RenderedImage {
            width: gb.width,
            height: gb.height,
            pixels: img,
        })
    }

    fn tolerance(&self, _config: &SamplerConfig, _filter: Filter) -> NamedTolerance {
        EXACT_F32
    }
}
