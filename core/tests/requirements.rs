//! `Requirements::for_colors`: what a sampler of given colors needs, read off the colors.

use meshcolors::{
    Capabilities, Filter, FilterSet, MeshColors, Requirements, Resolution, Topology,
    glam::{Vec3, Vec4},
};

fn two_faces(res: [u32; 2]) -> MeshColors {
    let topo = Topology::from_triangles(&[[0, 1, 2], [2, 1, 3]], 4).unwrap();
    let res = res.map(|r| Resolution::new(r).unwrap());
    let pos = [Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::ONE];
    MeshColors::from_fn(topo, &res, &pos, |s| {
        // Channels spread over [-3, 5] so that the range is not the LDR one.
        let p = s.position.as_vec3();
        Vec4::new(p.x * 8.0 - 3.0, p.y, 0.5, 1.0)
    })
    .unwrap()
}

#[test]
fn requirements_are_read_off_the_colors() {
    let colors = two_faces([16, 4]);
    let req = Requirements::for_colors(&colors, FilterSet::of(&[Filter::Linear]));
    assert_eq!(req.faces, 2);
    assert_eq!(req.max_resolution, Resolution::new(16).unwrap());
    assert!(!req.mips, "linear alone reads the finest level");
    assert!(req.hdr());
    // The range is that of the stored samples, channel by channel.
    let mut lo = f32::INFINITY;
    let mut hi = f32::NEG_INFINITY;
    for f in 0..2 {
        let r = colors.resolution(f).get();
        for j in 0..=r {
            for i in 0..=r - j {
                let c = colors.get(f, i, j).unwrap();
                lo = lo.min(c.min_element());
                hi = hi.max(c.max_element());
            }
        }
    }
    assert_eq!(req.values, [lo, hi]);
    assert!(
        lo < 0.0 && hi > 1.0,
        "the test colors leave [0, 1]: {lo} {hi}"
    );

    let tri = Requirements::for_colors(&colors, FilterSet::ALL);
    assert!(tri.mips, "trilinear reads coarser levels");
    assert!(
        Requirements::for_colors(&colors, FilterSet::of(&[Filter::Nearest]))
            .with_mips(true)
            .mips
    );
}

#[test]
fn an_ldr_format_refuses_colors_past_one() {
    let colors = two_faces([4, 4]);
    let req = Requirements::for_colors(&colors, FilterSet::ALL);
    assert!(exact_capabilities().check(&req).is_ok());
    let ldr = Capabilities {
        hdr: false,
        ..exact_capabilities()
    };
    assert!(
        ldr.check(&req).is_err(),
        "an LDR sampler must refuse {:?}",
        req.values
    );
}

fn exact_capabilities() -> Capabilities {
    Capabilities {
        filters: FilterSet::ALL,
        formats: Vec::new(),
        max_resolution: Resolution::MAX,
        max_faces: u32::MAX,
        mips: true,
        hdr: true,
        max_texture_dimension: None,
        precision: None,
    }
}
