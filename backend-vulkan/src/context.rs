//! Instance, physical device, logical device and queue: created here (headless) or taken from
//! the caller.
//!
//! # Design
//! Everything a Vulkan object needs to be destroyed lives in [`Shared`], behind an `Arc`: every
//! buffer, image and pipeline holds a clone, so the device cannot be destroyed while an object
//! made from it is alive, and every object destroys itself on drop. The validation messenger
//! writes into a [`ValidationLog`] that outlives the instance, so that the leak reports the
//! layer prints at `vkDestroyDevice` can still be read (and fail a test) afterwards.

use std::ffi::{CStr, CString, c_void};
use std::sync::{Arc, Mutex};

use ash::vk;
use meshcolors::{Error, FilterPrecision};

use crate::conv::{vk_err, vk_result};

/// The Khronos validation layer's name.
pub const VALIDATION_LAYER: &CStr = c"VK_LAYER_KHRONOS_validation";

/// Whether to enable the Khronos validation layer.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Validation {
    /// Never (the default: the layer is slow).
    #[default]
    Off,
    /// When the layer and `VK_EXT_debug_utils` are installed.
    IfAvailable,
    /// Always: a missing layer is [`InitError::Failed`] with [`Error::Unsupported`].
    Required,
}

/// Which physical device to pick when several are present.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct DeviceSelector {
    /// Only devices whose name contains this string (case-insensitive).
    pub name_contains: Option<String>,
}

/// How to create a [`GpuContext`].
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct HeadlessOptions {
    /// Validation layer policy.
    pub validation: Validation,
    /// Device choice.
    pub selector: DeviceSelector,
    /// Load the Vulkan loader from this path instead of the system's default name.
    pub loader_path: Option<std::path::PathBuf>,
}

/// Why a [`GpuContext`] could not be created. The first two mean "no Vulkan here": a test skips on
/// them unless `MESHCOLORS_REQUIRE_GPU=1`.
#[derive(Debug, Clone, PartialEq)]
pub enum InitError {
    /// The Vulkan loader library could not be loaded.
    NoLoader(String),
    /// The loader works but offers no usable device (none, or none matching the selector, or
    /// none with a compute and graphics queue).
    NoDevice(String),
    /// Anything else (a required layer missing, device creation failing, ...).
    Failed(Error),
}

impl std::fmt::Display for InitError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            InitError::NoLoader(s) => write!(f, "no Vulkan loader: {s}"),
            InitError::NoDevice(s) => write!(f, "no Vulkan device: {s}"),
            InitError::Failed(e) => write!(f, "{e}"),
        }
    }
}

impl std::error::Error for InitError {}

impl From<InitError> for Error {
    fn from(e: InitError) -> Error {
        match e {
            InitError::Failed(e) => e,
            other => Error::Backend(other.to_string()),
        }
    }
}

impl From<Error> for InitError {
    fn from(e: Error) -> InitError {
        InitError::Failed(e)
    }
}

/// One message from the validation layer.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ValidationMessage {
    /// `"error"`, `"warning"`, `"info"` or `"verbose"`.
    pub severity: &'static str,
    /// The message text.
    pub text: String,
}

/// Messages the validation layer reported (warnings and errors; info and verbose are dropped).
#[derive(Debug, Default)]
pub struct ValidationLog {
    messages: Mutex<Vec<ValidationMessage>>,
}

impl ValidationLog {
    /// A copy of the messages so far.
    pub fn messages(&self) -> Vec<ValidationMessage> {
        self.messages.lock().map(|m| m.clone()).unwrap_or_default()
    }

    /// Removes and returns the messages so far.
    pub fn take(&self) -> Vec<ValidationMessage> {
        self.messages
            .lock()
            .map(|mut m| std::mem::take(&mut *m))
            .unwrap_or_default()
    }

    fn push(&self, m: ValidationMessage) {
        if let Ok(mut v) = self.messages.lock() {
            v.push(m);
        }
    }
}

