//! Local illumination: gradients (central, Sobel, precomputed), Blinn–Phong with
//! directional, point and head lights, gradient-magnitude weighting and two-sided
//! lighting, on the GPU against the CPU twin and against closed forms.

use glam::Vec3;
use lumivox::{
    Camera, GpuVolume, GradientFilter, Light, Lighting, Projection, RenderSettings, RenderTarget,
    Shading, ShadowMode, TransferFunction,
};
use lumivox_tests::{Case, gpu, max_abs_diff, renderer, volume_from_fn};

fn ortho_down_z() -> Camera {
    Camera {
        projection: Projection::Orthographic { height: 1.2 },
        eye: Vec3::new(0.15, -0.2, 3.0),
        target: Vec3::ZERO,
        up: Vec3::Y,
        near: 1e-3,
    }
}

fn phong(lights: Vec<Light>) -> Lighting {
    Lighting {
        shading: Shading::Phong,
        lights,
        ..Lighting::default()
    }
}

/// The shadow scene (24³, an orange occluder) seen down z at 20², lit as `lighting` says.
fn shadow_scene_case(lighting: Lighting) -> Case {
    Case {
        volume: lumivox::shadow_scene::volume(24),
        tf: lumivox::shadow_scene::transfer_function([0.9, 0.5, 0.3], 0.9),
        camera: ortho_down_z(),
        settings: RenderSettings {
            jitter: false,
            lighting,
            ..Default::default()
        },
        size: [20, 20],
    }
}

#[test]
fn precomputed_gradients_equal_the_twin() {
    let ctx = gpu();
    let mut r = renderer();
    let volume = lumivox::shadow_scene::volume(24);
    let gv = GpuVolume::upload(ctx, &volume).unwrap();
    let texels = lumivox::texels::Texels::encode(
        &volume,
        lumivox::texels::TexelFormat::choose(&volume, ctx.texel_caps()),
    );
    let mut target = RenderTarget::new(ctx, 8, 8).unwrap();
    for filter in [GradientFilter::Central, GradientFilter::Sobel] {
        let settings = RenderSettings {
            lighting: Lighting {
                gradient: filter,
                ..phong(vec![Light::headlight()])
            },
            ..Default::default()
        };
        let tf = lumivox::shadow_scene::transfer_function([1.0; 3], 0.9);
        r.render_frame(ctx, &gv, &tf, &ortho_down_z(), &settings, &mut target)
            .unwrap();
        let gpu_grad = r.read_gradients(ctx).unwrap();
        let cpu_grad =
            lumivox_reference::shadows::gradient_volume(&texels, filter == GradientFilter::Sobel);
        let diff = max_abs_diff(&gpu_grad, &cpu_grad);
        let largest = cpu_grad
            .iter()
            .map(|g| g[0].abs().max(g[1].abs()).max(g[2].abs()).max(g[3]))
            .fold(0.0, f32::max);
        eprintln!("{filter:?}: max |GPU − twin| {diff:.2e} (largest component {largest:.3})");
        // rgba16float keeps 11 significant bits; llvmpipe rounds towards zero, so up
        // to one unit in the last place: ≤ 2^-10 of the largest value.
        assert!(diff <= largest / 1024.0 + 1e-6, "{filter:?}: {diff}");
        assert!(largest > 0.1, "the scene has edges");
    }
}

#[test]
fn phong_matches_the_twin_for_every_gradient_and_light_kind() {
    let lights = vec![
        Light::Directional {
            direction: [0.4, -0.7, -0.6],
            color: [1.0, 0.9, 0.8],
            intensity: 0.8,
            angular_radius_deg: 0.0,
        },
        Light::Point {
            position: [30.0, 10.0, 40.0],
            color: [0.3, 0.5, 1.0],
            intensity: 0.7,
            radius: 0.0,
        },
        Light::Headlight {
            color: [1.0; 3],
            intensity: 0.3,
        },
    ];
    for (gradient, precomputed, two_sided, shadows) in [
        (GradientFilter::Central, false, true, ShadowMode::None),
        (GradientFilter::Sobel, false, false, ShadowMode::None),
        (GradientFilter::Central, true, true, ShadowMode::None),
        (GradientFilter::Sobel, true, false, ShadowMode::Rays),
        (GradientFilter::Central, true, true, ShadowMode::RaysOpaque),
    ] {
        let case = shadow_scene_case(Lighting {
            gradient,
            precomputed_gradients: precomputed,
            two_sided,
            shadows,
            ..phong(lights.clone())
        });
        let gpu_image = case.gpu().linear;
        let cpu_image = case.cpu();
        let diff = max_abs_diff(&gpu_image, &cpu_image);
        let brightest = cpu_image
            .iter()
            .map(|p| p[0].max(p[1]).max(p[2]))
            .fold(0.0, f32::max);
        eprintln!(
            "{gradient:?} precomputed {precomputed} two-sided {two_sided} {}: \
             max |GPU − twin| {diff:.2e}, brightest {brightest:.2}",
            shadows.name()
        );
        // llvmpipe: ≤ 1e-4 on the fly; the precomputed volume is rgba16float on the
        // GPU and f32 in the twin: ≤ 2e-3.
        let bound = if precomputed { 5e-3 } else { 5e-4 };
        assert!(diff < bound, "GPU and twin differ by {diff}");
        assert!(brightest > 0.2, "the image is dark");
    }
}

