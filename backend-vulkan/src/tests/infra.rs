//! The infrastructure on a real device: buffers, images, samplers, compute and graphics
//! pipelines from naga-translated WGSL, readback, limits and typed errors. Every test runs under
//! the validation layer when it is installed, and any message fails it.

use ash::vk;

use super::common::with_context;
use crate::pipeline::TargetDesc;
use crate::shader::{BindingKind, Stage, compile};
use crate::{
    Bind, Buffer, ComputePipeline, DeviceSelector, GpuContext, GraphicsPipeline, HeadlessOptions,
    Image, InitError, Location, Resource, TextureSampler,
};
use meshcolors::Error;

/// A kernel of this test only: `out[n] = a[n] * p.scale + b[n] + f32(n)`.
const AXPY: &str = r#"
struct P { scale: f32, count: u32 }
@group(0) @binding(0) var<uniform> p: P;
@group(0) @binding(1) var<storage, read> a: array<f32>;
@group(1) @binding(0) var<storage, read> b: array<f32>;
@group(1) @binding(2) var<storage, read_write> out: array<f32>;
@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let n = id.x;
    if (n >= p.count) { return; }
    out[n] = a[n] * p.scale + b[n] + f32(n);
}
"#;

/// Samples a 2-texel-wide texture along its row at `xs` (texel space), linear filter.
const RAMP: &str = r#"
@group(0) @binding(0) var tex: texture_2d<f32>;
@group(0) @binding(1) var smp: sampler;
@group(0) @binding(2) var<storage, read> xs: array<f32>;
@group(0) @binding(3) var<storage, read_write> out: array<vec4<f32>>;
@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let n = id.x;
    if (n >= arrayLength(&xs)) { return; }
    out[n] = textureSampleLevel(tex, smp, vec2<f32>(xs[n] / 2.0, 0.5), 0.0);
}
"#;

/// One triangle with per-vertex colors.
const TRI: &str = r#"
struct VsOut { @builtin(position) pos: vec4<f32>, @location(0) color: vec4<f32> }
@vertex
fn vs(@location(0) pos: vec2<f32>, @location(1) color: vec4<f32>) -> VsOut {
    var o: VsOut;
    o.pos = vec4<f32>(pos, 0.5, 1.0);
    o.color = color;
    return o;
}
@fragment
fn fs(v: VsOut) -> @location(0) vec4<f32> { return v.color; }
"#;

fn bytes_f32(v: &[f32]) -> &[u8] {
    bytemuck::cast_slice(v)
}

#[test]
fn device_reports_precision_and_limits() {
    with_context("device_reports_precision_and_limits", |ctx| {
        let info = ctx.info();
        eprintln!("device: {info:?}");
        let l = ctx.limits();
        assert_eq!(
            u32::from(info.precision.sub_texel_bits),
            l.sub_texel_precision_bits
        );
        assert_eq!(
            u32::from(info.precision.mipmap_bits),
            l.mipmap_precision_bits
        );
        // Vulkan's minimums.
        assert!(info.precision.sub_texel_bits >= 4);
        assert!(info.precision.mipmap_bits >= 4);
        assert!(info.max_image_dimension_2d >= 4096);
    });
}

#[test]
fn reflection_follows_the_wgsl_bindings() {
    let s = compile(AXPY, "main", Stage::Compute).expect("compiles");
    let got: Vec<_> = s
        .bindings
        .iter()
        .map(|b| (b.group, b.binding, b.kind))
        .collect();
    assert_eq!(
        got,
        vec![
            (0, 0, BindingKind::Uniform),
            (0, 1, BindingKind::StorageRead),
            (1, 0, BindingKind::StorageRead),
            (1, 2, BindingKind::StorageReadWrite),
        ]
    );
    assert_eq!(s.workgroup_size, [64, 1, 1]);
    assert_eq!(s.words[0], 0x0723_0203, "SPIR-V magic");
    let v = compile(TRI, "vs", Stage::Vertex).expect("compiles");
    assert_eq!(v.vertex_inputs.len(), 2);
    assert_eq!(v.vertex_inputs[1].format, vk::Format::R32G32B32A32_SFLOAT);
    let f = compile(TRI, "fs", Stage::Fragment).expect("compiles");
    assert_eq!(f.color_outputs, 1);
}

