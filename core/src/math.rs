//! Float functions that are the same bits on every platform.
//!
//! `floor`, `log2` and `sqrt` are taken from `libm` whether or not `std` is enabled: the CPU
//! reference must be deterministic across platforms, and `std`'s versions may call the
//! platform's C library. Only `+ - * /` and these functions are used by the filtering math.

/// Largest integer not greater than `x`.
#[inline]
pub fn floor(x: f32) -> f32 {
    libm::floorf(x)
}

/// Largest integer not greater than `x`, in `f64`.
#[inline]
pub fn floor64(x: f64) -> f64 {
    libm::floor(x)
}

/// Base-2 logarithm.
#[inline]
pub fn log2(x: f32) -> f32 {
    libm::log2f(x)
}

/// Square root (correctly rounded, as IEEE-754 requires).
#[inline]
pub fn sqrt(x: f32) -> f32 {
    libm::sqrtf(x)
}