unsafe extern "system" fn debug_callback(
    severity: vk::DebugUtilsMessageSeverityFlagsEXT,
    _types: vk::DebugUtilsMessageTypeFlagsEXT,
    data: *const vk::DebugUtilsMessengerCallbackDataEXT<'_>,
    user: *mut c_void,
) -> vk::Bool32 {
    let sev = if severity.contains(vk::DebugUtilsMessageSeverityFlagsEXT::ERROR) {
        "error"
    } else if severity.contains(vk::DebugUtilsMessageSeverityFlagsEXT::WARNING) {
        "warning"
    } else {
        return vk::FALSE;
    };
    // SAFETY: the layer passes a valid callback-data pointer (or null) for the duration of the
    // call; `p_message` is a NUL-terminated string or null.
    let text = unsafe {
        data.as_ref()
            .and_then(|d| d.message_as_c_str())
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default()
    };
    // SAFETY: `user` is `Arc::as_ptr` of the instance's `ValidationLog`; the instance holds
    // that Arc until after the messenger is destroyed, so the pointee is alive here.
    if let Some(log) = unsafe { (user as *const ValidationLog).as_ref() } {
        log.push(ValidationMessage {
            severity: sev,
            text,
        });
    }
    vk::FALSE
}

/// The objects every resource needs to destroy itself, and what the device can do.
pub(crate) struct Shared {
    pub(crate) entry: ash::Entry,
    pub(crate) instance: ash::Instance,
    pub(crate) physical: vk::PhysicalDevice,
    pub(crate) device: ash::Device,
    pub(crate) queue: vk::Queue,
    pub(crate) queue_family: u32,
    pub(crate) pool: Mutex<vk::CommandPool>,
    pub(crate) props: vk::PhysicalDeviceProperties,
    pub(crate) memory: vk::PhysicalDeviceMemoryProperties,
    pub(crate) features: vk::PhysicalDeviceFeatures,
    /// Whether the device has dynamic rendering enabled (pipelines without a render pass).
    pub(crate) dynamic_rendering: bool,
    owns_device: bool,
    owns_instance: bool,
    messenger: Option<(ash::ext::debug_utils::Instance, vk::DebugUtilsMessengerEXT)>,
    pub(crate) log: Arc<ValidationLog>,
}

impl std::fmt::Debug for Shared {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Shared")
            .field("device", &self.device.handle())
            .field("queue_family", &self.queue_family)
            .finish_non_exhaustive()
    }
}

impl Drop for Shared {
    fn drop(&mut self) {
        // SAFETY: every object made from the device holds an `Arc<Shared>`, so none is alive
        // any more; waiting for idle makes sure no submitted work still uses the pool.
        unsafe {
            let _ = self.device.device_wait_idle();
            if let Ok(pool) = self.pool.get_mut() {
                self.device.destroy_command_pool(*pool, None);
            }
            if self.owns_device {
                self.device.destroy_device(None);
            }
            if let Some((du, m)) = self.messenger.take() {
                // Destroyed after the device, so that its leak reports reach the log.
                if self.owns_instance {
                    du.destroy_debug_utils_messenger(m, None);
                }
            }
            if self.owns_instance {
                self.instance.destroy_instance(None);
            }
        }
    }
}

/// Handles a caller already owns, for [`GpuContext::from_raw`].
#[derive(Clone)]
pub struct RawHandles {
    /// The loader entry points.
    pub entry: ash::Entry,
    /// The instance.
    pub instance: ash::Instance,
    /// The physical device the device was made from.
    pub physical: vk::PhysicalDevice,
    /// The device.
    pub device: ash::Device,
    /// A queue supporting compute, graphics and transfer.
    pub queue: vk::Queue,
    /// Its family.
    pub queue_family: u32,
    /// Whether `device` was created with dynamic rendering enabled (Vulkan 1.3's
    /// `dynamicRendering` feature, or `VK_KHR_dynamic_rendering` with its feature), which
    /// [`crate::Renderer::set_dynamic_rendering`] needs.
    pub dynamic_rendering: bool,
}

