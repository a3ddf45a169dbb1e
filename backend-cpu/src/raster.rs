//! A CPU rasterizer: per pixel, the visible face, its perspective-correct barycentrics and
//! their screen-space derivatives (the footprint, from which the level of detail follows).
//!
//! # Design
//! - Vertices are projected in `f64` and snapped to `1/256` pixel ([`SUBPIXEL_BITS`]) as GPUs
//!   do; coverage is decided with exact `i64` edge functions at pixel centres, so two triangles
//!   sharing an edge (the same two snapped vertices) cover complementary pixel sets: no gaps,
//!   no double coverage.
//! - Fill rule: top-left (D3D/Vulkan/wgpu). A pixel centre exactly on an edge belongs to the
//!   triangle for which that edge is a top edge (horizontal, interior below) or a left edge.
//! - Either winding is drawn (no back-face culling): the depth buffer decides visibility, so
//!   meshes with inconsistent winding still render. Depth test: strictly less, so of two
//!   fragments at the same depth the lower face id wins, deterministically.
//! - No clipping: a triangle with a vertex in front of the near plane, or a vertex beyond a
//!   guard band of `2^20` pixels, is dropped and counted in [`RasterStats`]. The canonical
//!   scenes and [`crate::Camera::framing`] keep every triangle behind the near plane.
//! - Barycentrics: screen-space weights `l_k` from `f64` edge functions of the *unsnapped*
//!   vertex positions, then `b_k = (l_k / w_k) / sum(l_n / w_n)`. GPUs set up attribute
//!   planes from the float positions too; snapping moves a vertex by up to 1/512 pixel, which
//!   under strong perspective (a vertex far off-screen and near the camera, as in `hdr-plane`)
//!   moved the barycentrics at the far end by ~4e-5: 600 pixels over 1e-3 there at R = 16 with
//!   colors up to 8, none with the unsnapped weights.
//! - Derivatives of the barycentrics, per [`Derivatives`]:
//!   - [`Derivatives::QuadFine`] (the default, used by the scenes and every render
//!     comparison): as WGSL `dpdxFine`/`dpdyFine`, the differences within the pixel's 2x2 quad.
//!     For pixel `(x, y)` in the quad at `(x & !1, y & !1)`: `d/dx = b(x | 1, y) - b(x & !1, y)`,
//!     `d/dy = b(x, y | 1) - b(x, y & !1)`, `b` the face's perspective-correct barycentrics at
//!     those pixel centres. As on a GPU, a neighbour outside the face (a helper pixel) still
//!     evaluates *this* face's barycentric plane there, extrapolated, never the neighbour's own
//!     face. This is the rule the GPU fragment shaders use (`core/src/shaders/*.wgsl`), so the
//!     suite and a GPU renderer pick the same level of detail up to `f32` interpolation.
//!   - [`Derivatives::Analytic`]: exact at the pixel centre (quotient rule on the
//!     screen-affine `l_k / w_k`). Under perspective it differs from a one-pixel difference by
//!     a few hundredths of a level.

use glam::{DMat4, DVec4, Vec3};
use meshcolors::render_mesh::{RenderMesh, RenderTriangle};
use meshcolors::{Error, MipChain, Query, filter};

/// Bits of sub-pixel precision of snapped vertex positions.
pub const SUBPIXEL_BITS: u32 = 8;
const ONE: i64 = 1 << SUBPIXEL_BITS;
const HALF: i64 = ONE / 2;
/// Vertices farther than this many pixels outside the image drop their triangle.
const GUARD_BAND: f64 = (1u64 << 20) as f64;
/// The largest image side accepted.
pub const MAX_IMAGE_SIDE: u32 = 16384;

