//! Render meshes: subdivision (counts, sharing, displacement without cracks), the closest-point
//! map with splitting (identity, nesting, crossing edges, coverage errors), and typed errors.

use std::collections::HashMap;

use glam::{DVec3, Vec3};
use meshcolors::render_mesh::{
    BARY_SUM_TOLERANCE, MAX_SUBDIVISION_LEVELS, Normals, RenderMesh, RenderTriangle,
};
use meshcolors::{Error, Limits, Topology, shapes};

fn topo(s: &shapes::Shape) -> Topology {
    Topology::from_triangles(&s.faces, s.vertex_count()).unwrap()
}

/// The color-mesh point a corner maps to, in f64.
fn color_point(s: &shapes::Shape, face: u32, b: [f32; 3]) -> DVec3 {
    let f = s.faces[face as usize];
    (0..3)
        .map(|k| s.positions[f[k] as usize].as_dvec3() * f64::from(b[k]))
        .sum()
}

fn area(p: [Vec3; 3]) -> f64 {
    let [a, b, c] = p.map(|x| x.as_dvec3());
    (b - a).cross(c - a).length() * 0.5
}

#[test]
fn subdivision_counts_and_level_zero_is_the_color_mesh() {
    let s = shapes::icosphere(1);
    let t = topo(&s);
    let (v, e, f) = (
        u64::from(t.vertex_count()),
        u64::from(t.edge_count()),
        u64::from(t.face_count()),
    );
    for k in 0..4u32 {
        let m = RenderMesh::subdivide(&t, &s.positions, k).unwrap();
        let n = 1u64 << k;
        assert_eq!(u64::from(m.triangle_count()), f * n * n, "level {k}");
        let expect_v = v + e * (n - 1) + f * (n - 1) * n.saturating_sub(2) / 2;
        assert_eq!(
            m.positions().len() as u64,
            expect_v,
            "vertices at level {k}"
        );
        // Every vertex is used, and each by the right number of triangles on a closed mesh:
        // sum over vertices of valence = 3 T.
        let mut used = vec![0u32; m.positions().len()];
        for tri in m.triangles() {
            for &x in &tri.vertices {
                used[x as usize] += 1;
            }
        }
        assert!(used.iter().all(|&u| u > 0), "unused vertex at level {k}");
        assert_eq!(m.color_face_count(), t.face_count());
        assert_eq!(m.positions()[..s.positions.len()], s.positions[..]);
    }
    let m0 = RenderMesh::subdivide(&t, &s.positions, 0).unwrap();
    let unit = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    for (n, tri) in m0.triangles().iter().enumerate() {
        assert_eq!(tri.vertices, s.faces[n]);
        assert_eq!(tri.face, n as u32);
        assert_eq!(tri.bary, unit);
    }
}

#[test]
fn subdivided_corners_lie_on_their_face_wound_as_it() {
    let s = shapes::icosphere(1);
    let t = topo(&s);
    let m = RenderMesh::subdivide(&t, &s.positions, 3).unwrap();
    let mut area_per_face = vec![0.0f64; s.faces.len()];
    for tri in m.triangles() {
        let p = tri.vertices.map(|v| m.positions()[v as usize]);
        for (pc, bc) in p.iter().zip(&tri.bary) {
            // The positions are the f64 barycentric combination rounded once to f32: within
            // half an ulp of each coordinate (|p| <= 1, so 2^-25).
            let want = color_point(&s, tri.face, *bc);
            let d = (pc.as_dvec3() - want).abs().max_element();
            assert!(d <= 2f64.powi(-25), "corner off its face by {d}");
            // Exact dyadic barycentrics (2^-3 steps).
            for &b in bc {
                assert_eq!(b * 8.0, (b * 8.0).round());
            }
        }
        let [a, b, c] = p.map(|x| x.as_dvec3());
        let f = s.faces[tri.face as usize].map(|v| s.positions[v as usize].as_dvec3());
        let nf = (f[1] - f[0]).cross(f[2] - f[0]);
        assert!((b - a).cross(c - a).dot(nf) > 0.0, "winding flipped");
        area_per_face[tri.face as usize] += area(p);
    }
    for (n, &a) in area_per_face.iter().enumerate() {
        let f = s.faces[n].map(|v| s.positions[v as usize]);
        let want = area(f);
        // 64 pieces whose corners moved by at most 2^-25: relative area error far below 1e-5.
        assert!((a - want).abs() <= 1e-5 * want, "face {n}: {a} vs {want}");
    }
}

