//! The bake report: textured models baked to mesh colors, rendered both ways, compared.
//!
//! For each asset and each resolution choice (a few fixed `R` and the automatic density), the
//! asset is baked ([`meshcolors_asset::bake`]) and rendered twice by the CPU rasterizer from
//! the same camera ([`Camera::framing`] of its bounds, 192 x 192):
//!
//! - **baked**: the mesh colors, filtered trilinearly ([`meshcolors::filter::sample`]) at each
//!   pixel's barycentrics and footprint, as every other run of the suite;
//! - **textured**: the original UV-textured mesh as texture hardware renders it: the UV
//!   interpolated at the pixel, the base color texture (sRGB decoded) read trilinearly from a
//!   box-filtered mip pyramid at the UV footprint (the barycentrics' screen derivatives
//!   through the UVs), times the material's factor and the vertex colors: the bake's source
//!   ([`meshcolors_asset::bake`]'s definition), rendered instead of baked.
//!
//! Both share the rasterizer's coverage, so every covered pixel is compared: RMS, max and PSNR
//! (peak 1) of the RGB channels in linear light, and PSNR after sRGB encoding (what a viewer
//! sees). The comparison is made twice:
//!
//! - **footprint** (`psnr_db`): both read at their pixel footprint, as renderers do. Besides
//!   the bake, this measures two different mip chains: the texture's 2x2 box levels at the
//!   footprint in texels against the mesh colors' hat-filtered levels at the footprint in
//!   lattice spacings of the barycentric lattice (`filter::lod_from_footprint`), which picks
//!   a level up to half a level coarser on a face whose lattice is skewed in UV (a triangle
//!   whose legs are a quad's side and diagonal), and, on a lattice finer than the texture,
//!   a level that went through more hat reductions than the texture's level went through box
//!   reductions: the mesh colors look softer where the texture has sharp detail.
//! - **finest** (`psnr_finest_db`): both at their finest level (texels bilinearly, mesh colors
//!   linearly): the bake's fidelity alone.
//!
//! Where every face reads one square texture (the globe, BoxTextured), the record also has the
//! **round trip** texture -> mesh colors -> texture ([`RoundTrip`]): the mesh colors exported
//! at the source's size through the asset's UVs, against the source over covered texels.
//!
//! Differences come from the lattice's resolution (detail finer than a lattice spacing is
//! averaged out), from the bake's footprint filter (a sample is the mean over its hat, then
//! linear filtering spreads it over its hat again), and, at UV seams, from the textured render
//! itself (bilinear and mip reads there blend texels across the island's border, which the
//! bake never reads). The report also gives the mesh colors' memory against the source
//! texture's (8-bit RGBA, once per image) and the bake's wall time per million stored samples
//! (a measurement on the machine at hand, not a test).
//!
//! Assets: a synthetic globe built in code (always), and, when Debian's `assimp-testmodels`
//! is installed, `BoxTextured.gltf` and `spider.obj` through
//! [`meshcolors_asset::import::load`] (listed as skipped otherwise, with the reason).

use std::f64::consts::PI;
use std::path::{Path, PathBuf};
use std::time::Instant;

use glam::{DVec4, Vec2, Vec3, Vec4};
use meshcolors::{Filter, MipChain, filter};
use meshcolors_asset::bake::texture::{LinearTexture, MipTexture, linear_to_srgb8};
use meshcolors_asset::bake::{BakeOptions, ResolutionChoice, bake};
use meshcolors_asset::export::{ExportFilter, ExportOptions, export_texture};
use meshcolors_asset::{Asset, Image, ImportSummary, Material, TextureRef, Wrap};
use serde::Serialize;

use crate::output::{Picture, file_part};
use crate::raster::{GBuffer, rasterize};
use crate::{Camera, HarnessError};

/// Width and height of the renders.
pub const IMAGE_SIZE: u32 = 384;

