//! The CPU model of the hardware path ([`meshcolors_cpu::texture_unit`]): the seed's 2D
//! layout filtered by a model of texture hardware, one backend per (UNORM strategy, trilinear
//! mode), each with one configuration per texel format it applies to. Its tolerances are the
//! error bounds of the model, checked against what `layout_report` measured (numbers below).
//!
//! # Why the tolerances are this wide
//! The hardware path is not the exact filter: inside a cell not cut by a diagonal, texture
//! hardware interpolates the four texels *bilinearly*, where the exact filter splits the cell
//! into two triangles. The difference is `u v (c0 + c3 - c1 - c2)` in the lower triangle and
//! `(1-u)(1-v)(c0 + c3 - c1 - c2)` in the upper, at most a quarter of the cell's mixed second
//! difference: for colors in `[0, 1]` at most `2 / 4 = 0.5`. That is a property of the method
//! (the speed-for-accuracy trade of the seed), so the tolerance holds it and the quantisation
//! of each format on top; the report logs the measured error of every run so that a scene
//! with smooth colors shows how far below the bound it stays. Measured with
//! `cargo run --release -p meshcolors-cpu --example layout_report` (icosphere, 1280 faces,
//! R = 16, 60 000 random queries): linear max error against the gold 0.058 (smooth colors)
//! and 0.42 (independent noise per sample) on `Rgba32Float`; 8-bit quantisation adds up to
//! 0.008 with scale-bias; clamping corrections adds seams up to 0.18.
//!
//! Nearest on the layout picks the nearest texel *centre* (square cells), the exact filter the
//! largest barycentric weight of the sub-triangle (triangular cells); the two disagree on 1/6
//! of every cell's area, where the error is a whole color step. The tolerance counts pixels:
//! up to 20% of the pixels compared may differ, the rest must match within quantisation.

use std::fmt::Write as _;
use std::sync::Arc;

use meshcolors::anisotropic::AnisotropicOptions;
use meshcolors::{
    Color, Error, Filter, LayoutOptions, LevelPlacement, MipChain, Packing, Path, Query,
    Requirements, Sampler, SamplerInfo, TexelFormat, TextureLayout, UnormStrategy,
};
use meshcolors_cpu::texture_unit::anisotropic::{HardwareAnisotropy, ProbePlacement};
use meshcolors_cpu::{TextureUnitConfig, TextureUnitSampler, TrilinearMode};
use serde::Serialize;

use crate::backends::{SamplerBackend, SamplerConfig};
use crate::scene::Scene;
use crate::tolerance::{NamedTolerance, Tolerance};

/// One backend: a UNORM strategy and a trilinear mode.
#[derive(Debug, Clone, Copy)]
pub struct CpuTextureUnit {
    name: &'static str,
    unorm: UnormStrategy,
    mode: TrilinearMode,
}

/// Every configuration, as backends: `cpu-texunit[-adjust|-scalebias][-1x]`. The plain
/// backends also carry the float formats (the strategy does not apply to them).
pub fn backends() -> Vec<CpuTextureUnit> {
    let mut v = Vec::new();
    for (mode, names) in [
        (
            TrilinearMode::TwoLookups,
            ["cpu-texunit", "cpu-texunit-adjust", "cpu-texunit-scalebias"],
        ),
        (
            TrilinearMode::SingleLookup,
            [
                "cpu-texunit-1x",
                "cpu-texunit-adjust-1x",
                "cpu-texunit-scalebias-1x",
            ],
        ),
    ] {
        for (unorm, name) in UnormStrategy::ALL.into_iter().zip(names) {
            v.push(CpuTextureUnit { name, unorm, mode });
        }
    }
    v
}

impl CpuTextureUnit {
    fn unit_configs(&self) -> Vec<TextureUnitConfig> {
        let formats: &[TexelFormat] = if self.unorm == UnormStrategy::Clamp {
            &TexelFormat::ALL
        } else {
            &[TexelFormat::Rgba8Unorm]
        };
        formats
            .iter()
            .map(|&format| TextureUnitConfig {
                layout: LayoutOptions {
                    format,
                    unorm: self.unorm,
                    ..LayoutOptions::default()
                },
                trilinear: self.mode,
                ..TextureUnitConfig::default()
            })
            .collect()
    }

