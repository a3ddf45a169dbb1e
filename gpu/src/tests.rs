//! The structs against the WGSL text, the plans against their contracts.

use crate::*;
use alloc::borrow::Cow;
use alloc::format;
use alloc::string::{String, ToString};
use alloc::vec::Vec;
use core::mem::{offset_of, size_of};
use meshcolors::filter::select_levels;
use meshcolors::layout::{LayoutOptions, LevelPlacement, TextureLayout};
use meshcolors::{Error, Filter, MipChain, Query, Resolution, TexelFormat};
use meshcolors::{MeshColors, Topology};

/// The fields of `struct name` in `wgsl`, as `(field, type)`, comments dropped.
fn wgsl_fields(wgsl: &str, name: &str) -> Vec<(String, String)> {
    let head = format!("struct {name} {{");
    let start = wgsl.find(&head).unwrap_or_else(|| panic!("no {head}")) + head.len();
    let body = &wgsl[start..start + wgsl[start..].find('}').unwrap()];
    body.lines()
        .map(|l| l.split("//").next().unwrap().trim().trim_end_matches(','))
        .filter(|l| !l.is_empty())
        .map(|l| {
            let (f, t) = l.split_once(':').unwrap();
            (f.trim().to_string(), t.trim().to_string())
        })
        .collect()
}

/// WGSL (uniform and storage) alignment and size of a type used by the shaders' structs.
fn wgsl_layout(wgsl: &str, ty: &str) -> (usize, usize) {
    match ty {
        "u32" | "f32" | "i32" => (4, 4),
        "vec2<f32>" => (8, 8),
        "vec4<f32>" | "vec4<u32>" => (16, 16),
        _ if ty.starts_with("array<") => {
            let inner = &ty["array<".len()..ty.len() - 1];
            let (elem, n) = inner.rsplit_once(',').unwrap();
            let (align, size) = wgsl_layout(wgsl, elem.trim());
            let stride = size.next_multiple_of(align);
            (align, stride * n.trim().parse::<usize>().unwrap())
        }
        _ => {
            let offsets = wgsl_offsets(wgsl, ty);
            let align = wgsl_fields(wgsl, ty)
                .iter()
                .map(|(_, t)| wgsl_layout(wgsl, t).0)
                .max()
                .unwrap();
            let (_, last_off, last_size) = offsets.last().cloned().unwrap();
            (align, (last_off + last_size).next_multiple_of(align))
        }
    }
}

/// `(field, offset, size)` of every field of WGSL `struct name`.
fn wgsl_offsets(wgsl: &str, name: &str) -> Vec<(String, usize, usize)> {
    let mut at = 0usize;
    wgsl_fields(wgsl, name)
        .into_iter()
        .map(|(f, t)| {
            let (align, size) = wgsl_layout(wgsl, &t);
            at = at.next_multiple_of(align);
            let r = (f, at, size);
            at += size;
            r
        })
        .collect()
}

#[test]
fn exact_structs_match_the_wgsl_byte_for_byte() {
    let w = crate::shaders::EXACT;
    assert_eq!(
        wgsl_offsets(w, "FaceEntry"),
        [
            ("base".into(), offset_of!(FaceEntry, base), 4),
            ("level".into(), offset_of!(FaceEntry, level), 4),
            ("first".into(), offset_of!(FaceEntry, first), 4),
            ("pad".into(), offset_of!(FaceEntry, pad), 4),
        ]
    );
    assert_eq!(wgsl_layout(w, "FaceEntry").1, size_of::<FaceEntry>());
    assert_eq!(size_of::<FaceEntry>(), 16);
    assert_eq!(
        wgsl_offsets(w, "Params"),
        [
            ("count".into(), offset_of!(ExactParams, count), 4),
            ("mode".into(), offset_of!(ExactParams, filter), 4),
            ("face_count".into(), offset_of!(ExactParams, face_count), 4),
            ("mips".into(), offset_of!(ExactParams, mips), 4),
        ]
    );
    assert_eq!(wgsl_layout(w, "Params").1, size_of::<ExactParams>());
    assert_eq!(wgsl_layout(w, "Query").1, size_of::<Query>());
    assert_eq!(QUERY_BYTES, 20);
}

