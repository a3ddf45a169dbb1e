//! Mutation harness (issue 8): valid meshes, resolutions, colors and queries, mutated the way
//! a hostile or careless caller would (indices out of range or repeated, vertex counts of 0 or
//! `u32::MAX`, lengths off by one, resolutions that are not powers of two, colors at the
//! bounds, NaN and infinity, queries off the face, lod of +-inf), fed through the public API.
//!
//! Contracts checked on every case:
//! - each call returns `Ok` or a typed [`Error`] (proptest fails the case on a panic), and no
//!   allocation beyond the topology's [`Limits`] is attempted (a case's limit is at most
//!   16 MiB, so a missing size check aborts or runs out of memory instead);
//! - every `Ok` color is finite, and lies within the per-channel range of the colors the case
//!   stored, widened by the rounding of the filter (below);
//! - `set` then `get` gives the same bits.
//!
//! The widening: every filter is a convex combination of stored samples, so in exact
//! arithmetic its result lies in `[lo, hi]`, the range of the stored values; in `f32` each of
//! the at most 8 operations of a linear tap and a mip blend (a difference, a product and a sum
//! per fraction, and the blend's `a + (c - a) t`) rounds by half an ulp of a value of
//! magnitude at most `4 M`, `M = max(|lo|, |hi|)`. Bound: `8 * 2^-24 * 4 M = 2^-19 M`.
//! The mip levels themselves are computed in `f64` and rounded once, to a value within
//! `[lo, hi]`.

use meshcolors::glam::{Vec3, Vec4};
use meshcolors::limits::MAX_COLOR;
use meshcolors::{
    Color, Error, Filter, Limits, MeshColors, MipChain, Query, Resolution, Topology, filter, shapes,
};
use proptest::prelude::*;

/// The most bytes a case lets one structure take: 16 MiB.
const MAX_CASE_BYTES: u64 = 16 << 20;

/// A vertex index or count after mutation.
fn index(valid: u32) -> impl Strategy<Value = u32> {
    prop_oneof![
        8 => 0..valid.max(1),
        1 => Just(valid),
        1 => Just(u32::MAX),
        1 => any::<u32>(),
    ]
}

/// A resolution as a caller could pass it: mostly valid and small, sometimes not a power of
/// two, zero, past [`Resolution::MAX`], or at it.
fn resolution() -> impl Strategy<Value = Result<Resolution, Error>> {
    prop_oneof![
        8 => (0u8..=5).prop_map(Resolution::from_log2),
        1 => any::<u32>().prop_map(Resolution::new),
        1 => any::<u8>().prop_map(Resolution::from_log2),
        1 => Just(Ok(Resolution::MAX)),
    ]
}

/// A color channel: ordinary, at the documented bound, past it, or not finite.
fn channel() -> impl Strategy<Value = f32> {
    prop_oneof![
        8 => -2.0f32..2.0,
        1 => Just(MAX_COLOR),
        1 => Just(-MAX_COLOR),
        1 => Just(3e38f32),
        1 => Just(f32::MIN_POSITIVE / 4.0),
        1 => any::<u32>().prop_map(f32::from_bits),
    ]
}

fn color() -> impl Strategy<Value = Color> {
    [channel(), channel(), channel(), channel()].prop_map(Vec4::from_array)
}

/// A barycentric weight: in the face, a little off it, extreme, or not finite.
fn weight() -> impl Strategy<Value = f32> {
    prop_oneof![
        8 => 0.0f32..=1.0,
        1 => -1e-6f32..0.0,
        1 => Just(-0.0f32),
        1 => Just(1e38f32),
        1 => Just(1e-38f32),
        1 => any::<u32>().prop_map(f32::from_bits),
    ]
}

fn lod() -> impl Strategy<Value = f32> {
    prop_oneof![
        4 => -2.0f32..16.0,
        1 => Just(f32::INFINITY),
        1 => Just(f32::NEG_INFINITY),
        1 => any::<u32>().prop_map(f32::from_bits),
    ]
}

fn query(faces: u32) -> impl Strategy<Value = (Filter, Query)> {
    (
        0usize..3,
        index(faces),
        [weight(), weight(), weight()],
        lod(),
    )
        .prop_map(|(f, face, bary, lod)| (Filter::ALL[f], Query::new(face, bary, lod)))
}

