//! A biopsy needle in the chest CT: the host application renders a mesh with its own
//! wgpu render pipeline (colour and depth, with lumivox's camera matrices), then
//! lumivox ray-casts the volume up to the mesh's depth and composites over it.
//!
//! `cargo run -p lumivox-examples --bin needle -- [OUT.png] [SIZE]`

use anyhow::{Context, Result};
use lumivox::glam::{Mat4, Vec3};
use lumivox::wgpu;
use lumivox::wgpu::util::DeviceExt;
use lumivox::{GeometryLayer, GpuContext, GpuVolume, RenderTarget, Renderer, TransferFunction};

const NEAR: f32 = 0.01;
const FAR: f32 = 20.0;
const SEGMENTS: usize = 32;

/// Vertices (position, normal) and triangle indices.
#[derive(Default)]
struct Mesh {
    vertices: Vec<[f32; 6]>,
    indices: Vec<u32>,
}

impl Mesh {
    /// A capped cone frustum along `a → b` with radii `ra`, `rb` (0 makes a tip).
    fn frustum(&mut self, a: Vec3, b: Vec3, ra: f32, rb: f32) {
        let axis = (b - a).normalize();
        let side = axis.any_orthonormal_vector();
        let other = axis.cross(side);
        let slope = (ra - rb) / (b - a).length();
        let base = self.vertices.len() as u32;
        for k in 0..=SEGMENTS {
            let angle = k as f32 / SEGMENTS as f32 * std::f32::consts::TAU;
            let radial = side * angle.cos() + other * angle.sin();
            let normal = (radial + axis * slope).normalize();
            for (centre, r) in [(a, ra), (b, rb)] {
                let p = centre + radial * r;
                self.vertices
                    .push([p.x, p.y, p.z, normal.x, normal.y, normal.z]);
            }
        }
        for k in 0..SEGMENTS as u32 {
            let i = base + 2 * k;
            self.indices
                .extend_from_slice(&[i, i + 1, i + 2, i + 1, i + 3, i + 2]);
        }
        // Caps.
        for (centre, r, n) in [(a, ra, -axis), (b, rb, axis)] {
            if r <= 0.0 {
                continue;
            }
            let c = self.vertices.len() as u32;
            self.vertices
                .push([centre.x, centre.y, centre.z, n.x, n.y, n.z]);
            for k in 0..=SEGMENTS {
                let angle = k as f32 / SEGMENTS as f32 * std::f32::consts::TAU;
                let p = centre + (side * angle.cos() + other * angle.sin()) * r;
                self.vertices.push([p.x, p.y, p.z, n.x, n.y, n.z]);
            }
            for k in 0..SEGMENTS as u32 {
                self.indices.extend_from_slice(&[c, c + 1 + k, c + 2 + k]);
            }
        }
    }

    fn transformed(mut self, m: Mat4) -> Self {
        for v in &mut self.vertices {
            let p = m.transform_point3(Vec3::new(v[0], v[1], v[2]));
            let n = m.transform_vector3(Vec3::new(v[3], v[4], v[5])).normalize();
            *v = [p.x, p.y, p.z, n.x, n.y, n.z];
        }
        self
    }
}

/// The needle in world space (mm): hub outside the chest, shaft, bevelled tip inside.
fn needle() -> Mesh {
    let entry = Vec3::new(-25.0, 200.0, -105.0);
    let tip = Vec3::new(-140.0, 185.0, -140.0);
    let dir = (tip - entry).normalize();
    let mut mesh = Mesh::default();
    mesh.frustum(entry - dir * 40.0, entry - dir * 10.0, 7.0, 7.0); // hub
    mesh.frustum(entry - dir * 10.0, tip - dir * 6.0, 1.6, 1.6); // shaft
    mesh.frustum(tip - dir * 6.0, tip, 1.6, 0.0); // tip
    mesh
}

fn texture(ctx: &GpuContext, size: [u32; 2], format: wgpu::TextureFormat) -> wgpu::Texture {
    ctx.device.create_texture(&wgpu::TextureDescriptor {
        label: Some("needle"),
        size: wgpu::Extent3d {
            width: size[0],
            height: size[1],
            depth_or_array_layers: 1,
        },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING,
        view_formats: &[],
    })
}