    fn find(&self, config: &SamplerConfig) -> Result<TextureUnitConfig, Error> {
        self.unit_configs()
            .into_iter()
            .find(|c| c.name() == config.info.detail)
            .ok_or_else(|| Error::Unsupported(format!("no configuration {}", config.info.detail)))
    }
}

/// Quantisation allowance of a configuration, on top of the model's bound, for colors in
/// `[0, 1]`: what a texel's rounding and the result's rounding can add.
fn quantisation(c: &TextureUnitConfig) -> f32 {
    match (c.layout.format, c.layout.unorm) {
        // f32 texels; the coordinate's rounding (half an ulp of at most 16384 texels, times a
        // color step of at most 2 per texel) bounds the rest.
        (TexelFormat::Rgba32Float, _) => 2.0e-3,
        // Half an f16 ulp of values below 2 (2^-11), texels and corrections.
        (TexelFormat::Rgba16Float, _) => 2.0e-3,
        // Half a quantum per texel and half for the 8-bit result.
        (TexelFormat::Rgba8Unorm, UnormStrategy::Clamp | UnormStrategy::Adjust) => 1.0 / 255.0,
        // The same, decoded by a scale of at most 3 (corrections of [0, 1] colors lie in
        // [-1, 2]), plus the widening margin of 4 quanta.
        (TexelFormat::Rgba8Unorm, UnormStrategy::ScaleBias) => 3.1 / 255.0 * 1.02,
    }
}

/// [`quantisation`] of a filtered (linear, trilinear) `Rgba8Unorm` result, in 8-bit steps
/// times the decode scale: half a step for each texel's rounding, half for each of the (up
/// to three) roundings of the result (lavapipe rounds after each lerp), and half a step per
/// axis for 8-bit sub-texel weights (a weight off by `2^-9` times a texel difference of at
/// most 255 steps): 3 steps. Float formats: [`quantisation`].
fn filtered_quantisation(c: &TextureUnitConfig) -> f32 {
    match (c.layout.format, c.layout.unorm) {
        (TexelFormat::Rgba8Unorm, UnormStrategy::ScaleBias) => 3.0 * 3.1 * 1.02 / 255.0,
        (TexelFormat::Rgba8Unorm, _) => 3.0 / 255.0,
        _ => quantisation(c),
    }
}

