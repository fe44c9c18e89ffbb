//! 3D light maps for translucency: the GPU sweep against its CPU twin, s = 0 as the
//! plain shadow volume, light reaching deeper and taking the colour of what it
//! passes through, rendered images against the twin, rebuilds only when the light
//! map's inputs change, and the errors for settings it cannot take.

use lumivox::light_map::LightMap;
use lumivox::path_tracing::Illumination;
use lumivox::{
    GpuVolume, Light, Lighting, RenderMode, RenderSettings, RenderTarget, Shading, ShadowMode,
    ShadowVolumeBuild,
};
use lumivox_tests::{Case, gpu, max_abs_diff, renderer};

fn light_map_case(light_map: LightMap, shading: Shading, size: u32) -> Case {
    Case {
        volume: lumivox::shadow_scene::volume(32),
        // A dense orange sphere over a grey receiver and floor.
        tf: lumivox::shadow_scene::transfer_function([1.0, 0.5, 0.1], 0.5),
        camera: lumivox::shadow_scene::camera(),
        settings: RenderSettings {
            jitter: false,
            background: [0.0, 0.0, 0.0, 1.0],
            illumination: Illumination::Lightmap,
            lighting: Lighting {
                shading,
                lights: vec![lumivox::shadow_scene::light()],
                shadow_volume_downsample: 1,
                colored_shadows: 0.0,
                light_map,
                ..Lighting::default()
            },
            ..Default::default()
        },
        size: [size, size],
    }
}

/// Renders `case` on the shared renderer and reads back its light map.
fn gpu_light_map(case: &Case) -> Vec<[f32; 4]> {
    let ctx = gpu();
    let gv = GpuVolume::upload(ctx, &case.volume).unwrap();
    let mut target = RenderTarget::new(ctx, case.size[0], case.size[1]).unwrap();
    let mut r = renderer();
    r.render_frame(
        ctx,
        &gv,
        &case.tf,
        &case.camera,
        &case.settings,
        &mut target,
    )
    .unwrap();
    r.read_light_map(ctx).unwrap()
}

fn twin_light_map(case: &Case) -> Vec<[f32; 4]> {
    case.with_twin(|inp| {
        inp.light
            .expect("lit")
            .light_map_data
            .expect("map")
            .to_vec()
    })
}

#[test]
fn gpu_light_map_equals_the_twin() {
    for (shading, blur) in [(Shading::None, 25.0), (Shading::Phong, 45.0)] {
        let case = light_map_case(
            LightMap {
                scattering: 0.7,
                blur_deg: blur,
            },
            shading,
            8,
        );
        let g = gpu_light_map(&case);
        let c = twin_light_map(&case);
        let rgb = |v: &[[f32; 4]]| {
            v.iter()
                .map(|p| [p[0], p[1], p[2], 0.0])
                .collect::<Vec<_>>()
        };
        let max = max_abs_diff(&rgb(&g), &rgb(&c));
        eprintln!("{shading:?}, blur {blur}°: max |GPU − twin| {max:.2e}");
        // rgba16float storage: 2⁻¹¹ relative.
        assert!(max < 2e-3, "{max}");
    }
}

#[test]
fn without_scattering_the_light_map_is_the_shadow_volume() {
    let case = light_map_case(
        LightMap {
            scattering: 0.0,
            blur_deg: 25.0,
        },
        Shading::None,
        8,
    );
    let map = gpu_light_map(&case);
    let mut shadowed = case.clone();
    shadowed.settings.illumination = Illumination::Raycast;
    shadowed.settings.lighting.shading = Shading::Phong;
    shadowed.settings.lighting.shadows = ShadowMode::Volume;
    shadowed.settings.lighting.shadow_volume_build = ShadowVolumeBuild::Sweep;
    let ctx = gpu();
    let gv = GpuVolume::upload(ctx, &shadowed.volume).unwrap();
    let mut target = RenderTarget::new(ctx, 8, 8).unwrap();
    let mut r = renderer();
    r.render_frame(
        ctx,
        &gv,
        &shadowed.tf,
        &shadowed.camera,
        &shadowed.settings,
        &mut target,
    )
    .unwrap();
    let volume = r.read_shadow_volume(ctx).unwrap();
    let rgb = |v: &[[f32; 4]]| {
        v.iter()
            .map(|p| [p[0], p[1], p[2], 0.0])
            .collect::<Vec<_>>()
    };
    assert_eq!(rgb(&map), rgb(&volume));
}

