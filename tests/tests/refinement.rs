//! Progressive refinement (the display pass's running mean) and GPU pass timing.

use lumivox::{Camera, GpuVolume, Preset, RenderSettings, RenderTarget, volume::synthetic};
use lumivox_reference::display::{display_main, running_mean};
use lumivox_tests::{gpu, renderer};

fn jittered_case() -> (
    lumivox::Volume,
    lumivox::TransferFunction,
    Camera,
    RenderSettings,
) {
    let volume = synthetic::lobed_ball(32);
    let tf = Preset::Generic.transfer_function();
    let settings = RenderSettings {
        jitter: true,
        step_len_voxels: 2.0,
        ..RenderSettings::default()
    };
    (volume, tf, Camera::framing_unit_volume(), settings)
}

/// n refined frames show the mean of the n single frames rendered with
/// frame_index 0..n, each of which differs (the jitter is really random).
#[test]
fn refinement_shows_the_mean_of_jittered_frames() {
    let ctx = gpu();
    let (volume, tf, camera, settings) = jittered_case();
    let gv = GpuVolume::upload(ctx, &volume).unwrap();
    let mut r = renderer();
    let mut single = RenderTarget::new(ctx, 48, 40).unwrap();
    let frames: Vec<Vec<[f32; 4]>> = (0..4u32)
        .map(|i| {
            let s = RenderSettings {
                frame_index: i,
                ..settings.clone()
            };
            r.render(ctx, &gv, &tf, &camera, &s, &mut single).unwrap();
            single.read_linear(ctx).unwrap()
        })
        .collect();
    let covered = frames[0].iter().filter(|p| p[3] > 0.05).count();
    assert!(
        covered > 200,
        "the test volume barely shows ({covered} pixels)"
    );
    let differ = frames[0]
        .iter()
        .zip(&frames[1])
        .filter(|(a, b)| (0..4).any(|k| (a[k] - b[k]).abs() > 1e-4))
        .count();
    assert!(
        differ > 20,
        "jittered frames barely differ ({differ} pixels)"
    );

    let mut target = RenderTarget::new(ctx, 48, 40).unwrap();
    r.render(ctx, &gv, &tf, &camera, &settings, &mut target)
        .unwrap();
    assert_eq!(target.samples(), 1);
    for n in 2..=4 {
        assert_eq!(
            r.refine(ctx, &gv, &tf, &camera, &settings, &mut target)
                .unwrap(),
            n
        );
    }
    let frame = target.read_frame(ctx).unwrap();
    let refs: Vec<&[[f32; 4]]> = frames.iter().map(Vec::as_slice).collect();
    let expected = running_mean(&refs);
    let worst = frame
        .linear
        .iter()
        .zip(&expected)
        .flat_map(|(a, b)| (0..4).map(move |k| (a[k] - b[k]).abs()))
        .fold(0.0f32, f32::max);
    // Set on lavapipe: the GPU and the twin both sum in f32, in the same order.
    assert!(worst < 1e-5, "mean of 4 frames off by {worst}");
    let off_by = frame
        .display
        .chunks_exact(4)
        .zip(&expected)
        .map(|(d, e)| {
            let want = display_main(*e);
            (0..4).map(|k| d[k].abs_diff(want[k])).max().unwrap()
        })
        .max()
        .unwrap();
    // One 8-bit level: the GPU's pow vs Rust's powf at rounding boundaries (lavapipe).
    assert!(off_by <= 1, "display of the mean off by {off_by} levels");

    // A new render starts the mean again.
    r.render(ctx, &gv, &tf, &camera, &settings, &mut target)
        .unwrap();
    assert_eq!(target.samples(), 1);
    let restarted = target.read_frame(ctx).unwrap();
    assert_eq!(restarted.linear, frames[0]);
}

