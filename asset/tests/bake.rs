//! Baking from UV textures and vertex colors: exact values where the math gives them, the
//! hat-weighted (not point) footprint, seams as area-weighted means, per-face resolution from
//! texel density and a budget, determinism, and typed errors.

mod bake_support;

use bake_support::{asset, cube, grid, image, lattice_points, material};
use glam::{DVec2, DVec4, Vec2, Vec3, Vec4};
use meshcolors::Resolution;
use meshcolors_asset::bake::texture::srgb8_to_linear;
use meshcolors_asset::bake::{BakeError, BakeOptions, BakeSource, ResolutionChoice, bake};
use meshcolors_asset::{Asset, Wrap};

fn fixed(r: u32) -> BakeOptions {
    BakeOptions {
        resolution: ResolutionChoice::Fixed(r),
        ..BakeOptions::default()
    }
}

/// A bound on the rounding of an `f64` value near `x` to `f32`: half an ulp of `2 x` (the
/// rounded value may have crossed into the next binade).
fn half_ulp(x: f64) -> f64 {
    let f = (2.0 * x as f32).abs();
    f64::from(f32::from_bits(f.to_bits() + 1) - f) / 2.0
}

/// A constant sRGB texture bakes to exactly its decoded value times the factor, at every
/// lattice point of every face, at every resolution, mixed resolutions and seams included:
/// the hat weights are exact integers and the mean of a constant is the constant.
#[test]
fn a_constant_texture_bakes_to_exactly_that_constant() {
    let (p, f, uv) = cube(16.0, 64.0, 48.0);
    let code = [200u8, 100, 50, 128];
    // Powers of two, so that the factor's product with the texel is exact in f32.
    let factor = Vec4::new(0.5, 1.0, 2.0, 1.0);
    let a = asset(
        p,
        f,
        uv,
        material(factor, Wrap::Repeat),
        image(64, 48, true, |_, _| code),
    );
    let want = Vec4::new(
        srgb8_to_linear(code[0]),
        srgb8_to_linear(code[1]),
        srgb8_to_linear(code[2]),
        f32::from(code[3]) / 255.0,
    ) * factor;
    let mut choices = vec![
        ResolutionChoice::Fixed(1),
        ResolutionChoice::Fixed(4),
        ResolutionChoice::Fixed(16),
    ];
    choices.push(ResolutionChoice::Auto {
        max: 64,
        budget_bytes: None,
    });
    for choice in choices {
        let o = BakeOptions {
            resolution: choice,
            ..BakeOptions::default()
        };
        let b = bake(&a, &o).unwrap();
        for (face, i, j) in lattice_points(&b.colors) {
            let c = b.colors.get(face, i, j).unwrap();
            assert_eq!(
                c.to_array().map(f32::to_bits),
                want.to_array().map(f32::to_bits),
                "{choice:?}: face {face} ({i}, {j})"
            );
        }
        assert_eq!(b.stats.faces_textured, 12);
        assert!(b.stats.seam_edges > 0 && b.stats.seam_samples > 0);
    }
}

