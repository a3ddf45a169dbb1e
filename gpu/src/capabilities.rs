//! What each GPU path can do on a device with given limits.

use alloc::vec;
use alloc::vec::Vec;

use meshcolors::{Capabilities, FilterSet, Resolution};
use meshcolors::{FilterPrecision, TexelFormat};

use crate::*;

/// What the exact path can do when a storage binding holds `max_binding` bytes.
pub fn software_capabilities(max_binding: u64, mips: bool) -> Capabilities {
    Capabilities {
        filters: FilterSet::ALL,
        formats: Vec::new(),
        max_resolution: Resolution::MAX,
        max_faces: (max_binding / COLOR_BYTES).min(u64::from(u32::MAX)) as u32,
        mips,
        hdr: true,
        max_texture_dimension: None,
        precision: None,
    }
}

/// What the hardware path with `format` and `options` can do on a device with textures up to
/// `max_dimension` and storage bindings up to `max_binding` bytes. `hdr` is
/// `format.holds_hdr()`, for every UNORM strategy: scale-bias can store any range, but 256
/// steps across an HDR range are too coarse to call it supported (the CPU texture-unit model
/// and both GPU backends agree on this).
pub fn hardware_capabilities(
    format: TexelFormat,
    options: HardwareOptions,
    mips: bool,
    max_dimension: u32,
    max_binding: u64,
    precision: Option<FilterPrecision>,
) -> Capabilities {
    let k =
        meshcolors::layout::max_fitting_level(options.packing, options.placement, max_dimension)
            .unwrap_or(0);
    Capabilities {
        filters: FilterSet::ALL,
        formats: vec![format],
        max_resolution: Resolution::from_log2(k).unwrap_or(Resolution::ONE),
        max_faces: (max_binding / FACE_FRAME_BYTES).min(u64::from(u32::MAX)) as u32,
        mips,
        hdr: format.holds_hdr(),
        max_texture_dimension: Some(max_dimension),
        precision,
    }
}