#[test]
fn displacement_is_once_per_vertex_and_continuous() {
    let s = shapes::icosphere(1);
    let t = topo(&s);
    let bump = |p: DVec3| (0.05 * (7.0 * p.x).sin() * (5.0 * p.y).cos()) as f32;
    for normals in [Normals::Interpolated, Normals::Face] {
        let mut calls = 0u64;
        let m = RenderMesh::subdivide_displaced(&t, &s.positions, 2, normals, |site| {
            calls += 1;
            assert!((site.normal.length() - 1.0).abs() < 1e-12);
            bump(site.position)
        })
        .unwrap();
        // Once per render vertex (every vertex of the icosphere is used).
        assert_eq!(calls, m.positions().len() as u64, "{normals:?}");
        let plain = RenderMesh::subdivide(&t, &s.positions, 2).unwrap();
        assert_eq!(
            plain.triangles(),
            m.triangles(),
            "same triangles and mapping"
        );
        let mut moved = 0;
        for (v, (p, q)) in plain.positions().iter().zip(m.positions()).enumerate() {
            let d = (*q - *p).length();
            let want = bump(p.as_dvec3()).abs();
            // Moved by |d| along a unit normal, up to f32 rounding of both positions.
            assert!(
                (d - want).abs() <= 4e-7,
                "vertex {v}: moved {d}, want {want}"
            );
            moved += usize::from(d > 0.0);
        }
        assert!(moved > m.positions().len() / 2);
    }
    // Interpolated normals at a lattice point on a color edge are the same from both faces
    // (they depend on the edge's two vertex normals only): the vertex is moved along the
    // normal a recomputation from the other face gives.
    let m = RenderMesh::subdivide_displaced(&t, &s.positions, 1, Normals::Interpolated, |_| 0.25)
        .unwrap();
    let mut vn = vec![DVec3::ZERO; s.positions.len()];
    for f in &s.faces {
        let [a, b, c] = f.map(|v| s.positions[v as usize].as_dvec3());
        for &v in f {
            vn[v as usize] += (b - a).cross(c - a);
        }
    }
    for tri in m.triangles() {
        let f = s.faces[tri.face as usize];
        for c in 0..3 {
            let b = tri.bary[c].map(f64::from);
            let n = (vn[f[0] as usize].normalize() * b[0]
                + vn[f[1] as usize].normalize() * b[1]
                + vn[f[2] as usize].normalize() * b[2])
                .normalize();
            let want = color_point(&s, tri.face, tri.bary[c]) + n * 0.25;
            let got = m.positions()[tri.vertices[c] as usize].as_dvec3();
            assert!(
                (got - want).abs().max_element() <= 2f64.powi(-24),
                "crack at a corner"
            );
        }
    }
}

