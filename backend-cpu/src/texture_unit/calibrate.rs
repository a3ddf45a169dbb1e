//! Calibration: which texture-unit rule a device follows, measured through the device itself.
//!
//! A GPU's filter unit is not documented to the bit (Vulkan reports `subTexelPrecisionBits`,
//! nothing about rounding, lerp order or fused operations; GL reports nothing at all), so the
//! model a hardware path is compared with must be *found*, never assumed from a name.
//! [`calibrate`] samples a calibration mesh through the device (the caller's closure runs the
//! device's hardware path with the layout it was given) at probe queries chosen to expose each
//! part of the rule, and the same queries through every modelled candidate
//! ([`candidates`]: each [`WeightRule`] at each plausible sub-texel precision); the candidate
//! that gives the device's bits for every probe is the device's rule.
//!
//! # Probes
//! A grid of 8 faces at `R` 1, 4 and 8 (mixed, so edge and vertex samples are read at several
//! levels), colors from a fixed generator over `[0, 1]` (every texel of an 8-bit format
//! distinct from its neighbours, so that a weight one step off changes the result), and, for
//! nearest, linear and trilinear:
//! - a sweep of 4096 points across one face's texels along a line that is irrational in texel
//!   units (every sub-texel fraction, at the finest level and at level 1): sub-texel bits and
//!   weight rounding;
//! - points exactly between texel centres and on lattice points (ties of nearest and of the
//!   weight rounding);
//! - 2048 random queries with random levels of detail, a fifth on edges or vertices (the
//!   corrected diagonal texels, the duplicated edges, level selection, the trilinear blend).
//!
//! # Result
//! [`Calibration::config`] is the first candidate with no differing probe, in [`candidates`]
//! order (the device's reported precision first). When none matches, it is the one with the
//! fewest differing probes (then the smallest largest difference), with `matched == false`:
//! the device follows a rule the model does not have, and a comparison with it can hold only
//! to [`Calibration::max_diff`], which the report must say.

use meshcolors::{
    Color, Error, Filter, FilterPrecision, LayoutOptions, MeshColors, MipChain, Query, Resolution,
    Sampler, Topology,
};

use super::{TextureUnitConfig, TextureUnitSampler, TrilinearMode, WeightRule};

/// A device's sampling of its hardware path, as [`calibrate`] calls it: `(chain, filter,
/// queries, out)`, one color per query, the sampler built with the layout [`calibrate`] was
/// given and with mips.
pub type DeviceSampling<'a> =
    dyn FnMut(&MipChain, Filter, &[Query], &mut [Color]) -> Result<(), Error> + 'a;

/// What [`calibrate`] found.
#[derive(Debug, Clone, PartialEq)]
pub struct Calibration {
    /// The modelled configuration that reproduces the device best (exactly when `matched`).
    pub config: TextureUnitConfig,
    /// Whether every probe of every filter gave the device's bits.
    pub matched: bool,
    /// Probes (queries, all filters together) whose result differs from the device's.
    pub mismatches: usize,
    /// Probes run per candidate (all filters together).
    pub probes: usize,
    /// The largest absolute difference of a channel between `config` and the device.
    pub max_diff: f32,
    /// Candidates tried.
    pub tried: usize,
}

impl Calibration {
    /// One line for reports: the rule and how well it matched.
    pub fn describe(&self) -> String {
        let rule = format!(
            "{} weights, {} sub-texel bits",
            self.config.weights.name(),
            self.config.precision.sub_texel_bits
        );
        if self.matched {
            format!(
                "{rule}: bit-exact on all {} probes ({} candidates tried)",
                self.probes, self.tried
            )
        } else {
            format!(
                "no modelled rule matches: closest {rule}, {} of {} probes differ, by up to {:e}",
                self.mismatches, self.probes, self.max_diff
            )
        }
    }
}

/// Sub-texel precisions tried, after the device's reported one: Vulkan requires at least 4,
/// D3D and desktop GPUs report 8.
const SUB_TEXEL_BITS: [u8; 7] = [8, 4, 6, 9, 10, 12, 16];

/// The configurations [`calibrate`] tries for a hardware path laid out with `layout`, in
/// order: [`WeightRule::Lavapipe`] at the `reported` precision and then at every other
/// plausible sub-texel precision, the same for [`WeightRule::FixedPoint`], then
/// [`WeightRule::SwiftShader`] once,
/// at the reported precision (its `f32` weights are not quantised, so the sub-texel bits do
/// not change its results and one candidate stands for all). Trilinear is always
/// [`TrilinearMode::TwoLookups`] (the GPU shaders blend two lookups in `f32`), so the mipmap
/// bits are not probed and are kept as reported.
pub fn candidates(layout: LayoutOptions, reported: FilterPrecision) -> Vec<TextureUnitConfig> {
    let mut bits = vec![reported.sub_texel_bits];
    bits.extend(
        SUB_TEXEL_BITS
            .iter()
            .filter(|&&b| b != reported.sub_texel_bits),
    );
    let mut out = Vec::new();
    for weights in [WeightRule::Lavapipe, WeightRule::FixedPoint] {
        for &sub_texel_bits in &bits {
            out.push(TextureUnitConfig {
                layout,
                trilinear: TrilinearMode::TwoLookups,
                precision: FilterPrecision {
                    sub_texel_bits,
                    mipmap_bits: reported.mipmap_bits,
                },
                weights,
            });
        }
    }
    out.push(TextureUnitConfig {
        layout,
        trilinear: TrilinearMode::TwoLookups,
        precision: reported,
        weights: WeightRule::SwiftShader,
    });
    out
}