/// Every entry point of the shared shaders translates and validates (naga), and, where
/// `spirv-val` is installed, passes it too.
#[test]
fn shared_shaders_translate_and_validate() {
    let entries = [
        (
            meshcolors_gpu::shaders::EXACT,
            "cs_sample_exact",
            Stage::Compute,
        ),
        (
            meshcolors_gpu::shaders::RENDER_VERTEX,
            "mc_vs_exact",
            Stage::Vertex,
        ),
        (meshcolors_gpu::shaders::EXACT, "fs_exact", Stage::Fragment),
        (
            meshcolors_gpu::shaders::HARDWARE,
            "cs_sample_hw",
            Stage::Compute,
        ),
        (
            meshcolors_gpu::shaders::RENDER_VERTEX,
            "mc_vs_hardware",
            Stage::Vertex,
        ),
        (meshcolors_gpu::shaders::HARDWARE, "fs_hw", Stage::Fragment),
    ];
    let spirv_val = std::process::Command::new("spirv-val")
        .arg("--version")
        .output()
        .is_ok();
    if !spirv_val {
        eprintln!("spirv-val not installed: naga's validator only");
    }
    for (src, entry, stage) in entries {
        let s = compile(src, entry, stage).unwrap_or_else(|e| panic!("{entry}: {e}"));
        assert!(!s.bindings.is_empty(), "{entry}");
        if spirv_val {
            let path = std::env::temp_dir().join(format!("meshcolors-{entry}.spv"));
            let bytes: Vec<u8> = s.words.iter().flat_map(|w| w.to_le_bytes()).collect();
            std::fs::write(&path, bytes).unwrap();
            let out = std::process::Command::new("spirv-val")
                .args(["--target-env", "vulkan1.1"])
                .arg(&path)
                .output()
                .unwrap();
            assert!(
                out.status.success(),
                "{entry}: {}",
                String::from_utf8_lossy(&out.stderr)
            );
        }
    }
    // The bindings are those the headers document: exact group 0 bindings 0..=4 for compute.
    let cs = compile(
        meshcolors_gpu::shaders::EXACT,
        "cs_sample_exact",
        Stage::Compute,
    )
    .unwrap();
    let got: Vec<_> = cs
        .bindings
        .iter()
        .map(|b| (b.group, b.binding, b.kind))
        .collect();
    assert_eq!(
        got,
        vec![
            (0, 0, BindingKind::StorageRead),
            (0, 1, BindingKind::StorageRead),
            (0, 2, BindingKind::Uniform),
            (0, 3, BindingKind::StorageRead),
            (0, 4, BindingKind::StorageReadWrite),
        ]
    );
    let hw = compile(meshcolors_gpu::shaders::HARDWARE, "fs_hw", Stage::Fragment).unwrap();
    let got: Vec<_> = hw
        .bindings
        .iter()
        .map(|b| (b.group, b.binding, b.kind))
        .collect();
    assert_eq!(
        got,
        vec![
            (0, 0, BindingKind::StorageRead),
            (0, 1, BindingKind::SampledImage),
            (0, 2, BindingKind::Sampler),
            (0, 3, BindingKind::Uniform),
        ]
    );
}

#[test]
fn bad_wgsl_is_a_typed_error() {
    let e = compile("fn main( {", "main", Stage::Compute).unwrap_err();
    assert!(
        matches!(e, Error::Backend(ref m) if m.starts_with("WGSL parse")),
        "{e}"
    );
    // Parses but does not validate: a store to a read-only buffer.
    let ro = "@group(0) @binding(0) var<storage, read> a: array<f32>;\n@compute @workgroup_size(1) fn main() { a[0] = 1.0; }";
    let e = compile(ro, "main", Stage::Compute).unwrap_err();
    assert!(matches!(e, Error::Backend(_)), "{e}");
    let e = compile(AXPY, "nope", Stage::Compute).unwrap_err();
    assert!(
        matches!(e, Error::Backend(ref m) if m.contains("nope")),
        "{e}"
    );
}