/// One asset baked at one resolution choice and compared.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BakeRecord {
    /// The asset's name.
    pub asset: String,
    /// Where it came from (a path, or `synthetic`).
    pub source: String,
    /// The resolution choice: `R=16`, `auto<=256`.
    pub resolution: String,
    /// Faces.
    pub faces: usize,
    /// Faces per resolution, `(R, faces)` for each `R` present.
    pub faces_by_resolution: Vec<(u32, u32)>,
    /// Stored colors.
    pub samples: u64,
    /// Stored colors on a UV or material seam.
    pub seam_samples: u64,
    /// Bytes of the mesh colors (`MeshColors::heap_bytes`, `f32` RGBA).
    pub mesh_color_bytes: u64,
    /// The same colors as 8-bit RGBA (4 bytes each), as an 8-bit texture stores them.
    pub mesh_color_bytes_rgba8: u64,
    /// Bytes of the source images (8-bit RGBA, `4 W H` each, once per image).
    pub texture_bytes: u64,
    /// `mesh_color_bytes_rgba8 / texture_bytes`: memory against the source at the same
    /// precision.
    pub memory_ratio: f64,
    /// Wall time of the bake, seconds.
    pub bake_seconds: f64,
    /// `bake_seconds` per million stored colors.
    pub seconds_per_million_samples: f64,
    /// Source texture reads (bilinear, 4 texels each).
    pub lookups: u64,
    /// Pixels compared (covered by the mesh).
    pub pixels: usize,
    /// RMS of the RGB differences, linear.
    pub rms: f64,
    /// Largest RGB difference, linear.
    pub max: f64,
    /// PSNR of the linear RGB differences, dB (peak 1).
    pub psnr_db: f64,
    /// PSNR after sRGB encoding both renders (not quantized), dB.
    pub psnr_srgb_db: f64,
    /// [`BakeRecord::rms`] with both renders read at their finest level (the mesh colors
    /// linearly, the texture bilinearly): the bake's fidelity without the two mip chains'
    /// different prefilters and level choices.
    pub rms_finest: f64,
    /// [`BakeRecord::max`] at the finest level.
    pub max_finest: f64,
    /// [`BakeRecord::psnr_db`] at the finest level.
    pub psnr_finest_db: f64,
    /// The round trip texture -> mesh colors -> texture, for an asset whose faces all read
    /// one square texture: `null` otherwise.
    pub round_trip: Option<RoundTrip>,
    /// The renders and the difference image, relative to the output folder.
    pub images: BakeImages,
}

/// The round trip of one [`BakeRecord`]: the mesh colors exported back into a texture of the
/// source's size through the asset's UVs ([`meshcolors_asset::export::export_texture`], its
/// default filter (the finest level), no gutter), compared with the source over the texels a
/// face covers.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RoundTrip {
    /// The texture's side.
    pub size: u32,
    /// Texels compared.
    pub texels: u64,
    /// RMS of the RGB differences, linear.
    pub rms: f64,
    /// Largest RGB difference, linear.
    pub max: f64,
    /// PSNR, dB (peak 1).
    pub psnr_db: f64,
    /// The exported texture, relative to the output folder.
    pub image: Option<String>,
}

/// The images of one [`BakeRecord`], relative to the output folder.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct BakeImages {
    /// The mesh colors rendered.
    pub baked: Option<String>,
    /// The UV-textured mesh rendered.
    pub textured: Option<String>,
    /// `|baked - textured|`, the largest RGB channel times [`DIFF_GAIN`], as gray.
    pub diff: Option<String>,
}

/// The gain of the difference images.
pub const DIFF_GAIN: f32 = 8.0;

/// An asset the report could not measure, and why.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BakeSkipped {
    /// The asset.
    pub asset: String,
    /// Why.
    pub reason: String,
}

/// Everything the bake report measured.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct BakeReport {
    /// One record per (asset, resolution choice).
    pub records: Vec<BakeRecord>,
    /// Assets not measured.
    pub skipped: Vec<BakeSkipped>,
}

/// An asset to measure: the model, where the camera looks from, and the choices to bake.
#[derive(Debug, Clone)]
pub struct BakeCase {
    /// Its name in the report and the image files.
    pub name: String,
    /// The model.
    pub asset: Asset,
    /// The direction the camera looks from (towards the eye).
    pub from: Vec3,
    /// The radius of the model's bounding sphere over its bounding box's half-diagonal
    /// (`1 / sqrt(3)` for a sphere): the camera frames that sphere.
    pub zoom: f32,
    /// The resolution choices to bake.
    pub choices: Vec<ResolutionChoice>,
}

/// Where the report writes, and what it prints.
#[derive(Debug, Clone, Default)]
pub struct BakeReportOptions {
    /// The suite's output folder; images go to its `bake/` folder (`None`: none written).
    pub out_dir: Option<PathBuf>,
    /// Print a line per bake to stderr.
    pub progress: bool,
}

/// The folder of the assimp test models.
pub const ASSIMP_MODELS: &str = "/usr/share/assimp/models";

