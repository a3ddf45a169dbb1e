//! What each texel format holds, and that a layout counts everything it clamps (finding 5 of
//! issue 8: `Rgba16Float` clamped above 65504 without a word while capabilities said HDR).

use meshcolors::glam::Vec4;
use meshcolors::layout::{F16_MAX, LayoutOptions, LevelPlacement, Packing, UnormStrategy};
use meshcolors::limits::MAX_COLOR;
use meshcolors::{
    Capabilities, Error, FilterSet, MeshColors, MipChain, Requirements, Resolution, TexelFormat,
    TextureLayout, Topology,
};

/// One face of resolution 1: three samples (the vertices) and one correction texel
/// `c1 + c2 - c0`.
fn one_face(v: [Vec4; 3]) -> MipChain {
    let topo = Topology::from_triangles(&[[0, 1, 2]], 3).unwrap();
    MipChain::build(&MeshColors::from_vertex_colors(topo, &[Resolution::ONE], &v).unwrap())
}

fn layout(chain: &MipChain, format: TexelFormat, unorm: UnormStrategy) -> TextureLayout {
    TextureLayout::build(
        chain,
        LayoutOptions {
            packing: Packing::Block,
            placement: LevelPlacement::Tight,
            format,
            unorm,
            max_dimension: 64,
        },
    )
    .unwrap()
}

#[test]
fn ranges_are_what_the_formats_hold() {
    assert_eq!(TexelFormat::Rgba8Unorm.range(), [0.0, 1.0]);
    assert_eq!(TexelFormat::Rgba16Float.range(), [-65504.0, 65504.0]);
    assert_eq!(TexelFormat::Rgba32Float.range(), [f32::MIN, f32::MAX]);
    // The top of the range is a value the format stores, and the next step up is not.
    for f in TexelFormat::ALL {
        let [lo, hi] = f.range();
        let c = Vec4::new(lo, hi, 0.0, 1.0);
        assert_eq!(f.quantize(c), c, "{f}");
    }
    assert_eq!(
        TexelFormat::Rgba16Float.quantize(Vec4::splat(65520.0)),
        Vec4::splat(F16_MAX)
    );
}

/// `Rgba16Float`: a sample beyond 65504 and a correction beyond it are clamped, and counted,
/// with the amounts; `Rgba32Float` holds the same colors without a clamp.
#[test]
fn f16_clamps_are_counted() {
    // c3 = c1 + c2 - c0 = 80000 in channel 0; v0 = -1e5 in channel 1; channel 2 in range.
    let chain = one_face([
        Vec4::new(0.0, -1e5, 3.0, 1.0),
        Vec4::new(4e4, 0.0, 2.0, 1.0),
        Vec4::new(4e4, 0.0, 1.0, 1.0),
    ]);
    let lay = layout(&chain, TexelFormat::Rgba16Float, UnormStrategy::Clamp);
    let st = lay.stats();
    assert_eq!(st.samples_clamped, 1, "{st:?}");
    assert_eq!(st.max_sample_clamp, 1e5 - F16_MAX);
    // Channel 0: 80000; channel 1: 0 + 0 - (-65504 as stored) = 65504 fits.
    assert_eq!(st.corrections, 1);
    assert_eq!(st.corrections_clamped, 1, "{st:?}");
    assert_eq!(st.max_correction_clamp, 8e4 - F16_MAX);
    // The texels hold the clamped values.
    let t = lay.level_texels(0, 0).unwrap();
    assert!(t.contains(&Vec4::new(0.0, -F16_MAX, 3.0, 1.0)), "{t:?}");
    assert!(t.contains(&Vec4::new(F16_MAX, F16_MAX, 0.0, 1.0)), "{t:?}");
    let full = layout(&chain, TexelFormat::Rgba32Float, UnormStrategy::Clamp);
    let st = full.stats();
    assert_eq!(
        (st.samples_clamped, st.corrections_clamped),
        (0, 0),
        "{st:?}"
    );
    assert_eq!((st.max_sample_clamp, st.max_correction_clamp), (0.0, 0.0));
}

