//! Local ambient occlusion: the GPU map against its CPU twin (both light
//! contributions, full and half resolution, with emission), progressive refinement
//! against the map built at once, rendered images against the twin, the cached map
//! against LAO evaluated directly at every sample, and a homogeneous medium against
//! the closed form of the tutorial's integral. Dynamic ambient occlusion: GPU
//! against the twin, a TF change updating only the cluster environments, and the
//! binned and clustered environments against the exact sphere averages.

use lumivox::gpu_data::LaoUniforms;
use lumivox::{
    AmbientOcclusion, DynamicOcclusion, GpuVolume, IsoSurface, LightContribution, Lighting,
    LocalHistograms, LocalOcclusion, RenderMode, RenderSettings, RenderTarget, Shading,
    TransferFunction, Volume,
};
use lumivox_tests::{Case, delta_e, gpu, max_abs_diff, renderer, volume_from_fn};

const N: u32 = 32;

fn lao_settings(lao: LocalOcclusion, shading: Shading) -> RenderSettings {
    RenderSettings {
        jitter: false,
        background: [0.0, 0.0, 0.0, 1.0],
        lighting: Lighting {
            shading,
            ambient_occlusion: AmbientOcclusion::Lao,
            lao,
            ..Lighting::default()
        },
        ..Default::default()
    }
}

fn small_lao() -> LocalOcclusion {
    LocalOcclusion {
        directions: 8,
        samples: 8,
        radius_voxels: 6.0,
        bias: 0.1,
        ..LocalOcclusion::default()
    }
}

/// The shadow scene (dense sphere, receiver sphere, floor), the dense sphere
/// emitting orange light when `emits`.
fn scene_case(lao: LocalOcclusion, shading: Shading, emits: bool, size: u32) -> Case {
    let mut tf = lumivox::shadow_scene::transfer_function([1.0, 0.6, 0.2], 0.9);
    if emits {
        tf.emission = vec![[0.7, 0.0], [0.8, 2.0]];
    }
    Case {
        volume: lumivox::shadow_scene::volume(N),
        tf,
        camera: lumivox::shadow_scene::camera(),
        settings: lao_settings(lao, shading),
        size: [size, size],
    }
}

fn render_and_read_map(case: &Case) -> Vec<[f32; 4]> {
    let ctx = gpu();
    let mut r = renderer();
    let volume = GpuVolume::upload(ctx, &case.volume).unwrap();
    let mut target = RenderTarget::new(ctx, case.size[0], case.size[1]).unwrap();
    r.render_frame(
        ctx,
        &volume,
        &case.tf,
        &case.camera,
        &case.settings,
        &mut target,
    )
    .unwrap();
    r.read_lao_map(ctx).unwrap()
}

fn twin_map(case: &Case) -> Vec<[f32; 4]> {
    let u = lao_uniforms(case);
    case.with_twin(|inp| lumivox_reference::occlusion::lao_map(inp, &u, None))
}

/// The uniforms of the whole map (all K directions at once) for `case`.
fn lao_uniforms(case: &Case) -> LaoUniforms {
    let volume = GpuVolume::upload(gpu(), &case.volume).unwrap();
    let k = case.settings.lighting.lao.directions;
    lumivox::Renderer::lao_uniforms(&volume, &case.tf, &case.settings, 0, k)
}

fn mean_abs_diff(a: &[[f32; 4]], b: &[[f32; 4]]) -> f32 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(a, b)| (0..4).map(|c| (a[c] - b[c]).abs()).sum::<f32>() / 4.0)
        .sum::<f32>()
        / a.len() as f32
}

