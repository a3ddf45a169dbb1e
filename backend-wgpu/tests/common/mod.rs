//! Shared by the GPU test binaries: one device per test process behind a lock, the skip/fail
//! rule, a deterministic generator and test meshes.
#![allow(dead_code, reason = "each test binary uses a different subset")]

use std::sync::{Mutex, MutexGuard, OnceLock};

use glam::{Vec3, Vec4};
use meshcolors::TexelFormat;
use meshcolors::{MeshColors, MipChain, Query, Resolution, Topology};
use meshcolors_cpu::TextureUnitConfig;
use meshcolors_test_support::cases::render::{self, SceneRenderer};
use meshcolors_test_support::cases::{DeviceFacts, SamplerBackend};
use meshcolors_wgpu::{GpuContext, HardwareOptions, HeadlessOptions, RenderOptions, RenderTarget};

static GPU: OnceLock<Mutex<Result<GpuContext, String>>> = OnceLock::new();

/// The process's one device, locked for the caller's test; `None` (after printing
/// `skipped: <reason>`) when there is none and `MESHCOLORS_REQUIRE_GPU` is not `1`, a panic
/// (a test failure) when it is.
pub(crate) fn gpu(test: &str) -> Option<MutexGuard<'static, Result<GpuContext, String>>> {
    let m = GPU.get_or_init(|| {
        Mutex::new(GpuContext::headless(&HeadlessOptions::default()).map_err(|e| e.to_string()))
    });
    // A test that panicked while holding the lock leaves the device usable.
    let g = m.lock().unwrap_or_else(|p| p.into_inner());
    if let Err(reason) = &*g {
        if require_gpu() {
            panic!("{test}: MESHCOLORS_REQUIRE_GPU requires wgpu but there is no GPU: {reason}");
        }
        skipped(test, reason);
        return None;
    }
    let device = g.as_ref().map(|c| c.describe()).unwrap_or_default();
    // A CI pass meant for one device (the GL pass) fails if another was picked.
    meshcolors_test_support::check_adapter(test, &device);
    eprintln!("{test}: running on {device}");
    log_gpu_test("ran", test, &device);
    Some(g)
}

/// [`meshcolors_test_support::log_gpu_test`] for this crate (`wgpu`).
pub(crate) fn log_gpu_test(outcome: &str, test: &str, detail: &str) {
    meshcolors_test_support::log_gpu_test("wgpu", outcome, test, detail);
}

/// Records and prints that `test` was skipped, and why.
pub(crate) fn skipped(test: &str, reason: &str) {
    meshcolors_test_support::skipped("wgpu", test, reason);
}

/// Whether `MESHCOLORS_REQUIRE_GPU` requires this backend (`1`, or a list naming `wgpu`).
pub(crate) fn require_gpu() -> bool {
    meshcolors_test_support::require_gpu("wgpu")
}

/// The shared deterministic generator (SplitMix64).
pub(crate) use meshcolors_test_support::SplitMix64 as Rng;

/// A smooth procedural color with some detail, in [0, 1].
pub(crate) fn pattern(p: Vec3) -> Vec4 {
    let s = |x: f32| 0.5 + 0.5 * x.sin();
    Vec4::new(
        s(7.0 * p.x + 1.0),
        s(5.0 * p.y - 2.0 * p.z),
        s(9.0 * p.z + 3.0 * p.x),
        1.0,
    )
}

/// A 3 x 3 grid of quads (18 triangles) in the z = 0 plane, [-1, 1]^2, with per-face
/// resolutions cycling through `res` (mixed R).
pub(crate) fn grid_mesh(res: &[u32]) -> (Vec<Vec3>, Vec<[u32; 3]>, MipChain) {
    let n = 3u32;
    let mut pos = Vec::new();
    for y in 0..=n {
        for x in 0..=n {
            pos.push(Vec3::new(
                -1.0 + 2.0 * x as f32 / n as f32,
                -1.0 + 2.0 * y as f32 / n as f32,
                0.0,
            ));
        }
    }
    let id = |x: u32, y: u32| y * (n + 1) + x;
    let mut tris = Vec::new();
    for y in 0..n {
        for x in 0..n {
            tris.push([id(x, y), id(x + 1, y), id(x, y + 1)]);
            tris.push([id(x + 1, y + 1), id(x, y + 1), id(x + 1, y)]);
        }
    }
    let topo = Topology::from_triangles(&tris, pos.len() as u32).unwrap();
    let rs: Vec<Resolution> = (0..tris.len())
        .map(|f| Resolution::new(res[f % res.len()]).unwrap())
        .collect();
    let colors =
        MeshColors::from_fn(topo, &rs, &pos, |s| pattern(s.position.as_vec3() * 1.3)).unwrap();
    let chain = MipChain::build(&colors);
    (pos, tris, chain)
}

