//! The exact path's dense lattice: every face's whole lattice for each stored level.

use alloc::vec::Vec;

use meshcolors::{Error, MipChain};

use crate::*;

/// Colors of level `k` of one face in the dense layout.
fn dense_level_len(k: u8) -> u64 {
    let r = 1u64 << k;
    (r + 1) * (r + 2) / 2
}

/// Colors of the dense layout of `chain` (all levels when `mips`, else each face's finest),
/// counted without building it, for the size checks.
pub fn dense_len(chain: &MipChain, mips: bool) -> u64 {
    (0..chain.topology().face_count())
        .map(|f| {
            let kf = chain.face_level(f);
            let first = if mips { 0 } else { kf };
            (first..=kf).map(dense_level_len).sum::<u64>()
        })
        .sum()
}

/// The exact path's buffers: the dense colors and the face table.
#[derive(Debug, Clone, PartialEq)]
pub struct DenseLattice {
    /// Every face's levels, coarsest first, each row by row in `j`, `i` fastest.
    pub colors: Vec<[f32; 4]>,
    /// One entry per face.
    pub faces: Vec<FaceEntry>,
}

impl DenseLattice {
    /// [`DenseLattice::build`] after checking the two buffers' sizes against a device's
    /// `limits` (each bound whole as a storage buffer), before building anything: what every
    /// GPU upload of the exact path does.
    ///
    /// Errors: [`Error::TooLarge`] naming the buffer over a limit, and those of
    /// [`DenseLattice::build`].
    pub fn build_within(
        chain: &MipChain,
        mips: bool,
        limits: &crate::device::DeviceLimits,
    ) -> Result<Self, Error> {
        let color_bytes = dense_len(chain, mips).saturating_mul(COLOR_BYTES);
        limits.check_buffer("dense mesh-color buffer (bytes)", color_bytes, true)?;
        let face_bytes = u64::from(chain.topology().face_count()) * COLOR_BYTES;
        limits.check_buffer("face table (bytes)", face_bytes, true)?;
        // Indices are u32 in the shader; the binding limit (at most 4 GiB) keeps n * 16 in
        // range, but a device could report a larger one: `build` refuses more than u32::MAX.
        DenseLattice::build(chain, mips)
    }

    /// Builds the dense layout of `chain`: all levels when `mips`, else each face's finest.
    ///
    /// Errors: [`Error::TooLarge`] when the colors do not fit the shader's `u32` indices, or
    /// their bytes (16 per color and per face) exceed the topology's
    /// [`Limits`](meshcolors::Limits), both checked before allocating; [`Error::Backend`] when the
    /// allocator refuses memory under the limit. A GPU upload calls
    /// [`DenseLattice::build_within`], which checks the device's limits first.
    pub fn build(chain: &MipChain, mips: bool) -> Result<Self, Error> {
        let n = dense_len(chain, mips);
        if n > u64::from(u32::MAX) {
            return Err(Error::TooLarge {
                what: "dense mesh-color count",
                size: n,
                limit: u64::from(u32::MAX),
            });
        }
        const WHAT: &str = "dense lattice (bytes)";
        let faces = chain.topology().face_count();
        let limits = chain.topology().limits();
        limits.check(WHAT, n + u64::from(faces), COLOR_BYTES)?;
        let mut colors: Vec<[f32; 4]> = limits.vec_with_capacity(WHAT, n)?;
        let mut table = limits.vec_with_capacity(WHAT, u64::from(faces))?;
        for f in 0..faces {
            let kf = chain.face_level(f);
            let first = if mips { 0 } else { kf };
            // `n <= u32::MAX` (checked above), so every base fits.
            table.push(FaceEntry {
                base: colors.len() as u32,
                level: u32::from(kf),
                first: u32::from(first),
                pad: 0,
            });
            for k in first..=kf {
                let r = 1u32 << k;
                for j in 0..=r {
                    for i in 0..=r - j {
                        colors.push(chain.point(f, k, i, j).to_array());
                    }
                }
            }
        }
        Ok(DenseLattice {
            colors,
            faces: table,
        })
    }

    /// Bytes of both buffers.
    pub fn bytes(&self) -> u64 {
        (self.colors.len() as u64 + self.faces.len() as u64) * COLOR_BYTES
    }
}