#[test]
fn pass_timing_reports_each_phase() {
    let ctx = gpu();
    let (volume, tf, camera, mut settings) = jittered_case();
    settings.lighting.shading = lumivox::Shading::Phong;
    settings.lighting.shadows = lumivox::ShadowMode::Volume;
    let gv = GpuVolume::upload(ctx, &volume).unwrap();
    let mut r = lumivox::Renderer::new(ctx).unwrap();
    assert!(r.pass_times(ctx).unwrap().is_empty());
    r.enable_pass_timing(ctx).unwrap();
    let mut target = RenderTarget::new(ctx, 64, 64).unwrap();
    r.render(ctx, &gv, &tf, &camera, &settings, &mut target)
        .unwrap();
    let times = r.pass_times(ctx).unwrap();
    let names: Vec<&str> = times.iter().map(|t| t.pass).collect();
    assert_eq!(names, ["bricks + light caches", "ray cast", "display"]);
    assert!(times.iter().all(|t| t.ms.is_finite() && t.ms >= 0.0));
    let ray = times[1].ms;
    assert!(ray > 0.0, "the ray pass took no GPU time: {times:?}");
}

/// Refining adds frames without rebuilding any light cache: the frames differ only
/// in their random offsets.
#[test]
fn refinement_reuses_the_light_caches() {
    let ctx = gpu();
    let (volume, tf, camera, mut settings) = jittered_case();
    settings.lighting = lumivox::assets::default_scene().unwrap().settings.lighting;
    let gv = GpuVolume::upload(ctx, &volume).unwrap();
    let mut r = lumivox::Renderer::new(ctx).unwrap();
    let mut target = RenderTarget::new(ctx, 32, 32).unwrap();
    r.render(ctx, &gv, &tf, &camera, &settings, &mut target)
        .unwrap();
    let built = r.cache_builds();
    for _ in 0..3 {
        r.refine(ctx, &gv, &tf, &camera, &settings, &mut target)
            .unwrap();
    }
    assert_eq!(r.cache_builds(), built, "refinement rebuilt a cache");
}

/// Exposure and tone mapping in the display pass: the GPU's display image against
/// the twin's for every operator, on an HDR frame (a light 6× as bright, Phong).
#[test]
fn tone_mapping_matches_the_twin_and_compresses_highlights() {
    let ctx = gpu();
    let volume = lumivox::shadow_scene::volume(32);
    let tf = lumivox::shadow_scene::transfer_function([1.0, 0.6, 0.2], 0.9);
    let camera = lumivox::shadow_scene::camera();
    let gv = GpuVolume::upload(ctx, &volume).unwrap();
    let mut r = renderer();
    let mut target = RenderTarget::new(ctx, 32, 32).unwrap();
    let mut saturated = Vec::new();
    for (tone_map, stops) in [
        (lumivox::ToneMap::Clamp, 0.0),
        (lumivox::ToneMap::Clamp, 1.0),
        (lumivox::ToneMap::Reinhard, 0.0),
        (lumivox::ToneMap::Aces, -0.5),
    ] {
        let mut settings = RenderSettings {
            jitter: false,
            exposure_stops: stops,
            tone_map,
            ..RenderSettings::default()
        };
        settings.lighting.shading = lumivox::Shading::Phong;
        settings.lighting.lights = vec![lumivox::Light::Directional {
            direction: lumivox::shadow_scene::LIGHT_TRAVEL,
            color: [1.0, 1.0, 1.0],
            intensity: 6.0,
            angular_radius_deg: 0.0,
        }];
        let frame = r
            .render_frame(ctx, &gv, &tf, &camera, &settings, &mut target)
            .unwrap();
        let hdr = frame.linear.iter().filter(|p| p[0] > 1.0).count();
        assert!(hdr > 20, "only {hdr} pixels above 1");
        let d = lumivox::gpu_data::DisplayUniforms::new(1, &settings);
        let off_by = frame
            .display
            .chunks_exact(4)
            .zip(&frame.linear)
            .map(|(got, lin)| {
                let want = lumivox_reference::display::display_main_with(&d, *lin);
                (0..4).map(|k| got[k].abs_diff(want[k])).max().unwrap()
            })
            .max()
            .unwrap();
        // One 8-bit level: pow and division rounding at level boundaries (lavapipe).
        assert!(off_by <= 1, "{tone_map:?} {stops}: off by {off_by} levels");
        let at_white = frame
            .display
            .chunks_exact(4)
            .filter(|p| p[..3].contains(&255))
            .count();
        saturated.push(at_white);
    }
    // Brighter exposure saturates more; both curves keep most highlights below white.
    assert!(saturated[1] > saturated[0], "{saturated:?}");
    assert!(
        saturated[2] < saturated[0] && saturated[3] < saturated[0],
        "{saturated:?}"
    );
}