/// The calibration mesh and its mip chain ([module docs](self)).
pub fn probe_chain() -> Result<MipChain, Error> {
    // A 2 x 2 grid of quads.
    let n = 2u32;
    let id = |x: u32, y: u32| y * (n + 1) + x;
    let mut tris = Vec::new();
    for y in 0..n {
        for x in 0..n {
            tris.push([id(x, y), id(x + 1, y), id(x, y + 1)]);
            tris.push([id(x + 1, y + 1), id(x, y + 1), id(x + 1, y)]);
        }
    }
    let topo = Topology::from_triangles(&tris, (n + 1) * (n + 1))?;
    let res: Vec<Resolution> = [8, 4, 1, 8, 4, 8, 1, 4]
        .iter()
        .map(|&r| Resolution::new(r))
        .collect::<Result<_, _>>()?;
    let pos: Vec<glam::Vec3> = (0..=n)
        .flat_map(|y| (0..=n).map(move |x| glam::Vec3::new(x as f32, y as f32, 0.0)))
        .collect();
    // Each stored sample gets colors from a generator seeded by its position, so a sample that
    // faces share has one color, and neighbouring texels differ.
    let colors = MeshColors::from_fn(topo, &res, &pos, |s| {
        let p = s.position;
        let mut rng =
            SplitMix(0x0ca1_1b4a_7e00_0001 ^ p.x.to_bits() ^ p.y.to_bits().rotate_left(21));
        Color::new(rng.unit(), rng.unit(), rng.unit(), rng.unit())
    })?;
    MipChain::try_build(&colors)
}

/// The probe queries ([module docs](self)) over `faces` faces.
pub fn probe_queries(faces: u32) -> Vec<Query> {
    let mut q = Vec::new();
    // A sweep across face 0 (R = 8) at level 0 and level 1, along a line whose slope is
    // irrational in texel units so every sub-texel fraction is visited.
    for level in [0.0f32, 1.0] {
        for k in 0..2048u32 {
            let t = (k as f32 + 0.5) / 2048.0;
            let b1 = 0.05 + 0.6 * t;
            let b2 = 0.05 + 0.3 * (t * core::f32::consts::SQRT_2).fract();
            q.push(Query::new(0, [1.0 - b1 - b2, b1, b2], level));
        }
    }
    // Midpoints between lattice points and the lattice points themselves (ties).
    for f in 0..faces {
        for j in 0..=16u32 {
            for i in 0..=16 - j {
                let (b1, b2) = (i as f32 / 16.0, j as f32 / 16.0);
                q.push(Query::new(f, [1.0 - b1 - b2, b1, b2], 0.0));
            }
        }
    }
    let mut rng = SplitMix(0x0ca1_1b4a_7e00_0002);
    for k in 0..2048u32 {
        let face = rng.below(faces);
        let mut b = [rng.unit(), rng.unit(), rng.unit()];
        match k % 5 {
            0 => {
                b = [0.0; 3];
                b[rng.below(3) as usize] = 1.0;
            }
            1 => {
                let t = rng.unit();
                let z = rng.below(3) as usize;
                b[z] = 0.0;
                b[(z + 1) % 3] = t;
                b[(z + 2) % 3] = 1.0 - t;
            }
            _ => {
                let s = b[0] + b[1] + b[2];
                b = b.map(|x| x / s);
            }
        }
        q.push(Query::new(face, b, -1.0 + 5.0 * rng.unit()));
    }
    q
}

