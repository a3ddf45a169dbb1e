//! Export to a UV texture: the round trip texture -> mesh colors -> texture against derived
//! bounds, conservative coverage, gutters, PNG output, typed errors.

mod bake_support;

use bake_support::{asset, grid, image, material};
use glam::{Vec2, Vec3, Vec4};
use meshcolors::{MeshColors, MipChain, Resolution, Topology};
use meshcolors_asset::bake::texture::LinearTexture;
use meshcolors_asset::bake::{BakeOptions, ResolutionChoice, bake};
use meshcolors_asset::export::{
    ExportError, ExportFilter, ExportOptions, ExportedTexture, MAX_SIZE, NO_FACE, export_texture,
};
use meshcolors_asset::{Image, Wrap};

const W: u32 = 256;
/// The smooth texture: `g = 0.5 + A sin(a x + phase) sin(b y)` per channel (texel units),
/// 8-bit, not sRGB, so that its error terms are in linear units.
const AMP: f64 = 0.35;
const A: f64 = 2.0 * std::f64::consts::PI * 2.0 / W as f64;
const B: f64 = 2.0 * std::f64::consts::PI * 3.0 / W as f64;

fn smooth(x: f64, y: f64, c: usize) -> f64 {
    match c {
        0 => 0.5 + AMP * (A * x + 0.3).sin() * (B * y).sin(),
        1 => 0.5 + AMP * (A * x).cos() * (B * y + 1.1).sin(),
        _ => 0.5,
    }
}

fn smooth_image() -> Image {
    image(W, W, false, |x, y| {
        let (cx, cy) = (f64::from(x) + 0.5, f64::from(y) + 0.5);
        let q = |c| (smooth(cx, cy, c) * 255.0).round() as u8;
        [q(0), q(1), q(2), 255]
    })
}

/// The grid of 4 x 4 cells (32 faces) over texels 16 ..= 240 of the smooth texture: cells of
/// 56 texels, lattice spacing `h = 56 / R` texels along u and v.
fn round_trip(r: u32, filter: ExportFilter) -> (ExportedTexture, LinearTexture) {
    let (p, f, uv) = grid(4, Vec2::splat(16.0 / 256.0), 56.0 / 256.0);
    let uvs = uv.clone();
    let img = smooth_image();
    let a = asset(
        p,
        f,
        uv,
        material(Vec4::ONE, Wrap::ClampToEdge),
        img.clone(),
    );
    let o = BakeOptions {
        resolution: ResolutionChoice::Fixed(r),
        ..BakeOptions::default()
    };
    let baked = bake(&a, &o).unwrap();
    let chain = MipChain::try_build(&baked.colors).unwrap();
    let e = ExportOptions {
        size: W,
        gutter: 2,
        filter,
        ..ExportOptions::default()
    };
    let out = export_texture(&chain, &uvs, &e).unwrap();
    let reference =
        LinearTexture::from_image(&img, [Wrap::ClampToEdge; 2], &meshcolors::Limits::DEFAULT)
            .unwrap();
    (out, reference)
}

/// The largest difference of horizontally (`dx`) or vertically adjacent texels, RGB: the
/// bilinear reconstruction's Lipschitz constant along that axis.
fn lipschitz(t: &LinearTexture, dx: bool) -> f64 {
    let (w, h) = (t.width() as usize, t.height() as usize);
    let mut m = 0.0f64;
    for y in 0..h - usize::from(!dx) {
        for x in 0..w - usize::from(dx) {
            let a = t.texels()[y * w + x];
            let b = t.texels()[(y + usize::from(!dx)) * w + x + usize::from(dx)];
            m = m.max(f64::from((a - b).truncate().abs().max_element()));
        }
    }
    m
}

