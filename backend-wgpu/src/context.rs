//! The device a backend runs on: the caller's, or one created headless.
//!
//! # Design
//! wgpu reports most failures asynchronously (validation errors, out of memory, device loss).
//! To turn every one of them into a typed [`Error`] instead of a panic, a [`GpuContext`]
//! - installs a device-lost callback and an uncaptured-error handler that record the failure,
//! - wraps every creation and submission in error scopes ([`GpuContext::scoped_async`]) and
//!   returns what they caught as [`Error::Backend`],
//! - checks buffer and texture sizes against [`wgpu::Device::limits`] *before* creating them
//!   ([`Error::TooLarge`]), because an over-limit creation is a validation error that would
//!   otherwise only show up later.
//!
//! # Async, and the blocking wrappers
//! Popping an error scope, mapping a buffer and waiting for a submission are futures in wgpu.
//! Every operation that waits for one is an `async fn` here (`*_async`), awaiting the future
//! or a one-shot completion that wgpu's callback completes (`completion.rs`); nothing in them
//! blocks in a browser, where the page's event loop completes the WebGPU promises. On native
//! the blocking versions (same names without `_async`) are those futures run by
//! `pollster::block_on`, and the async ones wait for the GPU in `Device::poll` (native wgpu
//! completes maps and submissions only inside a poll). The blocking versions do not exist on
//! wasm32.

use std::sync::{Arc, Mutex};

use meshcolors::Error;

use crate::completion::completion;

/// Where failures reported by wgpu callbacks are kept until the next operation looks.
#[derive(Debug, Default)]
struct Health {
    lost: Option<String>,
    uncaptured: Vec<String>,
}

/// A wgpu device and queue with the error plumbing every object of this crate relies on.
///
/// Cheap to clone (wgpu handles are reference counted); clones share the device and its
/// failure record.
#[derive(Debug, Clone)]
pub struct GpuContext {
    device: wgpu::Device,
    queue: wgpu::Queue,
    info: wgpu::AdapterInfo,
    limits: wgpu::Limits,
    features: wgpu::Features,
    adapter: wgpu::Adapter,
    health: Arc<Mutex<Health>>,
}

/// How [`GpuContext::headless`] picks and opens an adapter.
#[derive(Debug, Clone)]
pub struct HeadlessOptions {
    /// Backends to try (default: the `WGPU_BACKEND` environment variable, else all).
    pub backends: wgpu::Backends,
    /// Instance flags (default: none, so no validation layer: Debian's old layer logs a
    /// harmless "Invalid source language operand" per WGSL shader). `WGPU_DEBUG=1` and
    /// `WGPU_VALIDATION=1` still turn them on.
    pub flags: wgpu::InstanceFlags,
    /// Accept only a software adapter (lavapipe, WARP) when `true`.
    pub force_fallback_adapter: bool,
}

impl Default for HeadlessOptions {
    fn default() -> Self {
        HeadlessOptions {
            backends: wgpu::Backends::all().with_env(),
            flags: wgpu::InstanceFlags::empty().with_env(),
            force_fallback_adapter: false,
        }
    }
}

fn backend_err(what: &str, e: impl std::fmt::Display) -> Error {
    Error::Backend(format!("{what}: {e}"))
}

impl GpuContext {
    /// Opens the first adapter wgpu offers (no window) and a device with the adapter's own
    /// limits and the optional features this crate uses (`FLOAT32_FILTERABLE`), blocking:
    /// [`GpuContext::headless_async`] run to completion (native only; in a browser await
    /// the async one).
    ///
    /// No adapter is [`Error::Backend`] whose message says how to get a software one
    /// (lavapipe: `apt-get install mesa-vulkan-drivers`).
    #[cfg(not(target_arch = "wasm32"))]
    pub fn headless(options: &HeadlessOptions) -> Result<GpuContext, Error> {
        pollster::block_on(Self::headless_async(options))
    }

