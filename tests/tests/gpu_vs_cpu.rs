//! The GPU kernels against their CPU twins, on small volumes, every mode, both
//! projections, jitter off and on: at most 2/255 apart per channel.
//! (Set on llvmpipe/lavapipe, Mesa 22.3.6; differences there are ~1e-5.)

use glam::Vec3;
use lumivox::volume::VoxelData;
use lumivox::{
    Camera, Preset, Projection, RenderMode, RenderSettings, Shading, TransferFunction, Volume,
};
use lumivox_tests::{Case, max_abs_diff, volume_from_fn};

const TOLERANCE: f32 = 2.0 / 255.0;

/// A blobby field with sharp and smooth features.
fn blobs(n: u32) -> Volume {
    volume_from_fn([n, n + 3, n - 5], |x, y, z| {
        let p = Vec3::new(x as f32, y as f32, z as f32) / n as f32 - 0.5;
        let shell = (1.0 - ((p.length() - 0.3).abs() * 12.0)).max(0.0);
        let lobes = ((p.x * 17.0).sin() * (p.y * 11.0).cos() * (p.z * 13.0).sin() * 0.5 + 0.5)
            * (0.5 - p.length()).max(0.0);
        shell * 0.8 + lobes
    })
}

fn u8_copy(v: &Volume) -> Volume {
    let [lo, hi] = v.data_range();
    let data = (0..v.voxel_count())
        .map(|i| (((v.data().get_f64(i) - lo) / (hi - lo)) * 255.0) as u8)
        .collect();
    Volume::new(v.dims(), VoxelData::U8(data))
        .unwrap()
        .with_spacing(Vec3::new(1.0, 0.8, 1.5))
        .unwrap()
}

fn i16_copy(v: &Volume) -> Volume {
    let data = (0..v.voxel_count())
        .map(|i| (v.data().get_f64(i) * 3000.0 - 1000.0) as i16)
        .collect();
    Volume::new(v.dims(), VoxelData::I16(data)).unwrap()
}