/// The report's cases: the synthetic globe, and the assimp models that are installed (the
/// others are returned as skipped).
pub fn default_cases() -> (Vec<BakeCase>, Vec<BakeSkipped>) {
    let auto = |max| ResolutionChoice::Auto {
        max,
        budget_bytes: None,
    };
    let mut cases = vec![BakeCase {
        name: "globe".into(),
        asset: globe(24, 12, 256, 256),
        from: Vec3::new(1.0, 0.45, 0.55),
        zoom: 1.0 / 3f32.sqrt(),
        choices: vec![
            ResolutionChoice::Fixed(4),
            ResolutionChoice::Fixed(16),
            ResolutionChoice::Fixed(64),
            auto(256),
        ],
    }];
    let mut skipped = Vec::new();
    // The largest automatic R of each: the spider's 1312 faces read 2.9 MB of textures,
    // repeated over their UVs, so R = 32 keeps its bake near a second on two cores.
    let models = [
        (
            "box-textured",
            "glTF2/BoxTextured-glTF/BoxTextured.gltf",
            Vec3::new(1.0, 0.8, 1.3),
            128,
        ),
        ("spider", "OBJ/spider.obj", Vec3::new(0.3, 1.0, 1.0), 32),
    ];
    for (name, rel, from, max_auto) in models {
        let path = Path::new(ASSIMP_MODELS).join(rel);
        if !path.is_file() {
            skipped.push(BakeSkipped {
                asset: name.into(),
                reason: format!(
                    "{} not found (Debian package assimp-testmodels)",
                    path.display()
                ),
            });
            continue;
        }
        match meshcolors_asset::import::load(&path, &meshcolors_asset::ImportOptions::default()) {
            Ok(asset) => cases.push(BakeCase {
                name: name.into(),
                asset,
                from,
                zoom: 1.0,
                choices: vec![
                    ResolutionChoice::Fixed(4),
                    ResolutionChoice::Fixed(16),
                    auto(max_auto),
                ],
            }),
            Err(e) => skipped.push(BakeSkipped {
                asset: name.into(),
                reason: e.to_string(),
            }),
        }
    }
    (cases, skipped)
}

/// Runs the report on [`default_cases`].
///
/// Errors: a bake or render that fails (a bug: the cases are valid), an image that cannot be
/// written.
pub fn run(opts: &BakeReportOptions) -> Result<BakeReport, HarnessError> {
    let (cases, skipped) = default_cases();
    let mut report = measure(&cases, opts)?;
    report.skipped.extend(skipped);
    Ok(report)
}

/// Bakes, renders and compares every case. Stale PNGs of an earlier report are removed
/// first.
///
/// Errors: as [`run`].
pub fn measure(cases: &[BakeCase], opts: &BakeReportOptions) -> Result<BakeReport, HarnessError> {
    if let Some(dir) = &opts.out_dir {
        clear_pngs(&dir.join("bake"))?;
    }
    let mut report = BakeReport::default();
    for case in cases {
        let render = Render::new(&case.asset, case.from, case.zoom)?;
        let textured = render.textured(&case.asset, Lookup::Footprint)?;
        let textured_finest = render.textured(&case.asset, Lookup::Finest)?;
        let textured_file = save(
            opts,
            &format!("{}_textured.png", file_part(&case.name)),
            &picture(&textured),
        )?;
        for &choice in &case.choices {
            let o = BakeOptions {
                resolution: choice,
                ..BakeOptions::default()
            };
            let t = Instant::now();
            let baked = bake(&case.asset, &o)?;
            let secs = t.elapsed().as_secs_f64();
            let chain = MipChain::try_build(&baked.colors)?;
            let image = render.baked(&chain, Lookup::Footprint)?;
            let cmp = compare(&image, &textured);
            let finest = render.baked(&chain, Lookup::Finest)?;
            let cmp_finest = compare(&finest, &textured_finest);
            let label = match choice {
                ResolutionChoice::Fixed(r) => format!("R={r}"),
                ResolutionChoice::Auto { max, .. } => format!("auto<={max}"),
            };
            let stem = format!("{}_{}", file_part(&case.name), file_part(&label));
            let round_trip = match single_square_texture(&case.asset) {
                Some(image) => Some(round_trip(&case.asset, image, &chain, opts, &stem)?),
                None => None,
            };
            let images = BakeImages {
                baked: save(opts, &format!("{stem}_baked.png"), &picture(&image))?,
                textured: textured_file.clone(),
                diff: save(
                    opts,
                    &format!("{stem}_diff.png"),
                    &diff_picture(&image, &textured),
                )?,
            };
            let s = &baked.stats;
            let rgba8 = 4 * s.samples;
            let rec = BakeRecord {
                asset: case.name.clone(),
                source: case.asset.source.clone(),
                resolution: label,
                faces: case.asset.faces.len(),
                faces_by_resolution: s
                    .faces_by_resolution
                    .iter()
                    .enumerate()
                    .filter(|(_, n)| **n > 0)
                    .map(|(k, &n)| (1u32 << k, n))
                    .collect(),
                samples: s.samples,
                seam_samples: s.seam_samples,
                mesh_color_bytes: s.mesh_color_bytes,
                mesh_color_bytes_rgba8: rgba8,
                texture_bytes: s.source_texture_bytes,
                memory_ratio: if s.source_texture_bytes > 0 {
                    rgba8 as f64 / s.source_texture_bytes as f64
                } else {
                    f64::NAN
                },
                bake_seconds: secs,
                seconds_per_million_samples: secs / (s.samples as f64 / 1e6),
                lookups: s.lookups,
                pixels: cmp.pixels,
                rms: cmp.rms,
                max: cmp.max,
                psnr_db: cmp.psnr,
                psnr_srgb_db: cmp.psnr_srgb,
                rms_finest: cmp_finest.rms,
                max_finest: cmp_finest.max,
                psnr_finest_db: cmp_finest.psnr,
                round_trip,
                images,
            };
            if opts.progress {
                eprintln!(
                    "bake {} {}: PSNR {:.2} dB, {} samples in {:.3} s",
                    rec.asset, rec.resolution, rec.psnr_db, rec.samples, rec.bake_seconds
                );
            }
            report.records.push(rec);
        }
    }
    Ok(report)
}

