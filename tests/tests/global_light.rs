//! Global light propagation (Hernell et al. 2008): the GPU's segments, shadow
//! volume representation and in-scattering map against their CPU twins (directional
//! and point light, full and half resolution), rendered images against the twin,
//! progressive refinement against the map built at once, the piecewise direct light
//! against full ray integration for every segment length, closed forms (a
//! homogeneous medium's transmittance, the white furnace), and which caches a light
//! move, a colour change and a J change rebuild.

use lumivox::{
    AmbientOcclusion, GlobalLight, GpuVolume, Light, Lighting, LocalOcclusion, RenderSettings,
    RenderTarget, Shading, TransferFunction, Volume,
};
use lumivox_reference::global_light as twin;
use lumivox_tests::{Case, gpu, max_abs_diff, renderer, volume_from_fn};

const N: u32 = 32;

fn small_global() -> GlobalLight {
    GlobalLight {
        enabled: true,
        segment_voxels: 8.0,
        svr_downsample: 2,
        directions: 8,
        samples: 6,
        radius_voxels: 4.0,
        anisotropy: 0.3,
        bias: 0.05,
        ..GlobalLight::default()
    }
}

fn global_settings(global: GlobalLight, light: Light, shading: Shading) -> RenderSettings {
    RenderSettings {
        jitter: false,
        background: [0.0, 0.0, 0.0, 1.0],
        lighting: Lighting {
            shading,
            lights: vec![light],
            global_light: global,
            ..Lighting::default()
        },
        ..Default::default()
    }
}

/// The shadow scene (dense sphere, receiver sphere, floor) lit from the upper left.
fn scene_case(global: GlobalLight, light: Light, shading: Shading, size: u32) -> Case {
    Case {
        volume: lumivox::shadow_scene::volume(N),
        tf: lumivox::shadow_scene::transfer_function([1.0, 0.6, 0.2], 0.9),
        camera: lumivox::shadow_scene::camera(),
        settings: global_settings(global, light, shading),
        size: [size, size],
    }
}

fn directional() -> Light {
    Light::directional(lumivox::shadow_scene::LIGHT_TRAVEL)
}

/// Renders `case` (`frames` times) and reads the GPU's global-light maps.
fn render_and_read(case: &Case, frames: u32) -> lumivox::GlobalLightMaps {
    let ctx = gpu();
    let mut r = renderer();
    let volume = GpuVolume::upload(ctx, &case.volume).unwrap();
    let mut target = RenderTarget::new(ctx, case.size[0], case.size[1]).unwrap();
    for _ in 0..frames {
        r.render_frame(
            ctx,
            &volume,
            &case.tf,
            &case.camera,
            &case.settings,
            &mut target,
        )
        .unwrap();
    }
    r.read_global_light(ctx).unwrap()
}

/// The twin's segments, SVR and in-scattering map (from full integration when
/// `brute_force`).
fn twin_maps(case: &Case, brute_force: bool) -> lumivox::GlobalLightMaps {
    let gv = GpuVolume::upload(gpu(), &case.volume).unwrap();
    let g = case.global_uniforms(&gv);
    case.with_twin(|inp| {
        let l = inp.light.expect("a lit frame").l;
        case.twin_global_light(inp, l, &g, brute_force)
    })
}

fn mean_abs_rgb(a: &[[f32; 4]], b: &[[f32; 4]]) -> f32 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(a, b)| (0..3).map(|c| (a[c] - b[c]).abs()).sum::<f32>() / 3.0)
        .sum::<f32>()
        / a.len() as f32
}

fn rgb_only(m: &[[f32; 4]]) -> Vec<[f32; 4]> {
    m.iter().map(|v| [v[0], v[1], v[2], 0.0]).collect()
}