#[test]
fn gpu_lao_map_equals_the_twin() {
    // The iso mode's table is not opacity-corrected: the map reads it per opacity
    // unit (with Phong, which is when iso surfaces read the map).
    for (contribution, half, emits, iso) in [
        (LightContribution::Samples, false, true, false),
        (LightContribution::Boundary, false, false, false),
        (LightContribution::Samples, true, false, false),
        (LightContribution::Samples, false, false, true),
    ] {
        let lao = LocalOcclusion {
            contribution,
            half_resolution: half,
            ..small_lao()
        };
        let mut case = scene_case(lao, Shading::None, emits, 8);
        if iso {
            case.settings.mode = RenderMode::Iso;
            case.settings.isosurfaces = IsoSurface::nested(&[0.7]);
            case.settings.lighting.shading = Shading::Phong;
        }
        let gpu_map = render_and_read_map(&case);
        let cpu_map = twin_map(&case);
        let dims = lao.map_dims([N; 3]);
        assert_eq!(gpu_map.len() as u32, dims[0] * dims[1] * dims[2]);
        let (max, mean) = (
            max_abs_diff(&gpu_map, &cpu_map),
            mean_abs_diff(&gpu_map, &cpu_map),
        );
        eprintln!(
            "{contribution:?} half {half} emits {emits} iso {iso}: max {max:.2e}, mean {mean:.2e}"
        );
        // The map occludes: its darkest voxel gets far less than full light.
        let darkest = cpu_map.iter().map(|v| v[3]).fold(1.0, f32::min);
        assert!(darkest < 0.6, "{contribution:?}: darkest {darkest}");
        if emits {
            let brightest = cpu_map.iter().map(|v| v[0]).fold(0.0, f32::max);
            assert!(brightest > 0.1, "no emitted light ({brightest})");
        }
        // llvmpipe (Mesa 22.3.6): max 4.9e-4, mean 2e-5 (the map is rgba16float).
        assert!(
            max < 4e-3 && mean < 4e-4,
            "{contribution:?}: {max} / {mean}"
        );
    }
}

#[test]
fn progressive_map_converges_to_the_full_map_and_restarts_when_the_tf_changes() {
    let ctx = gpu();
    let mut r = renderer();
    let lao = LocalOcclusion {
        directions: 4,
        progressive: true,
        ..small_lao()
    };
    let mut case = scene_case(lao, Shading::None, false, 8);
    let volume = GpuVolume::upload(ctx, &case.volume).unwrap();
    let mut target = RenderTarget::new(ctx, 8, 8).unwrap();
    let mut render = |r: &mut lumivox::Renderer, case: &Case| {
        r.render_frame(
            ctx,
            &volume,
            &case.tf,
            &case.camera,
            &case.settings,
            &mut target,
        )
        .unwrap();
    };
    let before = r.cache_builds().lao_directions;
    for j in 1..=4 {
        render(&mut r, &case);
        let p = r.lao_progress().unwrap();
        assert_eq!((p.done, p.total), (j, 4), "frame {j}");
        assert_eq!(r.cache_builds().lao_directions, before + u64::from(j));
    }
    assert!(r.lao_progress().unwrap().complete());
    render(&mut r, &case);
    assert_eq!(
        r.cache_builds().lao_directions,
        before + 4,
        "a complete map is kept"
    );
    // I = I_new / j + (1 − 1/j) I_stored over four frames equals the mean of four
    // directions at once.
    let progressive = r.read_lao_map(ctx).unwrap();
    let full = twin_map(&case);
    let (max, mean) = (
        max_abs_diff(&progressive, &full),
        mean_abs_diff(&progressive, &full),
    );
    eprintln!("progressive vs full: max {max:.2e}, mean {mean:.2e}");
    // llvmpipe: max 1.1e-3 (four f16 roundings), mean 4e-5.
    assert!(max < 5e-3 && mean < 5e-4, "{max} / {mean}");
    // A TF change starts again from one direction; a change of I_bias does not.
    case.settings.lighting.lao.bias = 0.3;
    render(&mut r, &case);
    assert!(r.lao_progress().unwrap().complete());
    case.tf.points[4][4] = 0.5;
    render(&mut r, &case);
    assert_eq!(r.lao_progress().unwrap().done, 1);
}