/// A render: per pixel, nothing or linear RGBA.
type Image2 = Vec<Option<DVec4>>;

/// How both renders read their colors.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Lookup {
    /// Trilinear at the pixel's footprint (a renderer's choice of mip level).
    Footprint,
    /// At the finest level: bilinear texels, linear mesh colors.
    Finest,
}

/// The rasterized view of an asset, shared by both renders.
struct Render {
    gbuffer: GBuffer,
}

impl Render {
    fn new(asset: &Asset, from: Vec3, zoom: f32) -> Result<Render, HarnessError> {
        let first = asset.positions.first().copied().unwrap_or(Vec3::ZERO);
        let (lo, hi) = asset
            .positions
            .iter()
            .fold((first, first), |(lo, hi), &p| (lo.min(p), hi.max(p)));
        let (centre, half) = ((lo + hi) * 0.5, (hi - lo) * 0.5 * zoom);
        let cam = Camera::framing(centre - half, centre + half, from, IMAGE_SIZE, IMAGE_SIZE);
        let gbuffer = rasterize(
            &asset.positions,
            &asset.faces,
            &cam.view_proj(),
            IMAGE_SIZE,
            IMAGE_SIZE,
        )?;
        Ok(Render { gbuffer })
    }

    /// The mesh colors, trilinear at each pixel's footprint, or linear at the finest level.
    fn baked(&self, chain: &MipChain, lookup: Lookup) -> Result<Image2, HarnessError> {
        let (queries, index) = self.gbuffer.queries(chain)?;
        let mut out = vec![None; self.gbuffer.len()];
        for (q, &n) in queries.iter().zip(&index) {
            let c = match lookup {
                Lookup::Footprint => filter::sample(chain, Filter::Trilinear, q)?,
                Lookup::Finest => {
                    let q = meshcolors::Query::new(q.face, q.bary, f32::NEG_INFINITY);
                    filter::sample(chain, Filter::Linear, &q)?
                }
            };
            out[n as usize] = Some(c.as_dvec4());
        }
        Ok(out)
    }

    /// The UV-textured mesh: factor times the texture read at the interpolated UV (trilinearly
    /// at its footprint, or bilinearly at the finest level), times the interpolated vertex
    /// colors.
    fn textured(&self, asset: &Asset, lookup: Lookup) -> Result<Image2, HarnessError> {
        // One pyramid per (image, wrap) in use.
        let mut pyramids: Vec<((u32, [Wrap; 2]), MipTexture)> = Vec::new();
        let limits = meshcolors::Limits::DEFAULT;
        for m in &asset.materials {
            if let Some(t) = m.base_color_texture
                && !pyramids.iter().any(|(k, _)| *k == (t.image, t.wrap))
            {
                let img = asset.images.get(t.image as usize).ok_or_else(|| {
                    meshcolors::Error::Malformed(format!("image {} out of range", t.image))
                })?;
                let base = LinearTexture::from_image(img, t.wrap, &limits)?;
                pyramids.push(((t.image, t.wrap), MipTexture::new(base, &limits)?));
            }
        }
        let mut out = vec![None; self.gbuffer.len()];
        for (n, px) in self.gbuffer.pixels.iter().enumerate() {
            let Some(frag) = px else { continue };
            let f = frag.face as usize;
            let material = asset.face_material[f].and_then(|m| asset.materials.get(m as usize));
            let mut c = material.map_or(DVec4::ONE, |m| m.base_color.as_dvec4());
            let b = frag.bary.map(f64::from);
            let uvs = asset.face_uvs.as_ref().and_then(|u| u[f]);
            if let (Some(m), Some(uv)) = (material, uvs)
                && let Some(t) = m.base_color_texture
                && let Some((_, tex)) = pyramids.iter().find(|(k, _)| *k == (t.image, t.wrap))
            {
                let p = uv.map(|q| q.as_dvec2());
                let at = p[0] * b[0] + p[1] * b[1] + p[2] * b[2];
                // b0 = 1 - b1 - b2: d uv = db1 (uv1 - uv0) + db2 (uv2 - uv0).
                let d = |db: [f32; 2]| {
                    (p[1] - p[0]) * f64::from(db[0]) + (p[2] - p[0]) * f64::from(db[1])
                };
                c *= match lookup {
                    Lookup::Footprint => tex.trilinear(at, d(frag.db_dx), d(frag.db_dy)),
                    Lookup::Finest => tex.levels()[0].bilinear(at),
                };
            }
            if let Some(col) = asset.face_colors.as_ref().and_then(|v| v[f]) {
                c *= col[0].as_dvec4() * b[0] + col[1].as_dvec4() * b[1] + col[2].as_dvec4() * b[2];
            }
            out[n] = Some(c);
        }
        Ok(out)
    }
}

