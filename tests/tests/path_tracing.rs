//! The volumetric path tracer: the GPU against its CPU twin (majorant grid and
//! whole frames), the white furnace, single scattering in a homogeneous sphere
//! against numerical integration, error falling as 1/√N with a convergence
//! estimate that matches the measured noise, and the errors for bad settings.

use glam::{Mat4, Vec2, Vec3};
use lumivox::environment::{EnvironmentLight, EnvironmentMap, PreparedEnvironment};
use lumivox::gpu_data::BrickUniforms;
use lumivox::path_tracing::{Illumination, PathTracing};
use lumivox::{
    Convergence, GpuVolume, Light, Lighting, RenderMode, RenderSettings, RenderTarget, Renderer,
    Shading, TransferFunction,
};
use lumivox_reference::path_tracing as twin;
use lumivox_tests::{Case, gpu, renderer, volume_from_fn};

fn path_settings(path_tracing: PathTracing, lights: Vec<Light>, env: bool) -> RenderSettings {
    RenderSettings {
        background: [0.0, 0.0, 0.0, 0.0],
        illumination: Illumination::Pathtrace,
        path_tracing,
        lighting: Lighting {
            shading: Shading::None,
            lights,
            environment: EnvironmentLight {
                enabled: env,
                intensity: 1.0,
                ..EnvironmentLight::default()
            },
            ..Lighting::default()
        },
        ..Default::default()
    }
}

/// The shadow scene (a dense coloured sphere over a grey receiver and floor).
fn scene_case(settings: RenderSettings, size: u32) -> Case {
    Case {
        volume: lumivox::shadow_scene::volume(24),
        tf: lumivox::shadow_scene::transfer_function([1.0, 0.6, 0.2], 0.6),
        camera: lumivox::shadow_scene::camera(),
        settings,
        size: [size, size],
    }
}

/// A homogeneous ball of radius 9 voxels in a 24³ volume, opacity `alpha` per
/// voxel and colour `color` inside, empty outside.
fn ball_case(settings: RenderSettings, alpha: f32, color: [f32; 3], size: u32) -> Case {
    let volume = volume_from_fn([24, 24, 24], |x, y, z| {
        let r = (Vec3::new(x as f32, y as f32, z as f32) - Vec3::splat(11.5)).length();
        (9.0 - r + 0.5).clamp(0.0, 1.0)
    });
    let [r, g, b] = color;
    Case {
        volume,
        tf: TransferFunction {
            name: None,
            points: vec![
                [0.0, r, g, b, 0.0],
                [0.5, r, g, b, 0.0],
                [0.5001, r, g, b, alpha],
                [1.0, r, g, b, alpha],
            ],
            opacity_unit_voxels: 1.0,
            emission: Vec::new(),
        },
        camera: lumivox::shadow_scene::camera(),
        settings: RenderSettings {
            value_range: lumivox::volume::ValueRange::Explicit([0.0, 1.0]),
            ..settings
        },
        size: [size, size],
    }
}

fn sky() -> PreparedEnvironment {
    lumivox_tests::dim_sky()
}

/// `frames` path-traced frames of `case` on the GPU: their mean and, from two
/// frames on, the convergence estimate.
fn trace(
    case: &Case,
    env: Option<&PreparedEnvironment>,
    frames: u32,
) -> (Vec<[f32; 4]>, Option<Convergence>) {
    let ctx = gpu();
    let gv = GpuVolume::upload(ctx, &case.volume).expect("upload");
    let mut target = RenderTarget::new(ctx, case.size[0], case.size[1]).expect("target");
    let mut r = renderer();
    if let Some(env) = env {
        r.set_environment(ctx, env).expect("environment");
    }
    let s = &case.settings;
    r.render(ctx, &gv, &case.tf, &case.camera, s, &mut target)
        .expect("render");
    for _ in 1..frames {
        r.refine(ctx, &gv, &case.tf, &case.camera, s, &mut target)
            .expect("refine");
    }
    let mean = target.read_mean(ctx).expect("mean");
    let convergence = (frames > 1).then(|| target.read_convergence(ctx).expect("convergence"));
    (mean, convergence)
}