/// The round trip texture -> mesh colors -> texture, with the finest level read linearly,
/// against two bounds derived from the construction (every stored sample is a convex
/// combination of the texture's bilinear reconstruction `B` over its footprint, which on this
/// grid reaches at most `h` texels along u and v from the sample; the export interpolates the
/// samples of the sub-triangle around the texel centre linearly).
///
/// 1. First order, every covered texel: with `Lx`, `Ly` the largest adjacent texel
///    differences (so `|B(p) - B(q)| <= Lx |dx| + Ly |dy|`), a sample is within
///    `(Lx + Ly) h` of `B` at its point, the sub-triangle's samples within another
///    `(Lx + Ly) h` of `B` at the centre, which is the texel; a texel whose centre lies
///    outside every face reads the face's closest point, within `sqrt(2)/2` texel, so
///    `max(Lx, Ly)` more. Plus the f32 filter's rounding, `2^-24 (8 R + 10)` (the core's
///    documented bound for values below 1).
/// 2. Second order, texels at least `2 h` texels inside the island (every sample they read
///    has its whole, centrally symmetric footprint inside it, so the gradient term of its
///    mean cancels): with `M = A (a^2 + b^2)` bounding every second directional derivative
///    of `g`, a sample is within `M h_max^2` of `g` (its footprint reaches `sqrt(2) h`), plus
///    `|B - g| <= 1/510 + M / 4` (8-bit rounding and the bilinear error on the texel grid);
///    linear interpolation adds `M h_max^2` more; the texel is within `1/510` of `g`.
///
/// The PSNR over covered texels is then at least that of the mean of the squared bounds (2
/// inside, 1 on the border strip), and finer R gives a higher PSNR.
#[test]
fn the_round_trip_error_is_within_the_derived_bounds_and_falls_with_r() {
    let mut psnrs = Vec::new();
    for r in [4u32, 8, 16, 32, 64] {
        let (out, reference) = round_trip(r, ExportFilter::Finest);
        let (lx, ly) = (lipschitz(&reference, true), lipschitz(&reference, false));
        let h = 56.0 / f64::from(r);
        let rounding = 2f64.powi(-24) * (8.0 * f64::from(r) + 10.0);
        let first = 2.0 * (lx + ly) * h + lx.max(ly) + rounding;
        let m = AMP * (A * A + B * B);
        let q = 1.0 / 510.0;
        let hmax2 = 2.0 * h * h;
        let second = (q + m / 4.0) + m * hmax2 + m * hmax2 + q + rounding;
        let err = out.error_against(&reference).unwrap();
        // The island spans texels 16 ..= 240 exactly: 224 x 224 texels, and the texels beyond
        // only touch it.
        assert_eq!(err.texels, 224 * 224, "R = {r}");
        assert!(
            err.max <= first,
            "R = {r}: max {} > first-order bound {first}",
            err.max
        );
        assert!(
            err.psnr_db >= -20.0 * first.log10(),
            "R = {r}: {} dB",
            err.psnr_db
        );
        let mut inner_max = 0.0f64;
        let mut inner = 0u64;
        let lo = 16.0 + 2.0 * h;
        let hi = 240.0 - 2.0 * h;
        for y in 0..W as usize {
            for x in 0..W as usize {
                let (cx, cy) = (x as f64 + 0.5, y as f64 + 0.5);
                if !(cx >= lo && cx <= hi && cy >= lo && cy <= hi) {
                    continue;
                }
                let t = y * W as usize + x;
                inner += 1;
                let (a, b) = (out.linear[t], reference.texels()[t]);
                for c in 0..3 {
                    inner_max = inner_max.max((f64::from(a[c]) - f64::from(b[c])).abs());
                }
            }
        }
        assert!(
            inner_max <= second,
            "R = {r}: inner max {inner_max} > second-order bound {second}"
        );
        // Each texel's squared error is below its bound's square: the mean is below their mean.
        let mse = (inner as f64 * second.min(first).powi(2)
            + (err.texels - inner) as f64 * first.powi(2))
            / err.texels as f64;
        let psnr_bound = -10.0 * mse.log10();
        assert!(
            err.psnr_db >= psnr_bound,
            "R = {r}: {} dB < {psnr_bound} dB",
            err.psnr_db
        );
        psnrs.push(err.psnr_db);
        println!(
            "R = {r:2}: PSNR {:.2} dB (bound {psnr_bound:.2}), max {:.4} (bound {first:.4}), inner max {inner_max:.4} (bound {second:.4})",
            err.psnr_db, err.max
        );
    }
    for w in psnrs.windows(2) {
        assert!(w[1] > w[0], "finer R must give a higher PSNR: {psnrs:?}");
    }
}