/// The difference of two renders over the pixels both cover.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Comparison {
    pixels: usize,
    rms: f64,
    max: f64,
    psnr: f64,
    psnr_srgb: f64,
}

fn srgb(x: f64) -> f64 {
    let x = x.clamp(0.0, 1.0);
    if x <= 0.003_130_8 {
        12.92 * x
    } else {
        1.055 * x.powf(1.0 / 2.4) - 0.055
    }
}

fn psnr(mse: f64) -> f64 {
    meshcolors_asset::export::psnr(mse)
}

fn compare(a: &Image2, b: &Image2) -> Comparison {
    let (mut sum, mut sum_srgb, mut max, mut pixels) = (0.0f64, 0.0f64, 0.0f64, 0usize);
    for (x, y) in a.iter().zip(b) {
        if let (Some(x), Some(y)) = (x, y) {
            pixels += 1;
            for c in 0..3 {
                let d = x[c] - y[c];
                sum += d * d;
                max = max.max(d.abs());
                let ds = srgb(x[c]) - srgb(y[c]);
                sum_srgb += ds * ds;
            }
        }
    }
    let n = (3 * pixels.max(1)) as f64;
    Comparison {
        pixels,
        rms: (sum / n).sqrt(),
        max,
        psnr: psnr(sum / n),
        psnr_srgb: psnr(sum_srgb / n),
    }
}

fn picture(img: &Image2) -> Picture {
    let lin: Vec<Vec4> = img
        .iter()
        .map(|c| c.map_or(crate::scene::BACKGROUND, |c| c.as_vec4()))
        .collect();
    Picture::from_linear(IMAGE_SIZE, IMAGE_SIZE, &lin)
}

fn diff_picture(a: &Image2, b: &Image2) -> Picture {
    let lin: Vec<Vec4> = a
        .iter()
        .zip(b)
        .map(|(x, y)| match (x, y) {
            (Some(x), Some(y)) => {
                let d = (*x - *y).truncate().abs().max_element() as f32 * DIFF_GAIN;
                Vec4::new(d, d, d, 1.0)
            }
            _ => Vec4::new(0.0, 0.0, 0.0, 1.0),
        })
        .collect();
    Picture::from_linear(IMAGE_SIZE, IMAGE_SIZE, &lin)
}

fn save(
    opts: &BakeReportOptions,
    name: &str,
    pic: &Picture,
) -> Result<Option<String>, HarnessError> {
    let Some(dir) = &opts.out_dir else {
        return Ok(None);
    };
    let rel = format!("bake/{name}");
    pic.save(&dir.join(&rel))?;
    Ok(Some(rel))
}

fn clear_pngs(dir: &Path) -> Result<(), HarnessError> {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Ok(());
    };
    for e in entries.flatten() {
        let p = e.path();
        if p.extension().is_some_and(|x| x == "png") && p.is_file() {
            std::fs::remove_file(&p).map_err(|source| HarnessError::Io { path: p, source })?;
        }
    }
    Ok(())
}

/// The image every face of `asset` reads, when there is one and it is square, and every face
/// has UVs and a material with that texture.
fn single_square_texture(asset: &Asset) -> Option<u32> {
    let uvs = asset.face_uvs.as_ref()?;
    let mut image = None;
    for (f, m) in asset.face_material.iter().enumerate() {
        let t = asset.materials.get((*m)? as usize)?.base_color_texture?;
        uvs[f]?;
        match image {
            None => image = Some(t.image),
            Some(i) if i != t.image => return None,
            Some(_) => {}
        }
    }
    let img = asset.images.get(image? as usize)?;
    (img.width == img.height).then_some(image?)
}