#[test]
fn subdivision_errors_are_typed() {
    let s = shapes::icosphere(0);
    let t = topo(&s);
    assert!(matches!(
        RenderMesh::subdivide(&t, &s.positions[..11], 1),
        Err(Error::LengthMismatch { .. })
    ));
    let mut nan = s.positions.clone();
    nan[3].y = f32::NAN;
    assert_eq!(
        RenderMesh::subdivide(&t, &nan, 1),
        Err(Error::NonFinite {
            what: "color mesh position",
            index: 3
        })
    );
    assert!(matches!(
        RenderMesh::subdivide(&t, &s.positions, MAX_SUBDIVISION_LEVELS + 1),
        Err(Error::TooLarge {
            what: "subdivision levels",
            ..
        })
    ));
    // 20 * 4^14 triangles are past u32::MAX / 3.
    assert!(matches!(
        RenderMesh::subdivide(&t, &s.positions, 14),
        Err(Error::TooLarge {
            what: "render triangle count",
            ..
        })
    ));
    let mut small = t.clone();
    small.set_limits(Limits { max_bytes: 10_000 });
    assert!(matches!(
        RenderMesh::subdivide(&small, &s.positions, 3),
        Err(Error::TooLarge {
            what: "render mesh (bytes)",
            ..
        })
    ));
    assert!(RenderMesh::subdivide(&small, &s.positions, 1).is_ok());
    let r = RenderMesh::subdivide_displaced(&t, &s.positions, 1, Normals::Face, |site| {
        if site.face == 2 { f32::NAN } else { 0.0 }
    });
    assert!(matches!(
        r,
        Err(Error::NonFinite {
            what: "displacement of render vertex",
            ..
        })
    ));
    // Finite displacements of vertices already near f32::MAX leave the f32 range.
    let huge: Vec<Vec3> = s.positions.iter().map(|p| *p * 2e38).collect();
    let r = RenderMesh::subdivide_displaced(&t, &huge, 1, Normals::Face, |_| f32::MAX);
    assert!(matches!(
        r,
        Err(Error::NonFinite {
            what: "displaced render position",
            ..
        })
    ));
}

#[test]
fn new_validates_ids_and_barycentrics() {
    let s = shapes::icosphere(0);
    let t = topo(&s);
    let good = RenderTriangle {
        vertices: [0, 1, 2],
        face: 4,
        bary: [[1.0, 0.0, 0.0], [0.5, 0.5, 0.0], [0.25, 0.25, 0.5]],
    };
    let p = vec![Vec3::ZERO, Vec3::X, Vec3::Y];
    assert!(RenderMesh::new(&t, p.clone(), vec![good]).is_ok());
    assert_eq!(
        RenderMesh::new(&t, p.clone(), vec![]),
        Err(Error::EmptyMesh)
    );
    let bad = |f: &dyn Fn(&mut RenderTriangle)| {
        let mut x = good;
        f(&mut x);
        RenderMesh::new(&t, p.clone(), vec![good, x])
    };
    assert_eq!(
        bad(&|x| x.vertices[1] = 3),
        Err(Error::VertexOutOfRange {
            face: 1,
            vertex: 3,
            vertex_count: 3
        })
    );
    assert_eq!(
        bad(&|x| x.face = 20),
        Err(Error::FaceOutOfRange {
            face: 20,
            faces: 20
        })
    );
    assert_eq!(
        bad(&|x| x.bary[2][0] = f32::NAN),
        Err(Error::NonFinite {
            what: "render corner barycentrics",
            index: 5
        })
    );
    assert!(matches!(
        bad(&|x| x.bary[1] = [1.25, -0.25, 0.0]),
        Err(Error::ValueOutOfRange { index: 4, .. })
    ));
    // A sum off by more than the tolerance; one within it is accepted.
    assert!(matches!(
        bad(&|x| x.bary[0] = [1.0, 0.0, 4.0 * BARY_SUM_TOLERANCE as f32]),
        Err(Error::ValueOutOfRange { index: 3, .. })
    ));
    assert!(bad(&|x| x.bary[0] = [1.0, 0.0, (BARY_SUM_TOLERANCE / 2.0) as f32]).is_ok());
    let mut inf = p.clone();
    inf[1].x = f32::INFINITY;
    assert_eq!(
        RenderMesh::new(&t, inf, vec![good]),
        Err(Error::NonFinite {
            what: "render position",
            index: 1
        })
    );
}

