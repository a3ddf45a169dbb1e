//! The gold reference and the cpu backend's configurations.

use glam::DVec4;
use meshcolors::Color;
use meshcolors_conformance::backends::{CpuExact, SamplerBackend, core_gold, gold};
use meshcolors_conformance::scene;

#[test]
fn gold_is_bit_identical_to_the_core_definition_on_every_scene() {
    for sc in scene::all_canonical().unwrap() {
        let mut g = gold(&sc.chain, &sc.requirements).unwrap();
        let mut c = core_gold(&sc.chain);
        for f in sc.filters() {
            let mut a = vec![DVec4::ZERO; sc.queries.len()];
            let mut b = a.clone();
            g.sample_f64(f, &sc.queries, &mut a).unwrap();
            c.sample_f64(f, &sc.queries, &mut b).unwrap();
            let same = a
                .iter()
                .zip(&b)
                .all(|(x, y)| x.to_array().map(f64::to_bits) == y.to_array().map(f64::to_bits));
            assert!(same, "{} {}", sc.name, f.name());
        }
    }
}

#[test]
fn cpu_configurations_agree_bit_for_bit_where_they_should() {
    let sc = scene::canonical("icosphere-mixed").unwrap();
    let configs = CpuExact.configs();
    assert_eq!(configs.len(), 3);
    let mut outs = Vec::new();
    for c in &configs {
        assert!(c.capabilities.check(&sc.requirements).is_ok());
        let mut s = CpuExact.build(c, &sc.chain, &sc.requirements).unwrap();
        // The sampler's own detail names its threading, as the configuration does.
        let threads = if c.info.detail.contains("sequential") {
            "sequential"
        } else {
            "parallel"
        };
        assert!(s.info().detail.contains(threads), "{}", s.info().detail);
        let mut out = vec![Color::ZERO; sc.queries.len()];
        s.sample(meshcolors::Filter::Trilinear, &sc.queries, &mut out)
            .unwrap();
        outs.push(out);
    }
    let bits = |v: &[Color]| -> Vec<[u32; 4]> {
        v.iter().map(|c| c.to_array().map(f32::to_bits)).collect()
    };
    // Parallel and sequential: the same bits (the CPU reference's determinism contract).
    assert_eq!(bits(&outs[0]), bits(&outs[1]));
    // The gold rounded to f32 differs from the f32 filter somewhere (else one of them would
    // not be measuring anything).
    assert_ne!(bits(&outs[0]), bits(&outs[2]));
}