/// What the rasterizer found at one pixel.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fragment {
    /// The face.
    pub face: u32,
    /// The triangle drawn: `face` itself, or for a render mesh ([`rasterize_render_mesh`]) the
    /// render triangle, which lies in color face `face`. The 2x2-quad derivatives of a pixel
    /// come from this triangle's plane.
    pub primitive: u32,
    /// Perspective-correct barycentrics on the face's own `(v0, v1, v2)`, summing to 1 up to
    /// rounding.
    pub bary: [f32; 3],
    /// `(d b1 / dx, d b2 / dx)`, per pixel to the right, by the rasterizer's [`Derivatives`].
    pub db_dx: [f32; 2],
    /// `(d b1 / dy, d b2 / dy)`, per pixel down, by the rasterizer's [`Derivatives`].
    pub db_dy: [f32; 2],
    /// Depth after the perspective divide, `0` at the near plane, `1` at the far one.
    pub depth: f32,
}

/// How the rasterizer takes the screen-space derivatives of the barycentrics (the footprint
/// the level of detail comes from). See the [module docs](self).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Derivatives {
    /// `dpdxFine`/`dpdyFine`: differences within the pixel's 2x2 quad, the face's barycentrics
    /// extrapolated to neighbour centres it does not cover. What GPU renderers compute.
    #[default]
    QuadFine,
    /// Analytic derivatives at the pixel centre.
    Analytic,
}

/// Counts of what the rasterizer did.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct RasterStats {
    /// Triangles submitted.
    pub triangles: u32,
    /// Triangles dropped because a vertex is in front of the near plane.
    pub culled_near: u32,
    /// Triangles dropped because a vertex is beyond the guard band.
    pub culled_guard_band: u32,
    /// Triangles with zero area after snapping.
    pub culled_degenerate: u32,
    /// Pixels covered by some triangle, counting each triangle's coverage (before the depth
    /// test).
    pub fragments: u64,
}

/// The rasterizer's output: one optional [`Fragment`] per pixel, row-major, top row first.
#[derive(Debug, Clone, PartialEq)]
pub struct GBuffer {
    /// Image width.
    pub width: u32,
    /// Image height.
    pub height: u32,
    /// Per pixel, the visible fragment; `None` is background.
    pub pixels: Vec<Option<Fragment>>,
    /// What the rasterizer did.
    pub stats: RasterStats,
}

fn check_size(width: u32, height: u32) -> Result<(), Error> {
    if width == 0 || height == 0 {
        return Err(Error::Unsupported(format!("image size {width}x{height}")));
    }
    let side = width.max(height);
    if side > MAX_IMAGE_SIDE {
        return Err(Error::TooLarge {
            what: "image side",
            size: u64::from(side),
            limit: u64::from(MAX_IMAGE_SIDE),
        });
    }
    Ok(())
}

fn check_faces(faces: &[[u32; 3]], vertex_count: usize) -> Result<(), Error> {
    for (f, tri) in faces.iter().enumerate() {
        for &v in tri {
            if v as usize >= vertex_count {
                return Err(Error::VertexOutOfRange {
                    face: f as u32,
                    vertex: v,
                    vertex_count: vertex_count as u32,
                });
            }
        }
    }
    Ok(())
}

/// Edge function of `a -> b` at `p`, in sub-pixel units squared.
#[inline]
fn edge(a: (i64, i64), b: (i64, i64), p: (i64, i64)) -> i64 {
    (b.0 - a.0) * (p.1 - a.1) - (b.1 - a.1) * (p.0 - a.0)
}

/// [`edge`] in `f64` pixel units.
#[inline]
fn edge_f(a: (f64, f64), b: (f64, f64), p: (f64, f64)) -> f64 {
    (b.0 - a.0) * (p.1 - a.1) - (b.1 - a.1) * (p.0 - a.0)
}

/// Whether `a -> b` is a top or left edge of a triangle with positive [`edge`] area.
#[inline]
fn top_left(a: (i64, i64), b: (i64, i64)) -> bool {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    dy < 0 || (dy == 0 && dx > 0)
}

