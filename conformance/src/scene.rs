//! Scenes: a mesh with colors, a camera, and what the scene requires of a sampler.
//!
//! The canonical scenes, each small (256 x 256, a few hundred faces at most):
//!
//! | name | what | requires |
//! |---|---|---|
//! | `triangle-r1` | one triangle, vertex colors (R = 1) | all filters, no mips |
//! | `triangle-r8-checker` | one triangle at R = 8, a checker of lattice samples, magnified ~27x | nearest, linear; no mips |
//! | `icosphere-mixed` | a closed icosphere (320 faces), per-face R in 4..32, a perspective view across it: the near part magnified, the horizon minified | all filters, mips |
//! | `hdr-plane` | a receding quad at R = 16 with values up to 8 | all filters, mips, HDR |
//!
//! Beyond those, the scenes of [`ANISOTROPIC`], which need anisotropic filtering as well
//! ([`Scene::anisotropic`]; their runs are [`crate::anisotropic`]'s):
//!
//! | name | what | requires |
//! |---|---|---|
//! | `grazing-plane` | a 16 x 16 grid of unit quads (512 faces, R = 16) seen from 0.5 above, every covered pixel 80.5 to 88.5 degrees from the normal | trilinear, mips; anisotropic filtering (max anisotropy 16) |
//!
//! A scene's [`Requirements`] are derived from its data, not typed in: faces, largest
//! resolution and HDR from the colors; `mips` from its rasterized queries (true when some
//! query of some declared filter reads a level coarser than its face's finest).

use std::sync::Arc;

use glam::Vec3;
use meshcolors::anisotropic::AnisotropicOptions;
use meshcolors::{
    Color, Error, Filter, FilterSet, MeshColors, MipChain, Path, Query, Requirements, Resolution,
    SampleSite, Topology, filter,
};

use crate::backends::EXACT_F32;
use crate::raster::{GBuffer, rasterize};
use crate::tolerance::exact_f32_bound;
use crate::{Camera, Tolerance, ToleranceOverride};

/// The color of pixels no face covers, for every sampler and renderer: transparent black.
pub const BACKGROUND: Color = Color::ZERO;

/// A triangle mesh: positions and faces.
#[derive(Debug, Clone, PartialEq)]
pub struct Mesh {
    /// Vertex positions.
    pub positions: Vec<Vec3>,
    /// Faces, three indices into `positions` each.
    pub faces: Vec<[u32; 3]>,
}

impl Mesh {
    /// The axis-aligned bounding box `(min, max)`; `None` with no vertices.
    pub fn bounds(&self) -> Option<(Vec3, Vec3)> {
        let first = *self.positions.first()?;
        Some(
            self.positions
                .iter()
                .fold((first, first), |(lo, hi), &p| (lo.min(p), hi.max(p))),
        )
    }
}

/// A scene: mesh, colors, mip chain, camera, and what it requires.
#[derive(Debug, Clone)]
pub struct Scene {
    /// Short name, what `--scene` matches.
    pub name: String,
    /// One line on what it shows.
    pub description: String,
    /// The geometry.
    pub mesh: Mesh,
    /// The colors, with every mip level.
    pub chain: Arc<MipChain>,
    /// The view.
    pub camera: Camera,
    /// What a sampler must support to run it.
    pub requirements: Requirements,
    /// Additions to backends' default tolerances, with reasons.
    pub overrides: Vec<ToleranceOverride>,
    /// The rasterized view (computed once).
    pub gbuffer: GBuffer,
    /// One query per covered pixel of `gbuffer`, and the pixel each belongs to.
    pub queries: Vec<Query>,
    /// The pixel index of each query.
    pub query_pixels: Vec<u32>,
    /// Whether the scene needs anisotropic filtering, and with which options: `Some` for the
    /// scenes of [`ANISOTROPIC`], whose footprints are long and thin; their anisotropic runs
    /// are [`crate::anisotropic`]'s. [`Scene::build`] leaves it `None`.
    pub anisotropic: Option<AnisotropicOptions>,
}