/// The pipelines loop over exactly the frame's lights (`LIGHT_COUNT`, fixed per
/// pipeline): frames with 1, 3, 0, 2 and again 1 light through the one shared
/// renderer each equal the twin, and each further light brightens the image.
#[test]
fn the_light_loop_runs_over_exactly_the_frames_lights() {
    let all = [
        Light::directional([0.4, -0.7, -0.6]),
        Light::Headlight {
            color: [0.4, 0.5, 1.0],
            intensity: 0.5,
        },
        Light::directional([-0.6, 0.3, -0.7]),
    ];
    let mut mean_red = [0.0f32; 4];
    for count in [1, 3, 0, 2, 1] {
        let case = shadow_scene_case(Lighting {
            precomputed_gradients: false,
            ..phong(all[..count].to_vec())
        });
        let gpu_image = case.gpu().linear;
        let diff = max_abs_diff(&gpu_image, &case.cpu());
        eprintln!("{count} lights: max |GPU − twin| {diff:.2e}");
        // llvmpipe: ≤ 1e-6 (on-the-fly gradients, as in the test above).
        assert!(diff < 5e-4, "{count} lights: GPU and twin differ by {diff}");
        mean_red[count] = gpu_image.iter().map(|p| p[0]).sum::<f32>() / gpu_image.len() as f32;
    }
    eprintln!("mean red by light count: {mean_red:?}");
    assert!(
        mean_red.windows(2).all(|w| w[1] > w[0] + 1e-3),
        "each light must add light: {mean_red:?}"
    );
}

/// A whole shininess is taken by squaring (`SHININESS_BITS`, 1–13 bits), any other
/// by `pow`: both equal the twin, and the specular term they take is there.
#[test]
fn the_specular_power_is_the_twins_for_whole_and_fractional_shininesses() {
    let lights = vec![
        Light::directional([0.4, -0.7, -0.6]),
        Light::Headlight {
            color: [1.0; 3],
            intensity: 0.4,
        },
    ];
    let case_with = |shininess: f32, specular: f32| {
        shadow_scene_case(Lighting {
            precomputed_gradients: false,
            shininess,
            specular,
            ..phong(lights.clone())
        })
    };
    let mean = |image: &[[f32; 4]]| {
        image.iter().map(|p| p[0] + p[1] + p[2]).sum::<f32>() / image.len() as f32
    };
    let unlit_specular = mean(&case_with(7.0, 0.0).gpu().linear);
    for shininess in [1.0, 7.0, 40.0, 255.0, 4096.0, 12.5, 1.5] {
        let case = case_with(shininess, 0.8);
        let gpu_image = case.gpu().linear;
        let diff = max_abs_diff(&gpu_image, &case.cpu());
        let highlight = mean(&gpu_image) - unlit_specular;
        eprintln!(
            "shininess {shininess} ({} bits): max |GPU − twin| {diff:.2e}, specular adds {highlight:.4}",
            lumivox::gpu_data::specular_power_bits(shininess)
        );
        // llvmpipe: ≤ 1e-6 (on-the-fly gradients, as above).
        assert!(
            diff < 5e-4,
            "shininess {shininess}: GPU and twin differ by {diff}"
        );
        if shininess <= 40.0 {
            assert!(
                highlight > 1e-3,
                "shininess {shininess}: no specular term ({highlight})"
            );
        }
    }
}

/// A ramp along x fills the volume: ∇s points along +x everywhere, so the normal is
/// −x and a directional light at angle θ from it gives n·l = cos θ.
#[test]
fn a_ramp_is_lit_by_lambert_cosine() {
    let volume = volume_from_fn([32, 32, 32], |x, _, _| (x as f32 + 0.5) / 32.0);
    let tf = TransferFunction::constant([0.8, 0.8, 0.8], 0.05);
    let base = RenderSettings {
        jitter: false,
        background: [0.0; 4],
        ..Default::default()
    };
    let camera = Camera {
        projection: Projection::Orthographic { height: 0.5 },
        eye: Vec3::new(0.0, 0.0, 3.0),
        target: Vec3::ZERO,
        up: Vec3::Y,
        near: 1e-3,
    };
    let centre = |settings: &RenderSettings| {
        let case = Case {
            volume: volume.clone(),
            tf: tf.clone(),
            camera,
            settings: settings.clone(),
            size: [5, 5],
        };
        Case::pixel(&case.gpu(), 2, 2)
    };
    let unshaded = centre(&base);
    for theta_deg in [0.0f32, 30.0, 60.0, 85.0] {
        let theta = theta_deg.to_radians();
        // Towards the light: −x tilted towards +z by θ; the light travels the other way.
        let to_light = Vec3::new(-theta.cos(), 0.0, theta.sin());
        let lighting = Lighting {
            ambient: 0.2,
            diffuse: 0.7,
            specular: 0.0,
            gradient_threshold: 0.0,
            ..phong(vec![Light::directional((-to_light).to_array())])
        };
        let lit = centre(&RenderSettings {
            lighting,
            ..base.clone()
        });
        let expected = 0.2 + 0.7 * theta.cos();
        let ratio = lit[0] / unshaded[0];
        eprintln!("θ = {theta_deg}°: lit/unshaded {ratio:.4}, closed form {expected:.4}");
        assert!(
            (ratio - expected).abs() < 2e-3,
            "θ {theta_deg}: {ratio} vs {expected}"
        );
        assert!(
            (lit[3] - unshaded[3]).abs() < 1e-6,
            "shading changed the opacity"
        );
    }
}

