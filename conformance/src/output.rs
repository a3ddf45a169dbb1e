//! Writing images: PNG encoding of linear colors, error masks, and failure strips.

use std::path::{Path, PathBuf};

use glam::Vec4;

use crate::HarnessError;

/// Encodes a linear value in `[0, 1]` (clamped; NaN is 0) with the sRGB transfer function, to
/// 8 bits: [`meshcolors::srgb::srgb_encode`], the curve every PNG of the project is written
/// with (the CLI's, the GPU frames' `to_rgba8`).
pub fn srgb8(linear: f32) -> u8 {
    meshcolors::srgb::srgb_encode(linear)
}

/// An 8-bit RGBA picture for display.
#[derive(Debug, Clone, PartialEq)]
pub struct Picture {
    /// Width.
    pub width: u32,
    /// Height.
    pub height: u32,
    /// `4 * width * height` bytes, RGBA.
    pub rgba: Vec<u8>,
}

impl Picture {
    /// Linear colors for display: RGB sRGB-encoded and clamped to `[0, 1]` (HDR values
    /// saturate), alpha kept linear (PNG alpha is coverage).
    pub fn from_linear(width: u32, height: u32, pixels: &[Vec4]) -> Picture {
        let mut rgba = Vec::with_capacity(pixels.len() * 4);
        for p in pixels {
            rgba.extend_from_slice(&[
                srgb8(p.x),
                srgb8(p.y),
                srgb8(p.z),
                (p.w.clamp(0.0, 1.0) * 255.0 + 0.5) as u8,
            ]);
        }
        Picture {
            width,
            height,
            rgba,
        }
    }

    /// The error mask: black for background (`covered` false), a gray ramp from dark (no error)
    /// to light (at `max_diff`) for pixels within tolerance, red for pixels over it; excluded
    /// pixels (silhouette allowance) dark blue, or light blue when over.
    pub fn mask(
        width: u32,
        height: u32,
        covered: &[bool],
        error: &[f64],
        over: &[bool],
        excluded: Option<&[bool]>,
        max_diff: f32,
    ) -> Picture {
        let mut rgba = Vec::with_capacity(covered.len() * 4);
        for n in 0..covered.len() {
            let ex = excluded.is_some_and(|e| e[n]);
            let px: [u8; 4] = if ex {
                if over[n] {
                    [80, 170, 255, 255]
                } else {
                    [0, 0, 110, 255]
                }
            } else if over[n] {
                [255, 0, 0, 255]
            } else if !covered[n] {
                [0, 0, 0, 255]
            } else {
                let t = if max_diff > 0.0 {
                    (error[n] / f64::from(max_diff)).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                let g = (40.0 + 180.0 * t) as u8;
                [g, g, g, 255]
            };
            rgba.extend_from_slice(&px);
        }
        Picture {
            width,
            height,
            rgba,
        }
    }

    /// `self | gap | others...` side by side, separated by 4 white columns.
    pub fn strip(parts: &[&Picture]) -> Picture {
        let gap = 4u32;
        let height = parts.iter().map(|p| p.height).max().unwrap_or(0);
        let width =
            parts.iter().map(|p| p.width).sum::<u32>() + gap * parts.len().saturating_sub(1) as u32;
        let mut rgba = vec![255u8; (width * height * 4) as usize];
        let mut x0 = 0u32;
        for p in parts {
            for y in 0..p.height {
                let src = &p.rgba[(y * p.width * 4) as usize..((y + 1) * p.width * 4) as usize];
                let d = ((y * width + x0) * 4) as usize;
                rgba[d..d + src.len()].copy_from_slice(src);
            }
            x0 += p.width + gap;
        }
        Picture {
            width,
            height,
            rgba,
        }
    }

    /// Writes a PNG, creating the parent folder.
    pub fn save(&self, path: &Path) -> Result<(), HarnessError> {
        if let Some(dir) = path.parent() {
            std::fs::create_dir_all(dir).map_err(|e| HarnessError::Io {
                path: dir.to_path_buf(),
                source: e,
            })?;
        }
        image::save_buffer(
            path,
            &self.rgba,
            self.width,
            self.height,
            image::ExtendedColorType::Rgba8,
        )
        .map_err(|e| HarnessError::Image {
            path: path.to_path_buf(),
            message: e.to_string(),
        })
    }
}

/// A file name component from `s`: ASCII letters, digits, `-`, `_` and `.`; anything else
/// becomes `_`.
pub fn file_part(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.') {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// The default output folder: `$CARGO_TARGET_DIR/conformance` when that is set; else
/// `target/conformance` in the workspace root when the binary was built from this repository
/// (the parent of this crate's manifest folder holds the workspace's `Cargo.toml`); else, for a
/// binary from `cargo install` (whose manifest folder is in the cargo registry, not a place
/// to write to), `meshcolors-conformance` in the current directory.
pub fn default_out_dir() -> PathBuf {
    if let Some(t) = std::env::var_os("CARGO_TARGET_DIR") {
        return PathBuf::from(t).join("conformance");
    }
    let manifest = Path::new(env!("CARGO_MANIFEST_DIR"));
    match manifest.parent() {
        Some(root) if is_workspace_root(root) => root.join("target").join("conformance"),
        _ => PathBuf::from("meshcolors-conformance"),
    }
}

/// Whether `dir` holds a `Cargo.toml` with a `[workspace]` table.
fn is_workspace_root(dir: &Path) -> bool {
    std::fs::read_to_string(dir.join("Cargo.toml"))
        .is_ok_and(|toml| toml.lines().any(|l| l.trim() == "[workspace]"))
}