/// Faces of different resolution beside each other (the edge rule scatters a fine face's
/// edge points to the coarse edge's samples with the interpolation weights): a constant still
/// bakes to exactly itself.
#[test]
fn mixed_resolutions_keep_a_constant_exact() {
    // Cells of growing UV size: the density rule gives them different R.
    let mut positions = Vec::new();
    let mut faces = Vec::new();
    let mut uvs = Vec::new();
    for n in 0..4u32 {
        let x = n as f32;
        let base = positions.len() as u32;
        positions.extend([
            Vec3::new(x, 0.0, 0.0),
            Vec3::new(x + 1.0, 0.0, 0.0),
            Vec3::new(x, 1.0, 0.0),
            Vec3::new(x + 1.0, 1.0, 0.0),
        ]);
        faces.push([base, base + 1, base + 2]);
        faces.push([base + 3, base + 2, base + 1]);
        let s = (4u32 << n) as f32 / 256.0;
        uvs.push(Some([Vec2::ZERO, Vec2::new(s, 0.0), Vec2::new(0.0, s)]));
        uvs.push(Some([Vec2::splat(s), Vec2::new(0.0, s), Vec2::new(s, 0.0)]));
    }
    // Weld the shared columns, so that faces of different R share edges.
    let mut weld = Vec::new();
    let mut map = Vec::new();
    for p in &positions {
        match weld.iter().position(|q| q == p) {
            Some(n) => map.push(n as u32),
            None => {
                weld.push(*p);
                map.push(weld.len() as u32 - 1);
            }
        }
    }
    let faces: Vec<[u32; 3]> = faces.iter().map(|f| f.map(|v| map[v as usize])).collect();
    let c = [10u8, 20, 30, 255];
    let a = asset(
        weld,
        faces,
        uvs,
        material(Vec4::ONE, Wrap::ClampToEdge),
        image(256, 256, false, |_, _| c),
    );
    let o = BakeOptions {
        resolution: ResolutionChoice::Auto {
            max: 64,
            budget_bytes: None,
        },
        ..BakeOptions::default()
    };
    let b = bake(&a, &o).unwrap();
    // Legs of 4, 8, 16, 32 texels: R = 4, 8, 16, 32, two faces each.
    let h = b.stats.faces_by_resolution;
    assert_eq!(&h[2..6], &[2, 2, 2, 2], "{h:?}");
    let want = Vec4::from_array(c.map(|x| f32::from(x) / 255.0));
    for (face, i, j) in lattice_points(&b.colors) {
        assert_eq!(
            b.colors.get(face, i, j).unwrap(),
            want,
            "face {face} ({i}, {j})"
        );
    }
}

/// A 256 x 256 texture whose red is the texel column and green the row (8-bit, not sRGB):
/// its bilinear reconstruction is exactly linear in texel space, `(u W - 0.5) / 255`,
/// wherever a read stays between texel centres.
fn linear_texture() -> meshcolors_asset::Image {
    image(256, 256, false, |x, y| [x as u8, y as u8, 0, 255])
}

fn linear_value(uv: DVec2) -> [f64; 2] {
    let t = |u: f64| (u * 256.0 - 0.5) / 255.0;
    [t(uv.x), t(uv.y)]
}

/// On a regular grid whose UVs are affine in position, every sample away from the mesh's
/// boundary has a centrally symmetric footprint (six sub-triangles of equal area, and
/// micro-triangle centroids symmetric about the sample), so a texture linear across it bakes
/// to its value at the sample. The error is only rounding: each texel value is rounded to
/// `f32` once (at most `2^-25`, values below 1), the sums are `f64` (below `1e-12`), and the
/// mean is rounded to `f32` once (half an ulp).
#[test]
fn a_linear_texture_bakes_exactly_linear_away_from_the_boundary() {
    let n = 4;
    // UV (16 + 56 x) / 256: exact in f32, inside the texel centres' range.
    let (p, f, uv) = grid(n, Vec2::splat(16.0 / 256.0), 56.0 / 256.0);
    let uvs = uv.clone();
    let a = asset(
        p.clone(),
        f.clone(),
        uv,
        material(Vec4::ONE, Wrap::ClampToEdge),
        linear_texture(),
    );
    for r in [2u32, 8] {
        let b = bake(&a, &fixed(r)).unwrap();
        let mut checked = 0;
        let mut boundary_off = 0.0f64;
        for (face, i, j) in lattice_points(&b.colors) {
            let corners = f[face as usize];
            let rf = r as f32;
            let bary = [(rf - (i + j) as f32) / rf, i as f32 / rf, j as f32 / rf];
            let pos: Vec3 = (0..3).map(|k| p[corners[k] as usize] * bary[k]).sum();
            let t = uvs[face as usize].unwrap().map(|x| x.as_dvec2());
            let w = bary.map(f64::from);
            let uv = t[0] * w[0] + t[1] * w[1] + t[2] * w[2];
            let want = linear_value(uv);
            let got = b.colors.get(face, i, j).unwrap();
            let err = [
                (f64::from(got.x) - want[0]).abs(),
                (f64::from(got.y) - want[1]).abs(),
            ];
            let on_boundary =
                pos.x == 0.0 || pos.y == 0.0 || pos.x == n as f32 || pos.y == n as f32;
            if on_boundary {
                boundary_off = boundary_off.max(err[0].max(err[1]));
                continue;
            }
            for (c, e) in err.into_iter().enumerate() {
                let bound = 2f64.powi(-25) + half_ulp(want[c]) + 1e-12;
                assert!(
                    e <= bound,
                    "R = {r}: face {face} ({i}, {j}) channel {c}: {e:e} > {bound:e}"
                );
            }
            assert_eq!((got.z, got.w), (0.0, 1.0));
            checked += 1;
        }
        assert!(checked > 0);
        // The boundary's footprint is one-sided: the mean is pulled inwards, by a good part
        // of a lattice spacing's change (56 / r texels per spacing, 1/255 per texel).
        assert!(
            boundary_off > 0.1 * 56.0 / r as f64 / 255.0,
            "{boundary_off:e}"
        );
    }
}