    /// [`GpuContext::headless`] without blocking: the adapter and device requests are
    /// awaited. In a browser (wasm32, wgpu's WebGPU backend) this is the way to get a
    /// context; no adapter there (no `navigator.gpu`, or WebGPU disabled) is
    /// [`Error::Backend`].
    pub async fn headless_async(options: &HeadlessOptions) -> Result<GpuContext, Error> {
        let mut desc = wgpu::InstanceDescriptor::new_without_display_handle();
        desc.backends = options.backends;
        desc.flags = options.flags;
        let instance = wgpu::Instance::new(desc);
        let adapter = instance
            .request_adapter(&wgpu::RequestAdapterOptions {
                power_preference: wgpu::PowerPreference::HighPerformance,
                force_fallback_adapter: options.force_fallback_adapter,
                compatible_surface: None,
                apply_limit_buckets: false,
            })
            .await
            .map_err(|e| {
                Error::Backend(format!(
                    "no GPU adapter ({e}); {}",
                    if cfg!(target_arch = "wasm32") {
                        "in a browser, WebGPU must be enabled (navigator.gpu)"
                    } else {
                        "for a software Vulkan device install lavapipe: \
                         `apt-get install mesa-vulkan-drivers`"
                    }
                ))
            })?;
        let wanted = wgpu::Features::FLOAT32_FILTERABLE;
        let features = adapter.features() & wanted;
        let (device, queue) = adapter
            .request_device(&wgpu::DeviceDescriptor {
                label: Some("meshcolors-wgpu"),
                required_features: features,
                required_limits: adapter.limits(),
                experimental_features: wgpu::ExperimentalFeatures::disabled(),
                memory_hints: wgpu::MemoryHints::Performance,
                trace: wgpu::Trace::Off,
            })
            .await
            .map_err(|e| backend_err("request_device", e))?;
        Ok(Self::build(adapter, device, queue, true))
    }

    /// Wraps the caller's device and queue. `adapter` is the adapter they came from: it tells
    /// which texture formats filter (a format the adapter cannot filter is refused with
    /// [`Error::Unsupported`]).
    ///
    /// Installs nothing on the device: the caller's device-lost callback and uncaptured-error
    /// handler stay theirs. This crate creates everything inside its own error scopes, so its
    /// failures come back as return values; [`GpuContext::check_health`] then detects a lost
    /// device by polling it, and errors outside those scopes reach the caller's handler, not
    /// this context. (A context from [`GpuContext::headless`] owns its device and installs
    /// both, so that `check_health` also reports escaped errors.)
    pub fn from_device(adapter: &wgpu::Adapter, device: wgpu::Device, queue: wgpu::Queue) -> Self {
        Self::build(adapter.clone(), device, queue, false)
    }

    fn build(
        adapter: wgpu::Adapter,
        device: wgpu::Device,
        queue: wgpu::Queue,
        own_handlers: bool,
    ) -> Self {
        let info = adapter.get_info();
        let health = Arc::new(Mutex::new(Health::default()));
        if own_handlers {
            let h = health.clone();
            device.set_device_lost_callback(move |reason, msg| {
                if let Ok(mut h) = h.lock() {
                    h.lost = Some(format!("{reason:?}: {msg}"));
                }
            });
            let h = health.clone();
            device.on_uncaptured_error(Arc::new(move |e: wgpu::Error| {
                if let Ok(mut h) = h.lock() {
                    // Keep the first few: one bad call can cascade into many follow-up errors.
                    if h.uncaptured.len() < 16 {
                        h.uncaptured.push(e.to_string());
                    }
                }
            }));
        }
        GpuContext {
            limits: device.limits(),
            features: device.features(),
            device,
            queue,
            info,
            adapter,
            health,
        }
    }

    /// The device.
    pub fn device(&self) -> &wgpu::Device {
        &self.device
    }

    /// The queue.
    pub fn queue(&self) -> &wgpu::Queue {
        &self.queue
    }

    /// The adapter's description (name, driver, backend).
    pub fn adapter_info(&self) -> &wgpu::AdapterInfo {
        &self.info
    }

    /// The device's limits, as every size check of this crate reads them.
    pub fn limits(&self) -> &wgpu::Limits {
        &self.limits
    }

    /// The adapter the device came from.
    pub fn adapter(&self) -> &wgpu::Adapter {
        &self.adapter
    }

    /// The device's enabled features.
    pub fn features(&self) -> wgpu::Features {
        self.features
    }

    /// What the adapter can do with `format`.
    pub fn format_features(&self, format: wgpu::TextureFormat) -> wgpu::TextureFormatFeatures {
        self.adapter.get_texture_format_features(format)
    }

    /// `"<adapter name> (<driver>, <backend>)"`, for reports.
    pub fn describe(&self) -> String {
        format!(
            "{} ({}, {:?})",
            self.info.name, self.info.driver, self.info.backend
        )
    }

    /// [`Error::Backend`] when the device was lost or an error escaped the error scopes.
    pub fn check_health(&self) -> Result<(), Error> {
        // A non-blocking poll lets wgpu run a pending device-lost callback.
        if let Err(e) = self.device.poll(wgpu::PollType::Poll)
            && let Ok(mut h) = self.health.lock()
        {
            h.lost.get_or_insert_with(|| e.to_string());
        }
        let mut h = self
            .health
            .lock()
            .map_err(|_| Error::Backend("device state poisoned".into()))?;
        if let Some(l) = &h.lost {
            return Err(Error::Backend(format!("device lost: {l}")));
        }
        if !h.uncaptured.is_empty() {
            let all = h.uncaptured.join("; ");
            h.uncaptured.clear();
            return Err(Error::Backend(format!("uncaptured GPU error: {all}")));
        }
        Ok(())
    }

