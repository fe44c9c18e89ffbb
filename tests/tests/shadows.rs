//! Light and shadows on a scene with a known occluder: a dense sphere over a
//! receiver sphere over a floor slab, lit by a directional light from the upper left
//! and seen from straight above. Which surface each pixel sees and whether the light
//! reaches it follow from the geometry in closed form (ray–sphere tests); every
//! shadow mode must darken the pixels in the umbra and leave the lit ones lit. Then:
//! GPU against the CPU twin, each cached mode against shadow rays (mean CIE ΔE) on
//! this scene and on the chest CT, cache reuse, coloured and soft shadows.

use glam::{Vec3, Vec4};
use lumivox::{
    Camera, GpuVolume, Light, Lighting, RenderSettings, RenderTarget, Renderer, Shading,
    ShadowMode, ShadowVolumeBuild, TransferFunction, Volume, VolumeGeometry,
};
use lumivox_tests::{Case, delta_e, gpu, max_abs_diff, renderer};

use lumivox::shadow_scene::{
    DENSE, FLOOR_TOP, LIGHT_TRAVEL, RECEIVER, camera as top_down, transfer_function as occluder_tf,
};

const N: u32 = 64;

fn occluder_volume() -> Volume {
    lumivox::shadow_scene::volume(N)
}

fn lit_settings(shadows: ShadowMode) -> RenderSettings {
    RenderSettings {
        jitter: false,
        background: [0.0, 0.0, 0.0, 1.0],
        lighting: Lighting {
            shading: Shading::Phong,
            shadows,
            lights: vec![Light::directional(LIGHT_TRAVEL)],
            shadow_volume_downsample: 1,
            shadow_map_size: 128,
            opaque_threshold: 0.3,
            ..Lighting::default()
        },
        ..Default::default()
    }
}

