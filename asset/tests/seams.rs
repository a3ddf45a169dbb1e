//! Imported models are seam-free: along every edge, the faces on either side read the same
//! mesh colors, at every level of the mip chain.
//!
//! Edges are matched by *position* (the two end points' coordinates), not by the topology's
//! edge ids: a loader that split a vertex on a UV or normal seam would leave two faces that
//! meet in space but share no edge, and they would read different colors (the negative
//! control below shows by how much). For every model of `assimp-testmodels` that loads and has
//! UVs or normals, and for a handwritten cube with both, each edge is read from both faces at
//! 17 dyadic points `t = m / 16`, at every level both faces have, with the linear filter; the
//! colors are a smooth non-constant function of the position.
//!
//! # The bound
//! As in the core's seam test (`core/tests/seams.rs`): at a dyadic `t` both faces see the same
//! exact point of the edge (`1 - t` is exact), and read the same stored samples of the edge;
//! only the order of the interpolation's roundings differs, so the colors agree within
//! `8 u' max(|c|, 1)` with `u' = f32::EPSILON` (the core's bound, in its units). Faces at
//! different resolutions agree at every level at or above the edge's (the smaller) level, and
//! at the same absolute level below it.

mod import_common;

use std::collections::HashMap;
use std::path::Path;

use glam::{DVec3, Vec3, Vec4};
use import_common::{model_files, relative, require_models};
use meshcolors::{Filter, MeshColors, MipChain, Query, Resolution, SampleSite, Topology, filter};
use meshcolors_asset::import;
use meshcolors_asset::{Asset, ImportOptions};

/// A smooth color of the position normalised to the box `lo + extent [0, 1]^3`: bands at three
/// scales, alpha 1, every channel in `[0, 1]`.
fn color(lo: DVec3, extent: DVec3) -> impl Fn(SampleSite) -> Vec4 {
    move |s| {
        use std::f64::consts::TAU;
        let p = (s.position - lo) / extent;
        Vec4::new(
            (0.5 + 0.5 * (TAU * (3.0 * p.x + p.y)).sin()) as f32,
            (0.5 + 0.5 * (TAU * (5.0 * p.y - 2.0 * p.z)).sin()) as f32,
            (0.5 + 0.5 * (TAU * (2.0 * p.z + p.x)).sin()) as f32,
            1.0,
        )
    }
}

/// Mesh colors of `positions` / `faces` at the resolutions `pattern` cycles through (by face),
/// colored by [`color`], and their mip chain.
fn colors(positions: &[Vec3], faces: &[[u32; 3]], pattern: &[u32]) -> MipChain {
    let topo = Topology::from_triangles(faces, positions.len() as u32).unwrap();
    let res: Vec<Resolution> = (0..faces.len())
        .map(|f| Resolution::new(pattern[f % pattern.len()]).unwrap())
        .collect();
    let (lo, hi) = positions
        .iter()
        .fold((Vec3::MAX, Vec3::MIN), |(l, h), p| (l.min(*p), h.max(*p)));
    let side = (hi - lo).as_dvec3();
    let extent = DVec3::select(side.cmpgt(DVec3::ZERO), side, DVec3::ONE);
    let mc = MeshColors::from_fn(topo, &res, positions, color(lo.as_dvec3(), extent)).unwrap();
    MipChain::try_build(&mc).unwrap()
}

/// A position as a hashable key (`-0` and `0` one key, as the weld treats them).
fn key(p: Vec3) -> [u32; 3] {
    (p + Vec3::ZERO).to_array().map(f32::to_bits)
}

/// A face on an edge, with its corners at the edge's two ends.
type Side = (u32, [usize; 2]);

/// Every edge in space (a pair of end point positions) with the faces that have it and, per
/// face, the corners at the edge's two ends (in the order of the edge's key).
fn spatial_edges(positions: &[Vec3], faces: &[[u32; 3]]) -> Vec<Vec<Side>> {
    let mut edges: HashMap<([u32; 3], [u32; 3]), Vec<Side>> = HashMap::new();
    for (f, t) in faces.iter().enumerate() {
        for c in 0..3 {
            let (i, j) = (c, (c + 1) % 3);
            let (ki, kj) = (key(positions[t[i] as usize]), key(positions[t[j] as usize]));
            let (k, corners) = if ki <= kj {
                ((ki, kj), [i, j])
            } else {
                ((kj, ki), [j, i])
            };
            edges.entry(k).or_default().push((f as u32, corners));
        }
    }
    let mut out: Vec<_> = edges.into_values().collect();
    out.sort();
    out
}