fn main() -> Result<()> {
    // Quiet on a headless machine (no Wayland session): see the README.
    // SAFETY: first thing in main, before any other thread starts.
    #[allow(unsafe_code)]
    unsafe {
        lumivox::quiet_headless_device_select()
    };
    let mut args = std::env::args().skip(1);
    let out = args.next().unwrap_or_else(|| "needle.png".into());
    let edge: u32 = args
        .next()
        .map(|s| s.parse())
        .transpose()
        .context("SIZE must be a number")?
        .unwrap_or(512);
    let size = [edge, edge];

    let ctx = GpuContext::new()?;
    let volume = lumivox::assets::default_volume()?;
    let scene = lumivox::assets::default_scene()?;
    let gpu_volume = GpuVolume::upload(&ctx, &volume)?;
    let camera = scene.camera();
    let basis = camera.basis(size[0], size[1])?;
    let clip_from_scene = basis.projection_matrix(NEAR, FAR) * basis.view_matrix();

    // The host's part: its mesh, in the volume's scene frame, drawn with depth.
    let mesh = needle().transformed(gpu_volume.geometry.scene_from_world);
    let vertices = ctx
        .device
        .create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("needle vertices"),
            contents: lumivox::bytemuck::cast_slice(&mesh.vertices),
            usage: wgpu::BufferUsages::VERTEX,
        });
    let indices = ctx
        .device
        .create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("needle indices"),
            contents: lumivox::bytemuck::cast_slice(&mesh.indices),
            usage: wgpu::BufferUsages::INDEX,
        });
    let mut frame_uniforms = clip_from_scene.to_cols_array().to_vec();
    frame_uniforms.extend_from_slice(&[basis.eye.x, basis.eye.y, basis.eye.z, 1.0]);
    frame_uniforms.extend_from_slice(&[0.75, 0.78, 0.82, 1.0]);
    let uniforms = ctx
        .device
        .create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("needle frame"),
            contents: lumivox::bytemuck::cast_slice(&frame_uniforms),
            usage: wgpu::BufferUsages::UNIFORM,
        });
    let module = ctx
        .device
        .create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("needle.wgsl"),
            source: wgpu::ShaderSource::Wgsl(include_str!("needle.wgsl").into()),
        });
    let color_format = wgpu::TextureFormat::Rgba16Float;
    let pipeline = ctx
        .device
        .create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("needle"),
            layout: None,
            vertex: wgpu::VertexState {
                module: &module,
                entry_point: Some("vs_main"),
                compilation_options: Default::default(),
                buffers: &[Some(wgpu::VertexBufferLayout {
                    array_stride: 24,
                    step_mode: wgpu::VertexStepMode::Vertex,
                    attributes: &wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3],
                })],
            },
            primitive: wgpu::PrimitiveState::default(),
            depth_stencil: Some(wgpu::DepthStencilState {
                format: wgpu::TextureFormat::Depth32Float,
                depth_write_enabled: Some(true),
                depth_compare: Some(wgpu::CompareFunction::Less),
                stencil: Default::default(),
                bias: Default::default(),
            }),
            multisample: Default::default(),
            fragment: Some(wgpu::FragmentState {
                module: &module,
                entry_point: Some("fs_main"),
                compilation_options: Default::default(),
                targets: &[Some(color_format.into())],
            }),
            multiview_mask: None,
            cache: None,
        });
    let bind_group = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("needle"),
        layout: &pipeline.get_bind_group_layout(0),
        entries: &[wgpu::BindGroupEntry {
            binding: 0,
            resource: uniforms.as_entire_binding(),
        }],
    });
    let depth = texture(&ctx, size, wgpu::TextureFormat::Depth32Float);
    let color = texture(&ctx, size, color_format);
    let mut encoder = ctx.device.create_command_encoder(&Default::default());
    {
        let color_view = color.create_view(&Default::default());
        let depth_view = depth.create_view(&Default::default());
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("needle"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: &color_view,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(wgpu::Color::TRANSPARENT),
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: &depth_view,
                depth_ops: Some(wgpu::Operations {
                    load: wgpu::LoadOp::Clear(1.0),
                    store: wgpu::StoreOp::Store,
                }),
                stencil_ops: None,
            }),
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_pipeline(&pipeline);
        pass.set_bind_group(0, &bind_group, &[]);
        pass.set_vertex_buffer(0, vertices.slice(..));
        pass.set_index_buffer(indices.slice(..), wgpu::IndexFormat::Uint32);
        pass.draw_indexed(0..mesh.indices.len() as u32, 0, 0..1);
    }
    ctx.queue.submit([encoder.finish()]);

    // lumivox's part: the volume, up to the needle, over it.
    let tf: TransferFunction = lumivox::Preset::CtSkinBone.transfer_function();
    let mut renderer = Renderer::new(&ctx)?;
    let mut target = RenderTarget::new(&ctx, size[0], size[1])?;
    let geometry = GeometryLayer {
        depth: &depth,
        color: &color,
        near: NEAR,
        far: FAR,
    };
    renderer.render_with_geometry(
        &ctx,
        &gpu_volume,
        &tf,
        &camera,
        &scene.settings,
        &mut target,
        &geometry,
    )?;
    let frame = target.read_frame(&ctx)?;
    lumivox::output::save(&frame, &out)?;
    println!(
        "wrote {out} ({}x{}, a needle of {} triangles in the chest CT)",
        size[0],
        size[1],
        mesh.indices.len() / 3
    );
    Ok(())
}
