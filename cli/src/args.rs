//! The command line (clap derive).

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand, ValueEnum};
use glam::Vec3;

use crate::fail::EXIT_CODES_HELP;

/// Mesh colors from textured OBJ / glTF assets: bake, inspect, render, export.
#[derive(Debug, Parser)]
#[command(name = "meshcolors", version, after_help = EXIT_CODES_HELP)]
pub(crate) struct Cli {
    /// No progress bars and no informational messages on stderr (errors are still printed).
    #[arg(short, long, global = true)]
    pub(crate) quiet: bool,
    /// The command.
    #[command(subcommand)]
    pub(crate) command: Command,
}

/// The commands.
#[derive(Debug, Subcommand)]
pub(crate) enum Command {
    /// Bake mesh colors from an OBJ or glTF asset into a .meshcolors file.
    ///
    /// Imports an OBJ (+ MTL) or glTF 2.0 (.gltf, .glb) asset (printing what the import
    /// welded, converted, dropped and noted), bakes mesh colors from its base color texture
    /// (or vertex colors) and saves them with the vertex positions and per-corner UVs.
    #[command(after_help = EXIT_CODES_HELP)]
    Bake(BakeArgs),
    /// Describe a .meshcolors file.
    ///
    /// Faces, vertices, edges, faces per resolution, samples and bytes of every mip level,
    /// per-channel value bounds, encoding, version, whether positions and UVs are stored, and
    /// the sections the reader skipped.
    #[command(after_help = EXIT_CODES_HELP)]
    Info(InfoArgs),
    /// Render a .meshcolors file or an asset to an sRGB PNG.
    ///
    /// The input is a .meshcolors file with positions, or an asset, baked with the default
    /// options first. The model is framed unless --eye, --target or --fov say otherwise. The
    /// PNG is sRGB-encoded: the renderer's linear colors go through the sRGB transfer curve to
    /// 8 bits (alpha stays linear); the background is transparent.
    #[command(after_help = EXIT_CODES_HELP)]
    Render(RenderArgs),
    /// Export the mesh colors of a .meshcolors file to a UV texture (sRGB PNG).
    ///
    /// Each face's UV triangle (the UVs the file stores, or those of --uv-from ASSET) is
    /// rasterized with the exact filter, with conservative coverage and dilated gutters.
    #[command(name = "export-texture", after_help = EXIT_CODES_HELP)]
    ExportTexture(ExportArgs),
}

/// `meshcolors bake`.
#[derive(Debug, Args)]
pub(crate) struct BakeArgs {
    /// The asset: .obj (with its .mtl and textures), .gltf or .glb.
    pub(crate) asset: PathBuf,
    /// The .meshcolors file to write.
    #[arg(short, long)]
    pub(crate) output: PathBuf,
    /// One resolution R for every face (a power of two, 1 to 8192).
    #[arg(long, value_name = "N", conflicts_with_all = ["density", "max_resolution", "budget"])]
    pub(crate) resolution: Option<u32>,
    /// Per-face R from the texture's texel density: the lattice spacing matched to the
    /// texture's texel spacing on each face, rounded to a power of two.
    #[arg(long, value_enum)]
    pub(crate) density: Option<Density>,
    /// The largest R automatic density may choose.
    #[arg(long, value_name = "N")]
    pub(crate) max_resolution: Option<u32>,
    /// A memory budget for the samples in megabytes (10^6 bytes): automatic density lowers
    /// resolutions until the baked colors fit.
    #[arg(long, value_name = "MB")]
    pub(crate) budget: Option<f64>,
    /// Where the colors come from.
    #[arg(long, value_enum, default_value_t = Source::Texture)]
    pub(crate) source: Source,
    /// Merge vertex positions closer than EPS (in the asset's units) before baking; without
    /// it only bit-identical positions merge.
    #[arg(long, value_name = "EPS")]
    pub(crate) weld: Option<f32>,
    /// How the file stores the samples.
    #[arg(long, value_enum, default_value_t = Encoding::F32)]
    pub(crate) encoding: Encoding,
    /// Which files the asset may name.
    #[command(flatten)]
    pub(crate) access: AccessArgs,
}

/// The file-access policy of an import (`--allow-read`).
#[derive(Debug, Args)]
pub(crate) struct AccessArgs {
    /// Also let the asset read files under DIR (repeatable). By default an asset may only
    /// name files inside its own folder: absolute paths, `..` out of the folder, symlinks
    /// leading out of it, and anything but regular files are refused (exit 1).
    #[arg(long, value_name = "DIR")]
    pub(crate) allow_read: Vec<PathBuf>,
}

/// `--density`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub(crate) enum Density {
    /// From the texture's texel density.
    Auto,
}