#[test]
fn compute_round_trip_is_exact() {
    with_context("compute_round_trip_is_exact", |ctx| {
        let n = 1000usize;
        let a: Vec<f32> = (0..n).map(|i| i as f32 * 0.5).collect();
        let b: Vec<f32> = (0..n).map(|i| 1.0 / (i as f32 + 1.0)).collect();
        let mut p = [0u8; 8];
        p[..4].copy_from_slice(&2.0f32.to_le_bytes());
        p[4..].copy_from_slice(&(n as u32).to_le_bytes());
        let storage = vk::BufferUsageFlags::STORAGE_BUFFER;
        let pb = Buffer::with_data(
            ctx,
            &p,
            vk::BufferUsageFlags::UNIFORM_BUFFER,
            Location::Host,
        )
        .unwrap();
        let ab = Buffer::with_data(ctx, bytes_f32(&a), storage, Location::Device).unwrap();
        let bb = Buffer::with_data(ctx, bytes_f32(&b), storage, Location::Host).unwrap();
        let ob = Buffer::new(ctx, (n * 4) as u64, storage, Location::Device).unwrap();
        let pipe =
            ComputePipeline::new(ctx, &compile(AXPY, "main", Stage::Compute).unwrap()).unwrap();
        let binds = [
            Bind::new(0, 0, Resource::Buffer(&pb)),
            Bind::new(0, 1, Resource::Buffer(&ab)),
            Bind::new(1, 0, Resource::Buffer(&bb)),
            Bind::new(1, 2, Resource::Buffer(&ob)),
        ];
        pipe.dispatch(ctx, &binds, [(n as u32).div_ceil(64), 1, 1])
            .unwrap();
        let mut raw = vec![0u8; n * 4];
        ob.read(ctx, 0, &mut raw).unwrap();
        let got: Vec<f32> = bytemuck::pod_collect_to_vec(&raw);
        let mut fused = 0;
        for i in 0..n {
            let want = a[i] * 2.0 + b[i] + i as f32;
            // a * 2 is exact, so a fused multiply-add cannot change the result.
            assert_eq!(got[i].to_bits(), want.to_bits(), "element {i}");
            fused += usize::from(got[i] != want);
        }
        assert_eq!(fused, 0);
        // A missing binding is a typed error, not a validation error or a crash.
        let e = pipe.dispatch(ctx, &binds[..3], [1, 1, 1]).unwrap_err();
        assert!(
            matches!(e, Error::Backend(ref m) if m.contains("@group(1) @binding(2)")),
            "{e}"
        );
        // A wrong kind too.
        let wrong = [
            binds[0],
            binds[1],
            binds[2],
            Bind::new(1, 2, Resource::Buffer(&pb)),
        ];
        let s = TextureSampler::new(ctx, vk::Filter::LINEAR).unwrap();
        let wrong2 = [
            binds[0],
            binds[1],
            binds[2],
            Bind::new(1, 2, Resource::Sampler(&s)),
        ];
        // A uniform buffer where a storage buffer goes (the validation layer caught this
        // before the check existed).
        let e = pipe.dispatch(ctx, &wrong, [1, 1, 1]).unwrap_err();
        assert!(
            matches!(e, Error::Backend(ref m) if m.contains("STORAGE_BUFFER")),
            "{e}"
        );
        let e = pipe.dispatch(ctx, &wrong2, [1, 1, 1]).unwrap_err();
        assert!(
            matches!(e, Error::Backend(ref m) if m.contains("needs")),
            "{e}"
        );
        // Too many workgroups.
        let max = ctx.limits().max_compute_work_group_count[0];
        let e = pipe.dispatch(ctx, &binds, [max + 1, 1, 1]).unwrap_err();
        assert!(
            matches!(
                e,
                Error::TooLarge {
                    what: "workgroup count",
                    ..
                }
            ),
            "{e}"
        );
    });
}