    /// Runs `f` inside validation, out-of-memory and internal error scopes and returns what
    /// they caught as [`Error::Backend`] naming `what`, blocking on the scopes
    /// ([`GpuContext::scoped_async`] run to completion; native only).
    #[cfg(not(target_arch = "wasm32"))]
    pub fn scoped<T>(&self, what: &str, f: impl FnOnce() -> T) -> Result<T, Error> {
        pollster::block_on(self.scoped_async(what, f))
    }

    /// [`GpuContext::scoped`] without blocking: `f` runs at the first poll, then the three
    /// scopes are popped (in reverse order of the pushes) and their results awaited.
    pub async fn scoped_async<T>(&self, what: &str, f: impl FnOnce() -> T) -> Result<T, Error> {
        self.check_health()?;
        let v = error_scoped(&self.device, what, f).await?;
        self.check_health()?;
        Ok(v)
    }

    /// [`Error::TooLarge`] unless a buffer of `size` bytes fits `max_buffer_size` and, when
    /// `binding` (bound whole as a storage buffer), `max_storage_buffer_binding_size`.
    pub fn check_buffer(&self, what: &'static str, size: u64, storage: bool) -> Result<(), Error> {
        check_buffer_size(&self.limits, what, size, storage)
    }

    /// [`Error::TooLarge`] unless a 2D texture `width x height` fits `max_texture_dimension_2d`.
    pub fn check_texture(&self, what: &'static str, width: u32, height: u32) -> Result<(), Error> {
        check_texture_size(&self.limits, what, width, height)
    }

    /// Submits `encoder`, waits for the GPU, and reports errors and device loss, blocking
    /// ([`GpuContext::submit_and_wait_async`] run to completion; native only).
    #[cfg(not(target_arch = "wasm32"))]
    pub fn submit_and_wait(&self, what: &str, encoder: wgpu::CommandEncoder) -> Result<(), Error> {
        pollster::block_on(self.submit_and_wait_async(what, encoder))
    }

    /// [`GpuContext::submit_and_wait`] without blocking where the platform allows: in a
    /// browser it awaits the queue's `onSubmittedWorkDone`; on native wgpu has no thread of
    /// its own that would complete the wait, so this waits in `Device::poll` (the calling
    /// thread blocks until the GPU is done, as the blocking version does).
    pub async fn submit_and_wait_async(
        &self,
        what: &str,
        encoder: wgpu::CommandEncoder,
    ) -> Result<(), Error> {
        let idx = self
            .scoped_async(what, || self.queue.submit([encoder.finish()]))
            .await?;
        #[cfg(not(target_arch = "wasm32"))]
        self.device
            .poll(wgpu::PollType::Wait {
                submission_index: Some(idx),
                timeout: None,
            })
            .map_err(|e| backend_err(what, e))?;
        #[cfg(target_arch = "wasm32")]
        {
            // The browser polls the device itself; wait for this queue's work.
            let _ = idx;
            let (done, finished) = completion::<()>();
            self.queue.on_submitted_work_done(move || done.complete(()));
            if finished.await.is_none() {
                return Err(Error::Backend(format!(
                    "{what}: the queue dropped its completion callback"
                )));
            }
        }
        self.check_health()
    }

    /// Maps `buffer` (MAP_READ, already filled and waited for), copies its first `len` bytes
    /// out, and unmaps it, blocking ([`GpuContext::read_buffer_async`] run to completion;
    /// native only).
    #[cfg(not(target_arch = "wasm32"))]
    pub fn read_buffer(&self, buffer: &wgpu::Buffer, len: u64) -> Result<Vec<u8>, Error> {
        pollster::block_on(self.read_buffer_async(buffer, len))
    }