/// Runs `f` with the twin's inputs for the path tracer: the ray caster's, the
/// lighting and path uniforms, and the twin's majorant grid.
fn with_path_twin<R>(
    case: &Case,
    env: Option<&PreparedEnvironment>,
    f: impl FnOnce(&lumivox_reference::raycast::Inputs<'_>, &twin::PathInputs<'_>) -> R,
) -> R {
    let ctx = gpu();
    let gv = GpuVolume::upload(ctx, &case.volume).expect("upload");
    let l = Renderer::lighting_uniforms(&gv, &case.tf, &case.camera, &case.settings, case.size)
        .expect("lighting uniforms");
    let pt = {
        let mut r = renderer();
        if let Some(env) = env {
            r.set_environment(ctx, env).expect("environment");
        }
        r.path_uniforms(&case.tf, &case.settings)
    };
    case.with_twin(|inp| {
        let layout = &gv.bricks.layout;
        let b = BrickUniforms::new(
            layout,
            lumivox::gpu_data::ClassifyBy::Opacity,
            inp.u.value_scale,
            inp.u.value_offset,
            &[],
        );
        let minmax = lumivox_reference::bricks::brick_minmax(inp.texels, layout);
        let majorants = twin::brick_majorant(&b, &minmax, inp.tf_table);
        f(
            inp,
            &twin::PathInputs {
                pt: &pt,
                l: &l,
                brick_alpha_max: &majorants,
                environment: env,
            },
        )
    })
}

fn luminance(c: [f32; 4]) -> f32 {
    0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2]
}

#[test]
fn gpu_path_tracing_equals_the_twin() {
    let env = sky();
    let case = scene_case(
        path_settings(
            PathTracing {
                anisotropy: 0.4,
                max_bounces: 8,
                ..PathTracing::default()
            },
            vec![lumivox::shadow_scene::light()],
            true,
        ),
        24,
    );
    let (gpu_image, _) = trace(&case, Some(&env), 1);
    let ctx = gpu();
    let majorants_gpu = renderer().read_majorants(ctx).expect("majorants");
    let (cpu_image, majorants_cpu) = with_path_twin(&case, Some(&env), |inp, pi| {
        (twin::render(inp, pi), pi.brick_alpha_max.to_vec())
    });
    assert_eq!(majorants_gpu, majorants_cpu, "majorant grids");
    assert!(majorants_cpu.contains(&0.0) && majorants_cpu.iter().any(|a| *a > 0.2));
    // The same random sequences: pixels agree unless rounding flipped a decision
    // somewhere on the path.
    let close = gpu_image
        .iter()
        .zip(&cpu_image)
        .filter(|(a, b)| a.iter().zip(b.iter()).all(|(x, y)| (x - y).abs() < 1e-3))
        .count();
    let lit = cpu_image.iter().filter(|p| p[3] > 0.0).count();
    eprintln!(
        "{close} of {} pixels within 1e-3 ({lit} met the medium)",
        cpu_image.len()
    );
    assert!(lit > cpu_image.len() / 3, "the scene fills the view");
    // lavapipe, 2 cores: 544 of 576 (trilinear filtering's fixed-point weights
    // move σ by ~1e-4, enough to flip a rare decision).
    assert!(
        close as f32 >= 0.9 * cpu_image.len() as f32,
        "{close} of {} pixels agree",
        cpu_image.len()
    );
    let total = |im: &[[f32; 4]]| im.iter().map(|p| f64::from(luminance(*p))).sum::<f64>();
    let (g, c) = (total(&gpu_image), total(&cpu_image));
    assert!((g - c).abs() < 0.05 * c, "image radiance {g} vs {c}");
}

