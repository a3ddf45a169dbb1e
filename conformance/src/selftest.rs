//! Testing the harness: deliberately wrong samplers that the diff must catch.

use std::sync::Arc;

use meshcolors::{
    Capabilities, Color, Error, Filter, MipChain, Query, Requirements, Sampler, SamplerInfo,
};

use crate::HarnessError;
use crate::backends::{
    CoreExactSampler, CpuExact, EXACT_F32, Entry, SamplerBackend, SamplerConfig, exact_capabilities,
};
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

#[derive(Debug)]
struct BrokenSampler<'a> {
    inner: CoreExactSampler<'a>,
    fault: Fault,
    info: SamplerInfo,
}

impl Sampler for BrokenSampler<'_> {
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
        let moved: Vec<Query> = queries.iter().map(|q| self.fault.apply(q)).collect();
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
        Ok(Box::new(BrokenSampler {
            inner: CoreExactSampler::new(chain),
            fault: self.0,
            info: config.info.clone(),
        }))
    }

    fn tolerance(&self, _config: &SamplerConfig, _filter: Filter) -> NamedTolerance {
        EXACT_F32
    }
}

/// What the self-test found.
#[derive(Debug, Clone, PartialEq)]
pub struct SelfTest {
    /// The full report (the reference backend and every broken one).
    pub report: Report,
    /// Per fault: its backend name, failed runs, all runs.
    pub detected: Vec<(String, usize, usize)>,
    /// Whether the reference passed every run and every fault failed at least one.
    pub passed: bool,
}

/// Runs the reference exact backend and one broken backend per [`Fault`] on `scenes`.
pub fn self_test(scenes: &[Scene], opts: &RunOptions) -> Result<SelfTest, HarnessError> {
    let mut reg = vec![Entry::Sampler(Box::new(CpuExact))];
    reg.extend(
        Fault::ALL
            .iter()
            .map(|&f| Entry::Sampler(Box::new(Broken(f)) as Box<dyn SamplerBackend>)),
    );
    let opts = RunOptions {
        backend: None,
        ..opts.clone()
    };
    let report = run(scenes, &mut reg, &opts)?;
    let reference_ok = report
        .runs
        .iter()
        .filter(|r| r.backend == CpuExact.name())
        .all(|r| r.passed);
    let detected: Vec<(String, usize, usize)> = Fault::ALL
        .iter()
        .map(|f| {
            let runs: Vec<_> = report
                .runs
                .iter()
                .filter(|r| r.backend == f.name())
                .collect();
            let failed = runs.iter().filter(|r| !r.passed).count();
            (f.name().to_string(), failed, runs.len())
        })
        .collect();
    let passed = reference_ok && detected.iter().all(|&(_, failed, _)| failed > 0);
    Ok(SelfTest {
        report,
        detected,
        passed,
    })
}