/// What reading every spatial edge from both sides found.
#[derive(Debug, Default)]
struct Seams {
    /// Spatial edges, and those with two or more faces.
    edges: usize,
    shared: usize,
    /// Pairs of readings compared.
    compared: usize,
    /// The largest difference, relative to `max(|c|, 1)`.
    worst: f32,
}

/// Reads every spatial edge of the chain's mesh from every pair of its faces at `t = m / 16`,
/// at every pair of levels the rule in the [module docs](self) says must agree (`same_level`:
/// only equal absolute levels, for meshes whose faces share no stored edge).
fn read_seams(chain: &MipChain, positions: &[Vec3], same_level: bool) -> Seams {
    let edges = spatial_edges(positions, chain.topology().faces());
    // The edges in chunks over the cores; the results (counts, a maximum) do not depend on
    // the split.
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let chunk = edges.len().div_ceil(threads).max(1);
    let parts: Vec<Seams> = std::thread::scope(|scope| {
        let jobs: Vec<_> = edges
            .chunks(chunk)
            .map(|part| scope.spawn(move || read_edges(chain, part, same_level)))
            .collect();
        jobs.into_iter().map(|j| j.join().unwrap()).collect()
    });
    parts.into_iter().fold(
        Seams {
            edges: edges.len(),
            ..Seams::default()
        },
        |mut s, p| {
            s.shared += p.shared;
            s.compared += p.compared;
            s.worst = s.worst.max(p.worst);
            s
        },
    )
}

/// [`read_seams`] of some of the edges.
fn read_edges(chain: &MipChain, edges: &[Vec<Side>], same_level: bool) -> Seams {
    let mut s = Seams::default();
    for faces in edges {
        if faces.len() < 2 {
            continue;
        }
        s.shared += 1;
        for (n, &(a, ca)) in faces.iter().enumerate() {
            for &(b, cb) in &faces[n + 1..] {
                let (ka, kb) = (chain.face_level(a), chain.face_level(b));
                let ke = ka.min(kb);
                for la in 0..=ka {
                    for lb in 0..=kb {
                        if la != lb && (same_level || la < ke || lb < ke) {
                            continue;
                        }
                        for m in 0..=16u8 {
                            let t = f32::from(m) / 16.0;
                            let bary = |c: [usize; 2]| {
                                let mut w = [0.0; 3];
                                w[c[0]] = 1.0 - t;
                                w[c[1]] = t;
                                w
                            };
                            let qa = Query::new(a, bary(ca), f32::from(ka - la));
                            let qb = Query::new(b, bary(cb), f32::from(kb - lb));
                            let x = filter::sample(chain, Filter::Linear, &qa).unwrap();
                            let y = filter::sample(chain, Filter::Linear, &qb).unwrap();
                            let d = (x - y).abs().max_element() / x.abs().max_element().max(1.0);
                            s.worst = s.worst.max(d);
                            s.compared += 1;
                        }
                    }
                }
            }
        }
    }
    s
}

/// The core's bound for two readings of one edge at a dyadic point (see the module docs).
const BOUND: f32 = 8.0 * f32::EPSILON;

/// Resolutions by face: neighbours at 4 and 2, 8 and 1 (vertex colors only), so that edges
/// join faces of different resolutions.
const PATTERN: [u32; 4] = [4, 2, 8, 1];

/// Asserts that `asset` is seam-free (see the module docs) and returns what was read.
fn assert_seam_free(asset: &Asset, name: &str) -> Seams {
    let chain = colors(&asset.positions, &asset.faces, &PATTERN);
    let s = read_seams(&chain, &asset.positions, false);
    // Welded: an edge in space is one edge of the topology.
    assert_eq!(s.edges, chain.topology().edge_count() as usize, "{name}");
    assert!(
        s.worst <= BOUND,
        "{name}: an edge read from two faces differs by {} (bound {BOUND})",
        s.worst
    );
    s
}

fn cube() -> Asset {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/cube_uv_normals.obj");
    import::load(&path, &ImportOptions::default()).unwrap()
}