/// Calls `visit(x, y, fragment)` for every pixel every triangle covers, in face order and,
/// within a face, row by row; no depth test; derivatives by [`Derivatives::default`].
/// [`rasterize`] is this plus a depth buffer.
///
/// Errors: a face index not below `positions.len()`, an empty image or one with a side over
/// [`MAX_IMAGE_SIDE`].
pub fn rasterize_with(
    positions: &[Vec3],
    faces: &[[u32; 3]],
    view_proj: &DMat4,
    width: u32,
    height: u32,
    visit: impl FnMut(u32, u32, &Fragment),
) -> Result<RasterStats, Error> {
    rasterize_with_mode(
        positions,
        faces,
        view_proj,
        width,
        height,
        Derivatives::default(),
        visit,
    )
}

/// [`rasterize_with`] with the derivatives taken by `mode`. Errors as [`rasterize_with`].
pub fn rasterize_with_mode(
    positions: &[Vec3],
    faces: &[[u32; 3]],
    view_proj: &DMat4,
    width: u32,
    height: u32,
    mode: Derivatives,
    mut visit: impl FnMut(u32, u32, &Fragment),
) -> Result<RasterStats, Error> {
    check_size(width, height)?;
    check_faces(faces, positions.len())?;
    let (wf, hf) = (f64::from(width), f64::from(height));
    let mut stats = RasterStats {
        triangles: faces.len() as u32,
        ..RasterStats::default()
    };
    'faces: for (f, tri) in faces.iter().enumerate() {
        let mut clip = [DVec4::ZERO; 3];
        let mut snapped = [(0i64, 0i64); 3];
        let mut exact = [(0f64, 0f64); 3];
        for k in 0..3 {
            let c = *view_proj * positions[tri[k] as usize].as_dvec3().extend(1.0);
            // z >= 0 is "behind the near plane" for a [0, 1] depth range; it implies w > 0.
            if !(c.z >= 0.0 && c.w > 0.0) {
                stats.culled_near += 1;
                continue 'faces;
            }
            let sx = (c.x / c.w * 0.5 + 0.5) * wf;
            let sy = (0.5 - c.y / c.w * 0.5) * hf;
            if !(sx.abs() < GUARD_BAND && sy.abs() < GUARD_BAND) {
                stats.culled_guard_band += 1;
                continue 'faces;
            }
            clip[k] = c;
            exact[k] = (sx, sy);
            snapped[k] = (
                (sx * ONE as f64).round() as i64,
                (sy * ONE as f64).round() as i64,
            );
        }
        // Order the vertices so the area is positive; `perm[o]` is the face's own vertex
        // index of oriented vertex `o`.
        let mut perm = [0usize, 1, 2];
        let mut area = edge(snapped[0], snapped[1], snapped[2]);
        if area == 0 {
            stats.culled_degenerate += 1;
            continue;
        }
        if area < 0 {
            perm = [0, 2, 1];
            area = -area;
        }
        let v = perm.map(|p| snapped[p]);
        let w = perm.map(|p| clip[p].w);
        let zn = perm.map(|p| clip[p].z / clip[p].w);
        // Edge k is the one opposite oriented vertex k.
        let edges = [(v[1], v[2]), (v[2], v[0]), (v[0], v[1])];
        let bias = edges.map(|(a, b)| if top_left(a, b) { 0 } else { -1 });
        // The weights come from the unsnapped positions, as GPUs set up attribute planes from
        // the float vertex positions (snapping decides coverage only). A sliver whose
        // orientation snapping flipped keeps the snapped positions.
        let mut vf = perm.map(|p| exact[p]);
        let mut af = edge_f(vf[0], vf[1], vf[2]);
        if af.is_nan() || af <= 0.0 {
            let unit = ONE as f64;
            vf = v.map(|p| (p.0 as f64 / unit, p.1 as f64 / unit));
            af = area as f64 / (unit * unit);
        }
        let edges_f = [(vf[1], vf[2]), (vf[2], vf[0]), (vf[0], vf[1])];
        // Per-pixel derivatives of the screen weights l_k = e_k / area.
        let dl_dx = edges_f.map(|(a0, b0)| -(b0.1 - a0.1) / af);
        let dl_dy = edges_f.map(|(a0, b0)| (b0.0 - a0.0) / af);
        // The screen weights l_k at the centre of pixel (px, py), covered or not.
        let weights_at = |px: i64, py: i64| {
            let p = (px as f64 + 0.5, py as f64 + 0.5);
            edges_f.map(|(a0, b0)| edge_f(a0, b0, p) / af)
        };

        let min_x = v.iter().map(|p| p.0).min().unwrap_or(0);
        let max_x = v.iter().map(|p| p.0).max().unwrap_or(0);
        let min_y = v.iter().map(|p| p.1).min().unwrap_or(0);
        let max_y = v.iter().map(|p| p.1).max().unwrap_or(0);
        // Pixel x has its centre at x * ONE + HALF: the first centre at or after min, the last
        // at or before max.
        let first = |m: i64| -(-(m - HALF)).div_euclid(ONE);
        let last = |m: i64| (m - HALF).div_euclid(ONE);
        let (px0, px1) = (first(min_x), last(max_x));
        let (py0, py1) = (first(min_y), last(max_y));
        let (px0, px1) = (px0.max(0), px1.min(i64::from(width) - 1));
        let (py0, py1) = (py0.max(0), py1.min(i64::from(height) - 1));
        // The edge functions at the centre of pixel (px, py), covered or not.
        let edges_at = |px: i64, py: i64| {
            let p = (px * ONE + HALF, py * ONE + HALF);
            [
                edge(edges[0].0, edges[0].1, p),
                edge(edges[1].0, edges[1].1, p),
                edge(edges[2].0, edges[2].1, p),
            ]
        };
        // Perspective-correct barycentrics (oriented order) at the centre of pixel (px, py):
        // the face's plane, extrapolated where the face does not cover the centre.
        let bary_at = |px: i64, py: i64| {
            let l = weights_at(px, py);
            let pw = [l[0] / w[0], l[1] / w[1], l[2] / w[2]];
            let s = pw[0] + pw[1] + pw[2];
            pw.map(|x| x / s)
        };
        for py in py0..=py1 {
            for px in px0..=px1 {
                let e = edges_at(px, py);
                if e[0] + bias[0] < 0 || e[1] + bias[1] < 0 || e[2] + bias[2] < 0 {
                    continue;
                }
                stats.fragments += 1;
                let l = weights_at(px, py);
                let pw = [l[0] / w[0], l[1] / w[1], l[2] / w[2]];
                let s = pw[0] + pw[1] + pw[2];
                let dpx = [dl_dx[0] / w[0], dl_dx[1] / w[1], dl_dx[2] / w[2]];
                let dpy = [dl_dy[0] / w[0], dl_dy[1] / w[1], dl_dy[2] / w[2]];
                let (dsx, dsy) = (dpx[0] + dpx[1] + dpx[2], dpy[0] + dpy[1] + dpy[2]);
                let mut bary = [0f32; 3];
                let mut dbx = [0f64; 3];
                let mut dby = [0f64; 3];
                for o in 0..3 {
                    let k = perm[o];
                    bary[k] = (pw[o] / s) as f32;
                    dbx[k] = (dpx[o] * s - pw[o] * dsx) / (s * s);
                    dby[k] = (dpy[o] * s - pw[o] * dsy) / (s * s);
                }
                if mode == Derivatives::QuadFine {
                    // px, py >= 0, so the masks name the quad's columns and rows.
                    let (x0, x1) = (bary_at(px & !1, py), bary_at(px | 1, py));
                    let (y0, y1) = (bary_at(px, py & !1), bary_at(px, py | 1));
                    let fx: [f64; 3] = core::array::from_fn(|o| x1[o] - x0[o]);
                    let fy: [f64; 3] = core::array::from_fn(|o| y1[o] - y0[o]);
                    // A neighbour centre on the face's horizon (1/w = 0 there) has no
                    // barycentrics; keep the analytic derivative rather than a NaN lod. The
                    // canonical scenes never get within a pixel of a horizon.
                    if fx.iter().chain(&fy).all(|d| d.is_finite()) {
                        for o in 0..3 {
                            dbx[perm[o]] = fx[o];
                            dby[perm[o]] = fy[o];
                        }
                    }
                }
                let depth = l[0] * zn[0] + l[1] * zn[1] + l[2] * zn[2];
                let frag = Fragment {
                    face: f as u32,
                    primitive: f as u32,
                    bary,
                    db_dx: [dbx[1] as f32, dbx[2] as f32],
                    db_dy: [dby[1] as f32, dby[2] as f32],
                    depth: depth as f32,
                };
                visit(px as u32, py as u32, &frag);
            }
        }
    }
    Ok(stats)
}