/// Exports `chain` at the size of `asset`'s image `image` and compares it with the image.
fn round_trip(
    asset: &Asset,
    image: u32,
    chain: &MipChain,
    opts: &BakeReportOptions,
    stem: &str,
) -> Result<RoundTrip, HarnessError> {
    let img = &asset.images[image as usize];
    let uvs = asset.face_uvs.as_deref().unwrap_or(&[]);
    let o = ExportOptions {
        size: img.width,
        gutter: 0,
        filter: ExportFilter::Finest,
        ..ExportOptions::default()
    };
    let out = export_texture(chain, uvs, &o)?;
    let reference =
        LinearTexture::from_image(img, [Wrap::ClampToEdge; 2], &meshcolors::Limits::DEFAULT)?;
    let e = out.error_against(&reference)?;
    let file = match &opts.out_dir {
        Some(dir) => {
            let rel = format!("bake/{stem}_export.png");
            let path = dir.join(&rel);
            if let Some(parent) = path.parent() {
                std::fs::create_dir_all(parent).map_err(|source| HarnessError::Io {
                    path: parent.to_path_buf(),
                    source,
                })?;
            }
            out.save_png(&path)?;
            Some(rel)
        }
        None => None,
    };
    Ok(RoundTrip {
        size: img.width,
        texels: e.texels,
        rms: e.rms,
        max: e.max,
        psnr_db: e.psnr_db,
        image: file,
    })
}

/// A UV sphere of radius 1 with `segments` meridians and `rings` parallels, textured with a
/// `w x h` sRGB latitude-longitude map: continents, oceans and a 30 degree grid, defined on
/// the sphere so that the texture matches itself across the `u = 0 / 1` seam and at the poles.
/// Positions are shared (one vertex at each pole, one per meridian and parallel), UVs per face
/// corner: the seam meridian is one edge column with `u = 0` on one side and `u = 1` on the
/// other, and each pole one vertex with a different `u` in each face.
pub fn globe(segments: u32, rings: u32, w: u32, h: u32) -> Asset {
    let segments = segments.max(3);
    let rings = rings.max(2);
    let mut positions = vec![Vec3::Y];
    let ring = |r: u32, i: u32| 1 + (r - 1) * segments + i % segments;
    for r in 1..rings {
        let theta = PI * f64::from(r) / f64::from(rings);
        for i in 0..segments {
            let phi = 2.0 * PI * f64::from(i) / f64::from(segments);
            positions.push(Vec3::new(
                (theta.sin() * phi.cos()) as f32,
                theta.cos() as f32,
                (theta.sin() * phi.sin()) as f32,
            ));
        }
    }
    let south = positions.len() as u32;
    positions.push(-Vec3::Y);
    let (sf, rf) = (segments as f32, rings as f32);
    let uv = |i: u32, r: u32| Vec2::new(i as f32 / sf, r as f32 / rf);
    let mut faces = Vec::new();
    let mut uvs = Vec::new();
    for i in 0..segments {
        let pole_u = (i as f32 + 0.5) / sf;
        faces.push([0, ring(1, i + 1), ring(1, i)]);
        uvs.push(Some([Vec2::new(pole_u, 0.0), uv(i + 1, 1), uv(i, 1)]));
        for r in 1..rings - 1 {
            let (a, b) = (ring(r, i), ring(r, i + 1));
            let (c, d) = (ring(r + 1, i + 1), ring(r + 1, i));
            faces.push([a, b, c]);
            uvs.push(Some([uv(i, r), uv(i + 1, r), uv(i + 1, r + 1)]));
            faces.push([a, c, d]);
            uvs.push(Some([uv(i, r), uv(i + 1, r + 1), uv(i, r + 1)]));
        }
        faces.push([south, ring(rings - 1, i), ring(rings - 1, i + 1)]);
        uvs.push(Some([
            Vec2::new(pole_u, 1.0),
            uv(i, rings - 1),
            uv(i + 1, rings - 1),
        ]));
    }
    let n = faces.len();
    Asset {
        source: "synthetic".into(),
        positions,
        faces,
        face_uvs: Some(uvs),
        face_colors: None,
        face_material: vec![Some(0); n],
        materials: vec![Material {
            name: "globe".into(),
            base_color: Vec4::ONE,
            base_color_texture: Some(TextureRef {
                image: 0,
                wrap: [Wrap::Repeat, Wrap::ClampToEdge],
            }),
        }],
        images: vec![globe_texture(w, h)],
        summary: ImportSummary {
            triangles: n,
            ..ImportSummary::default()
        },
    }
}