/// The footprint filter gives the same ordering, and on this density-matched export (lod at
/// most `log2(64 / 56) = 0.19`) stays within the first-order bound of the coarser level it
/// blends in (`2 h`).
#[test]
fn the_footprint_filter_also_improves_with_r() {
    let mut psnrs = Vec::new();
    for r in [8u32, 16, 32, 64] {
        let (out, reference) = round_trip(r, ExportFilter::Footprint);
        let err = out.error_against(&reference).unwrap();
        let (lx, ly) = (lipschitz(&reference, true), lipschitz(&reference, false));
        let h = 2.0 * 56.0 / f64::from(r);
        let bound =
            2.0 * (lx + ly) * h + lx.max(ly) + 2f64.powi(-24) * (16.0 * f64::from(r) + 20.0);
        assert!(err.max <= bound, "R = {r}: {} > {bound}", err.max);
        psnrs.push(err.psnr_db);
    }
    for w in psnrs.windows(2) {
        assert!(w[1] > w[0], "{psnrs:?}");
    }
}

/// One face of constant color: both filters write exactly the color on every covered texel;
/// coverage is conservative (more texels than centres inside); the gutter fills exactly the
/// texels within `gutter` (8-connected) of a covered one with the same color (a mean of
/// equal dyadic values), and nothing beyond.
#[test]
fn coverage_is_conservative_and_gutters_dilate_by_their_width() {
    let c = Vec4::new(0.25, 0.5, 0.75, 1.0);
    let topo = Topology::from_triangles(&[[0, 1, 2]], 3).unwrap();
    let colors =
        MeshColors::from_vertex_colors(topo, &[Resolution::new(4).unwrap()], &[c; 3]).unwrap();
    let chain = MipChain::try_build(&colors).unwrap();
    let uv = [
        Vec2::new(0.2, 0.15),
        Vec2::new(0.8, 0.3),
        Vec2::new(0.35, 0.7),
    ];
    for filter in [ExportFilter::Finest, ExportFilter::Footprint] {
        for gutter in [0u32, 1, 3] {
            let o = ExportOptions {
                size: 32,
                gutter,
                filter,
                ..ExportOptions::default()
            };
            let t = export_texture(&chain, &[Some(uv)], &o).unwrap();
            let n = 32usize;
            let p = uv.map(|q| q * 32.0);
            let inside = |x: f32, y: f32| {
                let e = |a: Vec2, b: Vec2| (b - a).perp_dot(Vec2::new(x, y) - a);
                let (e0, e1, e2) = (e(p[0], p[1]), e(p[1], p[2]), e(p[2], p[0]));
                (e0 >= 0.0 && e1 >= 0.0 && e2 >= 0.0) || (e0 <= 0.0 && e1 <= 0.0 && e2 <= 0.0)
            };
            let centres = (0..n * n)
                .filter(|&k| inside((k % n) as f32 + 0.5, (k / n) as f32 + 0.5))
                .count() as u64;
            assert!(
                t.stats.covered_texels > centres,
                "{} vs {centres}",
                t.stats.covered_texels
            );
            for k in 0..n * n {
                let (x, y) = ((k % n) as i64, (k / n) as i64);
                // Chebyshev distance to the nearest covered texel.
                let d = (0..n * n)
                    .filter(|&m| t.covered[m])
                    .map(|m| ((m % n) as i64 - x).abs().max(((m / n) as i64 - y).abs()))
                    .min()
                    .unwrap();
                if t.covered[k] {
                    assert_eq!(t.face[k], 0);
                    assert_eq!(t.linear[k], c.to_array(), "{filter:?} texel {k}");
                    assert!(!t.gutter[k]);
                } else if d <= i64::from(gutter) {
                    assert!(t.gutter[k], "texel {k} at distance {d}, gutter {gutter}");
                    assert_eq!(t.linear[k], c.to_array());
                } else {
                    assert!(!t.gutter[k]);
                    assert_eq!((t.linear[k], t.face[k]), ([0.0; 4], NO_FACE));
                    assert_eq!(t.to_srgb8()[k], [0; 4]);
                }
            }
            assert_eq!(
                t.stats.gutter_texels,
                t.gutter.iter().filter(|&&g| g).count() as u64
            );
        }
    }
}

/// The PNG holds exactly `to_srgb8`; a path that cannot be written is an error naming it.
#[test]
fn the_png_holds_the_srgb_texels() {
    let (out, _) = round_trip(8, ExportFilter::Footprint);
    let bytes = out.to_srgb8();
    let dir = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("export-png");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("round-trip.png");
    out.save_png(&path).unwrap();
    let back = image::open(&path).unwrap().to_rgba8();
    assert_eq!((back.width(), back.height()), (W, W));
    let flat: Vec<u8> = bytes.iter().flatten().copied().collect();
    assert_eq!(back.as_raw(), &flat);
    let bad = dir.join("no-such-folder").join("x.png");
    match out.save_png(&bad) {
        Err(ExportError::Io { path, .. }) => assert!(path.ends_with("x.png"), "{path}"),
        other => panic!("{other:?}"),
    }
}

