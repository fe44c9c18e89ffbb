//! Volume and host geometry intermixed: rays end at the geometry's depth, exactly in
//! orthographic and perspective views, and the volume composites over its colour;
//! the GPU against the CPU twin fed the same depth and colour images.

use glam::Vec3;
use lumivox::wgpu;
use lumivox::{
    Camera, GeometryLayer, GpuVolume, Projection, RenderSettings, RenderTarget, Renderer,
    TransferFunction,
};
use lumivox_tests::{gpu, renderer, volume_from_fn};

/// Depth and colour images cleared to constants by a render pass, as a host's
/// pipeline would leave them where its geometry covers every pixel.
fn flat_geometry(size: [u32; 2], depth: f32, color: [f64; 4]) -> (wgpu::Texture, wgpu::Texture) {
    let ctx = gpu();
    let texture = |format, usage| {
        ctx.device.create_texture(&wgpu::TextureDescriptor {
            label: Some("test geometry"),
            size: wgpu::Extent3d {
                width: size[0],
                height: size[1],
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format,
            usage,
            view_formats: &[],
        })
    };
    let usage = wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING;
    let d = texture(wgpu::TextureFormat::Depth32Float, usage);
    let c = texture(wgpu::TextureFormat::Rgba16Float, usage);
    let (dv, cv) = (
        d.create_view(&Default::default()),
        c.create_view(&Default::default()),
    );
    let mut encoder = ctx.device.create_command_encoder(&Default::default());
    encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
        label: Some("clear"),
        color_attachments: &[Some(wgpu::RenderPassColorAttachment {
            view: &cv,
            depth_slice: None,
            resolve_target: None,
            ops: wgpu::Operations {
                load: wgpu::LoadOp::Clear(wgpu::Color {
                    r: color[0],
                    g: color[1],
                    b: color[2],
                    a: color[3],
                }),
                store: wgpu::StoreOp::Store,
            },
        })],
        depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
            view: &dv,
            depth_ops: Some(wgpu::Operations {
                load: wgpu::LoadOp::Clear(depth),
                store: wgpu::StoreOp::Store,
            }),
            stencil_ops: None,
        }),
        timestamp_writes: None,
        occlusion_query_set: None,
        multiview_mask: None,
    });
    ctx.queue.submit([encoder.finish()]);
    (d, c)
}