/// The globe's latitude-longitude map (see [`globe`]).
fn globe_texture(w: u32, h: u32) -> Image {
    let mut texels = Vec::with_capacity(w as usize * h as usize);
    let smooth = |e0: f64, e1: f64, x: f64| {
        let t = ((x - e0) / (e1 - e0)).clamp(0.0, 1.0);
        t * t * (3.0 - 2.0 * t)
    };
    for y in 0..h {
        for x in 0..w {
            let u = (f64::from(x) + 0.5) / f64::from(w);
            let v = (f64::from(y) + 0.5) / f64::from(h);
            let (phi, theta) = (2.0 * PI * u, PI * v);
            let d = [
                theta.sin() * phi.cos(),
                theta.cos(),
                theta.sin() * phi.sin(),
            ];
            // Continents: a smooth function on the sphere, thresholded with a soft edge.
            let n = (3.1 * d[0] + 1.0).sin() * (2.3 * d[1] + 0.5).sin() * (2.7 * d[2] + 2.0).sin()
                + 0.45 * (7.0 * d[0]).sin() * (6.0 * d[2] + 1.0).sin() * (5.0 * d[1]).cos();
            let land = smooth(0.02, 0.08, n);
            let ice = smooth(0.8, 0.9, d[1].abs());
            let ocean = [0.02, 0.08 + 0.05 * d[1], 0.30];
            let green = [0.10 + 0.25 * n.max(0.0), 0.30 - 0.1 * n.abs(), 0.05];
            let mut c: [f64; 3] = core::array::from_fn(|k| {
                let x = ocean[k] + (green[k] - ocean[k]) * land;
                x + (0.85 - x) * ice
            });
            // A 30 degree grid, about 1.5 texels wide: detail at the texture's resolution.
            let lon = u * 12.0;
            let lat = v * 6.0;
            let line_u = ((lon - lon.round()).abs() * f64::from(w) / 12.0) < 0.75;
            let line_v = ((lat - lat.round()).abs() * f64::from(h) / 6.0) < 0.75;
            if line_u || line_v {
                c = [0.9, 0.75, 0.2];
            }
            texels.push([
                linear_to_srgb8(c[0] as f32),
                linear_to_srgb8(c[1] as f32),
                linear_to_srgb8(c[2] as f32),
                255,
            ]);
        }
    }
    Image {
        name: "<globe>".into(),
        width: w,
        height: h,
        texels,
        srgb: true,
    }
}

/// The report as text: one line per record, then the skipped assets.
pub fn table(report: &BakeReport) -> String {
    use std::fmt::Write as _;
    let mut s = String::new();
    if report.records.is_empty() && report.skipped.is_empty() {
        return s;
    }
    let _ = writeln!(
        s,
        "bake report (mesh colors vs the UV-textured mesh, {IMAGE_SIZE}x{IMAGE_SIZE} CPU renders):"
    );
    let _ = writeln!(
        s,
        "  {:<13} {:<9} {:>9} {:>8} {:>8} {:>9} {:>9} {:>11} {:>9} {:>8} {:>9}  R histogram",
        "asset",
        "R",
        "samples",
        "rms",
        "max",
        "PSNR dB",
        "sRGB dB",
        "finest dB",
        "trip dB",
        "memory",
        "s/M smp"
    );
    for r in &report.records {
        let hist: Vec<String> = r
            .faces_by_resolution
            .iter()
            .map(|(res, n)| format!("{res}:{n}"))
            .collect();
        let _ = writeln!(
            s,
            "  {:<13} {:<9} {:>9} {:>8.2e} {:>8.2e} {:>9.2} {:>9.2} {:>11.2} {:>9} {:>8.3} {:>9.3}  {}",
            r.asset,
            r.resolution,
            r.samples,
            r.rms,
            r.max,
            r.psnr_db,
            r.psnr_srgb_db,
            r.psnr_finest_db,
            r.round_trip
                .as_ref()
                .map_or_else(|| "-".to_string(), |t| format!("{:.2}", t.psnr_db)),
            r.memory_ratio,
            r.seconds_per_million_samples,
            hist.join(" ")
        );
    }
    for k in &report.skipped {
        let _ = writeln!(s, "  skipped {}: {}", k.asset, k.reason);
    }
    s
}