/// A single face at R = 1: each corner's sample is the hat-weighted mean over the whole face,
/// not the texture at the corner. For a linear source `T = sum T_k lambda_k` the exact mean
/// is `T_0 / 2 + (T_1 + T_2) / 4` (`int lambda_0 lambda_k` is `A/6` for `k = 0`, `A/12` else,
/// over `int lambda_0 = A/3`); the centroid rule on `S^2` micro-triangles adds
/// `(T_1 + T_2 - 2 T_0) / (12 S^2)` (its error on the quadratic `lambda_0 T`, derived in
/// `bake/quadrature.rs`). Both are checked, to rounding.
#[test]
fn a_sample_is_the_hat_weighted_mean_over_its_footprint_not_a_point_lookup() {
    let t = [
        Vec2::new(20.5, 30.5) / 256.0,
        Vec2::new(200.5, 40.5) / 256.0,
        Vec2::new(60.5, 220.5) / 256.0,
    ];
    let a = asset(
        vec![Vec3::ZERO, Vec3::X * 3.0, Vec3::new(0.5, 2.0, 0.0)],
        vec![[0, 1, 2]],
        vec![Some(t)],
        material(Vec4::ONE, Wrap::ClampToEdge),
        linear_texture(),
    );
    for s in [1u32, 2, 5] {
        let o = BakeOptions {
            resolution: ResolutionChoice::Fixed(1),
            supersampling: s,
            max_supersampling: s,
            ..BakeOptions::default()
        };
        let b = bake(&a, &o).unwrap();
        assert_eq!(b.stats.lookups, u64::from(s * s));
        assert_eq!(b.stats.texels_read, 4 * u64::from(s * s));
        let tv: Vec<[f64; 2]> = t.iter().map(|&uv| linear_value(uv.as_dvec2())).collect();
        let s2 = f64::from(s * s);
        for (k, (i, j)) in [(0u32, 0u32), (1, 0), (0, 1)].into_iter().enumerate() {
            let (o1, o2) = ((k + 1) % 3, (k + 2) % 3);
            let got = b.colors.get(0, i, j).unwrap();
            for c in 0..2 {
                let (t0, t1, t2) = (tv[k][c], tv[o1][c], tv[o2][c]);
                let mean = t0 / 2.0 + (t1 + t2) / 4.0;
                let want = mean + (t1 + t2 - 2.0 * t0) / (12.0 * s2);
                let g = f64::from(got[c]);
                let bound = 2f64.powi(-25) + half_ulp(want) + 1e-12;
                assert!(
                    (g - want).abs() <= bound,
                    "S = {s} corner {k} channel {c}: {g} vs {want}"
                );
                // A point lookup would give t0, far from the mean.
                assert!(
                    (g - t0).abs() > 0.05,
                    "corner {k}: {g} is the point value {t0}"
                );
            }
        }
    }
}