#[test]
fn gpu_global_light_equals_the_twin() {
    for (name, light, half) in [
        ("directional", directional(), false),
        ("directional half", directional(), true),
        ("point inside", Light::point([8.0, 26.0, 16.0]), false),
    ] {
        let global = GlobalLight {
            half_resolution: half,
            ..small_global()
        };
        let case = scene_case(global, light, Shading::None, 8);
        let gpu_maps = render_and_read(&case, 1);
        let lumivox::GlobalLightMaps {
            segments,
            svr,
            scatter,
        } = twin_maps(&case, false);
        let dims = global.map_dims([N; 3]);
        assert_eq!(gpu_maps.segments.len() as u32, dims[0] * dims[1] * dims[2]);
        assert_eq!(gpu_maps.svr.len(), svr.len());
        for (what, g, c) in [
            ("segments", &gpu_maps.segments, &segments),
            ("svr", &gpu_maps.svr, &svr),
            // The phase weights (a) are sums of up to J values: compare the light.
            ("scatter", &rgb_only(&gpu_maps.scatter), &rgb_only(&scatter)),
        ] {
            let (max, mean) = (max_abs_diff(g, c), mean_abs_rgb(g, c));
            eprintln!("{name} {what}: max {max:.2e}, mean {mean:.2e}");
            // llvmpipe (Mesa 22.3.6): max 4.9e-4, mean ≤ 5.5e-5 (rgba16float maps).
            assert!(max < 8e-3 && mean < 5e-4, "{name} {what}: {max} / {mean}");
        }
        // The scene shadows: some voxels get far less than the full light.
        let darkest = scatter.iter().map(|v| v[1]).fold(1.0, f32::min);
        assert!(
            darkest < 0.5,
            "{name}: darkest in-scattered light {darkest}"
        );
    }
}

#[test]
fn gpu_renders_equal_the_twin() {
    for (name, shading, ambient) in [
        ("unshaded", Shading::None, AmbientOcclusion::None),
        ("phong", Shading::Phong, AmbientOcclusion::None),
        ("unshaded + lao", Shading::None, AmbientOcclusion::Lao),
    ] {
        let mut case = scene_case(small_global(), directional(), shading, 24);
        case.settings.lighting.ambient_occlusion = ambient;
        case.settings.lighting.lao = LocalOcclusion {
            directions: 4,
            samples: 4,
            radius_voxels: 4.0,
            ..LocalOcclusion::default()
        };
        let gpu_image = case.gpu().linear;
        let cpu_image = case.cpu();
        let max = max_abs_diff(&gpu_image, &cpu_image);
        eprintln!("{name}: max {max:.2e}");
        // llvmpipe (Mesa 22.3.6): max ≤ 2.3e-4.
        assert!(max < 5e-3, "{name}: {max}");
        let lit = cpu_image.iter().filter(|p| p[0] > 0.05).count();
        assert!(lit > 50, "{name}: only {lit} lit pixels");
    }
}

#[test]
fn progressive_in_scattering_converges_to_the_map_built_at_once() {
    let global = small_global();
    let at_once = render_and_read(&scene_case(global, directional(), Shading::None, 8), 1);
    let progressive = GlobalLight {
        progressive: true,
        ..global
    };
    let case = scene_case(progressive, directional(), Shading::None, 8);
    let ctx = gpu();
    let mut r = renderer();
    let volume = GpuVolume::upload(ctx, &case.volume).unwrap();
    let mut target = RenderTarget::new(ctx, 8, 8).unwrap();
    let mut seen = Vec::new();
    for _ in 0..global.directions + 2 {
        r.render_frame(
            ctx,
            &volume,
            &case.tf,
            &case.camera,
            &case.settings,
            &mut target,
        )
        .unwrap();
        seen.push(r.global_light_progress().unwrap().done);
    }
    // One direction per frame, then none.
    let expected: Vec<u32> = (1..=global.directions)
        .chain([global.directions; 2])
        .collect();
    assert_eq!(seen, expected);
    let maps = r.read_global_light(ctx).unwrap();
    let max = max_abs_diff(&rgb_only(&maps.scatter), &rgb_only(&at_once.scatter));
    eprintln!("progressive vs at once: max {max:.2e}");
    // llvmpipe (Mesa 22.3.6): 1.7e-3 (J blends through rgba16float).
    assert!(max < 5e-3, "{max}");
}