/// A 24³ homogeneous cube (scene extent 1, so z ∈ [−½, ½]) seen down −Z from z = 3,
/// behind it a red wall at view distance v: what is left of the cube in front of the
/// wall, (1 − a)^(voxels), over red. Tolerances set on llvmpipe (Mesa 22.3.6), where
/// the GPU is 9e-5 from the closed form and 6e-8 from the twin.
#[test]
fn rays_stop_at_the_geometry_in_orthographic_and_perspective_views() {
    let ctx = gpu();
    let volume = volume_from_fn([24, 24, 24], |_, _, _| 0.5);
    let gv = GpuVolume::upload(ctx, &volume).unwrap();
    let tf = TransferFunction::constant([1.0; 3], 0.1);
    let size = [9u32, 9];
    let (near, far) = (0.5f32, 10.0f32);
    for projection in [
        Projection::Orthographic { height: 0.5 },
        Projection::Perspective { vfov_deg: 6.0 },
    ] {
        let camera = Camera {
            projection,
            eye: Vec3::new(0.0, 0.0, 3.0),
            target: Vec3::ZERO,
            up: Vec3::Y,
            near: 1e-3,
        };
        let basis = camera.basis(size[0], size[1]).unwrap();
        // The wall at view distance 3.1: 0.6 scene units = 14.4 voxels into the cube.
        let v = 3.1f32;
        let depth = basis
            .projection_matrix(near, far)
            .project_point3(
                basis
                    .view_matrix()
                    .transform_point3(Vec3::new(0.0, 0.0, 3.0 - v)),
            )
            .z;
        let (d, c) = flat_geometry(size, depth, [1.0, 0.0, 0.0, 1.0]);
        let geometry = GeometryLayer {
            depth: &d,
            color: &c,
            near,
            far,
        };
        let settings = RenderSettings {
            jitter: true,
            ert_threshold: 2.0,
            background: [0.0, 0.0, 1.0, 1.0],
            ..Default::default()
        };
        let mut target = RenderTarget::new(ctx, size[0], size[1]).unwrap();
        renderer()
            .render_with_geometry(ctx, &gv, &tf, &camera, &settings, &mut target, &geometry)
            .unwrap();
        let image = target.read_linear(ctx).unwrap();
        let centre = image[(4 * size[0] + 4) as usize];
        let t = 0.9f32.powf((v - 2.5) * 24.0);
        let want = [(1.0 - t) + t, 1.0 - t, 1.0 - t];
        for ch in 0..3 {
            assert!(
                (centre[ch] - want[ch]).abs() < 2e-3,
                "{projection:?}: centre {centre:?}, expected {want:?} (T = {t})"
            );
        }

        // The twin, fed the same depth and colour.
        let texels = lumivox::texels::Texels::encode(&volume, gv.format);
        let table = Renderer::transfer_table(&tf, &settings);
        let mut u = Renderer::uniforms(&gv, &camera, &settings, size).unwrap();
        (u.geometry, u.geometry_near, u.geometry_far) = (1, near, far);
        let depths = vec![depth; (size[0] * size[1]) as usize];
        let colors = vec![[1.0, 0.0, 0.0, 1.0]; depths.len()];
        let (_, distance) = lumivox_reference::bricks::frame_bricks(
            &texels,
            &gv.bricks.layout,
            &u,
            &table,
            settings.mode,
        );
        let inputs = lumivox_reference::raycast::Inputs {
            multires: None,
            texels: &texels,
            tf_table: &table,
            u: &u,
            brick_distance: &distance,
            geometry: Some(lumivox_reference::raycast::GeometryImages {
                depth: &depths,
                color: &colors,
            }),
            light: None,
        };
        let cpu = lumivox_reference::raycast::render(&inputs, settings.mode);
        let diff = lumivox_tests::max_abs_diff(&image, &cpu);
        eprintln!(
            "{projection:?}: closed form off by {:.1e}, twin by {diff:.1e}",
            (0..3)
                .map(|c| (centre[c] - want[c]).abs())
                .fold(0.0, f32::max)
        );
        assert!(diff < 1e-3, "{projection:?}: GPU and twin differ by {diff}");
    }
}

#[test]
fn a_geometry_layer_of_the_wrong_size_or_format_is_refused() {
    let ctx = gpu();
    let volume = volume_from_fn([8, 8, 8], |_, _, _| 0.5);
    let gv = GpuVolume::upload(ctx, &volume).unwrap();
    let (d, c) = flat_geometry([4, 4], 0.5, [0.0; 4]);
    let mut target = RenderTarget::new(ctx, 8, 8).unwrap();
    let camera = Camera::framing_unit_volume();
    let tf = TransferFunction::grey_ramp();
    let settings = RenderSettings::default();
    let mut r = renderer();
    let e = r
        .render_with_geometry(
            ctx,
            &gv,
            &tf,
            &camera,
            &settings,
            &mut target,
            &GeometryLayer {
                depth: &d,
                color: &c,
                near: 0.1,
                far: 10.0,
            },
        )
        .unwrap_err();
    assert!(e.to_string().contains("4x4"), "{e}");
    let (d, c) = flat_geometry([8, 8], 0.5, [0.0; 4]);
    let e = r
        .render_with_geometry(
            ctx,
            &gv,
            &tf,
            &camera,
            &settings,
            &mut target,
            &GeometryLayer {
                depth: &d,
                color: &c,
                near: 1.0,
                far: 0.5,
            },
        )
        .unwrap_err();
    assert!(e.to_string().contains("near"), "{e}");
}
