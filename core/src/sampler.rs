//! The backend contract.

use alloc::string::String;

use crate::{Capabilities, Color, Error, Filter, Query, TexelFormat, Topology};

/// How a sampler filters.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Path {
    /// Software filtering of the shared storage, exact up to the arithmetic's precision.
    Exact,
    /// The 2D texture layout filtered by (a model of) texture hardware.
    Hardware,
}

impl Path {
    /// `"exact"` or `"hardware"`.
    pub const fn name(self) -> &'static str {
        match self {
            Path::Exact => "exact",
            Path::Hardware => "hardware",
        }
    }
}

/// Who a sampler is, for reports.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SamplerInfo {
    /// The backend: `"cpu"`, `"wgpu"`, `"vulkan"`, ...
    pub backend: String,
    /// The path.
    pub path: Path,
    /// The texel format of a hardware path.
    pub format: Option<TexelFormat>,
    /// Anything else that tells two configurations apart (precision, mode, device name).
    pub detail: String,
}

/// Filters batches of [`Query`]s over one mesh's colors.
///
/// # Contract
/// - `out[n]` is the color of `queries[n]` filtered with `filter`, following
///   [`crate::filter`] (the exact path) or the layout's texture model (the hardware path).
///   Every backend computing the same path and format aims at the same result; the
///   conformance suite measures how close each gets and holds it to a declared tolerance.
/// - Errors, not panics: [`Error::OutputLength`] when `out.len() != queries.len()`,
///   [`Error::InvalidQuery`] (with the index of the first bad query) before any work is done,
///   [`Error::Unsupported`] for a filter not in [`Capabilities::filters`], and
///   [`Error::Backend`] for failures a caller cannot foresee (device lost, out of memory).
/// - A backend that cannot build a sampler for a mesh (too large, missing feature) fails at
///   construction, not here.
pub trait Sampler {
    /// Who this sampler is.
    fn info(&self) -> SamplerInfo;
    /// What it can do.
    fn capabilities(&self) -> &Capabilities;
    /// Filters `queries` into `out`.
    fn sample(&mut self, filter: Filter, queries: &[Query], out: &mut [Color])
    -> Result<(), Error>;
}

/// The checks every [`Sampler::sample`] starts with: output length, filter support, and
/// [`Query::validate`] on every query.
pub fn validate_batch(
    topology: &Topology,
    capabilities: &Capabilities,
    filter: Filter,
    queries: &[Query],
    out: &[Color],
) -> Result<(), Error> {
    if out.len() != queries.len() {
        return Err(Error::OutputLength {
            expected: queries.len(),
            actual: out.len(),
        });
    }
    if !capabilities.filters.contains(filter) {
        return Err(Error::Unsupported(alloc::format!(
            "filter {}",
            filter.name()
        )));
    }
    for (n, q) in queries.iter().enumerate() {
        q.validate(n, topology)?;
    }
    Ok(())
}