/// The 2-texel ramp of gpu-on-cpu.md: a linear sampler between two texel centres, on every
/// format the device can filter. UNORM resolves at least `2^subTexelPrecisionBits` weight
/// steps (the reported precision is a minimum); float formats at least as many steps as
/// positions up to 2^16.
#[test]
fn linear_sampler_ramp_matches_the_precision_model() {
    with_context("linear_sampler_ramp_matches_the_precision_model", |ctx| {
        let pipe =
            ComputePipeline::new(ctx, &compile(RAMP, "main", Stage::Compute).unwrap()).unwrap();
        let smp = TextureSampler::new(ctx, vk::Filter::LINEAR).unwrap();
        let positions = 4096u32;
        // Texel centres at 0.5 and 1.5; sample strictly between.
        let xs: Vec<f32> = (0..=positions)
            .map(|k| 0.5 + k as f32 / positions as f32)
            .collect();
        let xb = Buffer::with_data(
            ctx,
            bytes_f32(&xs),
            vk::BufferUsageFlags::STORAGE_BUFFER,
            Location::Host,
        )
        .unwrap();
        let ob = Buffer::new(
            ctx,
            xs.len() as u64 * 16,
            vk::BufferUsageFlags::STORAGE_BUFFER,
            Location::Host,
        )
        .unwrap();
        let bits = ctx.precision().sub_texel_bits;
        for (format, texels) in [
            (
                vk::Format::R8G8B8A8_UNORM,
                vec![0u8, 0, 0, 255, 255, 255, 255, 255],
            ),
            (
                vk::Format::R32G32B32A32_SFLOAT,
                bytemuck::cast_slice(&[0.0f32, 0.0, 0.0, 1.0, 1.0, 1.0, 1.0, 1.0]).to_vec(),
            ),
        ] {
            let feats = ctx.format_features(format);
            if !feats.contains(vk::FormatFeatureFlags::SAMPLED_IMAGE_FILTER_LINEAR) {
                eprintln!("{format:?}: no linear filtering on this device");
                continue;
            }
            let img = Image::new(ctx, 2, 1, format, vk::ImageUsageFlags::SAMPLED).unwrap();
            img.upload(ctx, &texels, vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL)
                .unwrap();
            let binds = [
                Bind::new(0, 0, Resource::Image(&img)),
                Bind::new(0, 1, Resource::Sampler(&smp)),
                Bind::new(0, 2, Resource::Buffer(&xb)),
                Bind::new(0, 3, Resource::Buffer(&ob)),
            ];
            pipe.dispatch(ctx, &binds, [(xs.len() as u32).div_ceil(64), 1, 1])
                .unwrap();
            let mut raw = vec![0u8; xs.len() * 16];
            ob.read(ctx, 0, &mut raw).unwrap();
            let got: Vec<[f32; 4]> = bytemuck::pod_collect_to_vec(&raw);
            let mut distinct: Vec<u32> = got.iter().map(|c| c[0].to_bits()).collect();
            distinct.sort_unstable();
            distinct.dedup();
            let max_err = got
                .iter()
                .zip(&xs)
                .map(|(c, x)| (c[0] - (x - 0.5)).abs())
                .fold(0.0f32, f32::max);
            eprintln!(
                "{format:?}: {} distinct outputs for {} positions, max |err| {max_err:e}, subTexelPrecisionBits {bits}",
                distinct.len(),
                xs.len()
            );
            let on = |k: f32| got.iter().filter(|c| (c[0] * k).fract() == 0.0).count();
            eprintln!(
                "{format:?}: outputs on the 1/256 grid {}, on the 1/255 grid {} (of {})",
                on(256.0),
                on(255.0),
                got.len()
            );
            if format == vk::Format::R8G8B8A8_UNORM {
                let mut hits = [0usize; 4];
                for (c, x) in got.iter().zip(&xs) {
                    let a = f64::from(x - 0.5);
                    for (n, (wr, rr)) in
                        [(true, true), (true, false), (false, true), (false, false)]
                            .iter()
                            .enumerate()
                    {
                        let w = if *wr {
                            (a * 256.0).round()
                        } else {
                            (a * 256.0).floor()
                        };
                        let v = w * 255.0 / 256.0;
                        let k = if *rr { v.round() } else { v.floor() };
                        hits[n] += usize::from(((k / 255.0) as f32 - c[0]).abs() < 2e-7);
                    }
                }
                eprintln!(
                    "UNORM ramp vs models (weight nearest/floor x result nearest/floor, within 2e-7): {hits:?} of {}",
                    got.len()
                );
            }
            // Monotone in x; ends exact; alpha stays 1.
            assert!(got.windows(2).all(|w| w[0][0] <= w[1][0]));
            assert_eq!(got[0][0], 0.0);
            assert_eq!(got[xs.len() - 1][0], 1.0);
            assert!(got.iter().all(|c| c[3] == 1.0));
            if format == vk::Format::R8G8B8A8_UNORM {
                // subTexelPrecisionBits is a minimum: the ramp resolves at least its 2^bits + 1
                // weights, as far as an 8-bit result can tell them apart (256 values): lavapipe
                // gives exactly 256 (8-bit weights, 8-bit results); SwiftShader as Chromium
                // builds it filters UNORM with f32 weights and resolves every position. Each
                // result is within one weight step and one 8-bit step of the ramp.
                let resolvable = ((1usize << bits) + 1).min(256);
                assert!(distinct.len() >= resolvable, "{}", distinct.len());
                assert!(max_err <= 1.0 / (1u32 << bits) as f32 + 1.0 / 255.0);
            } else {
                assert!(
                    distinct.len() as u32 >= positions / 16,
                    "{}",
                    distinct.len()
                );
                assert!(max_err <= 1.0 / (1u32 << bits) as f32, "{max_err}");
            }
        }
    });
}