impl std::fmt::Debug for RawHandles {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RawHandles")
            .field("device", &self.device.handle())
            .field("queue_family", &self.queue_family)
            .finish_non_exhaustive()
    }
}

/// A Vulkan device and queue, owned or borrowed; cheap to clone (an `Arc`).
#[derive(Debug, Clone)]
pub struct GpuContext {
    pub(crate) shared: Arc<Shared>,
}

/// Facts about the device, for reports and capability checks.
#[derive(Debug, Clone, PartialEq)]
pub struct DeviceInfo {
    /// `deviceName`.
    pub name: String,
    /// `deviceType`, as Vulkan spells it (`"CPU"`, `"DISCRETE_GPU"`, ...).
    pub device_type: String,
    /// `apiVersion` as `major.minor.patch`.
    pub api_version: String,
    /// `driverVersion` (vendor-specific encoding).
    pub driver_version: u32,
    /// `subTexelPrecisionBits` and `mipmapPrecisionBits`.
    pub precision: FilterPrecision,
    /// `maxImageDimension2D`.
    pub max_image_dimension_2d: u32,
    /// `maxStorageBufferRange`.
    pub max_storage_buffer_range: u32,
    /// `maxComputeWorkGroupCount[0]`.
    pub max_workgroup_count_x: u32,
    /// Whether the validation layer is active on this context.
    pub validation: bool,
}

fn layer_available(entry: &ash::Entry) -> bool {
    // SAFETY: plain loader query with no preconditions.
    let layers = unsafe { entry.enumerate_instance_layer_properties() }.unwrap_or_default();
    layers
        .iter()
        .any(|l| l.layer_name_as_c_str() == Ok(VALIDATION_LAYER))
}

fn debug_utils_available(entry: &ash::Entry) -> bool {
    // SAFETY: plain loader query with no preconditions.
    let exts = unsafe { entry.enumerate_instance_extension_properties(None) }.unwrap_or_default();
    exts.iter()
        .any(|e| e.extension_name_as_c_str() == Ok(ash::ext::debug_utils::NAME))
}