/// The report as an HTML section: the table and each record's images.
pub fn html(report: &BakeReport) -> String {
    use std::fmt::Write as _;
    let esc = |s: &str| {
        s.replace('&', "&amp;")
            .replace('<', "&lt;")
            .replace('>', "&gt;")
    };
    let mut h = String::new();
    if report.records.is_empty() && report.skipped.is_empty() {
        return h;
    }
    h.push_str("<h2>Bake report</h2><p>Each asset baked to mesh colors and rendered by the CPU rasterizer, against the UV-textured mesh (trilinear texture reads at the UV footprint) from the same camera. Errors over covered pixels, RGB, linear, both read at the pixel footprint (as renderers do), and both at their finest level (the bake's fidelity alone); round trip: the mesh colors exported back to a texture of the source's size through the asset's UVs, against the source over covered texels; memory: the mesh colors as 8-bit RGBA over the source texture's bytes; bake time per million stored samples (wall time).</p><table><tr><th>asset</th><th>R</th><th>faces by R</th><th>samples</th><th>seam samples</th><th>rms</th><th>max</th><th>PSNR dB</th><th>PSNR sRGB dB</th><th>finest: max</th><th>finest: PSNR dB</th><th>round trip: PSNR dB</th><th>mesh colors (f32) bytes</th><th>texture bytes</th><th>memory ratio (8-bit)</th><th>bake s</th><th>s / M samples</th></tr>");
    for r in &report.records {
        let hist: Vec<String> = r
            .faces_by_resolution
            .iter()
            .map(|(res, n)| format!("{res}: {n}"))
            .collect();
        let _ = write!(
            h,
            "<tr><td>{}</td><td>{}</td><td>{}</td><td class=n>{}</td><td class=n>{}</td><td class=n>{:.2e}</td><td class=n>{:.2e}</td><td class=n>{:.2}</td><td class=n>{:.2}</td><td class=n>{:.2e}</td><td class=n>{:.2}</td><td class=n>{}</td><td class=n>{}</td><td class=n>{}</td><td class=n>{:.3}</td><td class=n>{:.3}</td><td class=n>{:.3}</td></tr>",
            esc(&r.asset),
            esc(&r.resolution),
            hist.join(", "),
            r.samples,
            r.seam_samples,
            r.rms,
            r.max,
            r.psnr_db,
            r.psnr_srgb_db,
            r.max_finest,
            r.psnr_finest_db,
            r.round_trip
                .as_ref()
                .map_or_else(|| "-".to_string(), |t| format!("{:.2}", t.psnr_db)),
            r.mesh_color_bytes,
            r.texture_bytes,
            r.memory_ratio,
            r.bake_seconds,
            r.seconds_per_million_samples
        );
    }
    h.push_str("</table>");
    for k in &report.skipped {
        let _ = write!(h, "<p>skipped {}: {}</p>", esc(&k.asset), esc(&k.reason));
    }
    for r in &report.records {
        let _ = write!(
            h,
            "<div class=run><p><b>{} {}</b></p>",
            esc(&r.asset),
            esc(&r.resolution)
        );
        let export = r.round_trip.as_ref().and_then(|t| t.image.clone());
        for (cap, img) in [
            ("baked", &r.images.baked),
            ("textured", &r.images.textured),
            ("difference x8", &r.images.diff),
            ("exported texture", &export),
        ] {
            if let Some(f) = img {
                let _ = write!(
                    h,
                    "<figure><img src=\"{0}\" width=192><figcaption>{cap}</figcaption></figure>",
                    esc(f)
                );
            }
        }
        h.push_str("</div>");
    }
    h
}

/// The difference of two renders of the same geometry (see the [module docs](self)): RGB,
/// linear, over the pixels the mesh covers.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Difference {
    /// Pixels compared.
    pub pixels: usize,
    /// RMS, both read at the footprint.
    pub rms: f64,
    /// Largest channel difference, at the footprint.
    pub max: f64,
    /// PSNR, dB (peak 1), at the footprint.
    pub psnr_db: f64,
    /// Largest channel difference, both read at their finest level.
    pub max_finest: f64,
    /// PSNR at the finest level, dB.
    pub psnr_finest_db: f64,
}

/// Bakes `baked` with `options` and compares its render with the textured render of
/// `textured` (the same geometry; normally the same asset), from `from` at `zoom` (see
/// [`BakeCase`]): what each record of the report measures, for tests and for a control that
/// must differ.
///
/// Errors: as [`run`]; [`meshcolors::Error::LengthMismatch`] when the two do not have the
/// same faces.
pub fn difference(
    baked: &Asset,
    textured: &Asset,
    from: Vec3,
    zoom: f32,
    options: &BakeOptions,
) -> Result<Difference, HarnessError> {
    if baked.faces != textured.faces || baked.positions != textured.positions {
        return Err(meshcolors::Error::LengthMismatch {
            what: "geometry of the two assets compared",
            expected: baked.faces.len(),
            actual: textured.faces.len(),
        }
        .into());
    }
    let render = Render::new(textured, from, zoom)?;
    let t = render.textured(textured, Lookup::Footprint)?;
    let chain = MipChain::try_build(&bake(baked, options)?.colors)?;
    let b = render.baked(&chain, Lookup::Footprint)?;
    let c = compare(&b, &t);
    let f = compare(
        &render.baked(&chain, Lookup::Finest)?,
        &render.textured(textured, Lookup::Finest)?,
    );
    Ok(Difference {
        pixels: c.pixels,
        rms: c.rms,
        max: c.max,
        psnr_db: c.psnr,
        max_finest: f.max,
        psnr_finest_db: f.psnr,
    })
}