#[test]
fn white_furnace_albedo_one_in_a_uniform_environment_shows_the_environment() {
    let env = PreparedEnvironment::new(&EnvironmentMap::uniform([1.0, 1.0, 1.0]));
    for g in [0.0f32, 0.7, -0.5] {
        let case = ball_case(
            path_settings(
                PathTracing {
                    anisotropy: g,
                    max_bounces: 1024,
                    ..PathTracing::default()
                },
                Vec::new(),
                true,
            ),
            0.3,
            [1.0; 3],
            24,
        );
        let (mean, conv) = trace(&case, Some(&env), 256);
        let conv = conv.expect("convergence");
        // Each pixel shows L·P(met) + 0·(1 − P(met)) with alpha P(met): its
        // radiance over its alpha is the environment's.
        let covered: Vec<(usize, &[f32; 4])> = mean
            .iter()
            .enumerate()
            .filter(|(_, p)| p[3] >= 0.9)
            .collect();
        assert!(covered.len() > 100, "{} covered pixels", covered.len());
        let mut worst = 0.0f32;
        let (mut sum, mut variance) = (0.0f64, 0.0f64);
        for (i, p) in &covered {
            let y = luminance(**p) / p[3];
            let se = conv.standard_error[*i] / p[3];
            sum += f64::from(y);
            variance += f64::from(se).powi(2);
            worst = worst.max((y - 1.0).abs() / (se + 1e-3));
        }
        let n = covered.len() as f64;
        let mean_l = sum / n;
        let mean_error = variance.sqrt() / n;
        eprintln!(
            "g {g}: mean radiance {mean_l:.4} ± {mean_error:.4} over {n} pixels, worst pixel {worst:.2} σ from 1"
        );
        // The mean over the covered pixels within 4 of its standard errors, and
        // every pixel within 6 of its own.
        assert!(
            (mean_l - 1.0).abs() < 4.0 * mean_error + 1e-3,
            "g {g}: mean radiance {mean_l}"
        );
        assert!(
            worst <= 6.0,
            "g {g}: a pixel is {worst} standard errors from 1"
        );
    }
}

/// The single-scattered radiance through `pixel`, by numerical integration with
/// the twin's medium: steps of ¼ voxel, each composited with its exact
/// transmittance, and the light's transmittance by ¼-voxel midpoint sums, over a
/// `sub` × `sub` grid of points in the pixel.
fn single_scattering_reference(
    inp: &lumivox_reference::raycast::Inputs<'_>,
    pi: &twin::PathInputs<'_>,
    pixel: [u32; 2],
    sub: u32,
) -> Vec3 {
    let u = inp.u;
    let tex_from_scene = Mat4::from_cols_array_2d(&u.tex_from_scene);
    let step = 0.25;
    let optical_depth = |p: Vec3, d: Vec3, t1: f32| -> f32 {
        let dt = step / u.voxels_along(d);
        let mut tau = 0.0;
        let mut t = 0.5 * dt;
        while t < t1 {
            tau += twin::medium_at(inp, pi.pt, p + d * t).w * step;
            t += dt;
        }
        tau
    };
    let mut sum = Vec3::ZERO;
    for sy in 0..sub {
        for sx in 0..sub {
            let offset = Vec2::new(
                (sx as f32 + 0.5) / sub as f32,
                (sy as f32 + 0.5) / sub as f32,
            );
            let ray = lumivox_reference::raycast::camera_ray_at(u, pixel, offset);
            let o = tex_from_scene.transform_point3(ray.origin);
            let d = tex_from_scene.transform_vector3(ray.dir);
            let seg = lumivox_reference::raycast::intersect_box(o, d, Vec3::ZERO, Vec3::ONE);
            let dt = step / u.voxels_along(d);
            let mut t = seg.x.max(ray.t_near) + 0.5 * dt;
            let mut transmittance = 1.0;
            let mut radiance = Vec3::ZERO;
            while t < seg.y {
                let p = o + d * t;
                let m = twin::medium_at(inp, pi.pt, p);
                if m.w > 0.0 {
                    let to = lumivox_reference::lighting::to_light(pi.l, 0, p, 0, 1, 0.0);
                    let l_tex = tex_from_scene.transform_vector3(to.truncate());
                    let exit =
                        lumivox_reference::raycast::intersect_box(p, l_tex, Vec3::ZERO, Vec3::ONE)
                            .y;
                    let light_t = (-optical_depth(p, l_tex, exit)).exp();
                    let light = Vec3::from_slice(&pi.l.lights[0].radiance[..3]);
                    let f = twin::phase_hg(pi.pt, to.truncate().dot(ray.dir));
                    let scattered = transmittance * (1.0 - (-m.w * step).exp());
                    radiance += scattered * m.truncate() * f * light * light_t;
                }
                transmittance *= (-m.w * step).exp();
                t += dt;
            }
            sum += radiance;
        }
    }
    sum / (sub * sub) as f32
}