/// Random queries, a fifth of them on an edge or a vertex, some with weights that do not sum
/// to 1 or are slightly negative, lods from below 0 to above the finest level.
pub(crate) fn random_queries(rng: &mut Rng, faces: u32, n: usize) -> Vec<Query> {
    (0..n)
        .map(|k| {
            let face = rng.below(faces);
            let mut b = [rng.unit(), rng.unit(), rng.unit()];
            match k % 10 {
                0 => {
                    // A vertex.
                    b = [0.0; 3];
                    b[rng.below(3) as usize] = 1.0;
                }
                1 => {
                    // An edge, weights summing to 1.
                    let t = rng.unit();
                    let z = rng.below(3) as usize;
                    b[z] = 0.0;
                    b[(z + 1) % 3] = t;
                    b[(z + 2) % 3] = 1.0 - t;
                }
                2 => {
                    // A lattice point of a fine level (on an exact dyadic grid).
                    let i = rng.below(17) as f32 / 16.0;
                    let j = (rng.below(17) as f32 / 16.0).min(1.0 - i);
                    b = [1.0 - i - j, i, j];
                }
                3 => {
                    // Slightly outside the face.
                    b = [1.0e-7 + rng.unit(), rng.unit(), -1.0e-6 * rng.unit()];
                }
                _ => {
                    let s = b[0] + b[1] + b[2];
                    if k % 2 == 0 {
                        // Normalised.
                        b = [b[0] / s, b[1] / s, b[2] / s];
                    }
                }
            }
            let lod = match k % 7 {
                0 => -2.0,
                1 => f32::INFINITY,
                2 => f32::NEG_INFINITY,
                _ => -1.0 + 7.0 * rng.unit(),
            };
            Query::new(face, b, lod)
        })
        .collect()
}

/// The CPU texture-unit model of a hardware-path sampler built with `format` and `hw` on
/// `ctx`, calibrated on the device (`meshcolors_test_support::cases::backend`).
pub(crate) fn model_config(
    ctx: &GpuContext,
    format: TexelFormat,
    hw: HardwareOptions,
) -> TextureUnitConfig {
    Wgpu(ctx).model_config(format, hw)
}

/// The wgpu backend under the shared test cases (`meshcolors_test_support::cases`).
pub(crate) struct Wgpu<'a>(pub(crate) &'a GpuContext);

impl DeviceFacts for Wgpu<'_> {
    fn describe(&self) -> String {
        self.0.describe()
    }
    fn max_texture_dimension(&self) -> u32 {
        self.0.limits().max_texture_dimension_2d
    }
    fn is_lavapipe(&self) -> bool {
        self.0.adapter_info().driver == "llvmpipe"
    }
    fn render_unsupported(&self) -> Option<String> {
        no_f32_target(self.0)
    }
}

meshcolors_test_support::gpu_backend!(Wgpu, meshcolors_wgpu, WgpuSampler);

/// Runs the shared render case `case` (`meshcolors_test_support::cases`) on the process's
/// device, unless it has none or cannot render the cases (`anisotropic`: the anisotropic ones);
/// a skip names the test and the reason.
pub(crate) fn run_render_case(name: &str, anisotropic: bool, case: fn(&dyn SceneRenderer)) {
    let Some(g) = gpu(name) else {
        return;
    };
    render::run(
        &Wgpu(g.as_ref().unwrap()),
        anisotropic,
        |why| skipped(name, why),
        case,
    );
}

impl Wgpu<'_> {
    /// The render cases' options: [`RenderOptions::exact`].
    fn exact_options(&self) -> RenderOptions {
        RenderOptions::exact(self.0)
    }
}