/// `asset`'s faces with a vertex per distinct (position, UV, face normal) corner: what a
/// loader that splits vertices on UV and normal seams makes of a flat-shaded mesh (tobj's
/// `single_index` on an OBJ whose `vn` are the faces' normals, as in the cubes here; glTF's
/// own vertices).
fn split_at_seams(asset: &Asset) -> (Vec<Vec3>, Vec<[u32; 3]>) {
    let uvs = asset.face_uvs.as_ref().unwrap();
    let mut index: HashMap<(u32, [u32; 2], [i32; 3]), u32> = HashMap::new();
    let mut positions = Vec::new();
    let faces = asset
        .faces
        .iter()
        .enumerate()
        .map(|(f, t)| {
            let uv = uvs[f].unwrap();
            let p = t.map(|v| asset.positions[v as usize]);
            let n = (p[1] - p[0]).cross(p[2] - p[0]).normalize();
            // Quantised, so that the two triangles of a quad have one normal.
            let n = (n * 1e4).round().to_array().map(|x| x as i32);
            [0, 1, 2].map(|c| {
                let k = (t[c], uv[c].to_array().map(f32::to_bits), n);
                *index.entry(k).or_insert_with(|| {
                    positions.push(asset.positions[t[c] as usize]);
                    positions.len() as u32 - 1
                })
            })
        })
        .collect();
    (positions, faces)
}

#[test]
fn a_cube_with_normals_and_uvs_is_8_vertices_18_edges_and_seam_free() {
    let a = cube();
    assert_eq!(a.summary.normals, 6);
    assert_eq!(a.summary.welded, 0);
    let topo = import::to_topology(&a).unwrap();
    assert_eq!(
        (a.positions.len(), a.faces.len(), topo.edge_count()),
        (8, 12, 18)
    );
    // Every edge of the cube is on a normal seam: split there, it has 24 vertices and 30
    // edges (six separate quads), tobj's single_index count.
    let (sp, sf) = split_at_seams(&a);
    let split = Topology::from_triangles(&sf, sp.len() as u32).unwrap();
    assert_eq!((sp.len(), split.edge_count()), (24, 30));
    let s = assert_seam_free(&a, "cube_uv_normals.obj");
    assert_eq!((s.edges, s.shared), (18, 18));
    eprintln!(
        "cube: {} readings, worst {:.2} ulps",
        s.compared,
        s.worst / f32::EPSILON
    );
}

/// The negative control: the same cubes split at their seams read different colors on either
/// side of an edge at the coarser levels (each side's mip chain averages only its own face),
/// far beyond the bound; so the seam test would see a loader that splits.
#[test]
fn split_at_seams_the_edges_jump() {
    let mut assets = vec![("cube_uv_normals.obj".to_string(), cube())];
    if let Some(dir) = require_models("split_at_seams_the_edges_jump") {
        let rel = "glTF2/BoxTextured-glTF/BoxTextured.gltf";
        let a = import::load(&dir.join(rel), &ImportOptions::default()).unwrap();
        assets.push((rel.to_string(), a));
    }
    for (name, a) in assets {
        let (positions, faces) = split_at_seams(&a);
        assert_eq!(positions.len(), 24, "{name}");
        // One resolution: the faces of a split edge are at the same level.
        let chain = colors(&positions, &faces, &[16]);
        let s = read_seams(&chain, &positions, true);
        assert_eq!(s.edges, 18, "{name}");
        assert!(s.worst > 1e3 * BOUND, "{name}: {}", s.worst);
        eprintln!(
            "{name} split at its seams: edges jump by up to {:.3}",
            s.worst
        );
    }
}

#[test]
fn every_assimp_model_with_uvs_or_normals_is_seam_free() {
    let Some(dir) = require_models("every_assimp_model_with_uvs_or_normals_is_seam_free") else {
        return;
    };
    let mut tested = Vec::new();
    let (mut edges, mut compared) = (0, 0);
    let mut worst = 0.0f32;
    for path in model_files(&dir) {
        let Ok(a) = import::load(&path, &ImportOptions::default()) else {
            continue;
        };
        if a.face_uvs.is_none() && a.summary.normals == 0 {
            continue;
        }
        let rel = relative(&dir, &path);
        let s = assert_seam_free(&a, &rel);
        edges += s.edges;
        compared += s.compared;
        worst = worst.max(s.worst);
        tested.push(rel);
    }
    eprintln!(
        "seams: {} models, {edges} edges, {compared} readings, worst {:.2} ulps: {tested:?}",
        tested.len(),
        worst / f32::EPSILON
    );
    for must in [
        "OBJ/spider.obj",
        "OBJ/WusonOBJ.obj",
        "OBJ/regr01.obj",
        "glTF2/BoxTextured-glTF-Binary/BoxTextured.glb",
        "glTF2/2CylinderEngine-glTF-Binary/2CylinderEngine.glb",
    ] {
        assert!(tested.iter().any(|t| t == must), "{must} was not tested");
    }
}