/// Rasterizes `faces` (indices into `positions`) seen through `view_proj` into a
/// `width x height` [`GBuffer`], with a depth buffer and derivatives by
/// [`Derivatives::default`]. Errors as [`rasterize_with`].
pub fn rasterize(
    positions: &[Vec3],
    faces: &[[u32; 3]],
    view_proj: &DMat4,
    width: u32,
    height: u32,
) -> Result<GBuffer, Error> {
    rasterize_mode(
        positions,
        faces,
        view_proj,
        width,
        height,
        Derivatives::default(),
    )
}

/// [`rasterize`] with the derivatives taken by `mode`. Errors as [`rasterize_with`].
pub fn rasterize_mode(
    positions: &[Vec3],
    faces: &[[u32; 3]],
    view_proj: &DMat4,
    width: u32,
    height: u32,
    mode: Derivatives,
) -> Result<GBuffer, Error> {
    check_size(width, height)?;
    let mut pixels: Vec<Option<Fragment>> = vec![None; width as usize * height as usize];
    let visit = |x: u32, y: u32, frag: &Fragment| {
        let slot = &mut pixels[y as usize * width as usize + x as usize];
        if slot.is_none_or(|old| frag.depth < old.depth) {
            *slot = Some(*frag);
        }
    };
    let stats = rasterize_with_mode(positions, faces, view_proj, width, height, mode, visit)?;
    Ok(GBuffer {
        width,
        height,
        pixels,
        stats,
    })
}