/// `Rgba32Float` at the data model's bound: corrections reach `3 MAX_COLOR`, no clamp.
#[test]
fn f32_holds_every_stored_color_and_its_corrections() {
    let m = MAX_COLOR;
    let chain = one_face([Vec4::splat(-m), Vec4::splat(m), Vec4::splat(m)]);
    let lay = layout(&chain, TexelFormat::Rgba32Float, UnormStrategy::Clamp);
    assert_eq!(lay.stats().corrections_clamped, 0);
    assert_eq!(lay.stats().samples_clamped, 0);
    assert!(
        lay.level_texels(0, 0)
            .unwrap()
            .contains(&Vec4::splat(3.0 * m))
    );
}

/// `Rgba8Unorm`: HDR samples are counted as clamped with the amount under clamp and adjust;
/// scale-bias encodes them in range and clamps nothing.
#[test]
fn unorm_clamps_are_counted_per_strategy() {
    let chain = one_face([
        Vec4::new(-0.5, 0.0, 0.0, 1.0),
        Vec4::new(2.0, 0.4, 0.0, 1.0),
        Vec4::new(0.0, 0.4, 0.0, 1.0),
    ]);
    for s in [UnormStrategy::Clamp, UnormStrategy::Adjust] {
        let st = *layout(&chain, TexelFormat::Rgba8Unorm, s).stats();
        assert_eq!(st.samples_clamped, 2, "{s:?} {st:?}");
        assert_eq!(st.max_sample_clamp, 1.0, "{s:?}");
        // Channel 0: 1 + 0 - 0 = 1 (as stored) fits; channel 1: 0.4 + 0.4 - 0 fits.
        assert_eq!(st.corrections_clamped, 0, "{s:?} {st:?}");
    }
    let st = *layout(&chain, TexelFormat::Rgba8Unorm, UnormStrategy::ScaleBias).stats();
    assert_eq!(
        (st.samples_clamped, st.corrections_clamped),
        (0, 0),
        "{st:?}"
    );
}

fn caps(formats: Vec<TexelFormat>, hdr: bool) -> Capabilities {
    Capabilities {
        filters: FilterSet::ALL,
        formats,
        max_resolution: Resolution::MAX,
        max_faces: 100,
        mips: true,
        hdr,
        max_texture_dimension: None,
        precision: None,
    }
}

/// Capabilities say how far HDR goes, and a scene can ask for its range.
#[test]
fn capabilities_report_the_range_they_hold() {
    let exact = caps(Vec::new(), true);
    assert_eq!(exact.value_range(), [-MAX_COLOR, MAX_COLOR]);
    let half = caps(vec![TexelFormat::Rgba16Float], true);
    assert_eq!(half.value_range(), [-65504.0, 65504.0]);
    let full = caps(vec![TexelFormat::Rgba32Float], true);
    assert_eq!(full.value_range(), [-MAX_COLOR, MAX_COLOR]);
    let unorm = caps(vec![TexelFormat::Rgba8Unorm], false);
    assert_eq!(unorm.value_range(), [0.0, 1.0]);
    assert_eq!(half.check_values(-8.0, 65504.0), Ok(()));
    assert_eq!(
        half.check_values(0.0, 1e5),
        Err(Error::Unsupported(
            "values in [0e0, 1e5] (this sampler holds [-6.5504e4, 6.5504e4])".into()
        ))
    );
    assert!(full.check_values(-1e5, 1e5).is_ok());
    assert!(unorm.check_values(0.0, 1.5).is_err());
    assert!(unorm.check_values(0.0, 1.0).is_ok());
    assert!(exact.check_values(f32::NAN, 0.0).is_err());
    // A scene declares its range, and `check` holds it to the format (finding 5: an
    // `Rgba16Float` sampler used to accept any HDR scene and clamp past 65504).
    let req = |values| Requirements {
        filters: FilterSet::ALL,
        mips: true,
        max_resolution: Resolution::new(8).unwrap(),
        faces: 1,
        values,
    };
    assert!(!req(Requirements::LDR).hdr() && req([-0.5, 1.0]).hdr());
    assert_eq!(half.check(&req([-8.0, 8.0])), Ok(()));
    assert!(half.check(&req([0.0, 1e5])).is_err());
    assert_eq!(full.check(&req([0.0, 1e5])), Ok(()));
    assert!(
        matches!(unorm.check(&req([0.0, 8.0])), Err(Error::Unsupported(m)) if m.contains("HDR"))
    );
    assert_eq!(unorm.check(&req(Requirements::LDR)), Ok(()));
}