#[test]
fn render_a_triangle_and_read_it_back() {
    with_context("render_a_triangle_and_read_it_back", |ctx| {
        let vs = compile(TRI, "vs", Stage::Vertex).unwrap();
        let fs = compile(TRI, "fs", Stage::Fragment).unwrap();
        let desc = TargetDesc {
            color: vk::Format::R32G32B32A32_SFLOAT,
            depth: true,
            cull_back: false,
        };
        let pipe = GraphicsPipeline::new(ctx, &vs, &fs, desc).unwrap();
        let (w, h) = (64u32, 48u32);
        let color =
            Image::new(ctx, w, h, desc.color, vk::ImageUsageFlags::COLOR_ATTACHMENT).unwrap();
        let depth = Image::new(
            ctx,
            w,
            h,
            vk::Format::D32_SFLOAT,
            vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT,
        )
        .unwrap();
        // A triangle covering the top-left half: (-1,1) top-left, (1,1) top-right,
        // (-1,-1) bottom-left in wgpu's clip space (y up).
        // Interleaved: position (vec2), color (vec4).
        let verts = [
            -1.0f32, 1.0, 1.0, 0.0, 0.0, 1.0, //
            1.0, 1.0, 1.0, 0.0, 0.0, 1.0, //
            -1.0, -1.0, 1.0, 0.0, 0.0, 1.0,
        ];
        let vb = vk::BufferUsageFlags::VERTEX_BUFFER;
        let buf = Buffer::with_data(ctx, bytes_f32(&verts), vb, Location::Device).unwrap();
        pipe.draw(
            ctx,
            &color,
            Some(&depth),
            [0.0, 0.0, 1.0, 1.0],
            &[],
            Some(&buf),
            3,
        )
        .unwrap();
        let raw = color
            .read(ctx, vk::ImageLayout::TRANSFER_SRC_OPTIMAL)
            .unwrap();
        let px: Vec<[f32; 4]> = bytemuck::pod_collect_to_vec(&raw);
        let at = |x: u32, y: u32| px[(y * w + x) as usize];
        // Row 0 is the top: wgpu's orientation.
        assert_eq!(at(2, 2), [1.0, 0.0, 0.0, 1.0]);
        assert_eq!(at(w - 3, h - 3), [0.0, 0.0, 1.0, 1.0]);
        let red = px.iter().filter(|p| p[0] == 1.0).count();
        let half = (w * h) as f32 / 2.0;
        assert!(
            (red as f32 - half).abs() < (w + h) as f32,
            "{red} red pixels"
        );
        // No vertex buffer, or one without vertex usage: typed errors.
        let e = pipe
            .draw(ctx, &color, Some(&depth), [0.0; 4], &[], None, 3)
            .unwrap_err();
        assert!(
            matches!(e, Error::Backend(ref m) if m.contains("needs")),
            "{e}"
        );
        let sb = Buffer::new(
            ctx,
            96,
            vk::BufferUsageFlags::STORAGE_BUFFER,
            Location::Host,
        )
        .unwrap();
        let e = pipe
            .draw(ctx, &color, Some(&depth), [0.0; 4], &[], Some(&sb), 3)
            .unwrap_err();
        assert!(
            matches!(e, Error::Backend(ref m) if m.contains("VERTEX_BUFFER")),
            "{e}"
        );
    });
}

