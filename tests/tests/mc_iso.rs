//! Monte-Carlo isosurface ray casting: the GPU against its CPU twin, a uniform
//! environment against the closed form, chromatic absorption inside (exact paths
//! and the squared approximation's bounds), the tutorial's primary × secondary budgets
//! converging to the same image, and the errors for settings it cannot take.

use glam::Vec3;
use lumivox::environment::{EnvironmentLight, EnvironmentMap, PreparedEnvironment};
use lumivox::mc_iso::McIso;
use lumivox::path_tracing::Illumination;
use lumivox::{
    Camera, GpuVolume, IsoSurface, Lighting, RenderMode, RenderSettings, RenderTarget, Renderer,
    Shading, TransferFunction,
};
use lumivox_reference::mc_iso as twin;
use lumivox_tests::{Case, gpu, renderer, volume_from_fn};

/// A ball of radius 14 voxels (a linear distance field cut at 0.5) in a 40³ volume.
fn ball_case(mc: McIso, color: [f32; 3], size: u32) -> Case {
    let centre = Vec3::splat(19.5);
    let volume = volume_from_fn([40, 40, 40], |x, y, z| {
        let r = (Vec3::new(x as f32, y as f32, z as f32) - centre).length();
        0.5 + (14.0 - r) / 20.0
    });
    Case {
        volume,
        tf: TransferFunction::grey_ramp(),
        camera: Camera::orbit(Vec3::ZERO, 2.2, 25.0, 15.0, 30.0),
        settings: RenderSettings {
            mode: RenderMode::Iso,
            background: [0.0, 0.0, 0.0, 0.0],
            value_range: lumivox::volume::ValueRange::Explicit([0.0, 1.0]),
            isosurfaces: vec![IsoSurface {
                value: 0.5,
                color,
                opacity: 1.0,
            }],
            illumination: Illumination::McIso,
            mc_iso: mc,
            lighting: Lighting {
                shading: Shading::None,
                diffuse: 0.8,
                specular: 0.0,
                environment: EnvironmentLight {
                    enabled: true,
                    intensity: 1.0,
                    ..EnvironmentLight::default()
                },
                ..Lighting::default()
            },
            ..Default::default()
        },
        size: [size, size],
    }
}

fn sky() -> PreparedEnvironment {
    lumivox_tests::dim_sky()
}

/// The mean of `frames` frames of `case` on the GPU.
fn gpu_mean(case: &Case, env: &PreparedEnvironment, frames: u32) -> Vec<[f32; 4]> {
    let ctx = gpu();
    let gv = GpuVolume::upload(ctx, &case.volume).unwrap();
    let mut target = RenderTarget::new(ctx, case.size[0], case.size[1]).unwrap();
    let mut r = renderer();
    r.set_environment(ctx, env).unwrap();
    let s = &case.settings;
    r.render(ctx, &gv, &case.tf, &case.camera, s, &mut target)
        .unwrap();
    for _ in 1..frames {
        r.refine(ctx, &gv, &case.tf, &case.camera, s, &mut target)
            .unwrap();
    }
    target.read_mean(ctx).unwrap()
}

fn twin_frame(case: &Case, env: &PreparedEnvironment) -> Vec<[f32; 4]> {
    let ctx = gpu();
    let gv = GpuVolume::upload(ctx, &case.volume).unwrap();
    let mut l = Renderer::lighting_uniforms(&gv, &case.tf, &case.camera, &case.settings, case.size)
        .unwrap();
    l.env_mean = env.mean;
    let mc = lumivox::gpu_data::McIsoUniforms::new(&case.settings.mc_iso);
    case.with_twin(|inp| {
        twin::render(
            inp,
            &twin::McInputs {
                mc: &mc,
                l: &l,
                env,
            },
        )
    })
}

#[test]
fn gpu_mc_iso_equals_the_twin() {
    let env = sky();
    let case = ball_case(
        McIso {
            secondary: 4,
            translucency: 0.5,
            absorption: 0.1,
            ..McIso::default()
        },
        [0.9, 0.7, 0.5],
        24,
    );
    let mut case = case;
    case.settings.lighting.specular = 0.3;
    let g = gpu_mean(&case, &env, 1);
    let c = twin_frame(&case, &env);
    let close = g
        .iter()
        .zip(&c)
        .filter(|(a, b)| a.iter().zip(b.iter()).all(|(x, y)| (x - y).abs() < 2e-3))
        .count();
    let hits = c.iter().filter(|p| p[3] > 0.0).count();
    eprintln!(
        "{close} of {} pixels within 2e-3 ({hits} hit the ball)",
        c.len()
    );
    assert!(hits > 150, "{hits} pixels hit the ball");
    // lavapipe, 2 cores: 570 of 576.
    assert!(close as f32 >= 0.9 * c.len() as f32, "{close} pixels agree");
}

