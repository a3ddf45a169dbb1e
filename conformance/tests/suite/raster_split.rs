//! Renders checked for rasterization apart from sampling (`raster_split`).

use meshcolors::{CoordQuery, Error, Filter, Query};
use meshcolors_conformance::backends::{
    CpuRaster, Entry, RenderBackend, RenderedImage, RenderedQueries, SamplerConfig,
};
use meshcolors_conformance::raster_split::{SHIFT_BOUND_PX, split, split_hardware};
use meshcolors_conformance::{NamedTolerance, RunKind, RunOptions, Scene, run, scene};

/// The scene's own queries, per pixel.
fn own_queries(scene: &Scene) -> Vec<Option<Query>> {
    let mut q = vec![None; scene.gbuffer.len()];
    for (c, &p) in scene.queries.iter().zip(&scene.query_pixels) {
        q[p as usize] = Some(*c);
    }
    q
}

#[test]
fn the_suites_own_render_splits_into_nothing() {
    let sc = scene::canonical("icosphere-mixed").unwrap();
    let img = sc.to_image(
        &sc.queries
            .iter()
            .map(|q| meshcolors::filter::sample(&sc.chain, Filter::Linear, q).unwrap())
            .collect::<Vec<_>>(),
        glam::Vec4::ZERO,
    );
    let s = split(&sc, Filter::Linear, &own_queries(&sc), &img).unwrap();
    assert_eq!(s.drawn, sc.queries.len());
    assert_eq!(
        (s.sampling_differing, s.coverage_differs, s.face_differs),
        (0, 0, 0)
    );
    assert_eq!(
        (s.max_bary_diff, s.max_shift_px, s.max_lod_diff),
        (0.0, 0.0, 0.0)
    );
    assert!(s.within_bounds());
    // Wrong sizes are typed errors.
    assert!(matches!(
        split(&sc, Filter::Linear, &own_queries(&sc)[1..], &img),
        Err(Error::LengthMismatch { .. })
    ));
}

/// The suite's rasterizer, reporting its queries moved by `shift` (in pixels, along the
/// scene's own per-pixel barycentric change) and, when `wrong_color`, a color off by one bit.
#[derive(Debug)]
struct Reporting {
    shift_px: f32,
    wrong_color: bool,
}

impl RenderBackend for Reporting {
    fn name(&self) -> &'static str {
        "reporting-render"
    }
    fn probe(&self) -> Result<(), String> {
        Ok(())
    }
    fn configs(&self) -> Vec<SamplerConfig> {
        let mut c = CpuRaster.configs();
        for c in &mut c {
            c.info.backend = self.name().into();
        }
        c
    }
    fn render(
        &mut self,
        config: &SamplerConfig,
        scene: &Scene,
        filter: Filter,
    ) -> Result<RenderedImage, Error> {
        // The colors of the (moved) queries, as a GPU filtering its own queries would give.
        let Some(Ok(RenderedQueries::Exact(qs))) = self.render_queries(config, scene, filter)
        else {
            unreachable!("this backend reports exact queries");
        };
        let mut img = CpuRaster.render(config, scene, filter)?;
        for (p, q) in img.pixels.iter_mut().zip(&qs) {
            if let Some(q) = q {
                *p = meshcolors::filter::sample(&scene.chain, filter, q)?;
            }
        }
        if self.wrong_color {
            let k = scene.query_pixels[scene.query_pixels.len() / 2] as usize;
            img.pixels[k].x = f32::from_bits(img.pixels[k].x.to_bits() ^ 1);
        }
        Ok(img)
    }
    fn render_queries(
        &mut self,
        _config: &SamplerConfig,
        scene: &Scene,
        _filter: Filter,
    ) -> Option<Result<RenderedQueries, Error>> {
        let mut q = own_queries(scene);
        for (p, q) in q.iter_mut().enumerate() {
            if let (Some(q), Some(f)) = (q, &scene.gbuffer.pixels[p]) {
                // Move along x by `shift_px` pixels of barycentric change.
                let (d1, d2) = (f.db_dx[0] * self.shift_px, f.db_dx[1] * self.shift_px);
                q.bary = [q.bary[0] - d1 - d2, q.bary[1] + d1, q.bary[2] + d2];
            }
        }
        Some(Ok(RenderedQueries::Exact(q)))
    }
    fn tolerance(&self, config: &SamplerConfig, filter: Filter) -> NamedTolerance {
        CpuRaster.tolerance(config, filter)
    }
}

