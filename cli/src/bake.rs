//! `meshcolors bake`: import an asset, bake its mesh colors, save them with the positions and
//! per-corner UVs; and the import and bake that `render` and `export-texture` run on assets.

use std::path::Path;
use std::time::Instant;

use glam::Vec2;
use meshcolors::file::{Positions, WriteOptions};
use meshcolors::{Error, FileProblem, Limits};
use meshcolors_asset::bake::{
    BakeError, BakeOptions, BakeSource, BakeStats, Baked, ResolutionChoice,
};
use meshcolors_asset::import::{AccessRule, FileAccess, ImportError, ImportErrorKind};
use meshcolors_asset::{Asset, ImportOptions, ImportSummary};

use crate::args::{AccessArgs, BakeArgs, Density, Source};
use crate::fail::{Exit, Failure};
use crate::info::encoding_name;
use crate::output::Output;
use crate::progress::Verbosity;
use crate::render::Model;

/// Bytes in the megabyte of `--budget`.
const MEGABYTE: f64 = 1e6;

/// Runs `bake`.
pub(crate) fn run(a: &BakeArgs, v: Verbosity) -> Result<(), Failure> {
    let options = bake_options(a)?;
    let mut out = Output::create(&a.output, &[&a.asset])?;
    let asset = import(&a.asset, a.weld, &a.access, v)?;
    let start = Instant::now();
    let baked = bake(&a.asset, &asset, &options, v)?;
    let seconds = start.elapsed().as_secs_f64();
    let positions = Positions::F32(asset.positions.clone());
    let uvs = corner_uvs(&asset);
    if uvs.is_none() {
        let why = match &asset.face_uvs {
            None => "the asset has no UVs".to_owned(),
            Some(u) => format!(
                "{} of {} faces have no UVs",
                u.iter().filter(|x| x.is_none()).count(),
                u.len()
            ),
        };
        v.note(format!(
            "note: UVs not stored ({why}); export-texture will need --uv-from"
        ));
    }
    let write = WriteOptions {
        encoding: a.encoding.file(),
        positions: Some(&positions),
        uvs: uvs.as_deref(),
    };
    let bytes =
        meshcolors::file::write(&baked.colors, &write, out.writer()).map_err(|e| match &e {
            Error::File {
                problem: FileProblem::Io(_),
                ..
            } => Failure::output(&a.output, e),
            _ => Failure::new(
                Exit::BadInput,
                a.output.display().to_string(),
                format!(
                    "cannot store the baked colors as {}: {e}",
                    encoding_name(write.encoding)
                ),
            ),
        })?;
    out.commit()?;
    if !v.quiet {
        println!(
            "wrote {}: {} faces, {} samples, {bytes} bytes ({}), baked in {seconds:.2} s",
            crate::fail::printable(&a.output.display().to_string()),
            baked.colors.topology().face_count(),
            baked.colors.stored_samples(),
            encoding_name(write.encoding),
        );
    }
    Ok(())
}

/// The bake options of the command line. Fails (exit 2) on values the bake would refuse as
/// options, before any work.
fn bake_options(a: &BakeArgs) -> Result<BakeOptions, Failure> {
    let pow2 = |option: &str, r: u32| {
        meshcolors::Resolution::new(r).map_err(|e| Failure::usage(option, e))
    };
    let resolution = match (a.resolution, a.density) {
        (Some(r), _) => {
            pow2("--resolution", r)?;
            ResolutionChoice::Fixed(r)
        }
        (None, Some(Density::Auto) | None) => {
            let default_max = match ResolutionChoice::default() {
                ResolutionChoice::Auto { max, .. } => max,
                ResolutionChoice::Fixed(r) => r,
            };
            let max = a.max_resolution.unwrap_or(default_max);
            pow2("--max-resolution", max)?;
            let budget_bytes = match a.budget {
                None => None,
                Some(mb) if mb.is_finite() && mb > 0.0 => Some((mb * MEGABYTE) as u64),
                Some(mb) => {
                    return Err(Failure::usage(
                        "--budget",
                        format!("{mb}: must be a positive number of megabytes"),
                    ));
                }
            };
            ResolutionChoice::Auto { max, budget_bytes }
        }
    };
    check_weld(a.weld)?;
    Ok(BakeOptions {
        resolution,
        source: match a.source {
            Source::Texture => BakeSource::Texture,
            Source::VertexColors => BakeSource::VertexColors,
        },
        ..BakeOptions::default()
    })
}

/// Fails (exit 2) unless the weld distance is finite and not negative.
pub(crate) fn check_weld(weld: Option<f32>) -> Result<(), Failure> {
    match weld {
        Some(eps) if !(eps.is_finite() && eps >= 0.0) => Err(Failure::usage(
            "--weld",
            format!("{eps}: must be a finite distance, 0 or more"),
        )),
        _ => Ok(()),
    }
}

/// Every face's UVs, when every face has them (the file stores UVs for all faces or none).
fn corner_uvs(asset: &Asset) -> Option<Vec<[Vec2; 3]>> {
    asset.face_uvs.as_ref()?.iter().copied().collect()
}