/// Two faces meeting at an edge that is a UV seam: face 0 reads a region of one color, face 1
/// (three times the area) a region of another. Every shared sample (the edge's and its two
/// vertices') is `(1 c_0 + 3 c_1) / 4`, the area-weighted mean (each face's hat at a shared
/// point covers the same number of sub-triangles, whose areas scale with the face's), and is
/// one stored value that both faces read; the rest of each face is its own color exactly.
#[test]
fn a_seam_sample_is_the_area_weighted_mean_of_both_sides() {
    let (ca, cb) = ([40u8, 200, 10, 255], [220u8, 30, 90, 255]);
    let img = image(64, 32, false, |x, _| if x < 32 { ca } else { cb });
    // Face 0: (0,0), (1,0), (0,1), area 1/2; face 1: (1,0), (0,1) and a far vertex, area 3/2.
    let positions = vec![Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::new(2.0, 2.0, 0.0)];
    let faces = vec![[0, 1, 2], [1, 3, 2]];
    let uv = |x: f32, y: f32| Vec2::new(x / 64.0, y / 32.0);
    let uvs = vec![
        Some([uv(4.0, 4.0), uv(28.0, 4.0), uv(4.0, 28.0)]),
        Some([uv(36.0, 4.0), uv(60.0, 28.0), uv(36.0, 28.0)]),
    ];
    let a = asset(
        positions,
        faces,
        uvs,
        material(Vec4::ONE, Wrap::ClampToEdge),
        img,
    );
    let lin = |c: [u8; 4]| DVec4::from_array(c.map(|x| f64::from(f32::from(x) / 255.0)));
    let (la, lb) = (lin(ca), lin(cb));
    let mixed = (la + lb * 3.0) / 4.0;
    for r in [1u32, 4, 8] {
        let b = bake(&a, &fixed(r)).unwrap();
        assert_eq!(b.stats.seam_edges, 1);
        assert_eq!(b.stats.seam_vertices, 2);
        assert_eq!(b.stats.seam_samples, u64::from(r - 1) + 2);
        for (face, i, j) in lattice_points(&b.colors) {
            // Face 0's edge 1 (v1 -> v2, i + j = R) is the shared one; face 1's is its
            // edge 2 (v2 -> v0, i = 0).
            let shared = if face == 0 { i + j == r } else { i == 0 };
            let got = b.colors.get(face, i, j).unwrap().as_dvec4();
            let want = if shared {
                mixed
            } else if face == 0 {
                la
            } else {
                lb
            };
            for c in 0..4 {
                let bound = half_ulp(want[c]) + 1e-12;
                assert!(
                    (got[c] - want[c]).abs() <= bound,
                    "R = {r}: face {face} ({i}, {j}) channel {c}: {} vs {}",
                    got[c],
                    want[c]
                );
            }
        }
        // Both faces read the one stored value along the edge.
        for p in 0..=r {
            let from0 = b.colors.get(0, r - p, p).unwrap();
            let from1 = b.colors.get(1, 0, p).unwrap();
            assert_eq!(
                from0.to_array().map(f32::to_bits),
                from1.to_array().map(f32::to_bits)
            );
        }
    }
}

/// Texel density: UV legs of 16 texels give R = 16, capped by `max`; a budget halves the
/// largest faces until the colors fit, and the bytes the bake predicts are exactly the bytes
/// the mesh colors hold (a budget of exactly those bytes keeps R = 16).
#[test]
fn auto_resolution_follows_texel_density_and_fits_the_budget() {
    let (p, f, uv) = grid(4, Vec2::splat(16.0 / 256.0), 16.0 / 256.0);
    let a = asset(
        p,
        f,
        uv,
        material(Vec4::ONE, Wrap::Repeat),
        linear_texture(),
    );
    let auto = |max, budget_bytes| BakeOptions {
        resolution: ResolutionChoice::Auto { max, budget_bytes },
        ..BakeOptions::default()
    };
    let b = bake(&a, &auto(64, None)).unwrap();
    assert_eq!(b.stats.faces_by_resolution[4], 32);
    let full = b.stats.mesh_color_bytes;
    assert_eq!(full, b.colors.heap_bytes());
    assert_eq!(b.stats.samples, b.colors.stored_samples());
    // 25 vertices + 56 edges at 15 + 32 faces at 105 colors; 9 bytes per element.
    assert_eq!(b.stats.samples, 25 + 56 * 15 + 32 * 105);
    assert_eq!(full, 16 * b.stats.samples + 9 * (25 + 56 + 32));
    let capped = bake(&a, &auto(8, None)).unwrap();
    assert_eq!(capped.stats.faces_by_resolution[3], 32);
    let exact = bake(&a, &auto(64, Some(full))).unwrap();
    assert_eq!(
        (
            exact.stats.budget_halvings,
            exact.stats.faces_by_resolution[4]
        ),
        (0, 32)
    );
    let under = bake(&a, &auto(64, Some(full - 1))).unwrap();
    assert_eq!(
        (
            under.stats.budget_halvings,
            under.stats.faces_by_resolution[3]
        ),
        (1, 32)
    );
    assert!(under.colors.heap_bytes() < full);
    // Every face at R = 1: 25 colors and the element overhead.
    let min = 16 * 25 + 9 * (25 + 56 + 32);
    assert_eq!(
        bake(&a, &auto(64, Some(min - 1))).unwrap_err(),
        BakeError::BudgetTooSmall {
            budget: min - 1,
            minimum: min
        }
    );
    assert_eq!(bake(&a, &auto(64, Some(min))).unwrap().stats.samples, 25);
}

