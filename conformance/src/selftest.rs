//! Testing the harness: deliberately wrong samplers that the diff must catch, on the exact
//! path ([`Fault`]) and on a hardware path ([`HwFault`]).

use std::sync::Arc;

use meshcolors::{
    Capabilities, Color, Error, Filter, MipChain, Query, Requirements, Sampler, SamplerInfo,
    TexelFormat,
};
use meshcolors_cpu::{TextureUnitConfig, TextureUnitSampler};

use crate::HarnessError;
use crate::backends::{
    CoreExactSampler, CpuExact, EXACT_F32, Entry, SamplerBackend, SamplerConfig, exact_capabilities,
};
use crate::model_reference::ModelReference;
use crate::runner::{Report, RunOptions, run};
use crate::scene::Scene;
use crate::tolerance::NamedTolerance;

/// A deliberate bug.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Fault {
    /// Moves every query by 1/64 of the face from `v0` towards `v1` (a barycentric offset, the
    /// kind of error a half-texel mistake makes).
    ShiftedBarycentrics,
    /// Reads one level coarser than asked (`lod + 1`): visible only where mips are read.
    LodPlusOne,
}

impl Fault {
    /// Both faults.
    pub const ALL: [Fault; 2] = [Fault::ShiftedBarycentrics, Fault::LodPlusOne];

    /// The backend name of a sampler with this fault.
    pub const fn name(self) -> &'static str {
        match self {
            Fault::ShiftedBarycentrics => "broken-shift",
            Fault::LodPlusOne => "broken-lod",
        }
    }

    fn apply(self, q: &Query) -> Query {
        match self {
            Fault::ShiftedBarycentrics => {
                let d = q.bary[0].min(1.0 / 64.0);
                Query::new(q.face, [q.bary[0] - d, q.bary[1] + d, q.bary[2]], q.lod)
            }
            Fault::LodPlusOne => Query::new(q.face, q.bary, q.lod + 1.0),
        }
    }
}

/// A backend whose samplers have a [`Fault`]; it claims the exact path's capabilities and
/// tolerance, so the suite must fail it.
#[derive(Debug, Clone, Copy)]
pub struct Broken(pub Fault);

/// A sampler that moves every query before `inner` filters it: how each fault is injected.
struct Perturbed<'a, S> {
    inner: S,
    perturb: Box<dyn Fn(&Query) -> Query + 'a>,
    info: SamplerInfo,
}

impl<S: std::fmt::Debug> std::fmt::Debug for Perturbed<'_, S> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Perturbed")
            .field("inner", &self.inner)
            .field("info", &self.info)
            .finish_non_exhaustive()
    }
}

impl<S: Sampler> Sampler for Perturbed<'_, S> {
    fn info(&self) -> SamplerInfo {
        self.info.clone()
    }

    fn capabilities(&self) -> &Capabilities {
        self.inner.capabilities()
    }

    fn sample(
        &mut self,
        filter: Filter,
        queries: &[Query],
        out: &mut [Color],
    ) -> Result<(), Error> {
        let moved: Vec<Query> = queries.iter().map(|q| (self.perturb)(q)).collect();
        self.inner.sample(filter, &moved, out)
    }
}

impl SamplerBackend for Broken {
    fn name(&self) -> &'static str {
        self.0.name()
    }

    fn probe(&self) -> Result<(), String> {
        Ok(())
    }

    fn configs(&self) -> Vec<SamplerConfig> {
        let mut c = CpuExact.configs();
        // One configuration (the exact f32 one) is enough to carry the fault.
        c.truncate(1);
        for cfg in &mut c {
            cfg.info.backend = self.name().into();
            cfg.info.detail = format!("deliberately wrong: {:?}", self.0);
            cfg.capabilities = exact_capabilities();
        }
        c
    }

    fn build<'a>(
        &self,
        config: &SamplerConfig,
        chain: &'a Arc<MipChain>,
        _requirements: &Requirements,
    ) -> Result<Box<dyn Sampler + 'a>, Error> {
        let fault = self.0;
        Ok(Box::new(Perturbed {
            inner: CoreExactSampler::new(chain),
            perturb: Box::new(move |q| fault.apply(q)),
            info: config.info.clone(),
        }))
    }

    fn tolerance(&self, _config: &SamplerConfig, _filter: Filter) -> NamedTolerance {
        EXACT_F32
    }
}

