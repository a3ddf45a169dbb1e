//! `meshcolors export-texture`: a `.meshcolors` file into a UV texture (sRGB PNG).

use glam::Vec2;
use meshcolors_asset::export::{ExportError, ExportOptions, export_texture};

use crate::args::ExportArgs;
use crate::bake::{check_weld, import};
use crate::fail::{Exit, Failure};
use crate::input;
use crate::output::Output;
use crate::png;
use crate::progress::Verbosity;

/// Runs `export-texture`.
pub(crate) fn run(a: &ExportArgs, v: Verbosity) -> Result<(), Failure> {
    check_weld(a.weld)?;
    let mut inputs = vec![a.file.as_path()];
    inputs.extend(a.uv_from.as_deref());
    let out = Output::create(&a.output, &inputs)?;
    let file = input::load_file(&a.file)?;
    let topo = file.colors.topology();
    let uvs: Vec<Option<[Vec2; 3]>> = match &a.uv_from {
        Some(asset_path) => {
            let asset = import(asset_path, a.weld, &a.access, v)?;
            // The UVs are per face: they only mean something on the faces they came with.
            if asset.faces != topo.faces() || asset.positions.len() != topo.vertex_count() as usize
            {
                return Err(Failure::input(
                    asset_path,
                    format!(
                        "its {} faces on {} vertices are not the {} faces on {} vertices of {} \
                         (give the asset and --weld it was baked with)",
                        asset.faces.len(),
                        asset.positions.len(),
                        topo.face_count(),
                        topo.vertex_count(),
                        a.file.display()
                    ),
                ));
            }
            asset
                .face_uvs
                .ok_or_else(|| Failure::input(asset_path, "has no UVs"))?
        }
        None => file
            .uvs
            .as_ref()
            .ok_or_else(|| {
                Failure::input(
                    &a.file,
                    "stores no UVs: give the asset's with --uv-from ASSET",
                )
            })?
            .iter()
            .map(|&uv| Some(uv))
            .collect(),
    };
    let chain = file.mips().map_err(|e| Failure::input(&a.file, e))?;
    let options = ExportOptions {
        size: a.size,
        gutter: a.gutter,
        ..ExportOptions::default()
    };
    let tex = {
        let _spin = v.spinner("exporting");
        export_texture(&chain, &uvs, &options).map_err(|e| {
            let exit = match e {
                ExportError::InvalidSize { .. } => Exit::Usage,
                _ => Exit::BadInput,
            };
            let subject = match (&e, &a.uv_from) {
                // The UVs' problems are the asset's, when they came from one.
                (ExportError::NonFiniteUv { .. } | ExportError::NoUvs, Some(asset)) => asset,
                _ => &a.file,
            };
            Failure::file(exit, subject, e)
        })?
    };
    let rgba: Vec<u8> = tex.to_srgb8().into_iter().flatten().collect();
    png::write_srgb8(out, tex.width, tex.height, &rgba)?;
    let s = tex.stats;
    v.note(format!(
        "wrote {}: {}x{}, {} texels covered, {} in gutters, {} overlapping; faces: {} without \
         UVs, {} degenerate in UV, {} clipped, {} outside [0, 1]",
        a.output.display(),
        tex.width,
        tex.height,
        s.covered_texels,
        s.gutter_texels,
        s.overlapping_texels,
        s.faces_without_uvs,
        s.faces_degenerate,
        s.faces_clipped,
        s.faces_outside
    ));
    Ok(())
}
