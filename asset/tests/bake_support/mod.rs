//! Assets built in code for the bake and export tests: images from a function, a planar grid
//! with UVs affine in position, two faces meeting at a UV seam, a cube with a cross layout.

#![allow(dead_code, reason = "each test binary uses a part of it")]

use glam::{Vec2, Vec3, Vec4};
use meshcolors_asset::{Asset, Image, ImportSummary, Material, TextureRef, Wrap};

/// Positions, faces and per-face UVs.
pub(crate) type Mesh = (Vec<Vec3>, Vec<[u32; 3]>, Vec<Option<[Vec2; 3]>>);

/// A `w x h` image whose texel `(x, y)` is `f(x, y)`.
pub(crate) fn image(w: u32, h: u32, srgb: bool, f: impl Fn(u32, u32) -> [u8; 4]) -> Image {
    let mut texels = Vec::with_capacity((w * h) as usize);
    for y in 0..h {
        for x in 0..w {
            texels.push(f(x, y));
        }
    }
    Image {
        name: "<test image>".into(),
        width: w,
        height: h,
        texels,
        srgb,
    }
}

/// One material: `factor` times image 0, read with `wrap`.
pub(crate) fn material(factor: Vec4, wrap: Wrap) -> Material {
    Material {
        name: "m".into(),
        base_color: factor,
        base_color_texture: Some(TextureRef {
            image: 0,
            wrap: [wrap; 2],
        }),
    }
}

/// An asset of `positions` and `faces`, with per-face UVs, every face of material 0.
pub(crate) fn asset(
    positions: Vec<Vec3>,
    faces: Vec<[u32; 3]>,
    uvs: Vec<Option<[Vec2; 3]>>,
    material: Material,
    image: Image,
) -> Asset {
    let n = faces.len();
    Asset {
        source: "<test asset>".into(),
        positions,
        faces,
        face_uvs: Some(uvs),
        face_colors: None,
        face_material: vec![Some(0); n],
        materials: vec![material],
        images: vec![image],
        summary: ImportSummary::default(),
    }
}

/// A planar `n x n` grid of unit cells in the `z = 0` plane, each cell cut along the same
/// diagonal (so that the faces' lattices together form one regular lattice), with
/// `uv = origin + scale * (x, y)`: one UV island, affine in position.
pub(crate) fn grid(n: u32, origin: Vec2, scale: f32) -> Mesh {
    let mut positions = Vec::new();
    for y in 0..=n {
        for x in 0..=n {
            positions.push(Vec3::new(x as f32, y as f32, 0.0));
        }
    }
    let id = |x: u32, y: u32| y * (n + 1) + x;
    let uv = |v: u32| {
        let p = positions[v as usize];
        origin + Vec2::new(p.x, p.y) * scale
    };
    let mut faces = Vec::new();
    for y in 0..n {
        for x in 0..n {
            // Both triangles have edges along x, along y, and the (1, -1) diagonal.
            faces.push([id(x, y), id(x + 1, y), id(x, y + 1)]);
            faces.push([id(x + 1, y + 1), id(x, y + 1), id(x + 1, y)]);
        }
    }
    let uvs = faces.iter().map(|f| Some(f.map(uv))).collect();
    (positions, faces, uvs)
}

/// A cube `[-1, 1]^3` of 8 shared vertices and 12 faces, UVs in a cross layout on a 4 x 3
/// grid of `cell` texels square each (texture `4 cell x 3 cell`): every edge of the cube
/// but the cross's inner ones is a UV seam.
pub(crate) fn cube(cell: f32, w: f32, h: f32) -> Mesh {
    let positions: Vec<Vec3> = (0..8)
        .map(|i| {
            Vec3::new(
                if i & 1 == 0 { -1.0 } else { 1.0 },
                if i & 2 == 0 { -1.0 } else { 1.0 },
                if i & 4 == 0 { -1.0 } else { 1.0 },
            )
        })
        .collect();
    // Each side: its 4 vertices (counter-clockwise seen from outside) and its cell in the
    // cross, (column, row).
    let sides: [([u32; 4], (f32, f32)); 6] = [
        ([4, 5, 7, 6], (1.0, 1.0)), // +z
        ([1, 0, 2, 3], (3.0, 1.0)), // -z
        ([5, 1, 3, 7], (2.0, 1.0)), // +x
        ([0, 4, 6, 2], (0.0, 1.0)), // -x
        ([6, 7, 3, 2], (1.0, 0.0)), // +y
        ([0, 1, 5, 4], (1.0, 2.0)), // -y
    ];
    let mut faces = Vec::new();
    let mut uvs = Vec::new();
    for (q, (cx, cy)) in sides {
        // Corners of the cell, in texels, inset by half a texel so bilinear reads stay in it.
        let c = |a: f32, b: f32| {
            let x = (cx + a) * cell + if a == 0.0 { 0.5 } else { -0.5 };
            let y = (cy + b) * cell + if b == 0.0 { 0.5 } else { -0.5 };
            Vec2::new(x / w, y / h)
        };
        let corner = [c(0.0, 1.0), c(1.0, 1.0), c(1.0, 0.0), c(0.0, 0.0)];
        faces.push([q[0], q[1], q[2]]);
        uvs.push(Some([corner[0], corner[1], corner[2]]));
        faces.push([q[0], q[2], q[3]]);
        uvs.push(Some([corner[0], corner[2], corner[3]]));
    }
    (positions, faces, uvs)
}

/// Every lattice point of every face of `colors`, as `(face, i, j)`.
pub(crate) fn lattice_points(colors: &meshcolors::MeshColors) -> Vec<(u32, u32, u32)> {
    let mut out = Vec::new();
    for f in 0..colors.topology().face_count() {
        let r = colors.resolution(f).get();
        for j in 0..=r {
            for i in 0..=r - j {
                out.push((f, i, j));
            }
        }
    }
    out
}