/// A deliberate bug in a hardware path: a texture unit (the CPU model, with lavapipe's rule)
/// reading the layout through a broken coordinate or level computation, as a shader bug
/// would. The backend presents itself as a GPU: hardware path, calibrated through itself, so
/// the suite has to catch it the way it would catch a real GPU's (the calibration finds no
/// rule with its bits, so every model diff fails).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum HwFault {
    /// The texel coordinate one sub-texel step (1/256 texel of the finest level) off along
    /// the face's first edge: a weight one step off.
    WeightStep,
    /// The texel coordinate one texel of the finest level off (`u_l` one texel off).
    TexelOff,
    /// The mip blend a quarter level off (`lod + 0.25`): a wrong trilinear `t` and a level
    /// switch a quarter level early.
    MipBlend,
    /// The correction texels beyond the diagonals (and the duplicated edge and vertex
    /// texels) never written: they read zero ([`meshcolors_cpu::Fault::MissingExtraTexels`]).
    MissingCorrection,
    /// Every lookup in the next layer of the texture ([`meshcolors_cpu::Fault::WrongPage`]),
    /// on a device whose texture limit of 64 texels splits a large layout into pages (the
    /// icosphere's; a scene of one page cannot show it).
    WrongPage,
}

impl HwFault {
    /// Every hardware fault.
    pub const ALL: [HwFault; 5] = [
        HwFault::WeightStep,
        HwFault::TexelOff,
        HwFault::MipBlend,
        HwFault::MissingCorrection,
        HwFault::WrongPage,
    ];

    /// The backend name of a hardware path with this fault.
    pub const fn name(self) -> &'static str {
        match self {
            HwFault::WeightStep => "broken-hw-weight",
            HwFault::TexelOff => "broken-hw-texel",
            HwFault::MipBlend => "broken-hw-blend",
            HwFault::MissingCorrection => "broken-hw-correction",
            HwFault::WrongPage => "broken-hw-page",
        }
    }

    fn apply(self, chain: &MipChain, q: &Query) -> Query {
        let r = chain.resolution(q.face.min(chain.topology().face_count().saturating_sub(1)));
        let step = |texels: f32| {
            let d = (texels / r.get() as f32).min(q.bary[0]);
            Query::new(q.face, [q.bary[0] - d, q.bary[1] + d, q.bary[2]], q.lod)
        };
        match self {
            HwFault::WeightStep => step(1.0 / 256.0),
            HwFault::TexelOff => step(1.0),
            HwFault::MipBlend => Query::new(q.face, q.bary, q.lod + 0.25),
            // In the texture unit, not the queries.
            HwFault::MissingCorrection | HwFault::WrongPage => *q,
        }
    }
}

/// A fake GPU hardware path: the CPU texture unit ([`TextureUnitConfig::default`] layout on
/// `Rgba8Unorm`, lavapipe's rule) with `Some` fault, or without one as the reference that must
/// pass (calibrated bit-exact to itself).
#[derive(Debug, Clone, Copy)]
pub struct FakeHardware(pub Option<HwFault>);

impl FakeHardware {
    /// The fake device's texture unit: the default layout, with a texture limit of 64 texels
    /// for [`HwFault::WrongPage`] (so that there is another page to read; every canonical
    /// scene's faces still fit).
    fn unit(fault: Option<HwFault>) -> TextureUnitConfig {
        let max_dimension = if fault == Some(HwFault::WrongPage) {
            64
        } else {
            meshcolors::LayoutOptions::default().max_dimension
        };
        TextureUnitConfig {
            layout: meshcolors::LayoutOptions {
                format: TexelFormat::Rgba8Unorm,
                max_dimension,
                ..meshcolors::LayoutOptions::default()
            },
            ..TextureUnitConfig::default()
        }
    }

    /// The name of the reference (no fault).
    pub const REFERENCE: &'static str = "fake-hw";
}

/// The fake GPU's sampler: the texture unit, its queries moved by the fault (if any).
fn fake_hw_sampler<'a>(
    chain: &'a MipChain,
    fault: Option<HwFault>,
    info: SamplerInfo,
) -> Result<Perturbed<'a, TextureUnitSampler>, Error> {
    let unit = FakeHardware::unit(fault);
    let inner = match fault {
        Some(HwFault::MissingCorrection) => {
            TextureUnitSampler::with_fault(chain, unit, meshcolors_cpu::Fault::MissingExtraTexels)?
        }
        Some(HwFault::WrongPage) => {
            TextureUnitSampler::with_fault(chain, unit, meshcolors_cpu::Fault::WrongPage)?
        }
        _ => TextureUnitSampler::new(chain, unit)?,
    };
    Ok(Perturbed {
        inner,
        perturb: Box::new(move |q| fault.map_or(*q, |f| f.apply(chain, q))),
        info,
    })
}