/// The blobs of edge `n` as u8, i16 (with the value range its copy was scaled to)
/// and f32 voxels; the u8 and f32 ones with anisotropic voxels (1 × 0.8 × 1.5).
fn voxel_types(n: u32) -> [(&'static str, Volume, lumivox::volume::ValueRange); 3] {
    use lumivox::volume::ValueRange;
    let f32_volume = blobs(n);
    [
        ("u8", u8_copy(&f32_volume), ValueRange::Default),
        (
            "i16",
            i16_copy(&f32_volume),
            ValueRange::Explicit([-1000.0, 2000.0]),
        ),
        (
            "f32",
            f32_volume.with_spacing(Vec3::new(1.0, 0.8, 1.5)).unwrap(),
            ValueRange::Default,
        ),
    ]
}

fn cameras() -> Vec<Camera> {
    let mut ortho = Camera::orbit(Vec3::ZERO, 2.5, -35.0, 25.0, 30.0);
    ortho.projection = Projection::Orthographic { height: 1.3 };
    let inside = Camera {
        projection: Projection::Perspective { vfov_deg: 70.0 },
        eye: Vec3::new(0.05, 0.1, -0.02),
        target: Vec3::new(0.4, -0.3, 0.2),
        up: Vec3::Z,
        near: 0.01,
    };
    vec![
        Camera::orbit(Vec3::ZERO, 2.6, 30.0, 20.0, 35.0),
        ortho,
        inside,
    ]
}

fn compare(case: &Case, label: &str) {
    let gpu = case.gpu();
    let cpu = case.cpu();
    let diff = max_abs_diff(&gpu.linear, &cpu);
    let coverage =
        gpu.linear.iter().filter(|p| p[3] > 0.05).count() as f32 / gpu.linear.len() as f32;
    eprintln!("{label}: max |gpu - cpu| = {diff:.2e}, coverage {coverage:.2}");
    assert!(
        coverage > 0.05,
        "{label}: the image is (nearly) empty; the comparison would prove nothing"
    );
    assert!(
        diff <= TOLERANCE,
        "{label}: GPU and CPU differ by {diff} (> {TOLERANCE})"
    );
}

/// The first-hit buffer: same pixels hit, same t and gradient to float rounding.
fn compare_surface_hits(case: &Case, label: &str) {
    let ctx = lumivox_tests::gpu();
    let (gpu, cpu) = case.surface_hits(ctx);
    let hits = gpu.iter().filter(|h| h[3] >= 0.0).count();
    assert!(hits > gpu.len() / 20, "{label}: only {hits} surface hits");
    for (g, c) in gpu.iter().zip(&cpu) {
        assert_eq!(
            g[3] >= 0.0,
            c[3] >= 0.0,
            "{label}: hit on one side only: {g:?} vs {c:?}"
        );
        if g[3] >= 0.0 {
            // t and the texture-space hit position.
            let dt = (g[3] - c[3]).abs();
            let dp = (Vec3::from_slice(&g[..3]) - Vec3::from_slice(&c[..3])).length();
            assert!(dt < 1e-4 && dp < 1e-4, "{label}: hit {g:?} vs {c:?}");
        }
    }
}

#[test]
fn every_mode_and_camera_matches_the_cpu_twin() {
    let volume = blobs(40);
    for (ci, camera) in cameras().into_iter().enumerate() {
        for mode in RenderMode::ALL {
            let tf = if mode.composites() {
                Preset::Generic.transfer_function()
            } else {
                TransferFunction::constant([1.0; 3], 1.0)
            };
            let tf = if mode.composites() {
                tf
            } else {
                TransferFunction {
                    points: vec![[0.0, 0.0, 0.0, 0.0, 1.0], [1.0, 1.0, 1.0, 1.0, 1.0]],
                    ..tf
                }
            };
            let [lo, hi] = volume.data_range();
            let at = |f: f64| (lo + f * (hi - lo)) as f32;
            let settings = RenderSettings {
                mode,
                jitter: false,
                background: [0.0, 0.0, 0.0, 0.0],
                isosurfaces: lumivox::IsoSurface::nested(&[at(0.25), at(0.6)]),
                ..Default::default()
            };
            let case = Case {
                volume: volume.clone(),
                tf,
                camera,
                settings,
                size: [48, 40],
            };
            compare(&case, &format!("camera {ci}, {}", mode.name()));
            if mode.draws_isosurfaces() {
                compare_surface_hits(&case, &format!("camera {ci}, {}", mode.name()));
            }
        }
    }
}

#[test]
fn jitter_steps_and_voxel_types_match_the_cpu_twin() {
    for (name, volume, range) in voxel_types(36) {
        for (jitter, step) in [(true, 0.5), (false, 0.37), (true, 1.3)] {
            let settings = RenderSettings {
                jitter,
                step_len_voxels: step,
                frame_index: 7,
                value_range: range,
                background: [0.1, 0.2, 0.3, 1.0],
                ..Default::default()
            };
            let case = Case {
                volume: volume.clone(),
                tf: Preset::CtSoftTissue.transfer_function(),
                camera: Camera::orbit(Vec3::ZERO, 2.4, 110.0, -30.0, 40.0),
                settings,
                size: [40, 44],
            };
            compare(&case, &format!("{name}, jitter {jitter}, step {step}"));
        }
    }
}

/// Both ways of storing a plain volume (a 3D texture, slice pairs) give the twin's
/// image: every kind of march (DVR, MIP, iso, hybrid), 8-bit, 16-bit and float
/// voxels, lit with gradients taken on the fly and precomputed, and skipping on
/// (the brick ranges are read from the layout too). The other tests render in the
/// device's preferred layout.
#[test]
fn both_volume_layouts_match_the_cpu_twin() {
    use lumivox::VolumeLayout;
    let mut cases = Vec::new();
    for (name, volume, range) in voxel_types(30) {
        // lavapipe filters 8-bit texels with 8-bit fixed-point weights (in x and y
        // with slice pairs, in all three axes in 3D), so with this sharp TF u8
        // volumes differ from the twin's exact weights by up to 8.6e-3 (3D) and
        // 7.8e-3 (slice pairs), and by up to 2.32e-2 (3D) and 2.02e-2 (slice pairs)
        // where DVR is lit by gradients taken on the fly, whose central differences
        // magnify the weights' rounding; f32 voxels, as anisotropic as the u8 ones,
        // differ by under 3.2e-5. (Mesa 22.3.6 lavapipe.)
        let tolerance = |mode: RenderMode, shading: Shading, precomputed: bool| match name {
            "u8" if mode == RenderMode::Dvr && shading != Shading::None && !precomputed => {
                7.0 / 255.0
            }
            "u8" => 3.0 / 255.0,
            _ => TOLERANCE,
        };
        let [lo, hi] = volume.data_range();
        let at = |f: f64| (lo + f * (hi - lo)) as f32;
        for mode in [
            RenderMode::Dvr,
            RenderMode::Mip,
            RenderMode::Iso,
            RenderMode::Hybrid,
        ] {
            for (shading, precomputed) in [
                (Shading::None, false),
                (Shading::Phong, false),
                (Shading::Phong, true),
            ] {
                if mode == RenderMode::Mip && shading != Shading::None {
                    continue;
                }
                let mut settings = RenderSettings {
                    mode,
                    jitter: false,
                    value_range: range,
                    isosurfaces: lumivox::IsoSurface::nested(&[at(0.3)]),
                    ..Default::default()
                };
                settings.lighting.shading = shading;
                settings.lighting.precomputed_gradients = precomputed;
                let case = Case {
                    volume: volume.clone(),
                    tf: Preset::Generic.transfer_function(),
                    camera: Camera::orbit(Vec3::ZERO, 2.4, 110.0, -30.0, 40.0),
                    settings,
                    size: [36, 32],
                };
                let label = format!(
                    "{name}, {}, {shading:?}, precomputed {precomputed}",
                    mode.name()
                );
                let cpu = case.cpu();
                cases.push((label, case, cpu, tolerance(mode, shading, precomputed)));
            }
        }
    }
    // Layout by layout: the renderer rebuilds its pipelines when it changes.
    for layout in [VolumeLayout::Texture3d, VolumeLayout::SlicePairs] {
        for (label, case, cpu, tolerance) in &cases {
            let gpu = case.gpu_in_layout(layout);
            let diff = max_abs_diff(&gpu.linear, cpu);
            let coverage = gpu.linear.iter().filter(|p| p[3] > 0.05).count();
            eprintln!("{label}, {layout:?}: max |gpu - cpu| = {diff:.2e}");
            assert!(
                coverage > gpu.linear.len() / 20,
                "{label}, {layout:?}: (nearly) empty image"
            );
            assert!(
                diff <= *tolerance,
                "{label}, {layout:?}: GPU and CPU differ by {diff} (> {tolerance})"
            );
        }
    }
}

/// A volume deeper than the device's 2D array layers is stored as a 3D texture by
/// the preferred layout, and asking for slice pairs says what fits and what to do.
#[test]
fn a_volume_deeper_than_the_array_layers_falls_back_to_a_3d_texture() {
    use lumivox::{GpuVolume, VolumeLayout};
    let ctx = lumivox_tests::gpu();
    let limits = ctx.device.limits();
    let depth = limits.max_texture_array_layers + 1;
    assert!(
        depth <= limits.max_texture_dimension_3d,
        "the case needs a deeper 3D limit"
    );
    let volume = volume_from_fn([4, 4, depth], |x, y, z| (x + y + z) as f32);
    assert_eq!(
        VolumeLayout::preferred(ctx, volume.dims()),
        VolumeLayout::Texture3d
    );
    let gv = GpuVolume::upload(ctx, &volume).unwrap();
    assert_eq!(gv.layout, VolumeLayout::Texture3d);
    let e = GpuVolume::upload_with_layout(ctx, &volume, 8, VolumeLayout::SlicePairs).unwrap_err();
    let message = e.to_string();
    assert!(
        message.contains(&limits.max_texture_array_layers.to_string())
            && message.contains("VolumeLayout::Texture3d"),
        "{message}"
    );
    // A shallower one takes slice pairs on a CPU device.
    if ctx.info.device_type == lumivox::wgpu::DeviceType::Cpu {
        let shallow = volume_from_fn([4, 4, 8], |x, y, z| (x + y + z) as f32);
        assert_eq!(
            GpuVolume::upload(ctx, &shallow).unwrap().layout,
            VolumeLayout::SlicePairs
        );
    }
}

#[test]
fn early_termination_matches_and_changes_the_image_little() {
    let volume = blobs(32);
    let mut tf = Preset::CtBone.transfer_function();
    tf.points = vec![
        [0.0, 1.0, 0.5, 0.2, 0.0],
        [0.2, 1.0, 0.6, 0.3, 0.6],
        [1.0, 1.0, 1.0, 1.0, 0.9],
    ];
    let base = Case {
        volume,
        tf,
        camera: Camera::framing_unit_volume(),
        settings: RenderSettings {
            jitter: false,
            ert_threshold: 0.95,
            ..Default::default()
        },
        size: [32, 32],
    };
    compare(&base, "ert 0.95");
    let mut full = base.clone();
    full.settings.ert_threshold = 2.0;
    let d = max_abs_diff(&base.gpu().linear, &full.gpu().linear);
    assert!(
        d > 0.0 && d <= 0.05 + 1e-6,
        "ERT at 0.95 should change pixels by at most the remaining 5%: {d}"
    );
}

#[test]
fn display_and_fetch_ceiling_kernels_match_their_twins() {
    use lumivox::texels::{TexelFormat, Texels};
    use lumivox::{GpuVolume, RenderTarget, Renderer};
    let ctx = lumivox_tests::gpu();
    let case = Case {
        volume: blobs(32),
        tf: Preset::Generic.transfer_function(),
        camera: Camera::framing_unit_volume(),
        settings: RenderSettings {
            jitter: false,
            ..Default::default()
        },
        size: [40, 36],
    };
    // Display: every byte within one step of the CPU's sRGB encoding.
    let frame = case.gpu();
    for (lin, px) in frame.linear.iter().zip(frame.display.chunks_exact(4)) {
        let want = lumivox_reference::display::display_main(*lin);
        for c in 0..4 {
            assert!(
                want[c].abs_diff(px[c]) <= 1,
                "display {lin:?}: GPU {px:?}, CPU {want:?}"
            );
        }
    }
    // Fetch ceiling: same rays, same fetches.
    let gv = GpuVolume::upload(ctx, &case.volume).unwrap();
    let mut target = RenderTarget::new(ctx, 40, 36).unwrap();
    lumivox_tests::renderer()
        .render_fetch_ceiling(ctx, &gv, &case.camera, &case.settings, &mut target)
        .unwrap();
    let gpu = target.read_linear(ctx).unwrap();
    let texels = Texels::encode(
        &case.volume,
        TexelFormat::choose(&case.volume, ctx.texel_caps()),
    );
    let u = Renderer::uniforms(&gv, &case.camera, &case.settings, case.size).unwrap();
    let table = Renderer::transfer_table(&case.tf, &case.settings);
    let inputs = lumivox_reference::raycast::Inputs {
        multires: None,
        texels: &texels,
        tf_table: &table,
        u: &u,
        brick_distance: &[],
        geometry: None,
        light: None,
    };
    let cpu: Vec<[f32; 4]> = (0..36)
        .flat_map(|y| (0..40).map(move |x| [x, y]))
        .map(|p| lumivox_reference::raycast::fetch_ceiling_main(&inputs, p))
        .collect();
    let diff = max_abs_diff(&gpu, &cpu);
    assert!(
        gpu.iter().any(|p| p[0] > 0.01),
        "the ceiling kernel summed nothing"
    );
    assert!(diff < 1e-4, "fetch ceiling: GPU and CPU differ by {diff}");
}

#[test]
fn clipping_and_skipping_match_the_cpu_twin() {
    use lumivox::{ClipPlane, CropBox};
    let volume = u8_copy(&blobs(40));
    let centre = volume
        .world_from_voxel()
        .transform_point3(Vec3::new(20.0, 21.5, 17.5));
    let settings = RenderSettings {
        jitter: true,
        background: [0.0; 4],
        clip_planes: vec![
            ClipPlane {
                point: centre.to_array(),
                normal: [0.3, -1.0, 0.4],
            },
            ClipPlane {
                point: (centre + Vec3::new(-8.0, 0.0, 0.0)).to_array(),
                normal: [1.0, 0.1, 0.0],
            },
        ],
        crop: Some(CropBox {
            min: [2.0, 0.0, 3.5],
            max: [38.0, 40.0, 30.0],
        }),
        ..Default::default()
    };
    for (ci, camera) in cameras().into_iter().enumerate() {
        for skip in [true, false] {
            let case = Case {
                volume: volume.clone(),
                tf: Preset::Generic.transfer_function(),
                camera,
                settings: RenderSettings {
                    skip,
                    ..settings.clone()
                },
                size: [48, 40],
            };
            compare(&case, &format!("camera {ci}, clipped, skip {skip}"));
        }
    }
}

/// Two slabs across z with one empty brick (8³) between them, seen along z: the
/// narrow gaps keep one segment across the empty brick, and the DVR loop steps over
/// that hole. The twin finds a hole on most rays and takes fewer samples for it; the
/// GPU matches the twin, and its picture with skipping off (the skipped samples are
/// transparent, so to rounding).
#[test]
fn dvr_steps_over_the_holes_of_segments_as_the_twin_does() {
    use lumivox_reference::raycast::{count_samples_skipping, next_segment, setup_march};
    // Slab A in brick row z = 1 (voxels 9–14), slab B in row 3 (25–30); row 2 and
    // its aprons (voxels 15–24) are empty, one brick from both: a narrow gap.
    let volume = volume_from_fn([40, 40, 40], |x, y, z| {
        let ripple = 0.1 * ((x as f32 * 0.7).sin() * (y as f32 * 0.5).cos());
        match z {
            9..=14 => 0.45 + ripple,
            25..=30 => 0.9 + ripple,
            _ => 0.0,
        }
    });
    let case = Case {
        volume,
        tf: Preset::Generic.transfer_function(),
        camera: Camera {
            projection: Projection::Perspective { vfov_deg: 30.0 },
            eye: Vec3::new(0.15, 0.1, 2.4),
            target: Vec3::ZERO,
            up: Vec3::Y,
            near: 0.01,
        },
        settings: RenderSettings {
            jitter: true,
            background: [0.0; 4],
            ..Default::default()
        },
        size: [40, 40],
    };
    let (rays_with_holes, with_holes, without_holes) = case.with_twin(|inp| {
        let [w, h] = inp.u.image_size;
        let (mut rays, mut without) = (0, 0u64);
        for y in 0..h {
            for x in 0..w {
                let m = setup_march(inp.u, [x, y]);
                let mut i = 0;
                let mut holes = false;
                while i < m.full_steps {
                    let segment = next_segment(inp, &m, i);
                    holes |= segment.hole_end > segment.hole_start;
                    without += u64::from(segment.end - segment.start);
                    i = segment.end.max(segment.start);
                }
                without += u64::from(m.last_fraction > 0.0);
                rays += u32::from(holes);
            }
        }
        (rays, count_samples_skipping(inp), without)
    });
    eprintln!(
        "rays with a hole: {rays_with_holes} of {}; samples {with_holes} with holes, \
         {without_holes} without",
        40 * 40
    );
    assert!(
        rays_with_holes > 40 * 40 / 2,
        "only {rays_with_holes} rays have a hole in a segment"
    );
    // Each hole is one brick, 16 steps of half a voxel: about a third of a
    // segment's samples.
    assert!(
        (with_holes as f64) < 0.85 * without_holes as f64,
        "holes save too little: {with_holes} against {without_holes}"
    );
    compare(&case, "slabs with a hole, skip on");
    let skip_off = Case {
        settings: RenderSettings {
            skip: false,
            ..case.settings.clone()
        },
        ..case.clone()
    };
    let diff = max_abs_diff(&case.gpu().linear, &skip_off.gpu().linear);
    // llvmpipe: 0 (the same samples composite in the same order).
    assert!(diff < 1e-5, "holes change the picture by {diff}");
}

/// Re-shading a G-buffer with new surface colours equals a whole frame with them.
fn reshading_matches_a_full_frame(case: &Case) {
    let ctx = lumivox_tests::gpu();
    let gv = lumivox::GpuVolume::upload(ctx, &case.volume).unwrap();
    let mut target = lumivox::RenderTarget::new(ctx, case.size[0], case.size[1]).unwrap();
    let mut r = lumivox_tests::renderer();
    r.render(
        ctx,
        &gv,
        &case.tf,
        &case.camera,
        &case.settings,
        &mut target,
    )
    .unwrap();
    let mut recoloured = case.settings.clone();
    for iso in &mut recoloured.isosurfaces {
        iso.color = [0.2, 0.9, 0.4];
    }
    r.reshade(ctx, &gv, &case.camera, &recoloured, &mut target)
        .unwrap();
    let reshaded = target.read_linear(ctx).unwrap();
    r.render(ctx, &gv, &case.tf, &case.camera, &recoloured, &mut target)
        .unwrap();
    let full = target.read_linear(ctx).unwrap();
    let diff = max_abs_diff(&reshaded, &full);
    assert!(diff < 1e-6, "reshading differs from a full frame by {diff}");
    assert!(max_abs_diff(&reshaded, &case.cpu()) > 1e-3 || case.settings.curvature_color);
}

#[test]
fn deferred_shading_matches_the_cpu_twin() {
    let volume = blobs(40);
    let [lo, hi] = volume.data_range();
    let at = |f: f64| (lo + f * (hi - lo)) as f32;
    for (ci, camera) in cameras().into_iter().enumerate() {
        for curvature in [false, true] {
            let case = Case {
                volume: volume.clone(),
                tf: Preset::Generic.transfer_function(),
                camera,
                settings: RenderSettings {
                    mode: RenderMode::Iso,
                    isosurfaces: lumivox::IsoSurface::nested(&[at(0.25), at(0.6)]),
                    deferred_shading: true,
                    curvature_color: curvature,
                    jitter: true,
                    background: [0.0; 4],
                    ..Default::default()
                },
                size: [48, 40],
            };
            compare(
                &case,
                &format!("camera {ci}, deferred, curvature {curvature}"),
            );
            compare_surface_hits(&case, &format!("camera {ci}, deferred G-buffer"));
            reshading_matches_a_full_frame(&case);
        }
    }
}
