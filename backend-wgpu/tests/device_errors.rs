//! Device-level failures, in their own process because they need devices of their own (made
//! one after the other, never two at once): no adapter, a device without
//! `FLOAT32_FILTERABLE`, the caller's error handler left in place, and a lost device.

use glam::Vec3;
use meshcolors::{
    Color, Error, Filter, MeshColors, MipChain, Query, Resolution, Sampler, TexelFormat, Topology,
};
use meshcolors_wgpu::{
    GpuContext, GpuPath, HeadlessOptions, RenderOptions, RenderTarget, Renderer, SamplerOptions,
    WgpuSampler, check_filterable,
};

fn chain() -> (Vec<Vec3>, MipChain) {
    let pos = vec![Vec3::ZERO, Vec3::X, Vec3::Y];
    let topo = Topology::from_triangles(&[[0, 1, 2]], 3).unwrap();
    let colors = MeshColors::from_fn(topo, &[Resolution::new(4).unwrap()], &pos, |s| {
        s.position.as_vec3().extend(1.0)
    })
    .unwrap();
    (pos, MipChain::build(&colors))
}

#[test]
fn no_adapter_is_a_typed_error_with_the_remedy() {
    let r = GpuContext::headless(&HeadlessOptions {
        backends: wgpu::Backends::empty(),
        ..HeadlessOptions::default()
    });
    match r {
        Err(Error::Backend(m)) => {
            assert!(m.contains("no GPU adapter"), "{m}");
            assert!(m.contains("apt-get install mesa-vulkan-drivers"), "{m}");
        }
        other => panic!("expected Error::Backend, got {other:?}"),
    }
}

mod common;
use common::require_gpu;

#[test]
fn device_failures_are_typed_errors() {
    // One test, so its devices are made one after the other.
    let instance = wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle());
    let Ok(adapter) = pollster::block_on(instance.request_adapter(&Default::default())) else {
        assert!(
            !require_gpu(),
            "MESHCOLORS_REQUIRE_GPU requires wgpu but no adapter"
        );
        common::skipped("device_failures_are_typed_errors", "no adapter");
        return;
    };
    let info = adapter.get_info();
    common::log_gpu_test(
        "ran",
        "device_failures_are_typed_errors",
        &format!("{} ({}, {:?})", info.name, info.driver, info.backend),
    );
    let (pos, chain) = chain();

    // 1. A device without FLOAT32_FILTERABLE: Rgba32Float is refused, never replaced.
    {
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            required_features: wgpu::Features::empty(),
            ..Default::default()
        }))
        .unwrap();
        let ctx = GpuContext::from_device(&adapter, device, queue);
        assert!(matches!(
            check_filterable(&ctx, TexelFormat::Rgba32Float),
            Err(Error::Unsupported(m)) if m.contains("FLOAT32_FILTERABLE")
        ));
        let opts = SamplerOptions {
            path: GpuPath::Hardware(TexelFormat::Rgba32Float),
            ..SamplerOptions::default()
        };
        assert!(matches!(
            WgpuSampler::new(&ctx, &chain, opts),
            Err(Error::Unsupported(_))
        ));
        let ro = RenderOptions {
            path: GpuPath::Hardware(TexelFormat::Rgba32Float),
            ..RenderOptions::default()
        };
        assert!(matches!(
            Renderer::new(&ctx, &chain, &pos, ro),
            Err(Error::Unsupported(_))
        ));
        // Formats it can filter still work.
        let opts = SamplerOptions {
            path: GpuPath::Hardware(TexelFormat::Rgba8Unorm),
            ..SamplerOptions::default()
        };
        let mut s = WgpuSampler::new(&ctx, &chain, opts).unwrap();
        let mut out = [Color::ZERO];
        s.sample(
            Filter::Linear,
            &[Query::new(0, [1.0, 0.0, 0.0], 0.0)],
            &mut out,
        )
        .unwrap();
        assert!(
            (out[0] - Color::new(0.0, 0.0, 0.0, 1.0))
                .abs()
                .max_element()
                < 1.0 / 255.0
        );
    }

    // 2. The caller's handlers stay theirs: a context on the caller's device installs none, so
    //    an error outside this crate's scopes reaches the handler the caller set, and this
    //    crate's own work (inside its scopes) leaves it untouched.
    {
        let (device, queue) =
            pollster::block_on(adapter.request_device(&Default::default())).unwrap();
        let seen = std::sync::Arc::new(std::sync::Mutex::new(Vec::<String>::new()));
        let s2 = seen.clone();
        device.on_uncaptured_error(std::sync::Arc::new(move |e: wgpu::Error| {
            s2.lock().unwrap().push(e.to_string());
        }));
        let ctx = GpuContext::from_device(&adapter, device, queue);
        let mut s = WgpuSampler::new(&ctx, &chain, SamplerOptions::default()).unwrap();
        let mut out = [Color::ZERO];
        s.sample(
            Filter::Linear,
            &[Query::new(0, [1.0, 0.0, 0.0], 0.0)],
            &mut out,
        )
        .unwrap();
        assert!(
            seen.lock().unwrap().is_empty(),
            "{:?}",
            seen.lock().unwrap()
        );
        // MAP_READ with MAP_WRITE is a validation error, outside any scope: the caller's.
        let _ = ctx.device().create_buffer(&wgpu::BufferDescriptor {
            label: Some("invalid on purpose"),
            size: 16,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::MAP_WRITE,
            mapped_at_creation: false,
        });
        assert_eq!(
            seen.lock().unwrap().len(),
            1,
            "the caller's handler saw nothing"
        );
        ctx.check_health().unwrap();
    }

    // 3. A lost device: every later call is Error::Backend, nothing panics, and a context that
    //    owns its device (`headless`: its device-lost callback is this crate's) says it was
    //    lost. (On a caller's device the callback is the caller's, so loss shows as the next
    //    call's Error::Backend.)
    drop(adapter);
    let ctx = GpuContext::headless(&HeadlessOptions::default()).unwrap();
    let mut s = WgpuSampler::new(&ctx, &chain, SamplerOptions::default()).unwrap();
    // An Rgba8Unorm target renders on every adapter (a GL adapter, what wgpu falls back to
    // without Vulkan, has no Rgba32Float render target); this part is about device loss.
    let ro = RenderOptions {
        target: RenderTarget {
            color_format: wgpu::TextureFormat::Rgba8Unorm,
            ..RenderTarget::default()
        },
        ..RenderOptions::default()
    };
    let r = Renderer::new(&ctx, &chain, &pos, ro).unwrap();
    ctx.device().destroy();
    let mut out = [Color::ZERO];
    let e = s.sample(
        Filter::Linear,
        &[Query::new(0, [1.0, 0.0, 0.0], 0.0)],
        &mut out,
    );
    assert!(matches!(&e, Err(Error::Backend(_))), "{e:?}");
    eprintln!("sample after destroy: {e:?}");
    let e = r.render_offscreen(8, 8, glam::Mat4::IDENTITY, Color::ZERO);
    assert!(matches!(&e, Err(Error::Backend(_))), "{e:?}");
    assert!(matches!(
        WgpuSampler::new(&ctx, &chain, SamplerOptions::default()),
        Err(Error::Backend(_))
    ));
    assert!(matches!(ctx.check_health(), Err(Error::Backend(m)) if m.contains("device lost")));
}