fn render_verdicts(b: Reporting) -> Vec<(bool, String)> {
    let scenes = vec![scene::canonical("triangle-r8-checker").unwrap()];
    let mut reg = vec![Entry::Render(Box::new(b))];
    let rep = run(&scenes, &mut reg, &RunOptions::default()).unwrap();
    rep.runs
        .iter()
        .filter(|r| r.kind == RunKind::Render)
        .map(|r| (r.passed, r.message.clone()))
        .collect()
}

#[test]
fn a_rasterization_within_the_bound_passes_by_its_own_queries() {
    // A shift of a fifth of the bound changes the image (the gold diff alone fails it) but
    // is a rasterization a conformant device may have.
    let v = render_verdicts(Reporting {
        shift_px: (SHIFT_BOUND_PX / 5.0) as f32,
        wrong_color: false,
    });
    assert!(!v.is_empty());
    for (passed, msg) in &v {
        assert!(passed, "{msg}");
    }
    assert!(
        v.iter()
            .any(|(_, m)| m.contains("only where the rasterizations differ"))
    );
}

#[test]
fn a_shift_past_the_bound_or_one_wrong_bit_fails() {
    for (passed, msg) in render_verdicts(Reporting {
        shift_px: (SHIFT_BOUND_PX * 2.0) as f32,
        wrong_color: false,
    }) {
        assert!(!passed, "{msg}");
        assert!(msg.contains("pixels, bound"), "{msg}");
    }
    for (passed, msg) in render_verdicts(Reporting {
        shift_px: 0.0,
        wrong_color: true,
    }) {
        assert!(!passed, "{msg}");
        assert!(msg.contains("1 of"), "{msg}");
    }
}

/// A hardware render reported as each fragment's 4D coordinate (the corners' coordinates
/// interpolated at the scene's own barycentrics) with the colors `device` filters there: the
/// split holds the colors to the model bit for bit and maps the coordinates back to the scene's
/// barycentrics.
fn hardware_split(
    sc: &Scene,
    device: &meshcolors_cpu::TextureUnitSampler,
    model: &meshcolors_cpu::TextureUnitSampler,
    shift_px: f32,
) -> meshcolors_conformance::raster_split::RasterSplit {
    let f = Filter::Linear;
    let mut coords = vec![None; sc.gbuffer.len()];
    for (q, &p) in sc.queries.iter().zip(&sc.query_pixels) {
        let c = model.layout().corner_coords(q.face).unwrap();
        let d = sc.gbuffer.pixels[p as usize].unwrap().db_dx;
        let b = [
            q.bary[0] - (d[0] + d[1]) * shift_px,
            q.bary[1] + d[0] * shift_px,
            q.bary[2] + d[1] * shift_px,
        ];
        let coord = std::array::from_fn(|n| b[0] * c[0][n] + b[1] * c[1][n] + b[2] * c[2][n]);
        coords[p as usize] = Some(CoordQuery {
            face: q.face,
            coord,
            lod: q.lod,
        });
    }
    let mut img = vec![glam::Vec4::ZERO; sc.gbuffer.len()];
    for (c, px) in coords.iter().zip(img.iter_mut()) {
        if let Some(c) = c {
            let mut o = [glam::Vec4::ZERO];
            device.sample_coords(f, &[*c], &mut o).unwrap();
            *px = o[0];
        }
    }
    split_hardware(sc, f, model, "model", &coords, &img).unwrap()
}

#[test]
fn a_hardware_render_is_held_to_the_model_of_its_own_coordinates() {
    use meshcolors_cpu::{Fault, TextureUnitConfig, TextureUnitSampler};
    let sc = scene::canonical("icosphere-mixed").unwrap();
    let config = TextureUnitConfig::default();
    let model = TextureUnitSampler::new(&sc.chain, config).unwrap();
    let s = hardware_split(&sc, &model, &model, 0.0);
    assert_eq!(s.drawn, sc.queries.len());
    assert_eq!(s.sampling_differing, 0, "{}", s.describe());
    assert!(s.within_bounds(), "{}", s.describe());
    // Mapped back to barycentrics within f32 interpolation: far inside the bound.
    assert!(s.max_shift_px < SHIFT_BOUND_PX / 100.0, "{}", s.describe());
    // A device whose layout lacks its extra texels differs from the model somewhere.
    let faulty =
        TextureUnitSampler::with_fault(&sc.chain, config, Fault::MissingExtraTexels).unwrap();
    let s = hardware_split(&sc, &faulty, &model, 0.0);
    assert!(s.sampling_differing > 0, "{}", s.describe());
    // Coordinates moved twice the bound are not a conformant rasterization.
    let s = hardware_split(&sc, &model, &model, (2.0 * SHIFT_BOUND_PX) as f32);
    assert_eq!(s.sampling_differing, 0);
    assert!(!s.within_bounds(), "{}", s.describe());
}