#[test]
fn scattered_light_reaches_deeper_and_takes_the_colour_it_passes_through() {
    let direct = light_map_case(
        LightMap {
            scattering: 0.0,
            blur_deg: 25.0,
        },
        Shading::None,
        8,
    );
    let translucent = light_map_case(LightMap::default(), Shading::None, 8);
    let t = gpu_light_map(&direct);
    let m = gpu_light_map(&translucent);
    // In the dense sphere's shadow (voxels outside it whose way to the light
    // passes through it, T < 0.3): more light, and redder than blue.
    let (centre, radius) = lumivox::shadow_scene::DENSE;
    let towards = -glam::Vec3::from(lumivox::shadow_scene::LIGHT_TRAVEL).normalize();
    let behind_dense = |i: usize| {
        let v = glam::UVec3::new(i as u32 % 32, (i as u32 / 32) % 32, i as u32 / 1024);
        let p = (v.as_vec3() + 0.5) / 32.0;
        let s = (centre - p).dot(towards).max(0.0);
        (p - centre).length() > radius * 1.2 && (p + s * towards - centre).length() < radius * 0.8
    };
    let (mut n, mut gain, mut red_over_blue) = (0, 0.0f64, 0.0f64);
    for (i, (a, b)) in t.iter().zip(&m).enumerate() {
        if a[1] < 0.3 && behind_dense(i) {
            n += 1;
            gain += f64::from(b[1] - a[1]);
            red_over_blue += f64::from(b[0] - b[2]);
        }
    }
    let (gain, red) = (gain / n as f64, red_over_blue / n as f64);
    eprintln!(
        "{n} voxels in the dense sphere's shadow: mean light gain {gain:.3}, red − blue {red:.3}"
    );
    assert!(n > 20, "{n} shadowed voxels");
    assert!(gain > 0.05, "light map adds {gain}");
    assert!(red > 0.05, "light through orange is not orange: {red}");
    // The blur softens shadow edges both ways (a lit voxel by a shadow gets some
    // of its darkness), but the light in the volume as a whole grows: the
    // scattered light is attenuated less.
    let total = |v: &[[f32; 4]]| v.iter().map(|p| f64::from(p[1])).sum::<f64>();
    assert!(total(&m) > total(&t), "{} vs {}", total(&m), total(&t));
}

#[test]
fn light_map_images_equal_the_twin() {
    for shading in [Shading::None, Shading::Phong] {
        let case = light_map_case(LightMap::default(), shading, 24);
        let g = case.gpu().linear;
        let c = case.cpu();
        let max = max_abs_diff(&g, &c);
        eprintln!("{shading:?}: max |GPU − twin| {max:.2e}");
        assert!(max < 3e-3, "{shading:?}: {max}");
    }
}

#[test]
fn the_light_map_is_rebuilt_only_when_its_inputs_change() {
    let ctx = gpu();
    let case = light_map_case(LightMap::default(), Shading::None, 8);
    let gv = GpuVolume::upload(ctx, &case.volume).unwrap();
    let mut target = RenderTarget::new(ctx, 8, 8).unwrap();
    let mut r = renderer();
    let mut render = |s: &RenderSettings, r: &mut lumivox::Renderer| {
        r.render(ctx, &gv, &case.tf, &case.camera, s, &mut target)
            .unwrap();
        r.cache_builds().light_map
    };
    let first = render(&case.settings, &mut r);
    assert_eq!(render(&case.settings, &mut r), first, "same frame");
    let mut other = case.settings.clone();
    other.lighting.lights[0] = Light::Directional {
        direction: lumivox::shadow_scene::LIGHT_TRAVEL,
        color: [1.0; 3],
        intensity: 2.0,
        angular_radius_deg: 0.0,
    };
    assert_eq!(render(&other, &mut r), first, "intensity only scales");
    other.lighting.light_map.blur_deg = 10.0;
    assert_eq!(render(&other, &mut r), first + 1, "blur");
    other.lighting.lights[0] = Light::directional([0.2, -1.0, 0.3]);
    assert_eq!(render(&other, &mut r), first + 2, "light direction");
}

#[test]
fn light_maps_need_a_directional_key_light_and_composited_samples() {
    let mut s = light_map_case(LightMap::default(), Shading::None, 8).settings;
    s.lighting.lights = vec![Light::point([0.0, 2.0, 0.0])];
    assert!(
        s.validate()
            .unwrap_err()
            .to_string()
            .contains("directional")
    );
    s.lighting.lights = vec![Light::directional([0.0, -1.0, 0.0])];
    s.mode = RenderMode::Mip;
    assert!(
        s.validate()
            .unwrap_err()
            .to_string()
            .contains("dvr or hybrid")
    );
    s.mode = RenderMode::Dvr;
    s.lighting.light_map.scattering = 1.5;
    assert!(s.validate().is_err());
}