/// `--source`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub(crate) enum Source {
    /// The base color: the material's factor times its texture through the face's UVs times
    /// the vertex colors, each where the asset has it (glTF's definition).
    Texture,
    /// The vertex colors (glTF COLOR_0, OBJ `v x y z r g b`).
    VertexColors,
}

/// `--encoding`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub(crate) enum Encoding {
    /// 32-bit floats: exact, 16 bytes a sample.
    F32,
    /// 16-bit floats: 8 bytes a sample.
    F16,
    /// 8-bit sRGB color, linear alpha: 4 bytes a sample, colors in [0, 1] only.
    Srgb8,
}

impl Encoding {
    /// The file format's encoding.
    pub(crate) fn file(self) -> meshcolors::file::SampleEncoding {
        use meshcolors::file::SampleEncoding as E;
        match self {
            Encoding::F32 => E::F32,
            Encoding::F16 => E::F16,
            Encoding::Srgb8 => E::Srgb8,
        }
    }
}

/// `meshcolors info`.
#[derive(Debug, Args)]
pub(crate) struct InfoArgs {
    /// The .meshcolors file.
    pub(crate) file: PathBuf,
    /// Print JSON instead of text.
    #[arg(long)]
    pub(crate) json: bool,
}

/// `meshcolors render`.
#[derive(Debug, Args)]
pub(crate) struct RenderArgs {
    /// A .meshcolors file with vertex positions, or an asset (.obj, .gltf, .glb), which is
    /// baked with the default options first. Told apart by the file's first bytes.
    pub(crate) input: PathBuf,
    /// The PNG to write (sRGB-encoded 8-bit RGBA).
    #[arg(short, long)]
    pub(crate) output: PathBuf,
    /// Who renders: the CPU reference rasterizer, or a GPU through wgpu or Vulkan.
    #[arg(long, value_enum, default_value_t = Backend::Cpu)]
    pub(crate) backend: Backend,
    /// Which files an asset input may name.
    #[command(flatten)]
    pub(crate) access: AccessArgs,
    /// The filtering path: exact (the mesh colors filter in f32) or hardware (the 2D texture
    /// layout filtered by a texture unit; on the CPU its model).
    #[arg(long, value_enum, default_value_t = PathArg::Exact)]
    pub(crate) path: PathArg,
    /// The hardware path's texel format [default: rgba16float]; only with --path hardware.
    #[arg(long, value_enum)]
    pub(crate) format: Option<Format>,
    /// The filter.
    #[arg(long, value_enum, default_value_t = FilterArg::Trilinear)]
    pub(crate) filter: FilterArg,
    /// Image size in pixels, WxH (each 1 to 16384).
    #[arg(long, value_name = "WxH", value_parser = parse_size, default_value = "512x512")]
    pub(crate) size: (u32, u32),
    /// Camera position, x,y,z [default: framing the model from the front right, above].
    #[arg(long, value_name = "X,Y,Z", value_parser = parse_vec3, allow_hyphen_values = true)]
    pub(crate) eye: Option<Vec3>,
    /// The point the camera looks at, x,y,z [default: the centre of the model's bounds].
    #[arg(long, value_name = "X,Y,Z", value_parser = parse_vec3, allow_hyphen_values = true)]
    pub(crate) target: Option<Vec3>,
    /// Vertical field of view in degrees, in (0, 180) [default: 45].
    #[arg(long, value_name = "DEG", value_parser = parse_fov)]
    pub(crate) fov: Option<f32>,
}

/// `--backend`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub(crate) enum Backend {
    /// The CPU reference rasterizer and samplers (meshcolors-cpu).
    Cpu,
    /// meshcolors-wgpu (needs the `wgpu` feature and a GPU adapter, e.g. lavapipe).
    Wgpu,
    /// meshcolors-vulkan (needs the `vulkan` feature and a Vulkan device, e.g. lavapipe).
    Vulkan,
}

impl Backend {
    /// The name on the command line.
    pub(crate) fn name(self) -> &'static str {
        match self {
            Backend::Cpu => "cpu",
            Backend::Wgpu => "wgpu",
            Backend::Vulkan => "vulkan",
        }
    }
}

/// `--path`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub(crate) enum PathArg {
    /// Exact filtering (CPU: `CpuSampler`; GPU: WGSL from storage buffers).
    Exact,
    /// The 2D texture layout through a texture unit (CPU: `TextureUnitSampler`).
    Hardware,
}

/// `--format`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub(crate) enum Format {
    /// 8-bit UNORM: colors in [0, 1].
    Rgba8unorm,
    /// 16-bit floats.
    Rgba16float,
    /// 32-bit floats (filterable on few devices).
    Rgba32float,
}

impl Format {
    /// The core's texel format.
    pub(crate) fn texel(self) -> meshcolors::TexelFormat {
        use meshcolors::TexelFormat as T;
        match self {
            Format::Rgba8unorm => T::Rgba8Unorm,
            Format::Rgba16float => T::Rgba16Float,
            Format::Rgba32float => T::Rgba32Float,
        }
    }
}