#[test]
fn hardware_structs_match_the_wgsl_byte_for_byte() {
    let w = crate::shaders::HARDWARE;
    assert_eq!(
        wgsl_offsets(w, "Level"),
        [
            (
                "offset_size".into(),
                offset_of!(LevelEntry, offset_size),
                16
            ),
            ("mip".into(), offset_of!(LevelEntry, mip), 16),
        ]
    );
    assert_eq!(wgsl_layout(w, "Level").1, size_of::<LevelEntry>());
    let hw = wgsl_offsets(w, "HwParams");
    let rust = [
        ("count", offset_of!(HwParams, count)),
        ("mode", offset_of!(HwParams, mode)),
        ("face_count", offset_of!(HwParams, face_count)),
        ("mips", offset_of!(HwParams, mips)),
        ("scale", offset_of!(HwParams, scale)),
        ("bias", offset_of!(HwParams, bias)),
        ("levels", offset_of!(HwParams, levels)),
        ("anisotropy", offset_of!(HwParams, anisotropy)),
    ];
    assert_eq!(hw.len(), rust.len());
    for ((f, off, _), (rf, roff)) in hw.iter().zip(rust) {
        assert_eq!((f.as_str(), *off), (rf, roff));
    }
    assert_eq!(hw[6].2, MAX_LEVELS * size_of::<LevelEntry>());
    assert_eq!(wgsl_layout(w, "HwParams").1, size_of::<HwParams>());
    // 16 (4 u32) + 16 (scale) + 16 (bias) + 14 levels of 32 bytes + 16 (anisotropy).
    assert_eq!(size_of::<HwParams>(), 48 + 14 * 32 + 16);
    assert_eq!(MAX_LEVELS, usize::from(Resolution::MAX_LOG2) + 1);
    assert_eq!(
        wgsl_layout(w, "FaceFrame").1 as u64,
        size_of::<meshcolors::layout::FaceFrame>() as u64
    );
    assert_eq!(
        size_of::<meshcolors::layout::FaceFrame>() as u64,
        FACE_FRAME_BYTES
    );
}

fn two_faces() -> MipChain {
    let topo = Topology::from_triangles(&[[0, 1, 2], [0, 2, 3]], 4).unwrap();
    let res = [Resolution::new(4).unwrap(), Resolution::new(1).unwrap()];
    let c = MeshColors::from_fn(topo, &res, &[glam::Vec3::ZERO; 4], |s| {
        glam::Vec4::new(s.bary.x, s.bary.y, s.bary.z, 1.0)
    })
    .unwrap();
    MipChain::build(&c)
}

#[test]
fn dense_len_counts_every_level() {
    let chain = two_faces();
    // Face 0: levels 0..=2: 3 + 6 + 15; face 1: level 0: 3.
    assert_eq!(dense_len(&chain, true), 3 + 6 + 15 + 3);
    assert_eq!(dense_len(&chain, false), 15 + 3);
}

#[test]
fn dense_lattice_is_row_by_row_per_level() {
    let chain = two_faces();
    for mips in [true, false] {
        let d = DenseLattice::build(&chain, mips).unwrap();
        assert_eq!(d.colors.len() as u64, dense_len(&chain, mips));
        assert_eq!(d.bytes(), (d.colors.len() as u64 + 2) * 16);
        let first = if mips { 0 } else { 2 };
        assert_eq!(
            d.faces[0],
            FaceEntry {
                base: 0,
                level: 2,
                first,
                pad: 0
            }
        );
        // Face 1 starts right after face 0's levels.
        let face0 = if mips { 3 + 6 + 15 } else { 15 };
        assert_eq!(d.faces[1].base, face0);
        assert_eq!((d.faces[1].level, d.faces[1].first), (0, 0));
        // Finest level of face 0: row j, column i at base + offset of the row.
        let base = if mips { 3 + 6 } else { 0 };
        let (mut at, r) = (base, 4u32);
        for j in 0..=r {
            for i in 0..=r - j {
                assert_eq!(d.colors[at], chain.point(0, 2, i, j).to_array(), "{i} {j}");
                at += 1;
            }
        }
    }
}