fn occluder_case(shadows: ShadowMode, size: u32) -> Case {
    Case {
        volume: occluder_volume(),
        tf: occluder_tf([0.9, 0.9, 0.9], 0.95),
        camera: top_down(),
        settings: lit_settings(shadows),
        size: [size, size],
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Class {
    ReceiverLit,
    ReceiverShadowed,
    FloorLit,
    FloorShadowed,
    /// Near an edge, on the dense sphere or in the receiver's own shade: not tested.
    Other,
}

/// Nearest positive hit of `o + s d` (unit d) with a sphere.
fn hit_sphere(o: Vec3, d: Vec3, (c, r): (Vec3, f32)) -> Option<f32> {
    let oc = o - c;
    let b = oc.dot(d);
    let disc = b * b - (oc.length_squared() - r * r);
    (disc >= 0.0).then(|| -b - disc.sqrt()).filter(|s| *s > 0.0)
}

/// How far the ray `o + s d` (s > 0) stays from a sphere's surface: negative when it
/// passes through the sphere deeper than |value|.
fn clearance(o: Vec3, d: Vec3, (c, r): (Vec3, f32)) -> f32 {
    let s = (c - o).dot(d).max(0.0);
    (o + s * d - c).length() - r
}

/// The class of each pixel of a `size`² image of the occluder case, from the geometry.
fn classify_pixels(size: u32) -> Vec<Class> {
    let volume = occluder_volume();
    let geometry = VolumeGeometry::of(&volume);
    let tex_from_scene = geometry.tex_from_scene();
    let basis = top_down().basis(size, size).unwrap();
    let to_light = -Vec3::from(LIGHT_TRAVEL).normalize();
    let margin = 2.0 / N as f32;
    let down = tex_from_scene.transform_vector3(basis.forward).normalize();
    let mut out = Vec::new();
    for py in 0..size {
        for px in 0..size {
            let ndc = [
                2.0 * (px as f32 + 0.5) / size as f32 - 1.0,
                1.0 - 2.0 * (py as f32 + 0.5) / size as f32,
            ];
            let origin = basis.eye
                + ndc[0] * basis.half_extent[0] * basis.right
                + ndc[1] * basis.half_extent[1] * basis.up;
            let o = tex_from_scene.transform_point3(origin);
            let floor_s = (o.y - FLOOR_TOP) / -down.y;
            let dense = hit_sphere(o, down, DENSE);
            let receiver = hit_sphere(o, down, RECEIVER);
            let class = match (dense, receiver) {
                (Some(_), _) => Class::Other,
                (None, Some(s)) => {
                    let p = o + s * down;
                    let n = (p - RECEIVER.0).normalize();
                    let silhouette = (Vec3::new(p.x, 0.0, p.z)
                        - Vec3::new(RECEIVER.0.x, 0.0, RECEIVER.0.z))
                    .length();
                    let c = clearance(p, to_light, DENSE);
                    if n.dot(to_light) < 0.4 || silhouette > RECEIVER.1 - margin {
                        Class::Other
                    } else if c < -margin {
                        Class::ReceiverShadowed
                    } else if c > margin {
                        Class::ReceiverLit
                    } else {
                        Class::Other
                    }
                }
                (None, None) => {
                    let p = o + floor_s * down;
                    let c = clearance(p, to_light, DENSE).min(clearance(p, to_light, RECEIVER));
                    let near_silhouette = (Vec3::new(p.x, 0.0, p.z)
                        - Vec3::new(RECEIVER.0.x, 0.0, RECEIVER.0.z))
                    .length()
                        < RECEIVER.1 + margin;
                    let near_border = p.x < 2.0 * margin
                        || p.x > 1.0 - 2.0 * margin
                        || p.z < 2.0 * margin
                        || p.z > 1.0 - 2.0 * margin;
                    if near_silhouette || near_border {
                        Class::Other
                    } else if c < -margin {
                        Class::FloorShadowed
                    } else if c > margin {
                        Class::FloorLit
                    } else {
                        Class::Other
                    }
                }
            };
            out.push(class);
        }
    }
    out
}

fn luminance(p: [f32; 4]) -> f32 {
    (p[0] + p[1] + p[2]) / 3.0
}

fn mean_of(image: &[[f32; 4]], classes: &[Class], class: Class) -> (f32, usize) {
    let values: Vec<f32> = image
        .iter()
        .zip(classes)
        .filter(|(_, c)| **c == class)
        .map(|(p, _)| luminance(*p))
        .collect();
    (
        values.iter().sum::<f32>() / values.len().max(1) as f32,
        values.len(),
    )
}

#[test]
fn every_mode_puts_the_shadow_where_the_geometry_says() {
    let size = 64;
    let classes = classify_pixels(size);
    let unshadowed = occluder_case(ShadowMode::None, size).gpu().linear;
    for mode in ShadowMode::ALL {
        let image = occluder_case(mode, size).gpu().linear;
        for (lit, shadowed) in [
            (Class::ReceiverLit, Class::ReceiverShadowed),
            (Class::FloorLit, Class::FloorShadowed),
        ] {
            let (lit_mean, lit_n) = mean_of(&image, &classes, lit);
            let (dark_mean, dark_n) = mean_of(&image, &classes, shadowed);
            let (free_mean, _) = mean_of(&unshadowed, &classes, lit);
            eprintln!(
                "{}: {lit:?} {lit_mean:.3} ({lit_n} px, unshadowed {free_mean:.3}), \
                 {shadowed:?} {dark_mean:.3} ({dark_n} px)",
                mode.name()
            );
            assert!(lit_n >= 8 && dark_n >= 4, "too few pixels to test");
            if mode == ShadowMode::None {
                continue;
            }
            // The umbra is dark, and the lit side keeps most of its light: what it
            // loses is the material's own attenuation of the light between the
            // surface and the samples below it, which the opaque modes count fully.
            // llvmpipe (Mesa 22.3.6): see the printed figures (docs/shadows.md).
            assert!(
                dark_mean < 0.5 * lit_mean,
                "{}: {shadowed:?} {dark_mean} is not darker than {lit:?} {lit_mean}",
                mode.name()
            );
            assert!(
                lit_mean > 0.3 * free_mean,
                "{}: {lit:?} {lit_mean} lost its light (unshadowed {free_mean})",
                mode.name()
            );
        }
    }
}

#[test]
fn gpu_matches_the_twin_in_every_mode() {
    for mode in ShadowMode::ALL {
        let case = occluder_case(mode, 24);
        let gpu_image = case.gpu().linear;
        let cpu_image = case.cpu();
        let diff = max_abs_diff(&gpu_image, &cpu_image);
        let mean: f32 = gpu_image
            .iter()
            .zip(&cpu_image)
            .map(|(a, b)| (0..3).map(|c| (a[c] - b[c]).abs()).sum::<f32>() / 3.0)
            .sum::<f32>()
            / gpu_image.len() as f32;
        eprintln!(
            "{}: max |GPU − twin| {diff:.2e}, mean {mean:.2e}",
            mode.name()
        );
        // llvmpipe: 1e-6 – 1e-3 (the caches are rgba16float on the GPU, f32 in the
        // twin; the shadow map's depth test flips on a few texels at the bias).
        let (max_bound, mean_bound) = match mode {
            ShadowMode::Map => (0.5, 5e-3),
            _ => (2e-2, 2e-3),
        };
        assert!(
            diff < max_bound && mean < mean_bound,
            "{}: GPU and twin differ by {diff} (mean {mean})",
            mode.name()
        );
    }
}

/// On slice-pair volumes the ray pass reads grey shadows from the shadow volume's
/// slice pairs (`shadow_volume_pairs.wgsl`), on 3D ones and for coloured shadows
/// from the 3D texture: the same trilinear lookup, so both frames match the twin
/// as closely as `gpu_matches_the_twin_in_every_mode` asks, and each other.
#[test]
fn the_shadow_volume_reads_alike_as_slice_pairs_and_as_a_3d_texture() {
    let ctx = gpu();
    let mut r = Renderer::new(ctx).unwrap();
    for colored in [0.0, 1.0] {
        let mut case = occluder_case(ShadowMode::Volume, 24);
        case.settings.lighting.colored_shadows = colored;
        let cpu_image = case.cpu();
        let mut frame = |layout: lumivox::VolumeLayout| {
            let volume = GpuVolume::upload_with_layout(
                ctx,
                &case.volume,
                lumivox::bricks::DEFAULT_BRICK_SIZE,
                layout,
            )
            .unwrap();
            let mut target = RenderTarget::new(ctx, 24, 24).unwrap();
            let before = r.cache_builds().shadow_volume_pairs;
            let frame = r
                .render_frame(
                    ctx,
                    &volume,
                    &case.tf,
                    &case.camera,
                    &case.settings,
                    &mut target,
                )
                .unwrap();
            (frame.linear, r.cache_builds().shadow_volume_pairs - before)
        };
        let (pairs_image, pairs_built) = frame(lumivox::VolumeLayout::SlicePairs);
        let (cube_image, cube_built) = frame(lumivox::VolumeLayout::Texture3d);
        // Grey shadows on lavapipe (FLOAT32_FILTERABLE): the pairs are read.
        let grey = colored == 0.0 && ctx.texel_caps().float32_filterable;
        assert_eq!((pairs_built, cube_built), (u64::from(grey), 0));
        for (name, image) in [("slice pairs", &pairs_image), ("3D", &cube_image)] {
            let diff = max_abs_diff(image, &cpu_image);
            // As in gpu_matches_the_twin_in_every_mode (llvmpipe).
            assert!(
                diff < 2e-2,
                "{name}, colored {colored}: GPU and twin differ by {diff}"
            );
        }
        // llvmpipe: the two lookups differ by f32 rounding of the weights (the
        // volume's own layouts differ by up to 3/255, its 8-bit x and y weights).
        let between = max_abs_diff(&pairs_image, &cube_image);
        assert!(
            between < 2e-2,
            "colored {colored}: layouts differ by {between}"
        );
    }
}

fn display_image(frame: &lumivox::Frame) -> image::RgbaImage {
    image::RgbaImage::from_raw(frame.width, frame.height, frame.display.clone()).unwrap()
}

fn mean(v: &[f32]) -> f32 {
    v.iter().sum::<f32>() / v.len() as f32
}

/// Mean ΔE of each cached mode (and of no shadows) against semi-transparent shadow
/// rays, and of the shadow map against opaque shadow rays, the kind of shadow it
/// approximates.
fn cached_vs_rays(case_for: impl Fn(ShadowMode) -> Case) -> Vec<(&'static str, f32)> {
    let image = |mode| display_image(&case_for(mode).gpu());
    let rays = image(ShadowMode::Rays);
    let opaque = image(ShadowMode::RaysOpaque);
    let map = image(ShadowMode::Map);
    let e = |a: &image::RgbaImage, b: &image::RgbaImage| mean(&delta_e(a, b));
    vec![
        ("volume vs rays", e(&image(ShadowMode::Volume), &rays)),
        ("deep vs rays", e(&image(ShadowMode::Deep), &rays)),
        ("map vs rays", e(&map, &rays)),
        ("map vs rays-opaque", e(&map, &opaque)),
        ("none vs rays", e(&image(ShadowMode::None), &rays)),
    ]
}

fn check_errors(scene: &str, errors: &[(&str, f32)], bounds: &[(&str, f32)]) {
    for (what, e) in errors {
        eprintln!("{scene}: {what}: mean ΔE {e:.2}");
    }
    let none = errors.iter().find(|(w, _)| *w == "none vs rays").unwrap().1;
    for (what, bound) in bounds {
        let e = errors.iter().find(|(w, _)| w == what).unwrap().1;
        assert!(e < *bound, "{scene}: {what}: mean ΔE {e} (bound {bound})");
        if what.ends_with("vs rays") {
            assert!(
                e < none,
                "{scene}: {what} ({e}) no closer than no shadows ({none})"
            );
        }
    }
}

#[test]
fn cached_modes_are_close_to_shadow_rays_on_the_occluder_scene() {
    // llvmpipe (Mesa 22.3.6): volume 0.98, deep 0.66, map 10.2 vs rays (the map is
    // binary and leaves the light inside semi-transparent material unattenuated)
    // but 2.3 vs opaque rays; no shadows 20.8.
    check_errors(
        "occluder scene",
        &cached_vs_rays(|mode| occluder_case(mode, 64)),
        &[
            ("volume vs rays", 2.0),
            ("deep vs rays", 1.5),
            ("map vs rays", 13.0),
            ("map vs rays-opaque", 4.0),
        ],
    );
}
fn chest_case(mode: ShadowMode) -> Case {
    let scene = lumivox::assets::default_scene().unwrap();
    let volume = lumivox::assets::default_volume().unwrap();
    let mut settings = scene.settings.clone();
    settings.lighting.shadows = mode;
    settings.lighting.lights = vec![Light::directional([-0.4, -1.0, -0.6])];
    settings.jitter = false;
    Case {
        volume,
        tf: scene.transfer_function().unwrap(),
        camera: scene.camera(),
        settings,
        size: [128, 128],
    }
}

#[test]
fn cached_modes_are_close_to_shadow_rays_on_the_chest_ct() {
    // llvmpipe: volume 0.26, deep 0.14, map 0.92 vs rays and 0.07 vs opaque rays;
    // no shadows 1.15.
    check_errors(
        "chest CT",
        &cached_vs_rays(chest_case),
        &[
            ("volume vs rays", 0.6),
            ("deep vs rays", 0.4),
            ("map vs rays", 1.1),
            ("map vs rays-opaque", 0.4),
        ],
    );
}

#[test]
fn cut_away_material_casts_no_shadow_in_any_mode() {
    // A clip plane removes the front of the chest CT, which lies between the light
    // (travelling towards −y, posterior) and what is kept: every mode must agree with
    // shadow rays, which only see what is kept.
    let clipped = |mode| {
        let mut case = chest_case(mode);
        case.settings.clip_planes = vec![lumivox::ClipPlane {
            point: [0.0, 200.0, 0.0],
            normal: [0.0, -1.0, 0.0],
        }];
        case
    };
    let errors = cached_vs_rays(clipped);
    // llvmpipe: volume 0.24, deep 0.12, map 0.64 vs rays, no shadows 0.82; a shadow
    // volume swept without the clip plane measured 0.63.
    check_errors(
        "chest CT, clipped",
        &errors,
        &[
            ("volume vs rays", 0.4),
            ("deep vs rays", 0.25),
            ("map vs rays", 0.9),
        ],
    );
    // A projection ignores the lighting and builds no cache.
    let ctx = gpu();
    let mut r = Renderer::new(ctx).unwrap();
    let case = chest_case(ShadowMode::Deep);
    let volume = GpuVolume::upload(ctx, &case.volume).unwrap();
    let mut target = RenderTarget::new(ctx, 16, 16).unwrap();
    let mip = RenderSettings {
        mode: lumivox::RenderMode::Mip,
        ..case.settings.clone()
    };
    r.render_frame(ctx, &volume, &case.tf, &case.camera, &mip, &mut target)
        .unwrap();
    assert_eq!(r.cache_builds(), Default::default());
}

#[test]
fn caches_are_rebuilt_only_when_the_light_tf_or_volume_changes() {
    let ctx = gpu();
    let mut r = Renderer::new(ctx).unwrap();
    let case = occluder_case(ShadowMode::Volume, 16);
    let volume = GpuVolume::upload(ctx, &case.volume).unwrap();
    let mut target = RenderTarget::new(ctx, 16, 16).unwrap();
    let mut render =
        |r: &mut Renderer, settings: &RenderSettings, tf: &TransferFunction, camera: &Camera| {
            r.render_frame(ctx, &volume, tf, camera, settings, &mut target)
                .unwrap();
            r.cache_builds()
        };
    let mut settings = case.settings.clone();
    let b1 = render(&mut r, &settings, &case.tf, &case.camera);
    assert_eq!((b1.shadow_volume, b1.gradients), (1, 1));
    // Another camera and frame: nothing is rebuilt.
    let mut camera = case.camera;
    camera.eye = Vec3::new(0.3, 3.0, 0.2);
    settings.frame_index = 7;
    let b2 = render(&mut r, &settings, &case.tf, &camera);
    assert_eq!(b2, b1, "camera moves must reuse the caches");
    // A new TF: the shadow volume is rebuilt, the gradients are not.
    let tf2 = occluder_tf([0.9, 0.2, 0.2], 0.9);
    let b3 = render(&mut r, &settings, &tf2, &camera);
    assert_eq!((b3.shadow_volume, b3.gradients), (2, 1));
    // A new light direction.
    settings.lighting.lights = vec![Light::directional([0.3, -1.0, 0.2])];
    let b4 = render(&mut r, &settings, &tf2, &camera);
    assert_eq!(b4.shadow_volume, 3);
    // The other caches follow the same rule.
    for mode in [ShadowMode::Map, ShadowMode::Deep] {
        settings.lighting.shadows = mode;
        render(&mut r, &settings, &tf2, &camera);
        render(&mut r, &settings, &tf2, &camera);
    }
    let b5 = r.cache_builds();
    assert_eq!((b5.shadow_map, b5.deep_shadow_map), (1, 1));
}

#[test]
fn light_through_red_material_casts_red_shadows() {
    // The dense sphere is red and half transparent: with coloured shadows the floor
    // in its shadow is reddish, without them grey.
    let size = 64;
    let classes = classify_pixels(size);
    for mode in [ShadowMode::Rays, ShadowMode::Volume, ShadowMode::Deep] {
        let redness = |bleeding: f32| {
            let mut case = occluder_case(mode, size);
            case.tf = occluder_tf([1.0, 0.15, 0.1], 0.15);
            case.settings.lighting.colored_shadows = bleeding;
            let image = case.gpu().linear;
            let shadowed: Vec<[f32; 4]> = image
                .iter()
                .zip(&classes)
                .filter(|(_, c)| **c == Class::ReceiverShadowed)
                .map(|(p, _)| *p)
                .collect();
            let sum = shadowed.iter().fold(Vec4::ZERO, |a, p| a + Vec4::from(*p));
            sum.x / sum.y.max(1e-6)
        };
        let (grey, red) = (redness(0.0), redness(1.0));
        eprintln!(
            "{}: red/green in the shadow {grey:.3} grey, {red:.3} coloured",
            mode.name()
        );
        // llvmpipe: ≈1.00 grey, 1.3–1.4 coloured.
        assert!(
            (grey - 1.0).abs() < 0.02,
            "{}: grey shadows are tinted: {grey}",
            mode.name()
        );
        assert!(
            red > 1.15,
            "{}: the shadow of red material is not red: {red}",
            mode.name()
        );
    }
}

#[test]
fn a_light_with_a_size_softens_the_shadow_edge() {
    // Across the receiver's shadow edge on the floor, a light with an angular radius
    // gives intermediate values where the point light gives a step.
    let size = 64;
    let classes = classify_pixels(size);
    for (mode, build) in [
        (ShadowMode::Rays, ShadowVolumeBuild::Auto),
        (ShadowMode::Volume, ShadowVolumeBuild::Sweep),
        (ShadowMode::Volume, ShadowVolumeBuild::Rays),
    ] {
        let penumbra = |angle: f32| {
            let mut case = occluder_case(mode, size);
            case.settings.lighting.shadow_volume_build = build;
            case.settings.lighting.soft_samples = 16;
            case.settings.lighting.lights = vec![Light::Directional {
                direction: LIGHT_TRAVEL,
                color: [1.0; 3],
                intensity: 1.0,
                angular_radius_deg: angle,
            }];
            let image = case.gpu().linear;
            let (lit, _) = mean_of(&image, &classes, Class::FloorLit);
            let (dark, _) = mean_of(&image, &classes, Class::FloorShadowed);
            // Floor pixels that are neither clearly lit nor clearly dark.
            image
                .iter()
                .zip(&classes)
                .filter(|(p, c)| {
                    let v = luminance(**p);
                    **c != Class::ReceiverLit
                        && **c != Class::ReceiverShadowed
                        && v > dark + 0.25 * (lit - dark)
                        && v < lit - 0.25 * (lit - dark)
                })
                .count()
        };
        let (hard, soft) = (penumbra(0.0), penumbra(8.0));
        eprintln!(
            "{} ({build:?}): penumbra pixels hard {hard}, soft {soft}",
            mode.name()
        );
        assert!(
            soft > hard + 10,
            "{}: no wider penumbra ({hard} → {soft})",
            mode.name()
        );
    }
}

#[test]
fn gpu_caches_equal_the_twins() {
    let ctx = gpu();
    let mut r = renderer();
    for (mode, build) in [
        (ShadowMode::Volume, ShadowVolumeBuild::Sweep),
        (ShadowMode::Volume, ShadowVolumeBuild::Rays),
        (ShadowMode::Map, ShadowVolumeBuild::Auto),
        (ShadowMode::Deep, ShadowVolumeBuild::Auto),
    ] {
        let mut case = occluder_case(mode, 8);
        case.settings.lighting.shadow_volume_build = build;
        case.settings.lighting.shadow_volume_downsample = 2;
        case.settings.lighting.shadow_map_size = 48;
        let volume = GpuVolume::upload(ctx, &case.volume).unwrap();
        let mut target = RenderTarget::new(ctx, 8, 8).unwrap();
        r.render_frame(
            ctx,
            &volume,
            &case.tf,
            &case.camera,
            &case.settings,
            &mut target,
        )
        .unwrap();
        let (max, mean) = case.with_twin(|inp| {
            let li = inp.light.expect("lit");
            let pairs: Vec<(f32, f32)> = match mode {
                ShadowMode::Volume => {
                    let g = r.read_shadow_volume(ctx).unwrap();
                    let c = li.shadow_volume.unwrap();
                    g.iter()
                        .zip(c)
                        .flat_map(|(a, b)| (0..3).map(move |k| (a[k], b[k])))
                        .collect()
                }
                ShadowMode::Map => {
                    let g = r.read_shadow_map(ctx).unwrap();
                    let c = li.shadow_map.unwrap();
                    // Depths in texels' units; misses compare as 0.
                    let clip = |d: f32| if d > 1e30 { 0.0 } else { d };
                    g.iter().zip(c).map(|(a, b)| (clip(*a), clip(*b))).collect()
                }
                _ => {
                    let g = r.read_deep_shadow_map(ctx).unwrap();
                    let c = li.deep_shadow_map.unwrap();
                    // The keys' transmittance at the twin's key depths.
                    let n = li.l.dsm_keys as usize;
                    g.chunks(n)
                        .zip(c.chunks(n))
                        .flat_map(|(a, b)| {
                            b.iter()
                                .filter(|k| k[0] < 3e38)
                                .map(|k| {
                                    let ga = lumivox_reference::lighting::dsm_texel(a, k[0]);
                                    let ca = lumivox_reference::lighting::dsm_texel(b, k[0]);
                                    (ga.x, ca.x)
                                })
                                .collect::<Vec<_>>()
                        })
                        .collect()
                }
            };
            let max = pairs.iter().map(|(a, b)| (a - b).abs()).fold(0.0, f32::max);
            let mean = pairs.iter().map(|(a, b)| (a - b).abs()).sum::<f32>() / pairs.len() as f32;
            (max, mean)
        });
        eprintln!(
            "{} {build:?}: GPU cache vs twin: max {max:.2e}, mean {mean:.2e}",
            mode.name()
        );
        // llvmpipe: volume ≤ 1e-3 (rgba16float), map ≤ 1 step at a handful of texels
        // where the opacity sits at the threshold, deep ≤ 1e-3.
        let (max_bound, mean_bound) = match mode {
            ShadowMode::Map => (0.05, 1e-3),
            _ => (5e-3, 5e-4),
        };
        assert!(
            max < max_bound && mean < mean_bound,
            "{} {build:?}: {max} / {mean}",
            mode.name()
        );
    }
}