#[test]
fn single_scattering_in_a_homogeneous_ball_matches_numerical_integration() {
    let case = ball_case(
        path_settings(
            PathTracing {
                anisotropy: 0.5,
                max_bounces: 1,
                ..PathTracing::default()
            },
            vec![Light::directional([0.4, -1.0, 0.3])],
            false,
        ),
        0.1,
        [0.9, 0.6, 0.3],
        16,
    );
    let (mean, conv) = trace(&case, None, 256);
    let conv = conv.expect("convergence");
    let reference = with_path_twin(&case, None, |inp, pi| {
        (0..16u32)
            .flat_map(|y| (0..16u32).map(move |x| [x, y]))
            .map(|p| single_scattering_reference(inp, pi, p, 3))
            .collect::<Vec<_>>()
    });
    let (mut sum_gpu, mut sum_ref, mut outliers) = (0.0f64, 0.0f64, 0);
    for (i, (g, r)) in mean.iter().zip(&reference).enumerate() {
        sum_gpu += f64::from(luminance(*g));
        sum_ref += f64::from(luminance(r.extend(0.0).to_array()));
        let d = (luminance(*g) - luminance(r.extend(0.0).to_array())).abs();
        if d > 4.0 * conv.standard_error[i] + 2e-3 {
            outliers += 1;
        }
    }
    let rel = (sum_gpu - sum_ref).abs() / sum_ref;
    eprintln!(
        "image radiance {sum_gpu:.4} vs reference {sum_ref:.4} ({:.2} %), {outliers} pixels beyond 4 σ",
        100.0 * rel
    );
    assert!(sum_ref > 1.0, "the ball is lit");
    assert!(rel < 0.03, "path traced {sum_gpu} vs integrated {sum_ref}");
    assert!(
        outliers <= 3,
        "{outliers} of 256 pixels beyond 4 standard errors"
    );
}

#[test]
fn error_falls_as_one_over_root_n_and_the_estimate_matches_it() {
    let env = sky();
    let make = |seed: u32| {
        let mut case = scene_case(
            path_settings(
                PathTracing::default(),
                vec![lumivox::shadow_scene::light()],
                true,
            ),
            32,
        );
        case.settings.frame_index = seed;
        case
    };
    let mut errors = Vec::new();
    for n in [4u32, 16, 64] {
        let (a, conv) = trace(&make(0), Some(&env), n);
        let (b, _) = trace(&make(1 << 20), Some(&env), n);
        // Two independent means differ by √2 times the error of one.
        let rms = (a
            .iter()
            .zip(&b)
            .map(|(p, q)| f64::from(luminance(*p) - luminance(*q)).powi(2))
            .sum::<f64>()
            / a.len() as f64
            / 2.0)
            .sqrt();
        let estimate = conv.expect("convergence").rms_error;
        eprintln!("N {n}: measured RMS error {rms:.4e}, estimated {estimate:.4e}");
        assert!(
            (f64::from(estimate) / rms - 1.0).abs() < 0.3,
            "N {n}: estimate {estimate} vs measured {rms}"
        );
        errors.push(rms);
    }
    for w in errors.windows(2) {
        let ratio = w[0] / w[1];
        // 4× the samples halves the error.
        assert!(
            (1.7..2.3).contains(&ratio),
            "error ratio {ratio} for 4× samples"
        );
    }
}

#[test]
fn bad_path_tracing_settings_are_refused_with_a_message() {
    let mut s = path_settings(PathTracing::default(), Vec::new(), false);
    s.mode = RenderMode::Mip;
    let e = s.validate().expect_err("mip");
    assert!(e.to_string().contains("mode dvr"), "{e}");
    s.mode = RenderMode::Dvr;
    s.path_tracing.anisotropy = 1.0;
    assert!(s.validate().is_err());
}