#[test]
fn piecewise_direct_light_is_close_to_full_integration_for_every_segment_length() {
    // Mean |I_d − I_d,full| over every 7th map voxel, and the same over the whole
    // in-scattering map, by segment length and SVR downsampling.
    let mut rows = Vec::new();
    for segment_voxels in [4.0, 8.0, 16.0, 32.0] {
        for svr_downsample in [1, 2, 4] {
            let global = GlobalLight {
                segment_voxels,
                svr_downsample,
                ..small_global()
            };
            let case = scene_case(global, directional(), Shading::None, 8);
            let gv = GpuVolume::upload(gpu(), &case.volume).unwrap();
            let g = case.global_uniforms(&gv);
            let (direct_error, scatter_error) = case.with_twin(|inp| {
                let l = inp.light.unwrap().l;
                let lumivox::GlobalLightMaps {
                    segments,
                    svr,
                    scatter,
                } = case.twin_global_light(inp, l, &g, false);
                let full_scatter = case.twin_global_light(inp, l, &g, true).scatter;
                let source = twin::DirectLight::Piecewise {
                    segments: &segments,
                    svr: &svr,
                };
                let mut sum = 0.0;
                let mut n = 0;
                for (i, v) in voxel_positions(g.map_dims).enumerate() {
                    if i % 7 != 0 {
                        continue;
                    }
                    let p = twin::map_voxel_position(&g, v);
                    let a = twin::direct_light(inp, l, &g, source, p);
                    let b = twin::direct_light(inp, l, &g, twin::DirectLight::FullIntegration, p);
                    sum += (a - b).abs().element_sum() / 3.0;
                    n += 1;
                }
                (sum / n as f32, mean_abs_rgb(&scatter, &full_scatter))
            });
            eprintln!(
                "L {segment_voxels:>2} svr /{svr_downsample}: I_d {direct_error:.4}, I_s {scatter_error:.4}"
            );
            rows.push((segment_voxels, svr_downsample, direct_error, scatter_error));
        }
    }
    for (l, ds, direct, scatter) in rows {
        // CPU (f32 twin with rgba16float maps): I_d 0.0000 (L 32) to 0.019 (L 4, SVR /4),
        // I_s 0.006 to 0.015.
        assert!(
            direct < 0.03 && scatter < 0.025,
            "L {l} /{ds}: {direct} {scatter}"
        );
    }
}

fn voxel_positions(dims: [u32; 3]) -> impl Iterator<Item = glam::UVec3> {
    (0..dims[2]).flat_map(move |z| {
        (0..dims[1]).flat_map(move |y| (0..dims[0]).map(move |x| glam::UVec3::new(x, y, z)))
    })
}

fn homogeneous_case(alpha: f32, skip: bool) -> Case {
    let volume: Volume = volume_from_fn([N; 3], |_, _, _| 1.0);
    let mut settings = global_settings(
        GlobalLight {
            svr_downsample: 1,
            ..small_global()
        },
        // Travelling +z: the light enters at texture z = 0.
        Light::directional([0.0, 0.0, 1.0]),
        Shading::None,
    );
    settings.skip = skip;
    Case {
        volume,
        tf: TransferFunction::constant([1.0, 1.0, 1.0], alpha),
        camera: lumivox::shadow_scene::camera(),
        settings,
        size: [8, 8],
    }
}

#[test]
fn direct_light_in_a_homogeneous_medium_is_the_closed_form() {
    // Opacity o per voxel: I_d at depth d voxels below the lit face is (1 − o)^d.
    let o = 0.05_f32;
    let case = homogeneous_case(o, true);
    let maps = render_and_read(&case, 1);
    let gv = GpuVolume::upload(gpu(), &case.volume).unwrap();
    let g = case.global_uniforms(&gv);
    let worst = case.with_twin(|inp| {
        let l = inp.light.unwrap().l;
        let source = twin::DirectLight::Piecewise {
            segments: &maps.segments,
            svr: &maps.svr,
        };
        let mut worst = 0.0_f32;
        for v in voxel_positions(g.map_dims) {
            let p = twin::map_voxel_position(&g, v);
            let expected = (1.0 - o).powf(v.z as f32 + 0.5);
            let got = twin::direct_light(inp, l, &g, source, p);
            worst = worst.max((got - glam::Vec3::splat(expected)).abs().max_element());
        }
        worst
    });
    eprintln!("homogeneous medium: max |I_d − (1 − o)^d| {worst:.2e}");
    // llvmpipe (Mesa 22.3.6) maps read by the twin's direct_light: 7.1e-4.
    assert!(worst < 5e-3, "{worst}");
}