#[test]
fn the_color_mesh_maps_onto_itself_unchanged() {
    for s in [shapes::icosphere(1), shapes::grid(3)] {
        let t = topo(&s);
        let m = RenderMesh::map_onto(&t, &s.positions, &s.positions, &s.faces).unwrap();
        assert_eq!(m, RenderMesh::subdivide(&t, &s.positions, 0).unwrap());
    }
}

#[test]
fn a_finer_sphere_maps_into_its_parent_faces() {
    // icosphere(2) subdivides icosphere(0)'s faces, its vertices pushed out to the sphere:
    // those on a coarse edge lie on the plane through the edge and the centre, which bisects
    // the faces there. Nothing is split, and face 16 q + r is in coarse face q.
    let coarse = shapes::icosphere(0);
    let fine = shapes::icosphere(2);
    let t = topo(&coarse);
    let m = RenderMesh::map_onto(&t, &coarse.positions, &fine.positions, &fine.faces).unwrap();
    assert_eq!(m.triangle_count(), 320);
    assert_eq!(m.positions(), &fine.positions[..]);
    for (n, tri) in m.triangles().iter().enumerate() {
        assert_eq!(tri.vertices, fine.faces[n]);
        assert_eq!(tri.face as usize, n / 16, "triangle {n}");
    }
}

/// Checks a mapped mesh against its input: pieces tile each input triangle (3D area kept,
/// winding kept), and each render position maps to one color point wherever it appears.
fn check_tiling(
    color: &shapes::Shape,
    m: &RenderMesh,
    input: &[[u32; 3]],
    input_pos: &[Vec3],
    jump: f64,
) -> usize {
    let total_in: f64 = input
        .iter()
        .map(|f| area(f.map(|v| input_pos[v as usize])))
        .sum();
    let total_out: f64 = m
        .triangles()
        .iter()
        .map(|t| area(t.vertices.map(|v| m.positions()[v as usize])))
        .sum();
    // Pieces are planar subsets of their triangle, their corners rounded to f32 once.
    assert!(
        (total_in - total_out).abs() <= 1e-5 * total_in,
        "area {total_out} vs {total_in}"
    );
    let mut seen: HashMap<[u32; 3], DVec3> = HashMap::new();
    let mut worst = 0.0f64;
    for tri in m.triangles() {
        for c in 0..3 {
            let p = m.positions()[tri.vertices[c] as usize];
            let q = color_point(color, tri.face, tri.bary[c]);
            let key = p.to_array().map(f32::to_bits);
            if let Some(old) = seen.insert(key, q) {
                worst = worst.max((old - q).length());
            }
        }
    }
    // The same render point maps to the same color point from every face it touches, up to
    // `jump` (the f32 rounding of the barycentrics, or where regions overlap off the surface).
    assert!(worst <= jump, "a render point maps to points {worst} apart");
    m.triangles().len()
}

#[test]
fn triangles_across_a_flat_grid_are_split_and_project_orthogonally() {
    let color = shapes::grid(4);
    let t = topo(&color);
    // A coarser grid rotated and lifted: its triangles cross many color edges.
    let mut render = shapes::grid(3);
    let (c, s) = (0.3f32.cos(), 0.3f32.sin());
    for p in &mut render.positions {
        let (x, y) = (p.x * 0.9 + 0.4, p.y * 0.9 + 0.3);
        *p = Vec3::new(c * x - s * y + 0.6, s * x + c * y - 0.2, 0.125);
    }
    let m = RenderMesh::map_onto(&t, &color.positions, &render.positions, &render.faces).unwrap();
    // Barycentrics rounded to f32 (2^-25 each) on coordinates below 4: far below 1e-6.
    let n = check_tiling(&color, &m, &render.faces, &render.positions, 1e-6);
    assert!(n > 3 * render.faces.len(), "only {n} pieces");
    for tri in m.triangles() {
        for c in 0..3 {
            // On a flat mesh the map is the orthogonal projection onto z = 0.
            let p = m.positions()[tri.vertices[c] as usize].as_dvec3();
            let q = color_point(&color, tri.face, tri.bary[c]);
            assert!(
                (q - DVec3::new(p.x, p.y, 0.0)).length() <= 1e-6,
                "{p} -> {q}"
            );
        }
        let p = tri.vertices.map(|v| m.positions()[v as usize].as_dvec3());
        assert!((p[1] - p[0]).cross(p[2] - p[0]).z > 0.0, "winding");
    }
}