/// The error bounds of the seed's hardware path on one scene, derived from its colors: the
/// largest `|c00 + c11 - c10 - c01| / 4` of any square of lattice samples read (a texture cell
/// inside a face, filtered bilinearly instead of as two triangles), and the largest
/// `max(0, c3 - 1, -c3) / 4` of any diagonal cell's correction texel `c3` (what clamping it to
/// `Rgba8Unorm`'s `[0, 1]` costs, under the `Clamp` strategy). Over every level the scene
/// reads (all of them when it minifies), every channel. Texel quantisation comes on top.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HardwareBounds {
    /// The bilinear cell bound.
    pub cell: f32,
    /// The correction clamp bound of `Rgba8Unorm` with the `Clamp` strategy.
    pub unorm_clamp: f32,
}

/// What [`Scene::build`] needs.
#[derive(Debug)]
pub struct SceneDesc<'a> {
    /// Name.
    pub name: &'a str,
    /// Description.
    pub description: &'a str,
    /// Geometry.
    pub mesh: Mesh,
    /// Per-face resolution.
    pub resolutions: Vec<Resolution>,
    /// View.
    pub camera: Camera,
    /// Filters the scene samples with.
    pub filters: FilterSet,
    /// Tolerance additions.
    pub overrides: Vec<ToleranceOverride>,
}

impl Scene {
    /// What the seed's hardware filtering can cost on this scene's own colors, from the math
    /// of the layout, per channel (see [`HardwareBounds`]).
    pub fn hardware_bounds(&self) -> HardwareBounds {
        let chain = &self.chain;
        let (mut cell, mut clamp) = (0.0f64, 0.0f64);
        for f in 0..chain.topology().face_count() {
            let top = chain.face_level(f);
            let lowest = if self.requirements.mips { 0 } else { top };
            for l in lowest..=top {
                let r = 1u32 << l;
                let c = |i, j| chain.point(f, l, i, j).as_dvec4();
                for j in 0..r {
                    for i in 0..r - j {
                        let (c00, c10, c01) = (c(i, j), c(i + 1, j), c(i, j + 1));
                        if i + j + 2 <= r {
                            // A square of four lattice samples: bilinear is the exact (linear
                            // on each triangle) filter plus `u v (c00 + c11 - c10 - c01)`,
                            // `u v <= 1/4` on either triangle.
                            let d = c00 + c(i + 1, j + 1) - c10 - c01;
                            cell = cell.max(d.abs().max_element() / 4.0);
                        } else {
                            // On the diagonal: the correction texel `c10 + c01 - c00` makes
                            // bilinear exact, unless an 8-bit texel clamps it into [0, 1].
                            let c3 = c10 + c01 - c00;
                            let over = (c3 - glam::DVec4::ONE).max(-c3).max(glam::DVec4::ZERO);
                            clamp = clamp.max(over.max_element() / 4.0);
                        }
                    }
                }
            }
        }
        HardwareBounds {
            cell: cell as f32,
            unorm_clamp: clamp as f32,
        }
    }