/// Rasterizes a [`RenderMesh`] (a finer mesh drawn with the colors of a coarser one) into a
/// [`GBuffer`] of color-mesh fragments, so that [`GBuffer::queries`] reads the coarse colors
/// unchanged: per fragment of render triangle `t`, the face is `t.face`, the barycentrics are
/// the render barycentrics `w` mapped by [`RenderMesh::map_bary`] (`sum_c w_c t.bary[c]`, in
/// `f64`, rounded once) and the derivatives are mapped by the same linear map (with
/// `dw0 = -(dw1 + dw2)`), as a GPU interpolating the corners' color barycentrics computes them.
/// Depth test and derivatives as [`rasterize_mode`]; [`RasterStats`] count render triangles.
///
/// A render mesh of the color mesh itself ([`RenderMesh::subdivide`] at level 0) gives the
/// [`rasterize_mode`] of the color mesh bit for bit: the map is the identity on every value.
///
/// Errors: those of [`rasterize_with`].
pub fn rasterize_render_mesh(
    mesh: &RenderMesh,
    view_proj: &DMat4,
    width: u32,
    height: u32,
    mode: Derivatives,
) -> Result<GBuffer, Error> {
    check_size(width, height)?;
    let faces: Vec<[u32; 3]> = mesh.indices().collect();
    let tris = mesh.triangles();
    let mut pixels: Vec<Option<Fragment>> = vec![None; width as usize * height as usize];
    let visit = |x: u32, y: u32, frag: &Fragment| {
        let slot = &mut pixels[y as usize * width as usize + x as usize];
        if slot.is_none_or(|old| frag.depth < old.depth) {
            *slot = Some(map_fragment(&tris[frag.face as usize], frag));
        }
    };
    let stats = rasterize_with_mode(
        mesh.positions(),
        &faces,
        view_proj,
        width,
        height,
        mode,
        visit,
    )?;
    Ok(GBuffer {
        width,
        height,
        pixels,
        stats,
    })
}