#[test]
fn sizes_over_limits_are_typed_errors() {
    with_context("sizes_over_limits_are_typed_errors", |ctx| {
        let lim = *ctx.limits();
        let e = Buffer::new(
            ctx,
            u64::from(lim.max_storage_buffer_range) + 16,
            vk::BufferUsageFlags::STORAGE_BUFFER,
            Location::Device,
        )
        .unwrap_err();
        assert!(
            matches!(
                e,
                Error::TooLarge {
                    what: "storage buffer",
                    ..
                }
            ),
            "{e}"
        );
        // Larger than any memory heap: refused before vkAllocateMemory.
        let e = Buffer::new(
            ctx,
            1 << 52,
            vk::BufferUsageFlags::TRANSFER_DST,
            Location::Device,
        )
        .unwrap_err();
        assert!(matches!(e, Error::TooLarge { .. }), "{e}");
        eprintln!("2^52-byte buffer: {e}");
        let e = Image::new(
            ctx,
            lim.max_image_dimension2_d + 1,
            1,
            vk::Format::R8G8B8A8_UNORM,
            vk::ImageUsageFlags::SAMPLED,
        )
        .unwrap_err();
        assert!(
            matches!(
                e,
                Error::TooLarge {
                    what: "image width",
                    ..
                }
            ),
            "{e}"
        );
        // A format that cannot be a color attachment.
        let e = Image::new(
            ctx,
            4,
            4,
            vk::Format::BC1_RGB_UNORM_BLOCK,
            vk::ImageUsageFlags::COLOR_ATTACHMENT,
        )
        .unwrap_err();
        assert!(matches!(e, Error::Unsupported(_)), "{e}");
        let b = Buffer::new(
            ctx,
            16,
            vk::BufferUsageFlags::STORAGE_BUFFER,
            Location::Host,
        )
        .unwrap();
        let e = b.write(ctx, 8, &[0u8; 16]).unwrap_err();
        assert!(matches!(e, Error::TooLarge { .. }), "{e}");
    });
}

#[test]
fn no_matching_device_and_no_loader_are_typed() {
    let _ = with_context("no_matching_device_and_no_loader_are_typed", |_ctx| {});
    let e = GpuContext::headless(&HeadlessOptions {
        loader_path: Some("/nonexistent/libvulkan.so.1".into()),
        ..HeadlessOptions::default()
    })
    .unwrap_err();
    assert!(matches!(e, InitError::NoLoader(_)), "{e}");
    let r = GpuContext::headless(&HeadlessOptions {
        selector: DeviceSelector {
            name_contains: Some("no such device name 1234".into()),
        },
        ..HeadlessOptions::default()
    });
    match r {
        Err(InitError::NoDevice(m)) => eprintln!("{m}"),
        Err(InitError::NoLoader(m)) => super::common::skipped(
            "no_matching_device_and_no_loader_are_typed",
            &format!("no loader: {m}"),
        ),
        other => panic!("expected NoDevice, got {other:?}"),
    }
}