/// Why `ctx` cannot run a test that reads `f32` renders back (neither `Rgba32Float` nor
/// `Rgba32Uint`, [`RenderTarget::exact`]'s formats, is a render target), or `None`.
pub(crate) fn no_f32_target(ctx: &GpuContext) -> Option<String> {
    let target = RenderTarget::exact(ctx).color_format;
    let usages = ctx.format_features(target).allowed_usages;
    (!usages.contains(wgpu::TextureUsages::RENDER_ATTACHMENT))
        .then(|| format!("{target:?} is not a render target on {}", ctx.describe()))
}

/// The color format the renderer tests render into and read back on a device: `Rgba32Float`
/// where it is a render target (every `f32` a fragment shader writes is stored as is), else
/// `Rgba16Float` (wgpu's GL backend on llvmpipe), a render target on every WebGPU device, as
/// the CLI falls back (cli/src/render.rs). Both sides of a comparison render into the same
/// format, so a bit-equality of `f32` renders is one of the same renders rounded to `f16`;
/// [`Readback::rounding`] bounds what the rounding moves where a comparison crosses formats
/// or has a tolerance.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Readback {
    pub(crate) format: wgpu::TextureFormat,
}

/// [`Readback`] for `ctx`.
pub(crate) fn readback(ctx: &GpuContext) -> Readback {
    // Not `RenderTarget::exact`: these tests blend, multisample and run callers' shaders,
    // which an `Rgba32Uint` target of `f32` bits cannot.
    let format = match RenderTarget::exact(ctx).color_format {
        wgpu::TextureFormat::Rgba32Float => wgpu::TextureFormat::Rgba32Float,
        _ => wgpu::TextureFormat::Rgba16Float,
    };
    eprintln!("readback format {format:?}");
    Readback { format }
}

impl Readback {
    /// [`RenderTarget::default`] (depth `Depth32Float`, one sample, no blending) in this format.
    pub(crate) fn target(&self) -> RenderTarget {
        RenderTarget {
            color_format: self.format,
            ..RenderTarget::default()
        }
    }

    /// Whether the format stores every `f32` exactly (`Rgba32Float`).
    pub(crate) fn exact(&self) -> bool {
        self.format == wgpu::TextureFormat::Rgba32Float
    }

    /// The smallest positive normal number of the format: above it (and below its largest
    /// finite value, far above the renders' colors) the format's grid in each binade is the
    /// grid of any other binade scaled by a power of two, so rounding to the format commutes
    /// with a power-of-two scale; below it the step is fixed (`f16`: 2^-24).
    pub(crate) fn min_normal(&self) -> f32 {
        if self.exact() {
            f32::MIN_POSITIVE
        } else {
            2f32.powi(-14)
        }
    }

    /// A bound on `|v - stored|` for the `f32` value `v` a fragment shader wrote where the
    /// target holds `stored`: 0 for `Rgba32Float`. For `Rgba16Float` (11 significant bits,
    /// rounded to nearest): `v` is within half a step of `stored`, the step at a normal
    /// `stored` being at most 2^-10 |stored| (`stored = m 2^(e-10)` with `m >= 2^10`; at a power
    /// of two the step below is half the one above), so at most 2^-11 |stored|; at a subnormal
    /// one or zero, half the fixed step 2^-24: 2^-25.
    pub(crate) fn rounding(&self, stored: f32) -> f32 {
        if self.exact() {
            0.0
        } else {
            (2f32.powi(-11) * stored.abs()).max(2f32.powi(-25))
        }
    }
}

/// `true` when `ctx` renders a target that keeps the `f32` bits the tests compare with `f32`
/// references ([`RenderTarget::exact`]: `Rgba32Float`, or `Rgba32Uint` holding the bits, as
/// on wgpu's GL backend); else logs `test` as skipped with the reason and returns `false`.
/// Not a failure even with `MESHCOLORS_REQUIRE_GPU`: the device is there, and says what it
/// cannot do.
pub(crate) fn f32_target_or_skip(ctx: &GpuContext, test: &str) -> bool {
    let why = no_f32_target(ctx);
    if let Some(why) = &why {
        skipped(test, why);
    }
    why.is_none()
}