/// One case: a mutated index buffer and vertex count, resolutions, colors, edits, queries.
#[derive(Debug, Clone)]
struct Case {
    faces: Vec<[u32; 3]>,
    vertices: u32,
    resolutions: Vec<Result<Resolution, Error>>,
    colors: Vec<Color>,
    by_function: bool,
    edits: Vec<(u32, u32, u32, Color)>,
    queries: Vec<(Filter, Query)>,
    max_bytes: u64,
}

/// A small valid mesh (a grid or an icosahedron), then mutated: some indices replaced, a
/// face made to repeat a vertex, faces dropped, the vertex count changed.
fn mesh() -> impl Strategy<Value = (Vec<[u32; 3]>, u32)> {
    let base = prop_oneof![(1u32..4).prop_map(shapes::grid), Just(shapes::icosphere(0)),];
    base.prop_flat_map(|s| {
        let nv = s.vertex_count();
        let nf = s.faces.len();
        (
            Just(s.faces),
            proptest::collection::vec((0..nf, 0usize..3, index(nv)), 0..3),
            proptest::option::weighted(0.1, 0..nf),
            0..=nf,
            prop_oneof![8 => Just(nv), 1 => index(nv), 1 => Just(0u32)],
        )
    })
    .prop_map(|(mut faces, replace, repeat, keep, nv)| {
        for (f, k, v) in replace {
            faces[f][k] = v;
        }
        if let Some(f) = repeat {
            faces[f][1] = faces[f][0];
        }
        faces.truncate(keep);
        (faces, nv)
    })
}

fn case() -> impl Strategy<Value = Case> {
    mesh()
        .prop_flat_map(|(faces, vertices)| {
            let nf = faces.len() as u32;
            let nv = vertices.min(64) as usize;
            (
                Just(faces),
                Just(vertices),
                // Mostly one per face, sometimes one off.
                proptest::collection::vec(
                    resolution(),
                    (nf as usize).saturating_sub(1)..=nf as usize + 1,
                ),
                proptest::collection::vec(color(), nv.saturating_sub(1)..=nv + 1),
                any::<bool>(),
                proptest::collection::vec((index(nf), 0u32..40, 0u32..40, color()), 0..4),
                proptest::collection::vec(query(nf), 1..12),
                prop_oneof![Just(MAX_CASE_BYTES), 0u64..4096],
            )
        })
        .prop_map(
            |(faces, vertices, resolutions, colors, by_function, edits, queries, max_bytes)| Case {
                faces,
                vertices,
                resolutions,
                colors,
                by_function,
                edits,
                queries,
                max_bytes,
            },
        )
}

/// The per-channel range `[lo, hi]` of every color a case may have stored (zero included: the
/// default of [`MeshColors::new`]), over the finite colors within [`MAX_COLOR`] (the others
/// are refused).
fn stored_range(case: &Case) -> (Vec4, Vec4) {
    let ok = |c: &&Color| c.is_finite() && c.abs().max_element() <= MAX_COLOR;
    let all = case
        .colors
        .iter()
        .chain(case.edits.iter().map(|e| &e.3))
        .filter(ok);
    all.fold((Vec4::ZERO, Vec4::ZERO), |(lo, hi), c| {
        (lo.min(*c), hi.max(*c))
    })
}