impl GpuContext {
    /// Creates an instance and a headless device: the first device matching `desc.selector`,
    /// discrete before integrated before virtual before CPU, with one queue that does graphics,
    /// compute and transfer.
    pub fn headless(desc: &HeadlessOptions) -> Result<GpuContext, InitError> {
        // SAFETY: loading the loader library runs its initialisers; we keep the library loaded
        // (inside `Entry`) for as long as any Vulkan object exists.
        let entry = unsafe {
            match &desc.loader_path {
                Some(p) => ash::Entry::load_from(p),
                None => ash::Entry::load(),
            }
        }
        .map_err(|e| InitError::NoLoader(e.to_string()))?;
        let validation = match desc.validation {
            Validation::Off => false,
            Validation::IfAvailable => layer_available(&entry) && debug_utils_available(&entry),
            Validation::Required => {
                if !layer_available(&entry) {
                    return Err(InitError::Failed(Error::Unsupported(
                        "the Khronos validation layer is not installed".into(),
                    )));
                }
                if !debug_utils_available(&entry) {
                    return Err(InitError::Failed(Error::Unsupported(
                        "VK_EXT_debug_utils is not available".into(),
                    )));
                }
                true
            }
        };
        let log = Arc::new(ValidationLog::default());
        let app_name = c"meshcolors";
        let app = vk::ApplicationInfo::default()
            .application_name(app_name)
            .engine_name(app_name)
            .api_version(vk::API_VERSION_1_1);
        let layers = [VALIDATION_LAYER.as_ptr()];
        let exts = [ash::ext::debug_utils::NAME.as_ptr()];
        let mut messenger_info = vk::DebugUtilsMessengerCreateInfoEXT::default()
            .message_severity(
                vk::DebugUtilsMessageSeverityFlagsEXT::WARNING
                    | vk::DebugUtilsMessageSeverityFlagsEXT::ERROR,
            )
            .message_type(
                vk::DebugUtilsMessageTypeFlagsEXT::GENERAL
                    | vk::DebugUtilsMessageTypeFlagsEXT::VALIDATION
                    | vk::DebugUtilsMessageTypeFlagsEXT::PERFORMANCE,
            )
            .pfn_user_callback(Some(debug_callback))
            .user_data(Arc::as_ptr(&log) as *mut c_void);
        let mut info = vk::InstanceCreateInfo::default().application_info(&app);
        if validation {
            // Chained here too, so that instance creation and destruction are validated.
            info = info
                .enabled_layer_names(&layers)
                .enabled_extension_names(&exts)
                .push_next(&mut messenger_info);
        }
        // SAFETY: `info` and everything it points to (names, app info, messenger info, whose
        // user data is kept alive by `log` inside `Shared`) outlive the call.
        let instance = unsafe { entry.create_instance(&info, None) }.map_err(|r| match r {
            vk::Result::ERROR_INCOMPATIBLE_DRIVER => {
                InitError::NoDevice("no compatible Vulkan driver (ICD)".into())
            }
            r => InitError::Failed(vk_err(r, "vkCreateInstance")),
        })?;
        let mut guard = InstanceGuard {
            instance: Some(instance),
            messenger: None,
        };
        if validation {
            let du = ash::ext::debug_utils::Instance::new(&entry, guard.get());
            // SAFETY: the instance is alive and was created with VK_EXT_debug_utils; the
            // messenger is destroyed before it (see `Shared::drop` and `InstanceGuard`).
            let m = unsafe { du.create_debug_utils_messenger(&messenger_info, None) }
                .map_err(|r| InitError::Failed(vk_err(r, "vkCreateDebugUtilsMessengerEXT")))?;
            guard.messenger = Some((du, m));
        }
        let instance = guard.get().clone();
        let (physical, family) = pick_device(&instance, &desc.selector)?;
        let priorities = [1.0f32];
        let queue_info = [vk::DeviceQueueCreateInfo::default()
            .queue_family_index(family)
            .queue_priorities(&priorities)];
        // SAFETY: `physical` came from this instance.
        let supported = unsafe { instance.get_physical_device_features(physical) };
        // Only what the shaders may use and the device has; nothing else is turned on.
        let features = vk::PhysicalDeviceFeatures::default()
            .shader_float64(supported.shader_float64 == vk::TRUE)
            .shader_int64(supported.shader_int64 == vk::TRUE)
            .fragment_stores_and_atomics(supported.fragment_stores_and_atomics == vk::TRUE)
            // For the hardware render's opt-in anisotropic filtering.
            .sampler_anisotropy(supported.sampler_anisotropy == vk::TRUE);
        // Dynamic rendering through its extension (the instance asks for Vulkan 1.1), when
        // the device has it and its two prerequisites.
        let dynamic_exts = [
            ash::khr::create_renderpass2::NAME,
            ash::khr::depth_stencil_resolve::NAME,
            ash::khr::dynamic_rendering::NAME,
        ];
        // SAFETY: `physical` came from this instance.
        let available =
            unsafe { instance.enumerate_device_extension_properties(physical) }.unwrap_or_default();
        let has = |n: &std::ffi::CStr| {
            available
                .iter()
                .any(|e| e.extension_name_as_c_str() == Ok(n))
        };
        let mut dynamic_query = vk::PhysicalDeviceDynamicRenderingFeaturesKHR::default();
        let dynamic_rendering = dynamic_exts.iter().all(|n| has(n)) && {
            let mut f2 = vk::PhysicalDeviceFeatures2::default().push_next(&mut dynamic_query);
            // SAFETY: `physical` came from this instance (Vulkan 1.1: features2 is core).
            unsafe { instance.get_physical_device_features2(physical, &mut f2) };
            dynamic_query.dynamic_rendering == vk::TRUE
        };
        let ext_names: Vec<*const std::ffi::c_char> = if dynamic_rendering {
            dynamic_exts.iter().map(|n| n.as_ptr()).collect()
        } else {
            Vec::new()
        };
        let mut dynamic_on =
            vk::PhysicalDeviceDynamicRenderingFeaturesKHR::default().dynamic_rendering(true);
        let mut dinfo = vk::DeviceCreateInfo::default()
            .queue_create_infos(&queue_info)
            .enabled_extension_names(&ext_names)
            .enabled_features(&features);
        if dynamic_rendering {
            dinfo = dinfo.push_next(&mut dynamic_on);
        }
        // SAFETY: `physical` belongs to `instance`; `dinfo` and its arrays outlive the call.
        let device = unsafe { instance.create_device(physical, &dinfo, None) }
            .map_err(|r| InitError::Failed(vk_err(r, "vkCreateDevice")))?;
        // SAFETY: the family was requested with one queue at index 0.
        let queue = unsafe { device.get_device_queue(family, 0) };
        let messenger = guard.messenger.take();
        guard.instance = None;
        Self::finish(
            entry,
            instance,
            physical,
            device,
            queue,
            family,
            true,
            true,
            messenger,
            log,
            (features, dynamic_rendering),
        )
        .map_err(InitError::Failed)
    }