/// A device the caller created: wrapped with `GpuContext::from_raw`, used, and dropped without
/// destroying the caller's device, which the caller then destroys and must still be able to
/// use. (The layer, enabled on the caller's instance without a messenger, prints any leak.)
#[test]
fn callers_device_is_borrowed_not_owned() {
    let _guard = super::common::lock();
    // SAFETY: loading the system loader; kept alive until the end of the test.
    let entry = match unsafe { ash::Entry::load() } {
        Ok(e) => e,
        Err(e) => {
            assert!(
                !super::common::require_gpu(),
                "MESHCOLORS_REQUIRE_GPU=1 but {e}"
            );
            super::common::skipped(
                "callers_device_is_borrowed_not_owned",
                &format!("no loader: {e}"),
            );
            return;
        }
    };
    let app = vk::ApplicationInfo::default().api_version(vk::API_VERSION_1_1);
    let layers = [crate::VALIDATION_LAYER.as_ptr()];
    // SAFETY: plain query.
    let have_layer = unsafe { entry.enumerate_instance_layer_properties() }
        .unwrap_or_default()
        .iter()
        .any(|l| l.layer_name_as_c_str() == Ok(crate::VALIDATION_LAYER));
    let mut info = vk::InstanceCreateInfo::default().application_info(&app);
    if have_layer {
        info = info.enabled_layer_names(&layers);
    }
    // SAFETY: valid create info; destroyed at the end.
    let instance = match unsafe { entry.create_instance(&info, None) } {
        Ok(i) => i,
        Err(e) => {
            assert!(
                !super::common::require_gpu(),
                "MESHCOLORS_REQUIRE_GPU=1 but {e:?}"
            );
            super::common::skipped(
                "callers_device_is_borrowed_not_owned",
                &format!("no instance: {e:?}"),
            );
            return;
        }
    };
    // SAFETY: valid instance.
    let pds = unsafe { instance.enumerate_physical_devices() }.unwrap_or_default();
    let found = pds.iter().find_map(|&pd| {
        // SAFETY: `pd` belongs to `instance`.
        let fams = unsafe { instance.get_physical_device_queue_family_properties(pd) };
        fams.iter()
            .position(|f| {
                f.queue_flags
                    .contains(vk::QueueFlags::GRAPHICS | vk::QueueFlags::COMPUTE)
            })
            .map(|q| (pd, q as u32))
    });
    let Some((pd, family)) = found else {
        // SAFETY: nothing was created from the instance.
        unsafe { instance.destroy_instance(None) };
        assert!(
            !super::common::require_gpu(),
            "MESHCOLORS_REQUIRE_GPU=1 but no device"
        );
        super::common::skipped("callers_device_is_borrowed_not_owned", "no device");
        return;
    };
    let prio = [1.0f32];
    let qi = [vk::DeviceQueueCreateInfo::default()
        .queue_family_index(family)
        .queue_priorities(&prio)];
    // SAFETY: valid physical device and create info.
    let device = unsafe {
        instance.create_device(
            pd,
            &vk::DeviceCreateInfo::default().queue_create_infos(&qi),
            None,
        )
    }
    .expect("device");
    // SAFETY: queue 0 of `family` was requested.
    let queue = unsafe { device.get_device_queue(family, 0) };
    let raw = crate::RawHandles {
        entry: entry.clone(),
        instance: instance.clone(),
        physical: pd,
        device: device.clone(),
        queue,
        queue_family: family,
        dynamic_rendering: false,
    };
    {
        // SAFETY: the handles belong together and outlive the context (dropped in this block).
        let ctx = unsafe { GpuContext::from_raw(raw) }.expect("wrap");
        assert!(!ctx.validation_enabled());
        let b = Buffer::with_data(
            &ctx,
            &[1, 2, 3, 4],
            vk::BufferUsageFlags::STORAGE_BUFFER,
            Location::Host,
        )
        .unwrap();
        let mut back = [0u8; 4];
        b.read(&ctx, 0, &mut back).unwrap();
        assert_eq!(back, [1, 2, 3, 4]);
    }
    // Still ours and still valid: this would fail (or crash) if the context had destroyed it.
    // SAFETY: the context and everything made from it are gone; nothing is in flight.
    unsafe {
        device.device_wait_idle().expect("device still valid");
        device.destroy_device(None);
        instance.destroy_instance(None);
    }
}