#[test]
fn gpu_renders_equal_the_twin() {
    for (shading, mode) in [
        (Shading::None, RenderMode::Dvr),
        (Shading::Phong, RenderMode::Dvr),
        (Shading::Phong, RenderMode::Iso),
        (Shading::None, RenderMode::Hybrid),
    ] {
        let mut case = scene_case(small_lao(), shading, true, 24);
        case.settings.mode = mode;
        case.settings.isosurfaces = IsoSurface::nested(&[0.7]);
        // Hybrid: the DVR behind a half-transparent surface shows.
        case.settings.isosurfaces[0].opacity = 0.4;
        let gpu_image = case.gpu().linear;
        let cpu_image = case.cpu();
        let (max, mean) = (
            max_abs_diff(&gpu_image, &cpu_image),
            mean_abs_diff(&gpu_image, &cpu_image),
        );
        eprintln!("{shading:?} {mode:?}: max |GPU − twin| {max:.2e}, mean {mean:.2e}");
        // llvmpipe: max 2.5e-4, mean 8e-5 (the f16 map).
        assert!(
            max < 2e-2 && mean < 2e-3,
            "{shading:?} {mode:?}: {max} / {mean}"
        );
    }
}

fn display(image: &[[f32; 4]], size: u32) -> image::RgbaImage {
    let bytes: Vec<u8> = image
        .iter()
        .flat_map(|p| {
            let srgb = |c: f32| {
                let c = c.clamp(0.0, 1.0);
                let s = if c <= 0.003_130_8 {
                    12.92 * c
                } else {
                    1.055 * c.powf(1.0 / 2.4) - 0.055
                };
                (s * 255.0).round() as u8
            };
            [srgb(p[0]), srgb(p[1]), srgb(p[2]), 255]
        })
        .collect();
    image::RgbaImage::from_raw(size, size, bytes).unwrap()
}

fn mean(v: &[f32]) -> f32 {
    v.iter().sum::<f32>() / v.len() as f32
}

#[test]
fn the_map_is_close_to_lao_evaluated_at_every_sample() {
    let size = 32;
    let mut errors = Vec::new();
    for half in [false, true] {
        let lao = LocalOcclusion {
            half_resolution: half,
            ..small_lao()
        };
        let case = scene_case(lao, Shading::None, false, size);
        let map = display(&case.cpu(), size);
        let direct = display(&case.cpu_direct_lao(), size);
        let e = mean(&delta_e(&map, &direct));
        errors.push(e);
        eprintln!("map (half {half}) vs direct LAO: mean ΔE {e:.2}");
    }
    let mut flat = scene_case(small_lao(), Shading::None, false, size);
    flat.settings.lighting.ambient_occlusion = AmbientOcclusion::None;
    let direct = display(
        &scene_case(small_lao(), Shading::None, false, size).cpu_direct_lao(),
        size,
    );
    let none = mean(&delta_e(&display(&flat.cpu(), size), &direct));
    eprintln!("no ambient occlusion vs direct LAO: mean ΔE {none:.2}");
    // CPU twin (the same on every device): full 0.71, half 0.68, no AO 19.5.
    assert!(errors[0] < 1.2, "full-resolution map: {}", errors[0]);
    assert!(errors[1] < 1.2, "half-resolution map: {}", errors[1]);
    assert!(
        none > 10.0 * errors[0].max(errors[1]),
        "LAO changes the image ({none})"
    );
}

/// A volume of one value with a TF of one opacity: an infinite homogeneous medium
/// for every voxel farther than R_Ω from the border.
fn homogeneous(alpha_per_voxel: f32) -> (Volume, TransferFunction) {
    let volume = volume_from_fn([40; 3], |_, _, _| 0.5);
    let tf = TransferFunction::constant([1.0, 1.0, 1.0], alpha_per_voxel);
    (volume, tf)
}