    /// Wraps a device the caller created. The caller keeps ownership: dropping the last clone
    /// of this context destroys only what this crate created (its command pool), never the
    /// device or instance, and the caller must keep them alive until then.
    ///
    /// # Safety
    /// All handles must be valid and belong together (`device` made from `physical` of
    /// `instance`, `queue` of family `queue_family` of `device`, which must support graphics,
    /// compute and transfer), and must outlive every object created through the context. The
    /// caller must not use `queue` from another thread while this crate submits to it.
    pub unsafe fn from_raw(raw: RawHandles) -> Result<GpuContext, Error> {
        let features = vk::PhysicalDeviceFeatures::default();
        Self::finish(
            raw.entry,
            raw.instance,
            raw.physical,
            raw.device,
            raw.queue,
            raw.queue_family,
            false,
            false,
            None,
            Arc::new(ValidationLog::default()),
            (features, raw.dynamic_rendering),
        )
    }

    #[expect(
        clippy::too_many_arguments,
        reason = "private constructor shared by two paths"
    )]
    fn finish(
        entry: ash::Entry,
        instance: ash::Instance,
        physical: vk::PhysicalDevice,
        device: ash::Device,
        queue: vk::Queue,
        queue_family: u32,
        owns_device: bool,
        owns_instance: bool,
        messenger: Option<(ash::ext::debug_utils::Instance, vk::DebugUtilsMessengerEXT)>,
        log: Arc<ValidationLog>,
        (features, dynamic_rendering): (vk::PhysicalDeviceFeatures, bool),
    ) -> Result<GpuContext, Error> {
        // SAFETY: `physical` is a device of `instance`.
        let props = unsafe { instance.get_physical_device_properties(physical) };
        // SAFETY: as above.
        let memory = unsafe { instance.get_physical_device_memory_properties(physical) };
        let pool_info = vk::CommandPoolCreateInfo::default()
            .queue_family_index(queue_family)
            .flags(vk::CommandPoolCreateFlags::TRANSIENT);
        // SAFETY: the device is valid; the pool is destroyed in `Shared::drop`.
        let pool = unsafe { device.create_command_pool(&pool_info, None) };
        let pool = match pool {
            Ok(p) => p,
            Err(r) => {
                // SAFETY: nothing else was created from these yet; destroy what we own.
                unsafe {
                    if owns_device {
                        device.destroy_device(None);
                    }
                    if let Some((du, m)) = &messenger {
                        du.destroy_debug_utils_messenger(*m, None);
                    }
                    if owns_instance {
                        instance.destroy_instance(None);
                    }
                }
                return Err(vk_err(r, "vkCreateCommandPool"));
            }
        };
        Ok(GpuContext {
            shared: Arc::new(Shared {
                entry,
                instance,
                physical,
                device,
                queue,
                queue_family,
                pool: Mutex::new(pool),
                props,
                memory,
                features,
                dynamic_rendering,
                owns_device,
                owns_instance,
                messenger,
                log,
            }),
        })
    }

    /// The raw device, for interop. Do not destroy it.
    pub fn device(&self) -> &ash::Device {
        &self.shared.device
    }

    /// The raw instance, for interop. Do not destroy it.
    pub fn instance(&self) -> &ash::Instance {
        &self.shared.instance
    }

    /// The loader entry points.
    pub fn entry(&self) -> &ash::Entry {
        &self.shared.entry
    }

    /// The physical device.
    pub fn physical_device(&self) -> vk::PhysicalDevice {
        self.shared.physical
    }

    /// The queue this crate submits to (graphics, compute and transfer), for interop. This
    /// crate submits from its own calls only, one submission at a time under an internal lock,
    /// and waits for each; a caller submitting to the same queue from other threads
    /// synchronises with those calls itself (Vulkan queues are externally synchronised).
    pub fn queue(&self) -> vk::Queue {
        self.shared.queue
    }

    /// Whether the device has dynamic rendering enabled: a headless context turns on
    /// `VK_KHR_dynamic_rendering` where the device has it; a caller's says so in
    /// [`RawHandles::dynamic_rendering`].
    pub fn dynamic_rendering(&self) -> bool {
        self.shared.dynamic_rendering
    }

    /// The family of [`GpuContext::queue`], for the caller's command pools.
    pub fn queue_family_index(&self) -> u32 {
        self.shared.queue_family
    }

    /// The validation log: empty unless validation is on. Keep a clone to read the leak
    /// reports the layer prints when the device is destroyed.
    pub fn validation_log(&self) -> Arc<ValidationLog> {
        self.shared.log.clone()
    }

    /// Whether the validation layer is active.
    pub fn validation_enabled(&self) -> bool {
        self.shared.messenger.is_some()
    }

    /// `VkPhysicalDeviceLimits`.
    pub fn limits(&self) -> &vk::PhysicalDeviceLimits {
        &self.shared.props.limits
    }

    /// The device features this crate enabled (all off for a wrapped device: the caller's
    /// choice is not known).
    pub fn enabled_features(&self) -> &vk::PhysicalDeviceFeatures {
        &self.shared.features
    }

    /// The largest anisotropy clamp of a sampler (`maxSamplerAnisotropy`) when this crate
    /// enabled `samplerAnisotropy`, `None` when the device lacks it (or for a wrapped device,
    /// whose features this crate does not know).
    pub fn max_sampler_anisotropy(&self) -> Option<f32> {
        (self.shared.features.sampler_anisotropy == vk::TRUE)
            .then(|| self.limits().max_sampler_anisotropy)
    }

    /// The texture unit's precision as the device reports it.
    pub fn precision(&self) -> FilterPrecision {
        let l = &self.shared.props.limits;
        FilterPrecision {
            sub_texel_bits: l.sub_texel_precision_bits.min(255) as u8,
            mipmap_bits: l.mipmap_precision_bits.min(255) as u8,
        }
    }

    /// The device in words, for logs and reports: its name, type and Vulkan version.
    pub fn describe(&self) -> String {
        let i = self.info();
        format!("{} ({}, Vulkan {})", i.name, i.device_type, i.api_version)
    }

    /// Facts about the device (name, precision, limits), structured; [`GpuContext::describe`]
    /// is the one-line description.
    pub fn info(&self) -> DeviceInfo {
        let p = &self.shared.props;
        let v = p.api_version;
        DeviceInfo {
            name: p
                .device_name_as_c_str()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default(),
            device_type: format!("{:?}", p.device_type),
            api_version: format!(
                "{}.{}.{}",
                vk::api_version_major(v),
                vk::api_version_minor(v),
                vk::api_version_patch(v)
            ),
            driver_version: p.driver_version,
            precision: self.precision(),
            max_image_dimension_2d: p.limits.max_image_dimension2_d,
            max_storage_buffer_range: p.limits.max_storage_buffer_range,
            max_workgroup_count_x: p.limits.max_compute_work_group_count[0],
            validation: self.validation_enabled(),
        }
    }

    /// Optimal-tiling features of `format`.
    pub fn format_features(&self, format: vk::Format) -> vk::FormatFeatureFlags {
        // SAFETY: `physical` belongs to `instance`.
        unsafe {
            self.shared
                .instance
                .get_physical_device_format_properties(self.shared.physical, format)
        }
        .optimal_tiling_features
    }

    /// Records commands with `record`, submits them and waits for completion. One submission
    /// at a time per context (the command pool and queue are behind one lock): `record` must
    /// not submit itself (it would wait on the lock it runs under).
    pub(crate) fn submit<R>(
        &self,
        record: impl FnOnce(vk::CommandBuffer) -> Result<R, Error>,
    ) -> Result<R, Error> {
        let d = &self.shared.device;
        let pool = self
            .shared
            .pool
            .lock()
            .map_err(|_| Error::Backend("command pool lock poisoned".into()))?;
        let alloc = vk::CommandBufferAllocateInfo::default()
            .command_pool(*pool)
            .level(vk::CommandBufferLevel::PRIMARY)
            .command_buffer_count(1);
        // SAFETY: the pool is valid and externally synchronised by the mutex we hold.
        let cmd = unsafe { d.allocate_command_buffers(&alloc) }
            .map_err(|r| vk_err(r, "vkAllocateCommandBuffers"))?[0];
        let cmds = [cmd];
        // SAFETY: the command buffer is freed on every path below, with the pool lock held.
        let free = |d: &ash::Device| unsafe { d.free_command_buffers(*pool, &cmds) };
        let begin = vk::CommandBufferBeginInfo::default()
            .flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT);
        // SAFETY: `cmd` is a fresh primary command buffer of a pool we hold.
        if let Err(r) = unsafe { d.begin_command_buffer(cmd, &begin) } {
            free(d);
            return Err(vk_err(r, "vkBeginCommandBuffer"));
        }
        let out = match record(cmd) {
            Ok(v) => v,
            Err(e) => {
                // SAFETY: end recording before freeing; the buffer was never submitted.
                unsafe {
                    let _ = d.end_command_buffer(cmd);
                }
                free(d);
                return Err(e);
            }
        };
        // SAFETY: recording began above.
        if let Err(r) = unsafe { d.end_command_buffer(cmd) } {
            free(d);
            return Err(vk_err(r, "vkEndCommandBuffer"));
        }
        // SAFETY: fence created, waited on and destroyed here.
        let fence = match unsafe { d.create_fence(&vk::FenceCreateInfo::default(), None) } {
            Ok(f) => f,
            Err(r) => {
                free(d);
                return Err(vk_err(r, "vkCreateFence"));
            }
        };
        let submit = [vk::SubmitInfo::default().command_buffers(&cmds)];
        // SAFETY: the queue is used only with the pool lock held (one submitter at a time);
        // `cmd` is fully recorded; we wait for the fence before freeing anything it uses.
        let res = unsafe {
            d.queue_submit(self.shared.queue, &submit, fence)
                .and_then(|_| d.wait_for_fences(&[fence], true, u64::MAX))
        };
        // SAFETY: after a successful wait nothing uses `cmd` or `fence`; after a failed
        // submit nothing was queued; after a failed wait (device lost) we idle the device
        // first, which returns once nothing executes.
        unsafe {
            if res.is_err() {
                let _ = d.device_wait_idle();
            }
            d.destroy_fence(fence, None);
        }
        free(d);
        vk_result(res, "vkQueueSubmit/vkWaitForFences")?;
        Ok(out)
    }
}