/// A face whose sub-triangles are wider than a texel is read more finely: `S` rises to the
/// longest UV edge in texels over `R` (here `sqrt(200^2 + 100^2) = 223.6` texels at R = 4:
/// 56), capped by
/// `max_supersampling`.
#[test]
fn supersampling_rises_on_faces_wider_than_their_lattice() {
    let t = [
        Vec2::ZERO,
        Vec2::new(200.0 / 256.0, 0.0),
        Vec2::new(0.0, 100.0 / 256.0),
    ];
    let a = asset(
        vec![Vec3::ZERO, Vec3::X, Vec3::Y],
        vec![[0, 1, 2]],
        vec![Some(t)],
        material(Vec4::ONE, Wrap::Repeat),
        linear_texture(),
    );
    let mut o = fixed(4);
    o.max_supersampling = 256;
    let b = bake(&a, &o).unwrap();
    assert_eq!(b.stats.max_supersampling_used, 56);
    assert_eq!(b.stats.lookups, 16 * 56 * 56);
    o.max_supersampling = 8;
    assert_eq!(bake(&a, &o).unwrap().stats.max_supersampling_used, 8);
    o.max_supersampling = 2;
    o.supersampling = 3;
    assert_eq!(bake(&a, &o).unwrap().stats.max_supersampling_used, 3);
}

fn colored(colors: Vec<Option<[Vec4; 3]>>, a: Asset) -> Asset {
    Asset {
        face_colors: Some(colors),
        ..a
    }
}