/// Finds the modelled rule of a device ([module docs](self)). `device` samples a chain through
/// the device's hardware path, built with `layout` (its packing, placement, format, UNORM
/// strategy and texture size limit) and with mips, writing one color per query; `reported`
/// is the precision the device reports (or the default where it reports none, as on GL).
///
/// Errors: those of `device` and of building the probe chain or a model (a layout the model
/// cannot build for these options).
pub fn calibrate(
    layout: LayoutOptions,
    reported: FilterPrecision,
    device: &mut DeviceSampling<'_>,
) -> Result<Calibration, Error> {
    let chain = probe_chain()?;
    let queries = probe_queries(chain.topology().face_count());
    let filters = [Filter::Nearest, Filter::Linear, Filter::Trilinear];
    let mut seen = Vec::with_capacity(filters.len());
    for f in filters {
        let mut out = vec![Color::ZERO; queries.len()];
        device(&chain, f, &queries, &mut out)?;
        seen.push(out);
    }
    let probes = queries.len() * filters.len();
    let mut best: Option<Calibration> = None;
    let all = candidates(layout, reported);
    let tried = all.len();
    let mut model_out = vec![Color::ZERO; queries.len()];
    for config in all {
        let mut model = TextureUnitSampler::new(&chain, config)?;
        let (mut mismatches, mut max_diff) = (0usize, 0.0f32);
        for (f, dev) in filters.iter().zip(&seen) {
            model.sample(*f, &queries, &mut model_out)?;
            for (a, b) in model_out.iter().zip(dev) {
                if a.to_array().map(f32::to_bits) != b.to_array().map(f32::to_bits) {
                    mismatches += 1;
                    max_diff = max_diff.max((*a - *b).abs().max_element());
                }
            }
        }
        let c = Calibration {
            config,
            matched: mismatches == 0,
            mismatches,
            probes,
            max_diff,
            tried,
        };
        if c.matched {
            return Ok(c);
        }
        let better = best.as_ref().is_none_or(|b| {
            c.mismatches < b.mismatches || (c.mismatches == b.mismatches && c.max_diff < b.max_diff)
        });
        if better {
            best = Some(c);
        }
    }
    // `candidates` is never empty.
    best.ok_or_else(|| Error::Unsupported("no texture-unit candidate to calibrate".into()))
}

/// SplitMix64: the same probes everywhere.
struct SplitMix(u64);

impl SplitMix {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in `[0, 1)`, 24 bits.
    fn unit(&mut self) -> f32 {
        (self.next() >> 40) as f32 / (1u64 << 24) as f32
    }
    fn below(&mut self, n: u32) -> u32 {
        (self.next() % u64::from(n)) as u32
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use meshcolors::TexelFormat;

    fn layout(format: TexelFormat) -> LayoutOptions {
        LayoutOptions {
            format,
            ..LayoutOptions::default()
        }
    }

    /// A device that is the model under `config`, perturbed by `perturb`.
    fn modelled(
        config: TextureUnitConfig,
        perturb: fn(usize, Color) -> Color,
    ) -> impl FnMut(&MipChain, Filter, &[Query], &mut [Color]) -> Result<(), Error> {
        move |chain, f, q, out| {
            TextureUnitSampler::new(chain, config)?.sample(f, q, out)?;
            for (k, c) in out.iter_mut().enumerate() {
                *c = perturb(k, *c);
            }
            Ok(())
        }
    }

    #[test]
    fn every_unorm_candidate_is_told_apart_and_found() {
        let reported = FilterPrecision::default();
        for truth in candidates(layout(TexelFormat::Rgba8Unorm), reported) {
            let mut dev = modelled(truth, |_, c| c);
            let c = calibrate(layout(TexelFormat::Rgba8Unorm), reported, &mut dev).unwrap();
            assert!(c.matched, "{}: {}", truth.name(), c.describe());
            // The probes separate every UNORM candidate, so the one found is the truth.
            assert_eq!(
                c.config,
                truth,
                "found {} for {}",
                c.config.name(),
                truth.name()
            );
        }
    }

    #[test]
    fn float_formats_find_a_rule_with_the_devices_bits() {
        let reported = FilterPrecision::default();
        for format in [TexelFormat::Rgba16Float, TexelFormat::Rgba32Float] {
            for truth in candidates(layout(format), reported) {
                let mut dev = modelled(truth, |_, c| c);
                let c = calibrate(layout(format), reported, &mut dev).unwrap();
                // lavapipe's rule uses f32 weights on float formats, whatever the sub-texel
                // bits, so candidates can coincide: the one found must give the same bits.
                assert!(c.matched, "{}: {}", truth.name(), c.describe());
                assert_eq!(c.config.weights, truth.weights, "{}", truth.name());
            }
        }
    }

    #[test]
    fn a_device_one_bit_off_matches_no_rule() {
        let reported = FilterPrecision::default();
        let truth = candidates(layout(TexelFormat::Rgba8Unorm), reported)[0];
        // One probe in 97 a last-bit step off in red: no modelled rule gives that.
        let mut dev = modelled(truth, |k, c| {
            if k % 97 == 3 {
                Color::new(f32::from_bits(c.x.to_bits() ^ 1), c.y, c.z, c.w)
            } else {
                c
            }
        });
        let c = calibrate(layout(TexelFormat::Rgba8Unorm), reported, &mut dev).unwrap();
        assert!(!c.matched);
        assert_eq!(c.config, truth, "the closest rule is the unperturbed one");
        assert!(c.mismatches > 0 && c.max_diff > 0.0 && c.max_diff < 1e-6);
        assert!(c.describe().contains("no modelled rule matches"));
    }
}