#[test]
fn a_uniform_environment_gives_the_closed_form() {
    // Irradiance L, every path leaves unabsorbed with L:
    // c_out = ((1 − k_t) k_d + k_t) L for a white surface.
    let env = PreparedEnvironment::new(&EnvironmentMap::uniform([1.0, 1.0, 1.0]));
    for (k_t, squared) in [(0.0, false), (0.5, false), (1.0, false), (0.5, true)] {
        let case = ball_case(
            McIso {
                secondary: 4,
                translucency: k_t,
                absorption: 0.0,
                squared_absorption: squared,
                ..McIso::default()
            },
            [1.0; 3],
            16,
        );
        let frame = gpu_mean(&case, &env, 2);
        let want = (1.0 - k_t) * 0.8 + k_t;
        let covered: Vec<f32> = frame.iter().filter(|p| p[3] >= 1.0).map(|p| p[1]).collect();
        assert!(covered.len() > 50, "{} covered pixels", covered.len());
        let worst = covered
            .iter()
            .map(|v| (v - want).abs())
            .fold(0.0f32, f32::max);
        eprintln!("k_t {k_t}, squared {squared}: want {want}, worst error {worst:.2e}");
        assert!(worst < 2e-3, "k_t {k_t}: {worst}");
    }
}

#[test]
fn light_inside_takes_the_surface_colour_and_the_squared_approximation_is_darker() {
    let env = PreparedEnvironment::new(&EnvironmentMap::uniform([1.0, 1.0, 1.0]));
    let mean_of = |squared: bool| {
        let case = ball_case(
            McIso {
                secondary: 8,
                translucency: 1.0,
                absorption: 0.05,
                squared_absorption: squared,
                ..McIso::default()
            },
            [1.0, 0.5, 0.25],
            16,
        );
        let frame = gpu_mean(&case, &env, 4);
        let covered: Vec<&[f32; 4]> = frame.iter().filter(|p| p[3] >= 1.0).collect();
        let n = covered.len() as f32;
        let mut m = [0.0f32; 3];
        for p in covered {
            for k in 0..3 {
                m[k] += p[k] / n;
            }
        }
        m
    };
    let exact = mean_of(false);
    let squared = mean_of(true);
    eprintln!("c · M: exact paths {exact:?}, squared absorption {squared:?}");
    // White light through red material: red passes unabsorbed (c_r = 1).
    assert!((exact[0] - 1.0).abs() < 2e-3, "{exact:?}");
    assert!(
        exact[1] < 0.5 * 0.9 && exact[2] < exact[1] * 0.5,
        "{exact:?}"
    );
    // The approximation takes the way in twice, T² where the exact path (out
    // through the far side) takes one chord: darker, but by Jensen no darker
    // than the square of the exact mean, M_exact² ≤ M_squared ≤ M_exact.
    let c = [1.0f32, 0.5, 0.25];
    for k in 1..3 {
        let (m_exact, m_squared) = (exact[k] / c[k], squared[k] / c[k]);
        assert!(
            m_exact * m_exact <= m_squared * 1.02 && m_squared <= m_exact,
            "channel {k}: exact {m_exact}, squared {m_squared}"
        );
    }
}

#[test]
fn primary_and_secondary_budgets_converge_to_the_same_image() {
    let env = sky();
    let mut means = Vec::new();
    let mut partial = Vec::new();
    for (primary, secondary) in [(1u32, 64u32), (8, 8), (64, 1)] {
        let case = ball_case(
            McIso {
                secondary,
                ..McIso::default()
            },
            [0.9, 0.8, 0.7],
            24,
        );
        let frame = gpu_mean(&case, &env, primary);
        let total: f64 = frame.iter().map(|p| f64::from(p[1])).sum();
        let edge = frame.iter().filter(|p| p[3] > 0.0 && p[3] < 1.0).count();
        eprintln!("{primary} × {secondary}: image sum {total:.3}, {edge} partly covered pixels");
        means.push(total);
        partial.push(edge);
    }
    for m in &means[1..] {
        assert!((m / means[0] - 1.0).abs() < 0.03, "{means:?}");
    }
    // One primary ray per pixel cannot antialias the outline; 64 do.
    assert_eq!(partial[0], 0);
    assert!(partial[2] > 20, "{partial:?}");
}

#[test]
fn mc_iso_needs_the_iso_mode_and_an_environment() {
    let mut s = ball_case(McIso::default(), [1.0; 3], 8).settings;
    s.lighting.environment.enabled = false;
    assert!(
        s.validate()
            .unwrap_err()
            .to_string()
            .contains("environment")
    );
    s.lighting.environment.enabled = true;
    s.mode = RenderMode::Dvr;
    assert!(s.validate().unwrap_err().to_string().contains("mode iso"));
    s.mode = RenderMode::Iso;
    s.mc_iso.secondary = 0;
    assert!(s.validate().is_err());
}