/// Vertex colors: the same hat-weighted mean, of the interpolated corner colors. At R = 1 on a
/// single face a corner gets `c_0 / 2 + (c_1 + c_2) / 4 + (c_1 + c_2 - 2 c_0) / (12 S^2)`;
/// corners whose faces disagree are a seam and take the area-weighted mean; with the texture
/// source, vertex colors multiply the texture (glTF's base color).
#[test]
fn vertex_colors_bake_as_the_same_mean_and_multiply_the_texture() {
    let c = [
        Vec4::new(1.0, 0.0, 0.0, 1.0),
        Vec4::new(0.0, 1.0, 0.0, 1.0),
        Vec4::new(0.0, 0.0, 1.0, 0.5),
    ];
    let base = asset(
        vec![Vec3::ZERO, Vec3::X, Vec3::Y],
        vec![[0, 1, 2]],
        vec![None],
        material(Vec4::ONE, Wrap::Repeat),
        image(1, 1, false, |_, _| [255; 4]),
    );
    let a = colored(vec![Some(c)], base.clone());
    let o = BakeOptions {
        resolution: ResolutionChoice::Fixed(1),
        source: BakeSource::VertexColors,
        supersampling: 4,
        ..BakeOptions::default()
    };
    let b = bake(&a, &o).unwrap();
    for (k, (i, j)) in [(0u32, 0u32), (1, 0), (0, 1)].into_iter().enumerate() {
        let (c0, c1, c2) = (
            c[k].as_dvec4(),
            c[(k + 1) % 3].as_dvec4(),
            c[(k + 2) % 3].as_dvec4(),
        );
        let want = c0 / 2.0 + (c1 + c2) / 4.0 + (c1 + c2 - c0 * 2.0) / (12.0 * 16.0);
        let got = b.colors.get(0, i, j).unwrap().as_dvec4();
        for n in 0..4 {
            assert!(
                (got[n] - want[n]).abs() <= half_ulp(want[n]) + 1e-12,
                "corner {k}: {got} vs {want}"
            );
        }
    }
    // No vertex colors at all: a typed error.
    assert_eq!(bake(&base, &o).unwrap_err(), BakeError::NoVertexColors);
    // Texture source, face without UVs: the texture is skipped (counted), the colors kept.
    let t = bake(
        &a,
        &BakeOptions {
            source: BakeSource::Texture,
            ..o
        },
    )
    .unwrap();
    assert_eq!((t.stats.faces_without_uvs, t.stats.faces_textured), (1, 0));
    assert_eq!(t.colors, b.colors);
    // With UVs on a half-gray (linear 128/255) texture: the colors times the texel.
    let gray = Asset {
        face_uvs: Some(vec![Some([Vec2::splat(0.5); 3])]),
        images: vec![image(1, 1, false, |_, _| [128, 128, 128, 255])],
        ..a.clone()
    };
    let g = bake(
        &gray,
        &BakeOptions {
            source: BakeSource::Texture,
            ..o
        },
    )
    .unwrap();
    let k = 128.0f32 / 255.0;
    for (i, j) in [(0, 0), (1, 0), (0, 1)] {
        let want = b.colors.get(0, i, j).unwrap().as_dvec4()
            * DVec4::new(f64::from(k), f64::from(k), f64::from(k), 1.0);
        let got = g.colors.get(0, i, j).unwrap().as_dvec4();
        assert!(
            (got - want).abs().max_element() < 4.0 * half_ulp(1.0),
            "{got} vs {want}"
        );
    }
}

/// The same bits for any thread count.
#[test]
fn the_bake_is_the_same_bits_for_any_thread_count() {
    let (p, f, uv) = cube(32.0, 128.0, 96.0);
    let img = image(128, 96, true, |x, y| {
        [
            (x * 2) as u8,
            (y * 3 % 256) as u8,
            ((x * y) % 251) as u8,
            255,
        ]
    });
    let a = asset(p, f, uv, material(Vec4::ONE, Wrap::Repeat), img);
    let run = |threads| {
        let o = BakeOptions {
            resolution: ResolutionChoice::Auto {
                max: 32,
                budget_bytes: None,
            },
            threads,
            ..BakeOptions::default()
        };
        let b = bake(&a, &o).unwrap();
        lattice_points(&b.colors)
            .into_iter()
            .map(|(f, i, j)| b.colors.get(f, i, j).unwrap().to_array().map(f32::to_bits))
            .collect::<Vec<_>>()
    };
    let one = run(1);
    assert_eq!(one, run(2));
    assert_eq!(one, run(3));
}

