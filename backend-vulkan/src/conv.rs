//! Conversions between Vulkan results and formats and the crate's types.

use ash::vk;
use meshcolors::Error;

/// The typed error of a failed Vulkan call `what`.
///
/// Out-of-memory results keep their name in the message so that a caller can tell them from a
/// lost device; everything here is something a caller cannot foresee, hence [`Error::Backend`].
pub(crate) fn vk_err(r: vk::Result, what: &str) -> Error {
    let kind = match r {
        vk::Result::ERROR_OUT_OF_DEVICE_MEMORY => "out of device memory",
        vk::Result::ERROR_OUT_OF_HOST_MEMORY => "out of host memory",
        vk::Result::ERROR_DEVICE_LOST => "device lost",
        vk::Result::ERROR_FEATURE_NOT_PRESENT => "feature not present",
        vk::Result::ERROR_FORMAT_NOT_SUPPORTED => "format not supported",
        vk::Result::ERROR_TOO_MANY_OBJECTS => "too many objects",
        _ => "failed",
    };
    Error::Backend(format!("{what}: {kind} ({r:?})"))
}

/// `r` as a typed error.
pub(crate) fn vk_result<T>(r: Result<T, vk::Result>, what: &str) -> Result<T, Error> {
    r.map_err(|e| vk_err(e, what))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn results_keep_their_kind() {
        let e = vk_err(vk::Result::ERROR_OUT_OF_DEVICE_MEMORY, "vkAllocateMemory");
        assert_eq!(
            e,
            Error::Backend(
                "vkAllocateMemory: out of device memory (ERROR_OUT_OF_DEVICE_MEMORY)".into()
            )
        );
        let e = vk_err(vk::Result::ERROR_DEVICE_LOST, "vkQueueSubmit");
        assert!(matches!(e, Error::Backend(ref m) if m.contains("device lost")));
        assert!(vk_result(Ok::<u8, vk::Result>(3), "x").is_ok());
    }
}