/// Imports `path` (merging positions within `weld`, when given; reading what it names under
/// the file-access policy widened by `access`) and prints its summary.
/// Fails (exit 1) with the importer's error naming the file and where in it (exit 2 for an
/// option the importer refuses).
pub(crate) fn import(
    path: &Path,
    weld: Option<f32>,
    access: &AccessArgs,
    v: Verbosity,
) -> Result<Asset, Failure> {
    let options = ImportOptions {
        weld_epsilon: weld,
        limits: Limits::DEFAULT,
        access: access
            .allow_read
            .iter()
            .fold(FileAccess::asset_folder_only(), |a, root| a.allow(root)),
        max_image_texels: ImportOptions::DEFAULT_MAX_IMAGE_TEXELS,
    };
    let asset = {
        let _spin = v.spinner("importing");
        meshcolors_asset::import::load(path, &options).map_err(import_failure)?
    };
    for line in summary(path, &asset) {
        v.note(line);
    }
    Ok(asset)
}

/// An import error as a failure: the file it names (an MTL file, for an error in one), and
/// where in it.
fn import_failure(e: ImportError) -> Failure {
    let exit = match e.kind {
        ImportErrorKind::BadOption(_) => Exit::Usage,
        _ => Exit::BadInput,
    };
    let hint = match e.kind {
        ImportErrorKind::Access(ref a) if !matches!(a.rule, AccessRule::NotRegular(_)) => {
            " (--allow-read DIR lets an asset read files under DIR)"
        }
        _ => "",
    };
    let cause = match &e.location {
        Some(l) => format!("{l}: {}{hint}", e.kind),
        None => format!("{}{hint}", e.kind),
    };
    Failure::new(exit, e.file, cause)
}

/// Bakes `asset` (imported from `path`) and prints what the bake did.
fn bake(path: &Path, asset: &Asset, options: &BakeOptions, v: Verbosity) -> Result<Baked, Failure> {
    let baked = {
        let _spin = v.spinner("baking");
        meshcolors_asset::bake::bake(asset, options).map_err(|e| {
            let exit = match e {
                BakeError::InvalidOption { .. } => Exit::Usage,
                _ => Exit::BadInput,
            };
            Failure::file(exit, path, e)
        })?
    };
    v.note(bake_line(&baked.stats));
    Ok(baked)
}

/// The colors and positions of the asset at `path`, imported and baked with the default
/// options (for `render`).
pub(crate) fn bake_for_render(
    path: &Path,
    access: &AccessArgs,
    v: Verbosity,
) -> Result<Model, Failure> {
    let asset = import(path, None, access, v)?;
    let baked = bake(path, &asset, &BakeOptions::default(), v)?;
    Ok(Model {
        colors: baked.colors,
        positions: asset.positions,
    })
}

/// The import summary, for stderr: what the import merged, converted, dropped and noted.
pub(crate) fn summary(path: &Path, asset: &Asset) -> Vec<String> {
    let s: &ImportSummary = &asset.summary;
    let mut lines = vec![format!(
        "import: {}: {} triangles, {} vertices, {} materials, {} images, from {} parts",
        path.display(),
        s.triangles,
        asset.positions.len(),
        asset.materials.len(),
        asset.images.len(),
        s.parts
    )];
    let counts = [
        (s.welded, "positions welded into others"),
        (s.polygons_triangulated, "polygons triangulated"),
        (
            s.primitives_converted,
            "strips or fans converted to triangles",
        ),
        (s.points_dropped, "points dropped"),
        (s.lines_dropped, "line segments dropped"),
        (s.degenerate_dropped, "degenerate triangles dropped"),
        (s.unused_vertices, "unused vertices left out"),
        (s.faces_without_uvs, "faces without UVs"),
        (s.faces_without_colors, "faces without vertex colors"),
        (s.normals, "normals read (mesh colors need none)"),
    ];
    lines.extend(
        counts
            .iter()
            .filter(|(n, _)| *n > 0)
            .map(|(n, what)| format!("  {n} {what}")),
    );
    lines.extend(s.notes.iter().map(|n| format!("  note: {n}")));
    lines
}

/// One line of what the bake did.
fn bake_line(s: &BakeStats) -> String {
    let hist: Vec<String> = s
        .faces_by_resolution
        .iter()
        .enumerate()
        .filter(|(_, n)| **n > 0)
        .map(|(k, n)| format!("R={}: {n}", 1u32 << k))
        .collect();
    format!(
        "bake: {} samples, faces by R {{{}}}, {} textured, {} seam edges and {} seam vertices \
         ({} seam samples), {} texture lookups, supersampling up to {}, {} budget halvings, \
         {} bytes of mesh colors for {} bytes of source texture (RGBA8)",
        s.samples,
        hist.join(", "),
        s.faces_textured,
        s.seam_edges,
        s.seam_vertices,
        s.seam_samples,
        s.lookups,
        s.max_supersampling_used,
        s.budget_halvings,
        s.mesh_color_bytes,
        s.source_texture_bytes
    )
}