impl SamplerBackend for CpuTextureUnit {
    fn name(&self) -> &'static str {
        self.name
    }

    fn probe(&self) -> Result<(), String> {
        Ok(())
    }

    fn configs(&self) -> Vec<SamplerConfig> {
        self.unit_configs()
            .iter()
            .map(|c| SamplerConfig {
                info: SamplerInfo {
                    backend: self.name.into(),
                    path: Path::Hardware,
                    format: Some(c.layout.format),
                    detail: c.name(),
                },
                capabilities: TextureUnitSampler::capabilities_for(c),
            })
            .collect()
    }

    fn build<'a>(
        &self,
        config: &SamplerConfig,
        chain: &'a Arc<MipChain>,
        _requirements: &Requirements,
    ) -> Result<Box<dyn Sampler + 'a>, Error> {
        Ok(Box::new(TextureUnitSampler::new(
            chain,
            self.find(config)?,
        )?))
    }

    /// `Rgba8Unorm` with [`UnormStrategy::Adjust`], every filter: adjusting moves a sample
    /// inside the face by up to the whole value range ([`meshcolors::layout::LayoutStats`]'s
    /// `max_adjustment`: 0.75 on `triangle-r8-checker`, 0.65 on `icosphere-mixed`, measured
    /// error 0.77 on noise colors), so no bound below the range of colors in `[0, 1]` holds
    /// for linear and trilinear, and a gold comparison would check nothing. Nearest reads an
    /// adjusted sample as stored, off by as much, at every pixel whose nearest texel was
    /// adjusted: a share of the surface the layout does not bound (measured 33% of the pixels
    /// compared on `triangle-r8-checker` with the square cells' 1/6), so no pixel allowance
    /// below "all of them" can be derived either.
    fn unchecked(&self, config: &SamplerConfig, _filter: Filter) -> Option<String> {
        let c = self.find(config).ok()?;
        (c.layout.format == TexelFormat::Rgba8Unorm && c.layout.unorm == UnormStrategy::Adjust)
            .then(|| {
                "not checked against the gold: adjusting moves samples inside a face by up to \
                 the whole value range, so no tolerance below it holds"
                    .to_string()
            })
    }

    /// Linear and trilinear on a float format, or on `Rgba8Unorm` with the clamp or
    /// scale-bias strategy: [`crate::tolerance::bilinear_cells`] of the scene, with this
    /// configuration's quantisation. Otherwise [`SamplerBackend::tolerance`].
    fn scene_tolerance(
        &self,
        config: &SamplerConfig,
        filter: Filter,
        scene: &Scene,
    ) -> NamedTolerance {
        let Ok(c) = self.find(config) else {
            return self.tolerance(config, filter);
        };
        let unorm = c.layout.format == TexelFormat::Rgba8Unorm;
        if filter == Filter::Nearest || (unorm && c.layout.unorm == UnormStrategy::Adjust) {
            return self.tolerance(config, filter);
        }
        let clamps = unorm && c.layout.unorm == UnormStrategy::Clamp;
        crate::tolerance::bilinear_cells(
            &scene.hardware_bounds(),
            clamps,
            filtered_quantisation(&c),
        )
    }

    /// The model's hardware anisotropic filtering
    /// ([`meshcolors_cpu::texture_unit::anisotropic`]) under each [`ProbePlacement`] (plain
    /// hardware, and the seed's proposed change both ways), and the model's trilinear on the
    /// same pixels: all measured ([`crate::anisotropic::MODEL_MEASURED`]).
    fn anisotropic(
        &self,
        config: &SamplerConfig,
        _scene: &Scene,
        options: &AnisotropicOptions,
    ) -> Result<Vec<crate::anisotropic::Method>, String> {
        use crate::anisotropic::{Check, FILTER, Filtered, Method, TRILINEAR_MEASURED};
        use crate::runner::RunKind;
        let c = self.find(config).map_err(|e| e.to_string())?;
        // The sampler state takes a whole clamp; the scene's is a whole number of probes.
        let max = options.max_anisotropy().floor() as u32;
        let mut methods = vec![Method {
            filter: "trilinear",
            name: "model, trilinear".into(),
            kind: RunKind::Sample,
            check: Check::Measured(TRILINEAR_MEASURED.into()),
            run: Box::new(move |scene, _| {
                let mut unit = TextureUnitSampler::new(&scene.chain, c)?;
                let mut out = vec![Color::ZERO; scene.queries.len()];
                let t = std::time::Instant::now();
                unit.sample(Filter::Trilinear, &scene.queries, &mut out)?;
                let seconds = t.elapsed().as_secs_f64();
                let reads = scene
                    .queries
                    .iter()
                    .map(|q| crate::anisotropic::trilinear_reads(&scene.chain, q.face, q.lod))
                    .sum();
                Ok(Filtered {
                    colors: out,
                    seconds,
                    level_reads: Some(reads),
                })
            }),
        }];
        for placement in ProbePlacement::ALL {
            let aniso = HardwareAnisotropy::new(max, placement).map_err(|e| e.to_string())?;
            let name = match placement {
                ProbePlacement::Extrapolated => "model, plain hardware (extrapolated probes)",
                ProbePlacement::ClampedToTriangle => {
                    "model, proposed change (probes clamped to the triangle)"
                }
                ProbePlacement::DiscardOutside => {
                    "model, proposed change (probes outside the triangle discarded)"
                }
            };
            methods.push(Method {
                filter: FILTER,
                name: name.into(),
                kind: RunKind::Sample,
                check: Check::Measured(crate::anisotropic::MODEL_MEASURED.into()),
                run: Box::new(move |scene, qs| {
                    let unit = TextureUnitSampler::new(&scene.chain, c)?;
                    let mut out = vec![Color::ZERO; qs.len()];
                    let t = std::time::Instant::now();
                    unit.sample_anisotropic(qs, &aniso, &mut out)?;
                    let seconds = t.elapsed().as_secs_f64();
                    // Probes issued (a discarded probe is still placed), 1 or 2 levels each.
                    let mut reads = 0;
                    for q in qs {
                        let rule = unit.anisotropic_probes(q, &aniso)?;
                        reads += u64::from(rule.count)
                            * crate::anisotropic::trilinear_reads(&scene.chain, q.face, rule.lod);
                    }
                    Ok(Filtered {
                        colors: out,
                        seconds,
                        level_reads: Some(reads),
                    })
                }),
            });
        }
        Ok(methods)
    }

    fn tolerance(&self, config: &SamplerConfig, filter: Filter) -> NamedTolerance {
        let Ok(c) = self.find(config) else {
            return NamedTolerance {
                name: "unknown configuration",
                tolerance: Tolerance::EXACT,
            };
        };
        let q = quantisation(&c);
        match filter {
            Filter::Nearest => NamedTolerance {
                name: "hardware nearest: square cells, 1/6 of each cell differs (20% of the pixels)",
                tolerance: Tolerance::share(q, 0.2),
            },
            _ if c.layout.format == TexelFormat::Rgba8Unorm
                && c.layout.unorm == UnormStrategy::Adjust =>
            {
                // Only the trivial bound of colors in [0, 1] holds (see `unchecked`): not
                // below the value range, so the runner does not run these against the gold.
                NamedTolerance {
                    name: "adjusted samples (colors in [0, 1])",
                    tolerance: Tolerance::new(1.0 + q, 0),
                }
            }
            _ => NamedTolerance {
                name: "bilinear cells: |c0 + c3 - c1 - c2| / 4 <= 0.5 for colors in [0, 1]",
                tolerance: Tolerance::new(0.5 + q, 0),
            },
        }
    }
}