/// `--filter`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub(crate) enum FilterArg {
    /// The nearest lattice sample.
    Nearest,
    /// Linear within the level the footprint picks.
    Linear,
    /// Linear in two levels, blended.
    Trilinear,
}

impl FilterArg {
    /// The core's filter.
    pub(crate) fn filter(self) -> meshcolors::Filter {
        use meshcolors::Filter as F;
        match self {
            FilterArg::Nearest => F::Nearest,
            FilterArg::Linear => F::Linear,
            FilterArg::Trilinear => F::Trilinear,
        }
    }
}

/// `meshcolors export-texture`.
#[derive(Debug, Args)]
pub(crate) struct ExportArgs {
    /// The .meshcolors file.
    pub(crate) file: PathBuf,
    /// The asset whose UVs to rasterize through (same faces as the file: the asset it was
    /// baked from); default: the UVs stored in the file.
    #[arg(long, value_name = "ASSET")]
    pub(crate) uv_from: Option<PathBuf>,
    /// The weld the file was baked with (`bake --weld`), so that the asset imports to the
    /// file's faces.
    #[arg(long, value_name = "EPS", requires = "uv_from")]
    pub(crate) weld: Option<f32>,
    /// Which files the `--uv-from` asset may name.
    #[command(flatten)]
    pub(crate) access: AccessArgs,
    /// Texture width and height in texels.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=16384))]
    pub(crate) size: u32,
    /// Texels to dilate each UV island by, so that filtering and mipmapping near an island's
    /// border do not read the background.
    #[arg(long, value_name = "N", default_value_t = 4)]
    pub(crate) gutter: u32,
    /// The PNG to write (sRGB-encoded 8-bit RGBA).
    #[arg(short, long)]
    pub(crate) output: PathBuf,
}

/// `WxH`, each side `1..=16384` (the CPU rasterizer's largest side).
fn parse_size(s: &str) -> Result<(u32, u32), String> {
    let (w, h) = s
        .split_once(['x', 'X'])
        .ok_or_else(|| format!("`{s}` is not WxH (e.g. 640x480)"))?;
    let side = |v: &str| -> Result<u32, String> {
        let n: u32 = v
            .trim()
            .parse()
            .map_err(|e| format!("`{v}` in `{s}`: {e}"))?;
        let max = meshcolors_cpu::raster::MAX_IMAGE_SIDE;
        if n == 0 || n > max {
            return Err(format!("`{s}`: each side must be 1 to {max}"));
        }
        Ok(n)
    };
    Ok((side(w)?, side(h)?))
}

/// `x,y,z`, finite.
fn parse_vec3(s: &str) -> Result<Vec3, String> {
    let parts: Vec<&str> = s.split(',').collect();
    let [x, y, z] = parts[..] else {
        return Err(format!("`{s}` is not x,y,z"));
    };
    let c = |v: &str| -> Result<f32, String> {
        let x: f32 = v
            .trim()
            .parse()
            .map_err(|e| format!("`{v}` in `{s}`: {e}"))?;
        if !x.is_finite() {
            return Err(format!("`{v}` in `{s}` is not finite"));
        }
        Ok(x)
    };
    Ok(Vec3::new(c(x)?, c(y)?, c(z)?))
}

/// Degrees strictly between 0 and 180.
fn parse_fov(s: &str) -> Result<f32, String> {
    let x: f32 = s.trim().parse().map_err(|e| format!("`{s}`: {e}"))?;
    if !(x > 0.0 && x < 180.0) {
        return Err(format!(
            "`{s}`: the field of view must be between 0 and 180 degrees"
        ));
    }
    Ok(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_parse_and_are_bounded() {
        assert_eq!(parse_size("640x480"), Ok((640, 480)));
        assert_eq!(parse_size("1X1"), Ok((1, 1)));
        assert!(parse_size("0x10").is_err());
        assert!(parse_size("16385x10").is_err());
        assert!(parse_size("640").is_err());
        assert!(parse_size("axb").is_err());
    }

    #[test]
    fn vectors_and_fov_parse() {
        assert_eq!(parse_vec3("1,-2.5, 3"), Ok(Vec3::new(1.0, -2.5, 3.0)));
        assert!(parse_vec3("1,2").is_err());
        assert!(parse_vec3("1,2,inf").is_err());
        assert!(parse_vec3("1,2,3,4").is_err());
        assert_eq!(parse_fov("60"), Ok(60.0));
        assert!(parse_fov("0").is_err());
        assert!(parse_fov("180").is_err());
        assert!(parse_fov("nan").is_err());
    }

    #[test]
    fn the_command_line_is_consistent() {
        use clap::CommandFactory;
        Cli::command().debug_assert();
    }
}