    /// [`GpuContext::read_buffer`] awaiting the map: in a browser the map completes with the
    /// WebGPU promise; on native `Device::poll` completes it (the calling thread waits in it).
    pub async fn read_buffer_async(
        &self,
        buffer: &wgpu::Buffer,
        len: u64,
    ) -> Result<Vec<u8>, Error> {
        let slice = buffer.slice(..len);
        let (mapped, map) = completion();
        slice.map_async(wgpu::MapMode::Read, move |r| mapped.complete(r));
        #[cfg(not(target_arch = "wasm32"))]
        self.device
            .poll(wgpu::PollType::Wait {
                submission_index: None,
                timeout: None,
            })
            .map_err(|e| backend_err("map readback", e))?;
        map.await
            .ok_or_else(|| Error::Backend("map readback: the map callback was dropped".into()))?
            .map_err(|e| backend_err("map readback", e))?;
        let bytes = slice
            .get_mapped_range()
            .map_err(|e| backend_err("map readback", e))?
            .to_vec();
        buffer.unmap();
        self.check_health()?;
        Ok(bytes)
    }

    /// A buffer holding `data` (`COPY_DST` is added to `usage`). Not
    /// `DeviceExt::create_buffer_init`: that maps at creation and panics when the device is
    /// lost; a queue write reports it as an error instead. Call inside [`GpuContext::scoped_async`].
    pub fn buffer_with_data(
        &self,
        label: &str,
        data: &[u8],
        usage: wgpu::BufferUsages,
    ) -> wgpu::Buffer {
        buffer_with_data(&self.device, &self.queue, label, data, usage)
    }
}

/// Runs `f` inside validation, out-of-memory and internal error scopes of `device`, pushed and
/// popped here (so scopes the caller pushed around it see none of its errors), and returns the
/// first error caught as [`Error::Backend`] naming `what`. Installs nothing on the device.
pub(crate) async fn error_scoped<T>(
    device: &wgpu::Device,
    what: &str,
    f: impl FnOnce() -> T,
) -> Result<T, Error> {
    let internal = device.push_error_scope(wgpu::ErrorFilter::Internal);
    let oom = device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
    let validation = device.push_error_scope(wgpu::ErrorFilter::Validation);
    let v = f();
    // Pop in reverse order of the pushes, all before the first await: the scope stack is
    // the device's, and nothing else may push or pop between these.
    let (p1, p2, p3) = (validation.pop(), oom.pop(), internal.pop());
    let e1 = p1.await;
    let e2 = p2.await;
    let e3 = p3.await;
    match e1.or(e2).or(e3) {
        Some(e) => Err(backend_err(what, e)),
        None => Ok(v),
    }
}

/// [`GpuContext::buffer_with_data`] on a bare device and queue.
pub(crate) fn buffer_with_data(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    label: &str,
    data: &[u8],
    usage: wgpu::BufferUsages,
) -> wgpu::Buffer {
    // Queue writes need a size that is a multiple of 4.
    let size = (data.len() as u64).next_multiple_of(wgpu::COPY_BUFFER_ALIGNMENT);
    let b = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size,
        usage: usage | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    if data.len() as u64 == size {
        queue.write_buffer(&b, 0, data);
    } else {
        let mut padded = data.to_vec();
        padded.resize(size as usize, 0);
        queue.write_buffer(&b, 0, &padded);
    }
    b
}

/// [`GpuContext::check_buffer`] against explicit `limits`.
pub fn check_buffer_size(
    limits: &wgpu::Limits,
    what: &'static str,
    size: u64,
    storage: bool,
) -> Result<(), Error> {
    crate::device::device_limits(limits).check_buffer(what, size, storage)
}

/// [`GpuContext::check_texture`] against explicit `limits`.
pub fn check_texture_size(
    limits: &wgpu::Limits,
    what: &'static str,
    width: u32,
    height: u32,
) -> Result<(), Error> {
    let max = limits.max_texture_dimension_2d;
    let big = width.max(height);
    if big > max {
        return Err(Error::TooLarge {
            what,
            size: u64::from(big),
            limit: u64::from(max),
        });
    }
    if width == 0 || height == 0 {
        return Err(Error::Unsupported(format!(
            "{what}: empty ({width} x {height})"
        )));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn size_checks_follow_the_limits() {
        let l = wgpu::Limits::downlevel_defaults();
        let b = l.max_storage_buffer_binding_size;
        assert!(check_buffer_size(&l, "x", b, true).is_ok());
        assert_eq!(
            check_buffer_size(&l, "x", b + 1, true),
            Err(Error::TooLarge {
                what: "x",
                size: b + 1,
                limit: b
            })
        );
        assert!(check_buffer_size(&l, "x", b + 1, false).is_ok());
        let t = l.max_texture_dimension_2d;
        assert!(check_texture_size(&l, "t", t, 1).is_ok());
        assert!(matches!(
            check_texture_size(&l, "t", 1, t + 1),
            Err(Error::TooLarge { size, .. }) if size == u64::from(t) + 1
        ));
        assert!(matches!(
            check_texture_size(&l, "t", 0, 4),
            Err(Error::Unsupported(_))
        ));
    }
}