/// What the layout of one scene costs and how well it closes seams, for the report: one
/// record per (scene, configuration), memory for the configuration's packing and placement.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LayoutRecord {
    /// The scene.
    pub scene: String,
    /// The configuration ([`TextureUnitConfig::name`]).
    pub config: String,
    /// `"block"` or `"paired"`.
    pub packing: String,
    /// `"tight"` or `"halving"`.
    pub placement: String,
    /// Pages (array layers).
    pub pages: u32,
    /// Page size in texels.
    pub page: [u32; 2],
    /// Shared samples over all levels (`MipChain::stored_samples`).
    pub shared_samples: u64,
    /// Texels holding a sample or a correction, per shared sample.
    pub used_ratio: f64,
    /// Texels of the level rectangles, per shared sample.
    pub level_ratio: f64,
    /// Texels allocated, per shared sample.
    pub allocated_ratio: f64,
    /// Bytes allocated in the configuration's format.
    pub bytes: u64,
    /// Correction channels clamped to fit the format.
    pub corrections_clamped: u64,
    /// Correction texels.
    pub corrections: u64,
    /// Largest difference between the two faces of an edge at the same point (linear).
    pub seam_linear: f64,
    /// The same with trilinear filtering at random lods.
    pub seam_trilinear: f64,
    /// Edge points compared.
    pub seam_points: usize,
}

/// Deterministic points on up to 2000 shared edges of `chain`, 4 per edge, read from every
/// pair of faces around the edge, with lods in `[-0.5, log2 R + 0.5]`.
fn seam_pairs(chain: &MipChain) -> Vec<(Query, Query)> {
    let topo = chain.topology();
    let n = topo.edge_count();
    let stride = n.div_ceil(2000).max(1);
    let mut state = 0x2545_f491_4f6c_dd1du64;
    let mut unit = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 40) as f32 / (1u64 << 24) as f32
    };
    let mut out = Vec::new();
    for e in (0..n).step_by(stride as usize) {
        let faces = topo.edge_faces(e);
        if faces.len() < 2 {
            continue;
        }
        let [lo, hi] = topo.edge(e);
        for _ in 0..4 {
            let t = unit();
            let kmax = faces
                .iter()
                .map(|&(f, _)| chain.face_level(f))
                .max()
                .unwrap_or(0);
            let lod = unit() * (f32::from(kmax) + 1.0) - 0.5;
            let q: Vec<Query> = faces
                .iter()
                .map(|&(f, _)| {
                    let v = topo.face(f);
                    let b = std::array::from_fn(|c| {
                        if v[c] == lo {
                            1.0 - t
                        } else if v[c] == hi {
                            t
                        } else {
                            0.0
                        }
                    });
                    // The face's lod is relative to its own finest level: shift so that all
                    // faces read the same absolute level.
                    Query::new(f, b, lod - f32::from(kmax - chain.face_level(f)))
                })
                .collect();
            for w in q.windows(2) {
                out.push((w[0], w[1]));
            }
        }
    }
    out
}