/// A render triangle's fragment as a fragment of its color face (see
/// [`rasterize_render_mesh`]); `depth` stays the render depth.
fn map_fragment(tri: &RenderTriangle, frag: &Fragment) -> Fragment {
    let w = frag.bary.map(f64::from);
    let bary = RenderMesh::map_bary(tri, w).map(|b| b as f32);
    let d = |d: [f32; 2]| {
        let (d1, d2) = (f64::from(d[0]), f64::from(d[1]));
        let m = RenderMesh::map_bary(tri, [-(d1 + d2), d1, d2]);
        [m[1] as f32, m[2] as f32]
    };
    Fragment {
        face: tri.face,
        primitive: frag.primitive,
        bary,
        db_dx: d(frag.db_dx),
        db_dy: d(frag.db_dy),
        depth: frag.depth,
    }
}

impl GBuffer {
    /// The number of pixels.
    pub fn len(&self) -> usize {
        self.pixels.len()
    }

    /// Whether the image has no pixels (never, for a buffer from [`rasterize`]).
    pub fn is_empty(&self) -> bool {
        self.pixels.is_empty()
    }

    /// The number of pixels some face covers.
    pub fn covered(&self) -> usize {
        self.pixels.iter().filter(|p| p.is_some()).count()
    }

    /// One [`Query`] per covered pixel, in row-major order, with the level of detail of the
    /// pixel's footprint on its face ([`filter::lod_from_footprint`] at the face's finest
    /// resolution in `chain`), and the index of the pixel each query belongs to.
    ///
    /// Errors: [`Error::FaceOutOfRange`] when a fragment's face is not in `chain`.
    pub fn queries(&self, chain: &MipChain) -> Result<(Vec<Query>, Vec<u32>), Error> {
        let mut queries = Vec::with_capacity(self.covered());
        let mut index = Vec::with_capacity(self.covered());
        for (n, p) in self.pixels.iter().enumerate() {
            if let Some(frag) = p {
                chain.topology().check_face(frag.face)?;
                let r = chain.resolution(frag.face);
                let lod = filter::lod_from_footprint(r, frag.db_dx, frag.db_dy);
                queries.push(Query::new(frag.face, frag.bary, lod));
                index.push(n as u32);
            }
        }
        Ok((queries, index))
    }

    /// Per pixel, whether a pixel within 1 pixel of it (its 3x3 neighbourhood, itself
    /// included) shows a different face or background: where a rasterizer with another
    /// snapping or fill rule may legitimately pick a different face.
    pub fn edge_mask(&self) -> Vec<bool> {
        let (w, h) = (self.width as i64, self.height as i64);
        let id = |x: i64, y: i64| self.pixels[(y * w + x) as usize].map(|f| f.face);
        let mut mask = vec![false; self.pixels.len()];
        for y in 0..h {
            for x in 0..w {
                let c = id(x, y);
                let mut edge = false;
                for dy in -1..=1 {
                    for dx in -1..=1 {
                        let (nx, ny) = (x + dx, y + dy);
                        if nx >= 0 && ny >= 0 && nx < w && ny < h && id(nx, ny) != c {
                            edge = true;
                        }
                    }
                }
                mask[(y * w + x) as usize] = edge;
            }
        }
        mask
    }
}