/// The same bits for any thread count.
#[test]
fn the_export_is_the_same_bits_for_any_thread_count() {
    let (p, f, uv) = grid(3, Vec2::splat(0.05), 0.3);
    let a = asset(
        p,
        f,
        uv.clone(),
        material(Vec4::ONE, Wrap::Repeat),
        smooth_image(),
    );
    let o = BakeOptions {
        resolution: ResolutionChoice::Fixed(8),
        ..BakeOptions::default()
    };
    let chain = MipChain::try_build(&bake(&a, &o).unwrap().colors).unwrap();
    let run = |threads| {
        let e = ExportOptions {
            size: 96,
            threads,
            ..ExportOptions::default()
        };
        let t = export_texture(&chain, &uv, &e).unwrap();
        t.linear
            .iter()
            .map(|c| c.map(f32::to_bits))
            .collect::<Vec<_>>()
    };
    let one = run(1);
    assert_eq!(one, run(2));
    assert_eq!(one, run(5));
}

/// Bad input: typed errors, and what cannot be exported is counted.
#[test]
fn bad_input_is_a_typed_error_and_skipped_faces_are_counted() {
    let positions = [Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::ONE, Vec3::Z];
    let faces = [[0, 1, 2], [1, 3, 2], [0, 2, 4], [0, 4, 1], [1, 4, 3]];
    let topo = Topology::from_triangles(&faces, positions.len() as u32).unwrap();
    let colors =
        MeshColors::from_vertex_colors(topo, &[Resolution::new(2).unwrap(); 5], &[Vec4::ONE; 5])
            .unwrap();
    let chain = MipChain::try_build(&colors).unwrap();
    let tri = |a: Vec2| Some([a, a + Vec2::new(0.2, 0.0), a + Vec2::new(0.0, 0.2)]);
    let uvs = vec![
        tri(Vec2::splat(0.1)),
        tri(Vec2::splat(0.15)), // overlaps face 0
        None,
        Some([Vec2::ZERO, Vec2::ONE, Vec2::splat(0.5)]), // no area
        tri(Vec2::new(0.9, 0.5)),                        // partly outside
    ];
    let o = ExportOptions {
        size: 64,
        ..ExportOptions::default()
    };
    let t = export_texture(&chain, &uvs, &o).unwrap();
    assert_eq!(t.stats.faces_without_uvs, 1);
    assert_eq!(t.stats.faces_degenerate, 1);
    assert_eq!(t.stats.faces_clipped, 1);
    assert_eq!(t.stats.faces_outside, 0);
    assert!(t.stats.overlapping_texels > 0);
    let mut far = uvs.clone();
    far[4] = tri(Vec2::splat(3.0));
    assert_eq!(
        export_texture(&chain, &far, &o)
            .unwrap()
            .stats
            .faces_outside,
        1
    );

    for size in [0, MAX_SIZE + 1] {
        let e = ExportOptions { size, ..o };
        assert_eq!(
            export_texture(&chain, &uvs, &e).unwrap_err(),
            ExportError::InvalidSize { size }
        );
    }
    assert_eq!(
        export_texture(&chain, &uvs[..4], &o).unwrap_err(),
        ExportError::LengthMismatch {
            expected: 5,
            actual: 4
        }
    );
    let mut nan = uvs.clone();
    nan[1].as_mut().unwrap()[2].x = f32::NAN;
    assert_eq!(
        export_texture(&chain, &nan, &o).unwrap_err(),
        ExportError::NonFiniteUv { face: 1, corner: 2 }
    );
    assert_eq!(
        export_texture(&chain, &[None; 5], &o).unwrap_err(),
        ExportError::NoUvs
    );
    let small = ExportOptions {
        limits: meshcolors::Limits { max_bytes: 1 << 16 },
        ..o
    };
    assert!(matches!(
        export_texture(&chain, &uvs, &small).unwrap_err(),
        ExportError::Core(meshcolors::Error::TooLarge { .. })
    ));
    let other =
        LinearTexture::from_linear("r", 8, 8, [Wrap::Repeat; 2], vec![Vec4::ZERO; 64]).unwrap();
    assert_eq!(
        t.error_against(&other).unwrap_err(),
        ExportError::SizeMismatch {
            expected: (64, 64),
            actual: (8, 8)
        }
    );
}
