//! Environment light on shaded samples: the GPU against the CPU twin (lobe and
//! cone sampling, gradient-driven shininess, DVR and iso), a uniform environment
//! against the closed form (its diffuse light equals a constant ambient term),
//! progressive refinement converging like Monte-Carlo, and the errors for a
//! missing map or missing shading.

use lumivox::environment::{
    EnvironmentLight, EnvironmentMap, PreparedEnvironment, SpecularSampling,
};
use lumivox::{GpuVolume, IsoSurface, Lighting, RenderMode, RenderSettings, RenderTarget, Shading};
use lumivox_tests::{Case, gpu, max_abs_diff, renderer};

fn sky() -> PreparedEnvironment {
    lumivox_tests::dim_sky()
}

fn env_case(environment: EnvironmentLight, size: u32) -> Case {
    Case {
        volume: lumivox::shadow_scene::volume(32),
        tf: lumivox::shadow_scene::transfer_function([1.0, 0.6, 0.2], 0.9),
        camera: lumivox::shadow_scene::camera(),
        settings: RenderSettings {
            jitter: false,
            background: [0.0, 0.0, 0.0, 1.0],
            lighting: Lighting {
                shading: Shading::Phong,
                lights: Vec::new(),
                environment,
                ..Lighting::default()
            },
            ..Default::default()
        },
        size: [size, size],
    }
}

fn on(sampling: SpecularSampling, shininess_from_gradient: bool) -> EnvironmentLight {
    EnvironmentLight {
        enabled: true,
        intensity: 0.5,
        samples: 4,
        sampling,
        shininess_from_gradient,
    }
}

#[test]
fn gpu_environment_lighting_equals_the_twin() {
    let env = sky();
    for (name, light, iso) in [
        ("lobe", on(SpecularSampling::Lobe, false), false),
        ("cone", on(SpecularSampling::Cone, false), false),
        (
            "lobe, shininess from gradient",
            on(SpecularSampling::Lobe, true),
            false,
        ),
        ("iso", on(SpecularSampling::Lobe, false), true),
    ] {
        let mut case = env_case(light, 24);
        if iso {
            case.settings.mode = RenderMode::Iso;
            case.settings.isosurfaces = IsoSurface::nested(&[0.5]);
        }
        let gpu_image = case.gpu_with_environment(Some(&env)).linear;
        let cpu_image = case.with_twin_environment(Some(&env), false, |inp| {
            lumivox_reference::raycast::render(inp, case.settings.mode)
        });
        let max = max_abs_diff(&gpu_image, &cpu_image);
        let brightest = cpu_image.iter().map(|p| p[0]).fold(0.0, f32::max);
        eprintln!("{name}: max {max:.2e} (brightest {brightest:.2})");
        assert!(
            brightest > 0.2,
            "{name}: the environment barely lights ({brightest})"
        );
        // llvmpipe (Mesa 22.3.6): max 7.3e-5 (atan2/acos/pow rounding at texel edges).
        assert!(max < 1e-3, "{name}: {max}");
    }
}

#[test]
fn a_uniform_environment_lights_diffusely_like_a_constant_ambient_term() {
    // D(n) = L for a uniform environment, so k_d = 1 under L = 1 equals k_a = 1.
    let uniform = PreparedEnvironment::new(&EnvironmentMap::uniform([1.0; 3]));
    let mut lit = env_case(
        EnvironmentLight {
            samples: 0,
            ..on(SpecularSampling::Lobe, false)
        },
        24,
    );
    lit.settings.lighting.environment.intensity = 1.0;
    lit.settings.lighting.ambient = 0.0;
    lit.settings.lighting.diffuse = 1.0;
    lit.settings.lighting.specular = 0.0;
    let mut ambient = env_case(EnvironmentLight::default(), 24);
    ambient.settings.lighting.ambient = 1.0;
    ambient.settings.lighting.diffuse = 0.0;
    ambient.settings.lighting.specular = 0.0;
    let a = lit.gpu_with_environment(Some(&uniform)).linear;
    let b = ambient.gpu().linear;
    let max = max_abs_diff(&a, &b);
    assert!(max < 1e-5, "{max}");
    assert!(b.iter().any(|p| p[0] > 0.2), "the scene is dark");
}

#[test]
fn refined_frames_converge_like_monte_carlo() {
    // The specular term alone: one frame of 2 directions against 16 refined
    // frames, both against a reference of 16 frames of 64 directions.
    let env = sky();
    let ctx = gpu();
    let mut r = renderer();
    r.set_environment(ctx, &env).unwrap();
    let mut case = env_case(on(SpecularSampling::Lobe, false), 32);
    case.settings.lighting.ambient = 0.0;
    case.settings.lighting.diffuse = 0.0;
    case.settings.lighting.specular = 1.0;
    let gv = GpuVolume::upload(ctx, &case.volume).unwrap();
    let mut target = RenderTarget::new(ctx, 32, 32).unwrap();
    let mut mean_of = |samples: u32, frames: u32, first_frame: u32, r: &mut lumivox::Renderer| {
        let mut s = case.settings.clone();
        s.lighting.environment.samples = samples;
        s.frame_index = first_frame;
        r.render(ctx, &gv, &case.tf, &case.camera, &s, &mut target)
            .unwrap();
        for _ in 1..frames {
            r.refine(ctx, &gv, &case.tf, &case.camera, &s, &mut target)
                .unwrap();
        }
        target.read_frame(ctx).unwrap().linear
    };
    // Other frame indices: the reference's directions are not the ones tested.
    let reference = mean_of(64, 16, 1000, &mut r);
    let rms = |a: &[[f32; 4]]| {
        (a.iter()
            .zip(&reference)
            .map(|(a, b)| (a[0] - b[0]).powi(2))
            .sum::<f32>()
            / a.len() as f32)
            .sqrt()
    };
    let one = rms(&mean_of(2, 1, 0, &mut r));
    let sixteen = rms(&mean_of(2, 16, 0, &mut r));
    eprintln!("rms error: 1 frame {one:.4}, 16 frames {sixteen:.4}");
    assert!(one > 1e-3, "no noise to converge from ({one})");
    // 16× the samples: the error falls by about 4 (1/√N); at least by 2.5.
    assert!(sixteen * 2.5 < one, "{one} → {sixteen}");
}

#[test]
fn environment_light_needs_shading_and_a_map() {
    let mut case = env_case(on(SpecularSampling::Lobe, false), 8);
    case.settings.lighting.shading = Shading::None;
    let err = case.settings.validate().unwrap_err().to_string();
    assert!(err.contains("needs shading"), "{err}");
    case.settings.lighting.shading = Shading::Phong;
    let ctx = gpu();
    // A renderer of its own: the shared one may hold an environment already.
    let mut r = lumivox::Renderer::new(ctx).unwrap();
    let gv = GpuVolume::upload(ctx, &case.volume).unwrap();
    let mut target = RenderTarget::new(ctx, 8, 8).unwrap();
    let err = r
        .render(
            ctx,
            &gv,
            &case.tf,
            &case.camera,
            &case.settings,
            &mut target,
        )
        .unwrap_err()
        .to_string();
    assert!(err.contains("set_environment"), "{err}");
}