#[test]
fn gradient_weighting_keeps_homogeneous_regions_from_sparkling() {
    // Nearly constant data: ±0.2 % noise, gradients far below the threshold, normals
    // random. Unweighted, the diffuse term follows the random normals; weighted,
    // every pixel gets the same light.
    let volume = volume_from_fn([32, 32, 32], |x, y, z| {
        let h = lumivox_reference::raycast::pcg_hash(x + 32 * (y + 32 * z));
        0.5 + 0.002 * (h as f32 / u32::MAX as f32 - 0.5)
    });
    let spread = |threshold: f32| {
        let case = Case {
            volume: volume.clone(),
            tf: TransferFunction::constant([0.8, 0.8, 0.8], 0.05),
            camera: ortho_down_z(),
            settings: RenderSettings {
                jitter: false,
                // Data values as they are (the default would stretch the noise to 0–1).
                value_range: lumivox::volume::ValueRange::Explicit([0.0, 1.0]),
                lighting: Lighting {
                    gradient_threshold: threshold,
                    precomputed_gradients: false,
                    ..phong(vec![Light::directional([0.3, -0.5, -1.0])])
                },
                ..Default::default()
            },
            size: [24, 24],
        };
        let image = case.gpu().linear;
        // Pixels fully inside the volume's footprint.
        let inner: Vec<f32> = (6..18)
            .flat_map(|y| (6..18).map(move |x| (x, y)))
            .map(|(x, y)| image[y * 24 + x][0])
            .collect();
        let mean = inner.iter().sum::<f32>() / inner.len() as f32;
        (inner.iter().map(|v| (v - mean).powi(2)).sum::<f32>() / inner.len() as f32).sqrt() / mean
    };
    let (weighted, unweighted) = (spread(0.01), spread(0.0));
    eprintln!("relative spread: weighted {weighted:.4}, unweighted {unweighted:.4}");
    // llvmpipe: weighted 0.003, unweighted 0.096.
    assert!(
        weighted < 0.01,
        "weighted shading still sparkles: {weighted}"
    );
    assert!(
        unweighted > 5.0 * weighted,
        "the noise did not show unweighted: {unweighted}"
    );
}

#[test]
fn deferred_shading_lights_the_first_hit_as_the_forward_pass_does() {
    // One opaque surface: forward and deferred shading light the same refined hit,
    // with the frame's lights and shadows, so the images agree; both equal the twin.
    let case = |deferred| Case {
        volume: lumivox::shadow_scene::volume(32),
        tf: lumivox::shadow_scene::transfer_function([0.9, 0.9, 0.9], 0.95),
        camera: lumivox::shadow_scene::camera(),
        settings: RenderSettings {
            mode: lumivox::RenderMode::Iso,
            isosurfaces: vec![lumivox::IsoSurface {
                value: 0.4,
                color: [0.8, 0.7, 0.6],
                opacity: 1.0,
            }],
            deferred_shading: deferred,
            jitter: false,
            lighting: Lighting {
                shadows: ShadowMode::Rays,
                ..phong(vec![
                    lumivox::shadow_scene::light(),
                    Light::Headlight {
                        color: [0.4, 0.5, 1.0],
                        intensity: 0.3,
                    },
                ])
            },
            ..Default::default()
        },
        size: [24, 24],
    };
    let (forward, deferred) = (case(false), case(true));
    let (f, d) = (forward.gpu().linear, deferred.gpu().linear);
    let twin = deferred.cpu();
    let forward_vs_deferred = max_abs_diff(&f, &d);
    let deferred_vs_twin = max_abs_diff(&d, &twin);
    eprintln!(
        "forward vs deferred {forward_vs_deferred:.2e}, deferred vs twin {deferred_vs_twin:.2e}"
    );
    // llvmpipe: 1e-6 and 1e-6; the shadowed floor must differ from a lit one.
    assert!(forward_vs_deferred < 1e-4, "{forward_vs_deferred}");
    assert!(deferred_vs_twin < 1e-4, "{deferred_vs_twin}");
    let spread =
        d.iter().map(|p| p[0]).fold(0.0, f32::max) - d.iter().map(|p| p[0]).fold(1.0, f32::min);
    assert!(spread > 0.3, "the lit image is flat: {spread}");
}