#[test]
fn lao_in_a_homogeneous_medium_equals_the_closed_form() {
    let alpha = 0.05f32;
    let (volume, tf) = homogeneous(alpha);
    let tau = -(1.0 - alpha).ln();
    for contribution in [LightContribution::Samples, LightContribution::Boundary] {
        let lao = LocalOcclusion {
            directions: 8,
            samples: 32,
            radius_voxels: 12.0,
            start_voxels: 0.5,
            contribution,
            ..LocalOcclusion::default()
        };
        let length = lao.radius_voxels - lao.start_voxels;
        // (1/L) ∫_0^L e^{−τ s} ds, and the transmittance through the sphere.
        let expected = match contribution {
            LightContribution::Samples => (1.0 - (-tau * length).exp()) / (tau * length),
            LightContribution::Boundary => (-tau * length).exp(),
        };
        let case = Case {
            volume: volume.clone(),
            tf: tf.clone(),
            camera: lumivox::shadow_scene::camera(),
            settings: lao_settings(lao, Shading::None),
            size: [4, 4],
        };
        let map = render_and_read_map(&case);
        let centre = (20 * 40 + 20) * 40 + 20;
        let gpu_value = map[centre][3];
        let u = lao_uniforms(&case);
        let p = glam::Vec3::splat(20.5 / 40.0);
        let cpu_value = case.with_twin(|inp| lumivox_reference::occlusion::lao_at(inp, &u, p).w);
        eprintln!(
            "{contribution:?}: closed form {expected:.5}, twin {cpu_value:.5}, GPU {gpu_value:.5}"
        );
        // The midpoint rule's error is about (τΔ)²/24 relative; the table's f16
        // opacity and the f16 map add the rest. llvmpipe: twin 4e-5–8e-5, GPU 5e-5–2e-4
        // off the closed form.
        assert!(
            (cpu_value - expected).abs() < 2e-3,
            "twin {cpu_value} vs {expected}"
        );
        assert!(
            (gpu_value - expected).abs() < 3e-3,
            "GPU {gpu_value} vs {expected}"
        );
    }
}

#[test]
fn voxels_no_visible_sample_reads_are_skipped_without_changing_the_image() {
    let ctx = gpu();
    let mut r = renderer();
    // A sphere large enough that voxels in empty bricks would see the material.
    let lao = LocalOcclusion {
        radius_voxels: 24.0,
        ..small_lao()
    };
    let mut case = scene_case(lao, Shading::None, false, 48);
    case.volume = lumivox::shadow_scene::volume(64);
    let volume = GpuVolume::upload(ctx, &case.volume).unwrap();
    let mut run = |skip: bool| {
        let mut settings = case.settings.clone();
        settings.skip = skip;
        let mut target = RenderTarget::new(ctx, 48, 48).unwrap();
        let frame = r
            .render_frame(ctx, &volume, &case.tf, &case.camera, &settings, &mut target)
            .unwrap();
        (frame.linear, r.read_lao_map(ctx).unwrap())
    };
    let (image_on, map_on) = run(true);
    let (image_off, map_off) = run(false);
    let skipped = map_on
        .iter()
        .zip(&map_off)
        .filter(|(a, b)| a[3] == 1.0 && b[3] < 0.99)
        .count();
    eprintln!("voxels skipped: {skipped} of {}", map_on.len());
    // llvmpipe: 4202 of 262144 (the floor spans the volume, so few bricks are far
    // from it).
    assert!(skipped > 1000, "{skipped} skipped");
    let diff = max_abs_diff(&image_on, &image_off);
    assert!(diff < 1e-5, "skipping changed the image by {diff}");
}

// ---- dynamic ambient occlusion ----

fn dao_case(shading: Shading, mode: RenderMode, size: u32) -> Case {
    let mut case = scene_case(small_lao(), shading, false, size);
    case.settings.mode = mode;
    case.settings.isosurfaces = IsoSurface::nested(&[0.7]);
    let l = &mut case.settings.lighting;
    l.ambient_occlusion = AmbientOcclusion::Dao;
    l.dao = DynamicOcclusion {
        radius_voxels: 5.0,
        grid_step: 2,
        bins: 8,
        clusters: 32,
        bias: 0.1,
        color_bleeding: 0.3,
    };
    case
}