/// Destroys a half-built instance (and its messenger) when `GpuContext::headless` fails midway.
struct InstanceGuard {
    instance: Option<ash::Instance>,
    messenger: Option<(ash::ext::debug_utils::Instance, vk::DebugUtilsMessengerEXT)>,
}

impl InstanceGuard {
    fn get(&self) -> &ash::Instance {
        // Set at construction and cleared only by the success path, which stops using it.
        self.instance.as_ref().unwrap_or_else(|| unreachable!())
    }
}

impl Drop for InstanceGuard {
    fn drop(&mut self) {
        // SAFETY: reached only on failure paths, where no device exists; the messenger goes
        // before its instance.
        unsafe {
            if let Some((du, m)) = self.messenger.take() {
                du.destroy_debug_utils_messenger(m, None);
            }
            if let Some(i) = self.instance.take() {
                i.destroy_instance(None);
            }
        }
    }
}

fn pick_device(
    instance: &ash::Instance,
    selector: &DeviceSelector,
) -> Result<(vk::PhysicalDevice, u32), InitError> {
    // SAFETY: the instance is valid.
    let devices = unsafe { instance.enumerate_physical_devices() }
        .map_err(|r| InitError::Failed(vk_err(r, "vkEnumeratePhysicalDevices")))?;
    if devices.is_empty() {
        return Err(InitError::NoDevice(
            "the loader lists no physical device".into(),
        ));
    }
    let rank = |t: vk::PhysicalDeviceType| match t {
        vk::PhysicalDeviceType::DISCRETE_GPU => 0,
        vk::PhysicalDeviceType::INTEGRATED_GPU => 1,
        vk::PhysicalDeviceType::VIRTUAL_GPU => 2,
        vk::PhysicalDeviceType::CPU => 3,
        _ => 4,
    };
    let mut best: Option<(u32, vk::PhysicalDevice, u32)> = None;
    let mut seen = Vec::new();
    for pd in devices {
        // SAFETY: `pd` was enumerated from this instance.
        let props = unsafe { instance.get_physical_device_properties(pd) };
        let name = props
            .device_name_as_c_str()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        seen.push(name.clone());
        if props.api_version < vk::API_VERSION_1_1 {
            continue;
        }
        if let Some(want) = &selector.name_contains
            && !name.to_lowercase().contains(&want.to_lowercase())
        {
            continue;
        }
        // SAFETY: as above.
        let families = unsafe { instance.get_physical_device_queue_family_properties(pd) };
        let need = vk::QueueFlags::GRAPHICS | vk::QueueFlags::COMPUTE;
        let Some(fam) = families
            .iter()
            .position(|f| f.queue_flags.contains(need) && f.queue_count > 0)
        else {
            continue;
        };
        let r = rank(props.device_type);
        if best.is_none_or(|b| r < b.0) {
            best = Some((r, pd, fam as u32));
        }
    }
    best.map(|(_, pd, f)| (pd, f)).ok_or_else(|| {
        InitError::NoDevice(format!(
            "no Vulkan 1.1 device with a graphics+compute queue matching {selector:?} among {seen:?}"
        ))
    })
}

/// Keeps `CString` in scope for callers building names; re-exported for convenience.
pub(crate) fn cstring(s: &str) -> Result<CString, Error> {
    CString::new(s).map_err(|_| Error::Backend(format!("name {s:?} contains a NUL byte")))
}