    /// Builds the colors (`color` is evaluated once per stored sample), the mip chain, the
    /// rasterized view and the queries, and derives the requirements.
    ///
    /// Errors: those of [`Topology::from_triangles`], [`MeshColors::from_fn`] and
    /// [`rasterize`].
    pub fn build(
        desc: SceneDesc<'_>,
        mut color: impl FnMut(SampleSite) -> Color,
    ) -> Result<Scene, Error> {
        let topo = Topology::from_triangles(&desc.mesh.faces, desc.mesh.positions.len() as u32)?;
        // The range of every channel stored, which every sampler must return unclamped.
        let mut values = [f32::INFINITY, f32::NEG_INFINITY];
        let mut max_abs = 0f32;
        let colors = MeshColors::from_fn(topo, &desc.resolutions, &desc.mesh.positions, |s| {
            let c = color(s);
            values = [
                values[0].min(c.min_element()),
                values[1].max(c.max_element()),
            ];
            max_abs = max_abs.max(c.abs().max_element());
            c
        })?;
        let chain = Arc::new(MipChain::try_build(&colors)?);
        let gbuffer = rasterize(
            &desc.mesh.positions,
            &desc.mesh.faces,
            &desc.camera.view_proj(),
            desc.camera.width,
            desc.camera.height,
        )?;
        let (queries, query_pixels) = gbuffer.queries(&chain)?;
        let mips = queries.iter().any(|q| {
            let k = chain.face_level(q.face);
            desc.filters
                .iter()
                .any(|f| filter::select_levels(f, k, q.lod).fine < k)
        });
        let requirements = Requirements {
            filters: desc.filters,
            mips,
            max_resolution: desc
                .resolutions
                .iter()
                .copied()
                .max()
                .unwrap_or(Resolution::ONE),
            faces: desc.mesh.faces.len() as u32,
            values,
        };
        let mut overrides = desc.overrides;
        let r = requirements.max_resolution.get();
        let need = exact_f32_bound(r, max_abs);
        let have = EXACT_F32.tolerance.max_diff;
        if need > have {
            // The default assumes R <= 32 and |c| <= 1; the f32 error grows with both.
            overrides.push(ToleranceOverride {
                backend: None,
                path: Some(Path::Exact),
                format: Some(None),
                filter: None,
                add: Tolerance::new(need - have, 0),
                reason: format!(
                    "f32 rounding grows with R and |c|: bound at R = {r}, max |c| = {max_abs}"
                ),
            });
        }
        Ok(Scene {
            name: desc.name.to_string(),
            description: desc.description.to_string(),
            mesh: desc.mesh,
            chain,
            camera: desc.camera,
            requirements,
            overrides,
            gbuffer,
            queries,
            query_pixels,
            anisotropic: None,
        })
    }

    /// The filters the scene runs, in the order nearest, linear, trilinear.
    pub fn filters(&self) -> impl Iterator<Item = Filter> {
        self.requirements.filters.iter()
    }

    /// Spreads per-query colors over the image, background elsewhere.
    pub fn to_image<T: Copy>(&self, colors: &[T], background: T) -> Vec<T> {
        let mut img = vec![background; self.gbuffer.len()];
        for (&p, &c) in self.query_pixels.iter().zip(colors) {
            img[p as usize] = c;
        }
        img
    }
}

/// The names of the canonical scenes, in run order.
pub const CANONICAL: [&str; 4] = [
    "triangle-r1",
    "triangle-r8-checker",
    "icosphere-mixed",
    "hdr-plane",
];

/// The scenes that need anisotropic filtering, in run order after [`CANONICAL`]; built by
/// [`canonical`] like the others.
pub const ANISOTROPIC: [&str; 1] = ["grazing-plane"];

/// Every scene name: [`CANONICAL`], then [`ANISOTROPIC`].
pub fn names() -> impl Iterator<Item = &'static str> {
    CANONICAL.into_iter().chain(ANISOTROPIC)
}

/// The image size of the canonical scenes.
pub const IMAGE_SIZE: u32 = 256;

fn camera(eye: Vec3, target: Vec3, fov: f32, near: f32, far: f32) -> Camera {
    Camera {
        eye,
        target,
        up: Vec3::Y,
        fov_y_degrees: fov,
        width: IMAGE_SIZE,
        height: IMAGE_SIZE,
        near,
        far,
    }
}

fn res(r: u32) -> Resolution {
    Resolution::new(r).expect("canonical resolutions are powers of two")
}

/// Builds the canonical scene `name` (one of [`CANONICAL`] or [`ANISOTROPIC`]).
///
/// Errors: [`Error::Unsupported`] for an unknown name.
pub fn canonical(name: &str) -> Result<Scene, Error> {
    match name {
        "triangle-r1" => triangle_r1(),
        "triangle-r8-checker" => triangle_r8_checker(),
        "icosphere-mixed" => icosphere_mixed(),
        "hdr-plane" => hdr_plane(),
        "grazing-plane" => grazing_plane(),
        _ => Err(Error::Unsupported(format!(
            "no scene named {name:?}; scenes: {}",
            names().collect::<Vec<_>>().join(", ")
        ))),
    }
}

/// Every canonical scene of [`CANONICAL`] (the filter scenes).
pub fn all_canonical() -> Result<Vec<Scene>, Error> {
    CANONICAL.iter().map(|n| canonical(n)).collect()
}

/// Every scene: [`CANONICAL`] and [`ANISOTROPIC`], the binary's default run.
pub fn all() -> Result<Vec<Scene>, Error> {
    names().map(canonical).collect()
}