#[test]
fn gpu_dao_renders_equal_the_twin() {
    for (shading, mode) in [
        (Shading::None, RenderMode::Dvr),
        (Shading::Phong, RenderMode::Dvr),
        (Shading::Phong, RenderMode::Iso),
    ] {
        let mut case = dao_case(shading, mode, 24);
        if mode == RenderMode::Iso {
            // Opaque surfaces (O_env takes the outer half of the sphere): the floor
            // and the receiver sphere above it, whose rim overhangs the floor.
            case.tf.points[2][4] = 1.0;
            case.tf.points[3][4] = 1.0;
            case.settings.isosurfaces = IsoSurface::nested(&[0.4]);
        }
        let gpu_image = case.gpu().linear;
        let cpu_image = case.cpu();
        let (max, mean) = (
            max_abs_diff(&gpu_image, &cpu_image),
            mean_abs_diff(&gpu_image, &cpu_image),
        );
        let mut flat = case.clone();
        flat.settings.lighting.ambient_occlusion = AmbientOcclusion::None;
        let effect = mean_abs_diff(&gpu_image, &flat.gpu().linear);
        eprintln!(
            "DAO {shading:?} {mode:?}: max |GPU − twin| {max:.2e}, mean {mean:.2e}; \
             mean change by DAO {effect:.2e}"
        );
        // llvmpipe: max 1.8e-7 (the same f32 environments on both sides).
        assert!(
            max < 2e-3 && mean < 2e-4,
            "{shading:?} {mode:?}: {max} / {mean}"
        );
        assert!(
            effect > 1e-4,
            "{shading:?} {mode:?}: DAO changed the image by {effect}"
        );
    }
}

#[test]
fn a_tf_change_updates_only_the_cluster_environments() {
    let ctx = gpu();
    let mut r = renderer();
    let mut case = dao_case(Shading::None, RenderMode::Dvr, 24);
    let volume = GpuVolume::upload(ctx, &case.volume).unwrap();
    r.set_local_histograms(ctx, &volume, case.local_histograms().unwrap())
        .unwrap();
    let mut target = RenderTarget::new(ctx, 24, 24).unwrap();
    let mut render = |r: &mut lumivox::Renderer, case: &Case| {
        r.render_frame(
            ctx,
            &volume,
            &case.tf,
            &case.camera,
            &case.settings,
            &mut target,
        )
        .unwrap()
        .linear
    };
    let before = r.cache_builds().dao_environments;
    let first = render(&mut r, &case);
    let same = render(&mut r, &case);
    assert_eq!(
        r.cache_builds().dao_environments,
        before + 1,
        "kept while the TF stays"
    );
    assert_eq!(first, same);
    // The receiver and floor turn transparent: their occlusion goes.
    case.tf.points[2][4] = 0.0;
    case.tf.points[3][4] = 0.0;
    let second = render(&mut r, &case);
    assert_eq!(r.cache_builds().dao_environments, before + 2);
    eprintln!(
        "environment update: {:?} for {} clusters",
        r.dao_update_time().unwrap(),
        case.local_histograms().unwrap().cluster_count()
    );
    assert_ne!(first, second);
    // The twin, with the histograms computed once and the new TF, agrees.
    let max = max_abs_diff(&second, &case.cpu());
    assert!(max < 2e-2, "after the TF change: {max}");
    // Settings the histograms were not computed for are refused with advice.
    case.settings.lighting.dao.radius_voxels = 7.0;
    let err = r
        .render_frame(
            ctx,
            &volume,
            &case.tf,
            &case.camera,
            &case.settings,
            &mut target,
        )
        .unwrap_err()
        .to_string();
    assert!(err.contains("set_local_histograms"), "{err}");
}