fn run(case: &Case) -> Result<(), TestCaseError> {
    let limits = Limits {
        max_bytes: case.max_bytes,
    };
    let topo = match Topology::with_limits(&case.faces, case.vertices, limits) {
        Ok(t) => t,
        Err(e) => {
            prop_assert!(!e.to_string().is_empty());
            return Ok(());
        }
    };
    let resolutions: Vec<Resolution> = match case.resolutions.iter().cloned().collect() {
        Ok(r) => r,
        Err(e) => {
            prop_assert!(!e.to_string().is_empty());
            return Ok(());
        }
    };
    let made = if case.by_function {
        let positions = vec![Vec3::new(1e6, -2.0, 3.5); case.vertices.min(1 << 16) as usize];
        let palette = &case.colors;
        MeshColors::from_fn(topo, &resolutions, &positions, |s| {
            if palette.is_empty() {
                return Color::ZERO;
            }
            let h = (s.bary.y * 7.0 + s.bary.z * 13.0) as usize + s.face as usize;
            palette[h % palette.len()]
        })
    } else {
        MeshColors::from_vertex_colors(topo, &resolutions, &case.colors)
    };
    let mut mc = match made {
        Ok(mc) => mc,
        Err(e) => {
            prop_assert!(!e.to_string().is_empty());
            return Ok(());
        }
    };
    for &(f, i, j, c) in &case.edits {
        match mc.set(f, i, j, c) {
            Ok(()) => prop_assert_eq!(
                mc.get(f, i, j).map(|g| g.to_array().map(f32::to_bits)),
                Ok(c.to_array().map(f32::to_bits))
            ),
            Err(e) => prop_assert!(!e.to_string().is_empty()),
        }
    }
    let chain = match MipChain::try_build(&mc) {
        Ok(c) => c,
        Err(e) => {
            prop_assert!(!e.to_string().is_empty());
            return Ok(());
        }
    };
    let (lo, hi) = stored_range(case);
    let m = lo.abs().max(hi.abs()).max_element();
    let slack = m * (1.0 / (1u32 << 19) as f32);
    for &(f, q) in &case.queries {
        match filter::sample(&chain, f, &q) {
            Ok(c) => {
                prop_assert!(c.is_finite(), "{f:?} {q:?}: {c}");
                prop_assert!(
                    c.cmpge(lo - slack).all() && c.cmple(hi + slack).all(),
                    "{f:?} {q:?}: {c} outside [{lo}, {hi}] +- {slack:e}"
                );
            }
            Err(e) => prop_assert!(!e.to_string().is_empty()),
        }
        match filter::sample_f64(&chain, f, &q) {
            Ok(c) => {
                prop_assert!(c.is_finite(), "{f:?} {q:?}: {c}");
                let (lo, hi) = (lo.as_dvec4(), hi.as_dvec4());
                let slack = f64::from(slack);
                prop_assert!(
                    c.cmpge(lo - slack).all() && c.cmple(hi + slack).all(),
                    "f64 {f:?} {q:?}: {c} outside [{lo}, {hi}]"
                );
            }
            Err(e) => prop_assert!(!e.to_string().is_empty()),
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    #[test]
    fn mutated_input_gives_a_typed_error_or_finite_colors_in_range(c in case()) {
        run(&c)?;
    }
}

/// The extremes the strategies above only sometimes reach, each once: a vertex count of
/// `u32::MAX` (finding 4: 16 GiB were tried), a face count and resolution past the limit, and
/// colors at the bound with queries at the extremes.
#[test]
fn extreme_cases_are_typed_errors_or_finite() {
    let base = Case {
        faces: vec![[0, 1, 2]],
        vertices: 3,
        resolutions: vec![Resolution::new(8)],
        colors: vec![
            Color::splat(MAX_COLOR),
            Color::splat(-MAX_COLOR),
            Color::ZERO,
        ],
        by_function: false,
        edits: Vec::new(),
        queries: vec![
            (Filter::Linear, Query::new(0, [1e38, 1e38, 1e38], 0.0)),
            (
                Filter::Trilinear,
                Query::new(0, [1e-38, 0.0, 0.0], f32::INFINITY),
            ),
            (
                Filter::Nearest,
                Query::new(0, [0.3, 0.3, 0.4], f32::NEG_INFINITY),
            ),
            (Filter::Linear, Query::new(0, [-0.0, 1.0, -1e-7], 0.5)),
        ],
        max_bytes: MAX_CASE_BYTES,
    };
    run(&base).unwrap();
    let huge_vertex_count = Case {
        vertices: u32::MAX,
        colors: Vec::new(),
        ..base.clone()
    };
    run(&huge_vertex_count).unwrap();
    let max_resolution = Case {
        resolutions: vec![Ok(Resolution::MAX)],
        ..base.clone()
    };
    run(&max_resolution).unwrap();
    let over_the_bound = Case {
        colors: vec![Color::splat(3e38), Color::ZERO, Color::ONE],
        ..base
    };
    run(&over_the_bound).unwrap();
}