impl SamplerBackend for FakeHardware {
    fn name(&self) -> &'static str {
        self.0.map_or(Self::REFERENCE, HwFault::name)
    }

    fn probe(&self) -> Result<(), String> {
        Ok(())
    }

    fn configs(&self) -> Vec<SamplerConfig> {
        let c = Self::unit(self.0);
        vec![SamplerConfig {
            info: SamplerInfo {
                backend: self.name().into(),
                path: meshcolors::Path::Hardware,
                format: Some(TexelFormat::Rgba8Unorm),
                detail: c.name(),
            },
            capabilities: TextureUnitSampler::capabilities_for(&c),
        }]
    }

    fn build<'a>(
        &self,
        config: &SamplerConfig,
        chain: &'a Arc<MipChain>,
        _requirements: &Requirements,
    ) -> Result<Box<dyn Sampler + 'a>, Error> {
        Ok(Box::new(fake_hw_sampler(
            chain,
            self.0,
            config.info.clone(),
        )?))
    }

    /// The plain texture unit's gold tolerance: the fault must be caught by the model diff,
    /// which is the tight check of a hardware path.
    fn tolerance(&self, config: &SamplerConfig, filter: Filter) -> NamedTolerance {
        crate::cpu_texture_unit::backends()[0].tolerance(config, filter)
    }

    fn scene_tolerance(
        &self,
        config: &SamplerConfig,
        filter: Filter,
        scene: &Scene,
    ) -> NamedTolerance {
        crate::cpu_texture_unit::backends()[0].scene_tolerance(config, filter, scene)
    }

    fn model_reference(&self, config: &SamplerConfig) -> Option<ModelReference> {
        let c = Self::unit(self.0);
        let fault = self.0;
        let info = config.info.clone();
        let mut device = |chain: &MipChain, f: Filter, q: &[Query], out: &mut [Color]| {
            fake_hw_sampler(chain, fault, info.clone())?.sample(f, q, out)
        };
        crate::model_reference::for_gpu(
            config,
            c.layout.packing,
            c.layout.placement,
            c.layout.unorm,
            self.name(),
            &mut device,
        )
    }
}

/// What the self-test found.
#[derive(Debug, Clone, PartialEq)]
pub struct SelfTest {
    /// The full report (the reference backends and every broken one).
    pub report: Report,
    /// Per fault: its backend name, failed runs, all runs.
    pub detected: Vec<(String, usize, usize)>,
    /// Whether the references passed every run and every fault failed at least one.
    pub passed: bool,
}

/// Runs the reference exact backend and one broken backend per [`Fault`], and the reference
/// fake hardware path and one broken one per [`HwFault`], on `scenes`.
pub fn self_test(scenes: &[Scene], opts: &RunOptions) -> Result<SelfTest, HarnessError> {
    let mut reg = vec![
        Entry::Sampler(Box::new(CpuExact)),
        Entry::Sampler(Box::new(FakeHardware(None))),
    ];
    reg.extend(
        Fault::ALL
            .iter()
            .map(|&f| Entry::Sampler(Box::new(Broken(f)) as Box<dyn SamplerBackend>)),
    );
    reg.extend(
        HwFault::ALL
            .iter()
            .map(|&f| Entry::Sampler(Box::new(FakeHardware(Some(f))) as Box<dyn SamplerBackend>)),
    );
    let opts = RunOptions {
        backend: None,
        ..opts.clone()
    };
    let report = run(scenes, &mut reg, &opts)?;
    let reference_ok = report
        .runs
        .iter()
        .filter(|r| r.backend == CpuExact.name() || r.backend == FakeHardware::REFERENCE)
        .all(|r| r.passed);
    let names = Fault::ALL
        .iter()
        .map(|f| f.name())
        .chain(HwFault::ALL.iter().map(|f| f.name()));
    let detected: Vec<(String, usize, usize)> = names
        .map(|name| {
            let runs: Vec<_> = report.runs.iter().filter(|r| r.backend == name).collect();
            let failed = runs.iter().filter(|r| !r.passed).count();
            (name.to_string(), failed, runs.len())
        })
        .collect();
    let passed = reference_ok && detected.iter().all(|&(_, failed, _)| failed > 0);
    Ok(SelfTest {
        report,
        detected,
        passed,
    })
}
