//! The GPU-test bookkeeping the workspace's test binaries share, so that every crate applies
//! the same rules CI relies on (`.ci/run`, `scripts/check-gpu-tests.sh`):
//! - [`require_gpu`]: `MESHCOLORS_REQUIRE_GPU` is `1` (every backend) or a comma-separated list
//!   of backend names; a required backend without a device fails its tests instead of skipping;
//! - [`log_gpu_test`] / [`skipped`]: one line `<outcome>\t<crate>\t<test>\t<detail>` per GPU test
//!   to the file `MESHCOLORS_GPU_TEST_LOG` names, which CI counts per device pass against
//!   `.ci/gpu-tests.expected` (a skip names the test and its reason);
//! - [`check_adapter`]: a pass meant for one device (`MESHCOLORS_EXPECT_ADAPTER`, a substring of
//!   the device description) fails if another was picked;
//! - [`SplitMix64`]: the deterministic generator the tests draw their inputs from.
//!
//! - [`cases`]: the test bodies both GPU backends run, written once.
//! - [`hostile`]: the one-triangle glTF documents the hostile-input tests take apart.
//!
//! Not published: a dev-dependency of the workspace's crates only.

use std::io::Write as _;

pub mod cases;
pub mod hostile;

/// Whether `MESHCOLORS_REQUIRE_GPU` requires `backend`: `1` (every backend) or a
/// comma-separated list naming it (as the conformance suite reads it).
pub fn require_gpu(backend: &str) -> bool {
    std::env::var("MESHCOLORS_REQUIRE_GPU")
        .is_ok_and(|v| v.trim() == "1" || v.split(',').any(|n| n.trim() == backend))
}

/// Appends `<outcome>\t<krate>\t<test>\t<detail>` to the file `MESHCOLORS_GPU_TEST_LOG` names,
/// if set. Panics (fails the test) when the file cannot be written: a log CI cannot count
/// would make the pass fail later for the wrong reason.
pub fn log_gpu_test(krate: &str, outcome: &str, test: &str, detail: &str) {
    let Some(path) = std::env::var_os("MESHCOLORS_GPU_TEST_LOG") else {
        return;
    };
    let line = format!("{outcome}\t{krate}\t{test}\t{detail}\n");
    std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(&path)
        .and_then(|mut f| f.write_all(line.as_bytes()))
        .unwrap_or_else(|e| panic!("{test}: cannot append to MESHCOLORS_GPU_TEST_LOG: {e}"));
}

/// Records and prints that `test` of `krate` was skipped, and why.
pub fn skipped(krate: &str, test: &str, reason: &str) {
    eprintln!("skipped: {test}: {reason}");
    log_gpu_test(krate, "skipped", test, reason);
}

/// Fails (panics) when `MESHCOLORS_EXPECT_ADAPTER` is set and `device` does not contain it.
pub fn check_adapter(test: &str, device: &str) {
    if let Ok(want) = std::env::var("MESHCOLORS_EXPECT_ADAPTER") {
        assert!(
            device.contains(want.as_str()),
            "{test}: the device is {device:?}, but MESHCOLORS_EXPECT_ADAPTER={want}"
        );
    }
}

/// SplitMix64: the same sequence everywhere, so a failure reproduces from its seed.
#[derive(Debug, Clone)]
pub struct SplitMix64(pub u64);

impl SplitMix64 {
    /// The next 64 bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `[0, 1)`, 24 bits.
    pub fn unit(&mut self) -> f32 {
        (self.next_u64() >> 40) as f32 / (1u64 << 24) as f32
    }

    /// Uniform in `[0, n)` (`n > 0`; modulo bias below 2^-32 for the sizes tests use).
    pub fn below(&mut self, n: u32) -> u32 {
        (self.next_u64() % u64::from(n)) as u32
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splitmix_is_the_reference_sequence() {
        // The first output of SplitMix64 seeded with 0 (Vigna's reference implementation).
        assert_eq!(SplitMix64(0).next_u64(), 0xE220_A839_7B1D_CDAF);
        let mut r = SplitMix64(7);
        for _ in 0..1000 {
            let u = r.unit();
            assert!((0.0..1.0).contains(&u));
            assert!(r.below(10) < 10);
        }
    }
}