#[test]
fn clustered_environments_are_close_to_the_exact_sphere_averages() {
    let case = dao_case(Shading::None, RenderMode::Dvr, 8);
    let dao = case.settings.lighting.dao;
    let (h, exact) =
        LocalHistograms::compute_with_exact(&case.volume, case.settings.value_range(), &dao)
            .unwrap();
    let classes = h.bin_classes(&case.tf);
    let clustered = h.environment(&case.tf);
    let unclustered = LocalHistograms::environment_of(&exact.histograms, &classes);
    // The brute force: the TF's opacity at every sphere sample's exact value.
    let n = N as i64;
    let step = i64::from(dao.grid_step);
    let value = |x: i64, y: i64, z: i64| -> Option<f32> {
        ((0..n).contains(&x) && (0..n).contains(&y) && (0..n).contains(&z))
            .then(|| case.volume.get(x as u32, y as u32, z as u32) as f32)
    };
    let r = dao.radius_voxels;
    let (mut e_cluster, mut e_bins, mut e_none, mut count) = (0.0f32, 0.0f32, 0.0f32, 0);
    for (g, c) in h.cluster_of.iter().enumerate() {
        let gx = (g as u32 % h.grid_dims[0]) as i64;
        let gy = (g as u32 / h.grid_dims[0] % h.grid_dims[1]) as i64;
        let gz = (g as u32 / (h.grid_dims[0] * h.grid_dims[1])) as i64;
        let centre = [gx * step, gy * step, gz * step].map(|v| v + (step - 1) / 2);
        let (mut sum, mut samples) = (0.0f32, 0);
        let reach = (r / step as f32).ceil() as i64;
        for dz in -reach..=reach {
            for dy in -reach..=reach {
                for dx in -reach..=reach {
                    let d = [dx * step, dy * step, dz * step];
                    if ((d[0] * d[0] + d[1] * d[1] + d[2] * d[2]) as f32).sqrt() > r {
                        continue;
                    }
                    samples += 1;
                    if let Some(v) = value(centre[0] + d[0], centre[1] + d[1], centre[2] + d[2]) {
                        sum += case.tf.eval(v)[3];
                    }
                }
            }
        }
        let direct = sum / samples as f32;
        e_cluster += (clustered[*c as usize][3] - direct).abs();
        e_bins += (unclustered[g][3] - direct).abs();
        e_none += direct;
        count += 1;
    }
    let (e_cluster, e_bins, e_none) = (
        e_cluster / count as f32,
        e_bins / count as f32,
        e_none / count as f32,
    );
    eprintln!(
        "mean |O_env − sphere average of α|: clustered {e_cluster:.4}, binned {e_bins:.4}; \
         mean occlusion {e_none:.4}; {} clusters of {} bins",
        h.cluster_count(),
        h.bins()
    );
    // 32³ scene, r = 5, 8 bins, 32 clusters: binned 0.0005, clustered 0.0058 against
    // a mean occlusion of 0.034 (the CPU, the same on every device).
    assert!(e_bins < 0.05 * e_none, "binning: {e_bins} (mean {e_none})");
    assert!(
        e_cluster < 0.3 * e_none,
        "clustering: {e_cluster} (mean {e_none})"
    );
}

#[test]
fn each_histogram_point_is_read_where_it_was_sampled() {
    for step in [1, 2, 3, 4] {
        let mut case = dao_case(Shading::None, RenderMode::Dvr, 8);
        case.settings.lighting.dao.grid_step = step;
        let h = case.local_histograms().unwrap();
        let env = h.environment(&case.tf);
        let gv = GpuVolume::upload(gpu(), &case.volume).unwrap();
        let l = lumivox::Renderer::lighting_uniforms(
            &gv,
            &case.tf,
            &case.camera,
            &case.settings,
            [8, 8],
        )
        .unwrap();
        let half = (step - 1) / 2;
        for g in [
            [0u32, 0, 0],
            [3, 5, 2],
            [h.grid_dims[0] - 2, 1, h.grid_dims[2] - 2],
        ] {
            // The point's centre voxel, as LocalHistograms samples it.
            let voxel = g.map(|c| (c * step + half) as f32);
            let p = glam::Vec3::from(voxel.map(|v| (v + 0.5) / N as f32));
            let read = lumivox_reference::occlusion::dao_environment(
                &l,
                &h.cluster_of,
                h.grid_dims,
                &env,
                p,
            );
            let at = (g[0] + h.grid_dims[0] * (g[1] + h.grid_dims[1] * g[2])) as usize;
            let own = glam::Vec4::from(env[h.cluster_of[at] as usize]);
            assert!(
                (read - own).abs().max_element() < 1e-6,
                "step {step}, point {g:?}: read {read} where its cluster has {own}"
            );
        }
    }
}