#[test]
fn a_rotated_finer_sphere_is_split_across_curved_edges() {
    let color = shapes::icosphere(1);
    let t = topo(&color);
    let mut render = shapes::icosphere(3);
    let (c, s) = (0.4f32.cos(), 0.4f32.sin());
    for p in &mut render.positions {
        *p = Vec3::new(c * p.x + s * p.z, p.y, -s * p.x + c * p.z);
    }
    let m = RenderMesh::map_onto(&t, &color.positions, &render.positions, &render.faces).unwrap();
    // The regions around a color vertex overlap (or miss) off the surface by at most the
    // render mesh's distance from the color mesh: here the unit sphere against faces whose
    // planes come as close as `inner` to the centre.
    let inner = color
        .faces
        .iter()
        .map(|f| {
            let [a, b, c] = f.map(|v| color.positions[v as usize].as_dvec3());
            (b - a).cross(c - a).normalize().dot(a).abs()
        })
        .fold(1.0f64, f64::min);
    let n = check_tiling(&color, &m, &render.faces, &render.positions, 1.0 - inner);
    assert!(n > render.faces.len(), "nothing split");
}

#[test]
fn a_triangle_reaching_past_the_boundary_is_not_covered() {
    let color = shapes::grid(1);
    let t = topo(&color);
    let inside = [
        Vec3::new(0.1, 0.1, 0.0),
        Vec3::new(0.9, 0.1, 0.0),
        Vec3::new(0.5, 0.8, 0.0),
    ];
    assert!(RenderMesh::map_onto(&t, &color.positions, &inside, &[[0, 1, 2]]).is_ok());
    let past = [
        Vec3::new(0.1, 0.1, 0.0),
        Vec3::new(1.5, 0.1, 0.0),
        Vec3::new(0.5, 0.8, 0.0),
    ];
    match RenderMesh::map_onto(&t, &color.positions, &past, &[[0, 1, 2]]) {
        Err(Error::NotCovered {
            triangle: 0,
            covered,
        }) => {
            assert!(covered > 0.3 && covered < 1.0, "{covered}");
        }
        other => panic!("{other:?}"),
    }
    assert!(matches!(
        RenderMesh::map_onto(&t, &color.positions, &inside, &[[0, 1, 3]]),
        Err(Error::VertexOutOfRange {
            face: 0,
            vertex: 3,
            ..
        })
    ));
    let nan = [inside[0], Vec3::NAN, inside[2]];
    assert!(matches!(
        RenderMesh::map_onto(&t, &color.positions, &nan, &[[0, 1, 2]]),
        Err(Error::NonFinite { index: 1, .. })
    ));
    assert_eq!(
        RenderMesh::map_onto(&t, &color.positions, &inside, &[]),
        Err(Error::EmptyMesh)
    );
}