/// Bad input: typed errors naming what is wrong, never a panic.
#[test]
fn bad_assets_and_options_are_typed_errors() {
    let (p, f, uv) = grid(2, Vec2::splat(0.1), 0.2);
    let good = asset(
        p,
        f,
        uv,
        material(Vec4::ONE, Wrap::Repeat),
        linear_texture(),
    );
    let o = fixed(2);
    assert!(bake(&good, &o).is_ok());

    let mut a = good.clone();
    a.face_uvs.as_mut().unwrap()[3].as_mut().unwrap()[1].y = f32::NAN;
    assert_eq!(
        bake(&a, &o).unwrap_err(),
        BakeError::NonFiniteUv { face: 3, corner: 1 }
    );

    let mut a = good.clone();
    a.face_uvs.as_mut().unwrap().pop();
    assert!(matches!(
        bake(&a, &o).unwrap_err(),
        BakeError::LengthMismatch {
            expected: 8,
            actual: 7,
            ..
        }
    ));

    let mut a = good.clone();
    a.face_material[5] = Some(9);
    assert_eq!(
        bake(&a, &o).unwrap_err(),
        BakeError::MaterialOutOfRange {
            face: 5,
            material: 9,
            materials: 1
        }
    );

    let mut a = good.clone();
    a.materials[0].base_color_texture.as_mut().unwrap().image = 2;
    assert!(matches!(
        bake(&a, &o).unwrap_err(),
        BakeError::ImageOutOfRange { image: 2, .. }
    ));

    let mut a = good.clone();
    a.materials[0].base_color.y = f32::INFINITY;
    assert_eq!(
        bake(&a, &o).unwrap_err(),
        BakeError::NonFiniteFactor { material: 0 }
    );

    let mut a = good.clone();
    a.images[0].texels.pop();
    assert!(matches!(
        bake(&a, &o).unwrap_err(),
        BakeError::BadImage { .. }
    ));

    let mut a = good.clone();
    a.positions[4].x = f32::NAN;
    assert!(matches!(
        bake(&a, &o).unwrap_err(),
        BakeError::Core(meshcolors::Error::NonFinite { index: 4, .. })
    ));

    let mut a = good.clone();
    a.faces[2] = [1, 1, 0];
    assert!(matches!(
        bake(&a, &o).unwrap_err(),
        BakeError::Core(meshcolors::Error::RepeatedVertex { face: 2, .. })
    ));

    let mut a = good.clone();
    a.faces.clear();
    a.face_uvs = Some(vec![]);
    a.face_material.clear();
    assert_eq!(
        bake(&a, &o).unwrap_err(),
        BakeError::Core(meshcolors::Error::EmptyMesh)
    );

    let mut a = good.clone();
    a.face_colors = Some(vec![Some([Vec4::ONE, Vec4::NAN, Vec4::ONE]); 8]);
    assert_eq!(
        bake(&a, &o).unwrap_err(),
        BakeError::NonFiniteColor { face: 0, corner: 1 }
    );

    for r in [0, 3, 16384] {
        assert!(
            matches!(
                bake(&good, &fixed(r)).unwrap_err(),
                BakeError::Core(meshcolors::Error::InvalidResolution { .. })
            ),
            "R = {r}"
        );
    }
    let auto = BakeOptions {
        resolution: ResolutionChoice::Auto {
            max: 12,
            budget_bytes: None,
        },
        ..o
    };
    assert!(matches!(
        bake(&good, &auto).unwrap_err(),
        BakeError::Core(_)
    ));
    for s in [0, 257] {
        let bad = BakeOptions {
            supersampling: s,
            ..o
        };
        assert!(matches!(
            bake(&good, &bad).unwrap_err(),
            BakeError::InvalidOption {
                what: "supersampling",
                ..
            }
        ));
    }
    // Limits: refused before allocating.
    let tiny = BakeOptions {
        limits: meshcolors::Limits { max_bytes: 1 << 12 },
        ..fixed(Resolution::MAX.get())
    };
    assert!(matches!(
        bake(&good, &tiny).unwrap_err(),
        BakeError::Core(meshcolors::Error::TooLarge { .. })
    ));
}

/// A face without a material is white times its vertex colors; a face whose material has no
/// texture is its factor, as one constant (no reads).
#[test]
fn untextured_faces_are_their_factor_without_reading_anything() {
    let (p, f, uv) = grid(1, Vec2::ZERO, 0.5);
    let mut a = asset(
        p,
        f,
        uv,
        material(Vec4::ONE, Wrap::Repeat),
        linear_texture(),
    );
    a.materials[0].base_color_texture = None;
    a.materials[0].base_color = Vec4::new(0.25, 0.5, 0.75, 1.0);
    a.face_material[1] = None;
    let b = bake(&a, &fixed(4)).unwrap();
    assert_eq!((b.stats.faces_constant, b.stats.lookups), (2, 0));
    // The two faces share an edge: a seam between the material and white.
    assert_eq!(b.stats.seam_edges, 1);
    assert_eq!(
        b.colors.get(0, 1, 1).unwrap(),
        Vec4::new(0.25, 0.5, 0.75, 1.0)
    );
    assert_eq!(b.colors.get(1, 1, 1).unwrap(), Vec4::ONE);
    // Equal areas: the shared edge is the plain mean.
    let e = b.colors.get(0, 2, 2).unwrap();
    assert!(
        (e - Vec4::new(0.625, 0.75, 0.875, 1.0)).abs().max_element() < 1e-7,
        "{e}"
    );
}