fn triangle_r1() -> Result<Scene, Error> {
    let mesh = Mesh {
        positions: vec![
            Vec3::new(-1.0, -0.8, 0.0),
            Vec3::new(1.0, -0.8, 0.0),
            Vec3::new(0.1, 0.9, 0.0),
        ],
        faces: vec![[0, 1, 2]],
    };
    let vc = [
        Color::new(1.0, 0.1, 0.1, 1.0),
        Color::new(0.1, 1.0, 0.1, 1.0),
        Color::new(0.1, 0.2, 1.0, 0.5),
    ];
    Scene::build(
        SceneDesc {
            name: "triangle-r1",
            description: "one triangle, vertex colors (R = 1)",
            mesh,
            resolutions: vec![Resolution::ONE],
            camera: camera(Vec3::new(0.0, 0.0, 2.5), Vec3::ZERO, 50.0, 0.1, 10.0),
            filters: FilterSet::ALL,
            overrides: Vec::new(),
        },
        |s| vc[0] * s.bary.x + vc[1] * s.bary.y + vc[2] * s.bary.z,
    )
}

fn triangle_r8_checker() -> Result<Scene, Error> {
    let mesh = Mesh {
        positions: vec![
            Vec3::new(-1.0, -1.0, 0.0),
            Vec3::new(1.0, -1.0, 0.0),
            Vec3::new(-1.0, 1.0, 0.0),
        ],
        faces: vec![[0, 1, 2]],
    };
    let r = 8.0f32;
    Scene::build(
        SceneDesc {
            name: "triangle-r8-checker",
            description: "one triangle at R = 8, checker of lattice samples, magnified",
            mesh,
            resolutions: vec![res(8)],
            camera: camera(
                Vec3::new(0.15, 0.1, 2.6),
                Vec3::new(-0.1, -0.1, 0.0),
                50.0,
                0.1,
                10.0,
            ),
            filters: FilterSet::of(&[Filter::Nearest, Filter::Linear]),
            overrides: Vec::new(),
        },
        |s| {
            // Lattice index (i, j) from the exact barycentrics of a sample.
            let i = (s.bary.y * r).round() as u32;
            let j = (s.bary.z * r).round() as u32;
            match (i + 2 * j) % 3 {
                0 => Color::new(0.95, 0.9, 0.2, 1.0),
                1 => Color::new(0.1, 0.2, 0.8, 1.0),
                _ => Color::new(0.9, 0.15, 0.1, 0.6),
            }
        },
    )
}

/// An icosphere: the icosahedron subdivided `levels` times, on the unit sphere.
pub fn icosphere(levels: u32) -> Mesh {
    let s = meshcolors::shapes::icosphere(levels);
    Mesh {
        positions: s.positions,
        faces: s.faces,
    }
}

/// A fixed, well-mixed pseudo-random resolution in `4..=32` for face `f`.
fn mixed_resolution(f: u32) -> Resolution {
    let h = f.wrapping_mul(2_654_435_761) >> 16;
    res(4 << (h % 4))
}

fn icosphere_mixed() -> Result<Scene, Error> {
    let mesh = icosphere(2);
    let resolutions: Vec<Resolution> = (0..mesh.faces.len() as u32).map(mixed_resolution).collect();
    Scene::build(
        SceneDesc {
            name: "icosphere-mixed",
            description: "closed icosphere, per-face R 4..32, perspective view across it",
            mesh,
            resolutions,
            camera: camera(
                Vec3::new(0.0, 0.75, 1.25),
                Vec3::new(0.0, 0.25, -1.0),
                60.0,
                0.05,
                6.0,
            ),
            filters: FilterSet::ALL,
            overrides: Vec::new(),
        },
        |s| {
            let p = s.position;
            let cell = ((p.x + 2.0) * 5.0).floor()
                + ((p.y + 2.0) * 5.0).floor()
                + ((p.z + 2.0) * 5.0).floor();
            let check = if cell as i32 % 2 == 0 { 0.9 } else { 0.15 };
            // In f64 from the f64 sample position: the gold sees the field itself.
            Color::new(
                (0.5 + 0.5 * (9.0 * p.x + 2.0 * p.y).sin()) as f32,
                (0.5 + 0.45 * (31.0 * p.z - 3.0 * p.y).sin()) as f32,
                check,
                1.0,
            )
        },
    )
}