#[test]
fn white_furnace_transparent_medium_gets_all_the_light() {
    // Nothing absorbs: every segment, the SVR and the in-scattered light are 1.
    let case = homogeneous_case(0.0, false);
    let maps = render_and_read(&case, 1);
    for (what, m) in [
        ("segments", &maps.segments),
        ("svr", &maps.svr),
        ("scatter", &maps.scatter),
    ] {
        let worst = m
            .iter()
            .map(|v| (0..3).map(|c| (v[c] - 1.0).abs()).fold(0.0, f32::max))
            .fold(0.0, f32::max);
        assert!(worst < 1e-3, "{what}: {worst}");
    }
}

#[test]
fn only_the_caches_a_change_touches_are_rebuilt() {
    let ctx = gpu();
    let mut r = renderer();
    let case = scene_case(small_global(), directional(), Shading::None, 8);
    let volume = GpuVolume::upload(ctx, &case.volume).unwrap();
    let mut target = RenderTarget::new(ctx, 8, 8).unwrap();
    let mut frame = |settings: &RenderSettings, r: &mut lumivox::Renderer| {
        r.render_frame(ctx, &volume, &case.tf, &case.camera, settings, &mut target)
            .unwrap();
        let b = r.cache_builds();
        (b.global_segments, b.global_svr, b.global_directions)
    };
    let j = u64::from(small_global().directions);
    let start = frame(&case.settings, &mut r);
    let diff = |a: (u64, u64, u64), b: (u64, u64, u64)| (b.0 - a.0, b.1 - a.1, b.2 - a.2);
    // The same frame again: nothing.
    let again = frame(&case.settings, &mut r);
    assert_eq!(diff(start, again), (0, 0, 0));
    // A brighter, redder light and a new I_bias: nothing (the ray caster applies them).
    let mut recolored = case.settings.clone();
    recolored.lighting.lights = vec![Light::Directional {
        direction: lumivox::shadow_scene::LIGHT_TRAVEL,
        color: [1.0, 0.5, 0.5],
        intensity: 2.0,
        angular_radius_deg: 0.0,
    }];
    recolored.lighting.global_light.bias = 0.3;
    let after = frame(&recolored, &mut r);
    assert_eq!(diff(again, after), (0, 0, 0));
    // Fewer in-scattering directions: the in-scattering only.
    let mut fewer = recolored.clone();
    fewer.lighting.global_light.directions = 4;
    let after_j = frame(&fewer, &mut r);
    assert_eq!(diff(after, after_j), (0, 0, 4));
    // A coarser SVR: the SVR and the in-scattering.
    let mut coarser = fewer.clone();
    coarser.lighting.global_light.svr_downsample = 4;
    let after_svr = frame(&coarser, &mut r);
    assert_eq!(diff(after_j, after_svr), (0, 1, 4));
    // The light moves: everything.
    let mut moved = case.settings.clone();
    moved.lighting.lights = vec![Light::directional([-0.5, -1.0, 0.2])];
    let after_move = frame(&moved, &mut r);
    assert_eq!(diff(after_svr, after_move), (1, 1, j));
}

#[test]
fn global_light_refuses_a_cached_shadow_mode() {
    let mut settings = global_settings(small_global(), directional(), Shading::Phong);
    settings.lighting.shadows = lumivox::ShadowMode::Volume;
    let err = settings.validate().unwrap_err().to_string();
    assert!(err.contains("global light"), "{err}");
    settings.lighting.lights.clear();
    settings.lighting.shadows = lumivox::ShadowMode::None;
    let err = settings.validate().unwrap_err().to_string();
    assert!(err.contains("needs a light"), "{err}");
}