fn seam(s: &mut TextureUnitSampler, filter: Filter, pairs: &[(Query, Query)]) -> f64 {
    let (a, b): (Vec<Query>, Vec<Query>) = pairs.iter().copied().unzip();
    let (mut oa, mut ob) = (vec![Color::ZERO; a.len()], vec![Color::ZERO; b.len()]);
    if s.sample(filter, &a, &mut oa).is_err() || s.sample(filter, &b, &mut ob).is_err() {
        return f64::NAN;
    }
    oa.iter()
        .zip(&ob)
        .map(|(x, y)| f64::from((*x - *y).abs().max_element()))
        .fold(0.0, f64::max)
}

/// One [`LayoutRecord`] per (scene, configuration of [`backends`] the scene can run), plus
/// the memory of the block packing and of the halving chain (float format, linear filtering)
/// for comparison.
pub fn layout_records(scenes: &[Scene]) -> Vec<LayoutRecord> {
    let mut configs: Vec<TextureUnitConfig> =
        backends().iter().flat_map(|b| b.unit_configs()).collect();
    for (packing, placement) in [
        (Packing::Block, LevelPlacement::Tight),
        (Packing::Quad, LevelPlacement::Tight),
        (Packing::Paired, LevelPlacement::Halving),
        (Packing::Block, LevelPlacement::Halving),
    ] {
        let mut c = TextureUnitConfig::default();
        c.layout.packing = packing;
        c.layout.placement = placement;
        configs.push(c);
    }
    let mut out = Vec::new();
    for scene in scenes {
        let pairs = seam_pairs(&scene.chain);
        for c in &configs {
            if TextureUnitSampler::capabilities_for(c)
                .check(&scene.requirements)
                .is_err()
            {
                continue;
            }
            let Ok(mut s) = TextureUnitSampler::new(&scene.chain, *c) else {
                continue;
            };
            let lay: &TextureLayout = s.layout();
            let m = lay.memory();
            let st = *lay.stats();
            let (pages, page) = (lay.page_count(), lay.page_size());
            out.push(LayoutRecord {
                scene: scene.name.clone(),
                config: c.name(),
                packing: c.layout.packing.name().into(),
                placement: c.layout.placement.name().into(),
                pages,
                page,
                shared_samples: m.shared_samples,
                used_ratio: m.used_ratio(),
                level_ratio: m.level_ratio(),
                allocated_ratio: m.allocated_ratio(),
                bytes: m.bytes(c.layout.format),
                corrections_clamped: st.corrections_clamped,
                corrections: st.corrections,
                seam_linear: seam(&mut s, Filter::Linear, &pairs),
                seam_trilinear: seam(&mut s, Filter::Trilinear, &pairs),
                seam_points: pairs.len(),
            });
        }
    }
    out
}

/// The `index.html` section of the layout records.
pub fn html(records: &[LayoutRecord]) -> String {
    let mut h = String::new();
    if records.is_empty() {
        return h;
    }
    h.push_str(
        "<h2>Hardware-path layout: memory and seams (cpu-texunit)</h2><p>Ratios are texels per \
         shared sample over all levels; used = samples and corrections, levels = the level \
         rectangles, allocated = the whole texture. Seam = largest difference of the two faces \
         of an edge at the same point and level.</p><table><tr><th>scene</th><th>config</th>\
         <th>pages</th><th>page</th><th>used</th><th>levels</th><th>allocated</th><th>bytes</th>\
         <th>clamped corrections</th><th>seam linear</th><th>seam trilinear</th><th>edge points</th></tr>",
    );
    for r in records {
        let _ = write!(
            h,
            "<tr><td>{}</td><td>{}</td><td class=n>{}</td><td>{}x{}</td><td class=n>{:.3}</td>\
             <td class=n>{:.3}</td><td class=n>{:.3}</td><td class=n>{}</td><td class=n>{} / {}</td>\
             <td class=n>{:.2e}</td><td class=n>{:.2e}</td><td class=n>{}</td></tr>",
            r.scene,
            r.config,
            r.pages,
            r.page[0],
            r.page[1],
            r.used_ratio,
            r.level_ratio,
            r.allocated_ratio,
            r.bytes,
            r.corrections_clamped,
            4 * r.corrections,
            r.seam_linear,
            r.seam_trilinear,
            r.seam_points
        );
    }
    h.push_str("</table>");
    h
}