fn hdr_plane() -> Result<Scene, Error> {
    let mesh = Mesh {
        positions: vec![
            Vec3::new(-2.0, 0.0, 1.0),
            Vec3::new(2.0, 0.0, 1.0),
            Vec3::new(2.0, 0.0, -14.0),
            Vec3::new(-2.0, 0.0, -14.0),
        ],
        faces: vec![[0, 1, 2], [0, 2, 3]],
    };
    let r = 16.0f32;
    Scene::build(
        SceneDesc {
            name: "hdr-plane",
            description: "receding quad at R = 16, values up to 8 (HDR)",
            mesh,
            resolutions: vec![res(16), res(16)],
            camera: camera(
                Vec3::new(0.0, 0.35, 1.6),
                Vec3::new(0.0, 0.0, -4.0),
                55.0,
                0.05,
                20.0,
            ),
            filters: FilterSet::ALL,
            // The hardware path's bound is derived from the plane's own colors (up to 8):
            // `Scene::hardware_bounds`, so no override.
            overrides: Vec::new(),
        },
        |s| {
            let i = (s.bary.y * r).round() as u32;
            let j = (s.bary.z * r).round() as u32;
            let p = s.position;
            if i.is_multiple_of(4) && j.is_multiple_of(4) {
                Color::new(8.0, 6.0, 2.0, 1.0)
            } else {
                Color::new(
                    (0.05 + 0.04 * (4.0 * p.z).sin()) as f32,
                    0.08,
                    (0.3 + 0.2 * (3.0 * p.x).cos()) as f32,
                    1.0,
                )
            }
        },
    )
}

/// The eye of `grazing-plane`: 0.5 above the plane, 3 before its near edge.
pub const GRAZING_EYE: Vec3 = Vec3::new(8.0, -3.0, 0.5);

/// The smallest angle from the normal at which `grazing-plane` shows its plane: a point at
/// horizontal distance `d >= 3` from the eye, `0.5` below it, is `90 - atan(0.5 / d)` degrees
/// from the normal, `80.54` at the near edge.
pub const GRAZING_MIN_DEGREES: f64 = 80.0;

/// A plane of 16 x 16 unit quads at R = 16, colored by smooth waves with detail down to a
/// dozen lattice spacings, seen at grazing angles: along the view the footprints are up to
/// 40 times longer than across (clamped to 16), so trilinear blurs what anisotropic
/// filtering keeps. A third of the pixels' footprints cross a face edge, where the hardware's
/// probes leave the shaded triangle.
fn grazing_plane() -> Result<Scene, Error> {
    let n = 16;
    let shape = meshcolors::shapes::grid(n);
    let mesh = Mesh {
        positions: shape.positions,
        faces: shape.faces,
    };
    let r = res(16);
    let mut sc = Scene::build(
        SceneDesc {
            name: "grazing-plane",
            description: "16 x 16 unit quads at R = 16 seen at 80.5 to 88.5 degrees from the \
                          normal; needs anisotropic filtering",
            resolutions: vec![r; mesh.faces.len()],
            mesh,
            camera: Camera {
                eye: GRAZING_EYE,
                target: Vec3::new(8.0, 6.0, 0.0),
                up: Vec3::Z,
                fov_y_degrees: 16.0,
                width: IMAGE_SIZE,
                height: IMAGE_SIZE / 2,
                near: 0.05,
                far: 40.0,
            },
            // Trilinear is what the anisotropic runs are compared with.
            filters: FilterSet::of(&[Filter::Trilinear]),
            overrides: Vec::new(),
        },
        |s| {
            let p = s.position;
            let w = |fx: f64, fy: f64, phase: f64| {
                (0.5 + 0.4 * (std::f64::consts::TAU * (fx * p.x + fy * p.y) + phase).sin()) as f32
            };
            Color::new(w(1.3, 0.45, 0.0), w(0.35, 1.1, 1.0), w(0.9, -0.8, 2.0), 1.0)
        },
    )?;
    sc.anisotropic = Some(AnisotropicOptions::default());
    Ok(sc)
}