#[test]
fn dense_lattice_is_refused_over_the_limits() {
    let mut chain = two_faces();
    let n = dense_len(&chain, true);
    let bytes = (n + 2) * COLOR_BYTES;
    let mut topo = chain.topology().clone();
    topo.set_limits(meshcolors::Limits {
        max_bytes: bytes - 1,
    });
    let c = MeshColors::new(topo, &[Resolution::new(4).unwrap(), Resolution::ONE]).unwrap();
    chain = MipChain::build(&c);
    assert_eq!(
        DenseLattice::build(&chain, true),
        Err(Error::TooLarge {
            what: "dense lattice (bytes)",
            size: bytes,
            limit: bytes - 1
        })
    );
    assert!(DenseLattice::build(&chain, false).is_ok());
}

#[test]
fn filter_codes_are_the_shaders() {
    assert_eq!(Filter::ALL.map(filter_code), [0, 1, 2]);
    let p = ExactParams::new(7, Filter::Trilinear, 9, true);
    assert_eq!(bytemuck::cast::<_, [u32; 4]>(p), [7, 2, 9, 1]);
}

#[test]
fn chunks_respect_workgroup_and_binding_limits() {
    assert_eq!(chunk_capacity(65_535, 128 << 20, 20), 65_535 * 64);
    assert_eq!(chunk_capacity(65_535, 1 << 20, 20), (1 << 20) / 20);
    assert_eq!(chunk_capacity(65_535, 1000, 20), 50);
    // Results (16 bytes) bound it when queries are smaller.
    assert_eq!(chunk_capacity(65_535, 1600, 8), 100);
    assert_eq!(chunk_capacity(0, 0, 20), 1);
}

#[test]
fn infinite_lods_become_finite_and_select_the_same_levels() {
    let qs = [
        Query::new(0, [1.0, 0.0, 0.0], f32::INFINITY),
        Query::new(0, [1.0, 0.0, 0.0], f32::NEG_INFINITY),
        Query::new(0, [1.0, 0.0, 0.0], 0.25),
    ];
    let f = finite_lods(&qs);
    assert!(f.iter().all(|q| q.lod.is_finite()));
    for (a, b) in qs.iter().zip(f.iter()) {
        for filter in Filter::ALL {
            assert_eq!(
                select_levels(filter, 5, a.lod),
                select_levels(filter, 5, b.lod)
            );
        }
    }
    assert!(matches!(finite_lods(&qs[2..]), Cow::Borrowed(_)));
}

#[test]
fn without_mips_only_the_finest_level_is_answered() {
    let levels = [2u8, 0];
    let fine = Query::new(0, [1.0, 0.0, 0.0], 0.0);
    let coarse = Query::new(0, [1.0, 0.0, 0.0], 1.5);
    assert!(check_levels(&levels, false, Filter::Linear, &[fine]).is_ok());
    assert!(matches!(
        check_levels(&levels, false, Filter::Trilinear, &[fine, coarse]),
        Err(Error::Unsupported(m)) if m.starts_with("query 1 ")
    ));
    assert!(check_levels(&levels, true, Filter::Trilinear, &[coarse]).is_ok());
    assert_eq!(
        check_levels(
            &levels,
            false,
            Filter::Linear,
            &[Query::new(5, [1.0, 0.0, 0.0], 0.0)]
        ),
        Err(Error::FaceOutOfRange { face: 5, faces: 2 })
    );
}