#[test]
fn hardware_coordinates_are_the_layouts_at_the_corner_barycentrics() {
    use meshcolors::{LayoutOptions, MeshColors, MipChain, Resolution, TextureLayout};
    let s = shapes::grid(4);
    let t = topo(&s);
    let res = vec![Resolution::new(16).unwrap(); s.faces.len()];
    let mc = MeshColors::new(t.clone(), &res).unwrap();
    let layout = TextureLayout::build(&MipChain::build(&mc), LayoutOptions::default()).unwrap();
    // At the color corners: corner_coords, bit for bit.
    let m0 = RenderMesh::subdivide(&t, &s.positions, 0).unwrap();
    for (n, c) in m0.corners().enumerate() {
        let want = layout.corner_coords(c.face).unwrap()[n % 3];
        let got = RenderMesh::hardware_coord(&layout, &c).unwrap();
        assert_eq!(got.map(f32::to_bits), want.map(f32::to_bits), "corner {n}");
    }
    // Inside: the layout maps the coordinate back to the corner's barycentrics, up to the f32
    // rounding of the two coordinates (half an ulp of the largest, `u`, each), which the unit,
    // perpendicular axes carry into the barycentrics at most doubled.
    // Corners of pieces cut from a rotated grid: barycentrics that are not dyadic.
    let mut render = shapes::grid(3);
    for p in &mut render.positions {
        *p = Vec3::new(
            0.8 * p.x + 0.3 * p.y + 0.2,
            -0.3 * p.x + 0.8 * p.y + 1.1,
            0.0,
        );
    }
    let m = RenderMesh::map_onto(&t, &s.positions, &render.positions, &render.faces).unwrap();
    let coords: Vec<_> = m
        .corners()
        .map(|c| (c, RenderMesh::hardware_coord(&layout, &c).unwrap()))
        .collect();
    let u = coords
        .iter()
        .flat_map(|(_, x)| [x[0].abs(), x[1].abs()])
        .fold(0.0f32, f32::max);
    let bound = 2.0 * f64::from(u) * 2f64.powi(-24);
    let mut worst = 0.0f64;
    for (c, coord) in &coords {
        let b = layout.coord_bary(c.face, *coord).unwrap();
        for (x, y) in b.iter().zip(c.bary) {
            worst = worst.max((x - f64::from(y)).abs());
        }
    }
    assert!(worst <= bound, "{worst} > {bound}");
    assert!(worst > 0.0, "the coordinates round");
    let bad = meshcolors::render_mesh::RenderCorner {
        position: Vec3::ZERO,
        face: 32,
        bary: [1.0, 0.0, 0.0],
    };
    assert_eq!(
        RenderMesh::hardware_coord(&layout, &bad),
        Err(Error::FaceOutOfRange {
            face: 32,
            faces: 32
        })
    );
}

#[test]
fn subdivision_shares_vertices_under_any_winding_and_topology() {
    // A grid with every third face flipped, plus a fin: a third face on an interior edge
    // (non-manifold), and an isolated vertex.
    let mut s = shapes::grid(3);
    for (n, f) in s.faces.iter_mut().enumerate() {
        if n % 3 == 0 {
            f.swap(1, 2);
        }
    }
    s.positions.push(Vec3::new(1.5, 1.5, 1.0));
    s.faces.push([5, 10, 16]);
    s.positions.push(Vec3::new(9.0, 9.0, 9.0));
    let t = topo(&s);
    let k = 2;
    let m = RenderMesh::subdivide(&t, &s.positions, k).unwrap();
    let n = 1u64 << k;
    let expect = u64::from(t.vertex_count())
        + u64::from(t.edge_count()) * (n - 1)
        + u64::from(t.face_count()) * (n - 1) * (n - 2) / 2;
    assert_eq!(m.positions().len() as u64, expect);
    // Each render vertex has one position; every corner using it is the point its own face's
    // barycentrics give (up to the rounding to f32: half an ulp of coordinates below 4,
    // 2^-23), so faces agree on shared vertices whatever their direction.
    for tri in m.triangles() {
        for (c, &v) in tri.vertices.iter().enumerate() {
            let want = color_point(&s, tri.face, tri.bary[c]);
            let got = m.positions()[v as usize].as_dvec3();
            assert!(
                (got - want).abs().max_element() <= 2f64.powi(-22),
                "vertex {v}"
            );
        }
    }
    // The isolated vertex keeps its place and no triangle uses it.
    let iso = s.positions.len() as u32 - 1;
    assert_eq!(m.positions()[iso as usize], Vec3::new(9.0, 9.0, 9.0));
    assert!(m.triangles().iter().all(|t| !t.vertices.contains(&iso)));
}