#[test]
fn hardware_plan_sizes_levels_and_uploads() {
    let chain = two_faces();
    for placement in [LevelPlacement::Tight, LevelPlacement::Halving] {
        let layout = TextureLayout::build(
            &chain,
            LayoutOptions {
                placement,
                ..LayoutOptions::default()
            },
        )
        .unwrap();
        let bpp = u64::from(layout.format().bytes_per_texel());
        for mips in [true, false] {
            let plan = HardwarePlan::new(&chain, &layout, mips, true, 1 << 14);
            assert!(plan.size.iter().all(|s| s.is_power_of_two()), "{plan:?}");
            assert_eq!(plan.need.len(), usize::from(layout.level_count()));
            // Faces at levels 2 and 0: without mips level 1 is left out.
            assert_eq!(plan.need[1], mips);
            let ups = plan.uploads(&layout);
            assert!(ups.iter().all(|u| plan.need[usize::from(u.level)]));
            let written: u64 = ups
                .iter()
                .map(|u| u64::from(u.extent[0]) * u64::from(u.extent[1]) * bpp)
                .sum();
            assert_eq!(written, plan.texel_bytes);
            assert!(plan.allocated_bytes >= plan.texel_bytes);
            for u in &ups {
                let e = plan.levels[usize::from(u.level)];
                assert_eq!(e.offset_size[..2], [u.offset[0] as f32, u.offset[1] as f32]);
                assert_eq!(e.mip[0], u.mip as f32);
                // Every level fits its mip of the texture.
                let m = [
                    (plan.size[0] >> u.mip).max(1),
                    (plan.size[1] >> u.mip).max(1),
                ];
                assert!(u.offset[0] + u.extent[0] <= m[0] && u.offset[1] + u.extent[1] <= m[1]);
            }
            let p = HwParams::new(&layout, &plan.levels, 5, Filter::Nearest, mips);
            assert_eq!(
                (p.count, p.mode, p.face_count, p.mips),
                (5, 0, 2, u32::from(mips))
            );
            assert_eq!(p.levels, plan.levels);
            let exact = HardwarePlan::new(&chain, &layout, mips, false, 1 << 14);
            assert!(exact.size[0] <= plan.size[0] && exact.size[1] <= plan.size[1]);
            assert_eq!(exact.texel_bytes, plan.texel_bytes);
        }
    }
}

#[test]
fn layouts_are_refused_past_the_layer_limit() {
    let chain = two_faces();
    let o = HardwareOptions::default();
    let l = o
        .build_layout(&chain, TexelFormat::Rgba8Unorm, 1 << 14, 2048, "layers")
        .unwrap();
    assert_eq!(l.options().packing, o.packing);
    assert_eq!(l.format(), TexelFormat::Rgba8Unorm);
    assert_eq!(
        o.build_layout(&chain, TexelFormat::Rgba8Unorm, 1 << 14, 0, "layers"),
        Err(Error::TooLarge {
            what: "layers",
            size: u64::from(l.page_count()),
            limit: 0
        })
    );
}

#[test]
fn capabilities_follow_the_limits() {
    let s = software_capabilities(1600, false);
    assert_eq!((s.max_faces, s.mips, s.hdr), (100, false, true));
    let h = hardware_capabilities(
        TexelFormat::Rgba8Unorm,
        HardwareOptions::default(),
        true,
        4096,
        4000,
        None,
    );
    assert_eq!((h.max_faces, h.hdr), (100, false));
    assert_eq!(h.formats, [TexelFormat::Rgba8Unorm]);
    assert_eq!(h.max_texture_dimension, Some(4096));
    assert!(
        hardware_capabilities(
            TexelFormat::Rgba16Float,
            HardwareOptions::default(),
            true,
            4096,
            4000,
            None
        )
        .hdr
    );
    let d = HardwareOptions::default().describe(TexelFormat::Rgba8Unorm, "image");
    let o = HardwareOptions::default();
    assert_eq!(
        d,
        format!(
            "{} image, {} packing, {} levels, unorm {}",
            TexelFormat::Rgba8Unorm,
            o.packing.name(),
            o.placement.name(),
            o.unorm.name()
        )
    );
    assert!(
        !o.describe(TexelFormat::Rgba16Float, "texture")
            .contains("unorm")
    );
}
