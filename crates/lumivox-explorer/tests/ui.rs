//! The explorer's UI, run headless: egui_kittest drives the real app (same
//! widgets, same renderer) on a wgpu device from the explorer's own setup
//! (lavapipe in CI) and renders the whole window to an image.
//!
//! The images are written to `target/explorer-ui/` to be looked at.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use egui_kittest::wgpu::WgpuTestRenderer;
use lumivox_explorer::loader::Source;
use lumivox_explorer::view::Showing;
use lumivox_explorer::{ExplorerApp, StartOptions, gpu};

const SIZE: [f32; 2] = [1280.0, 800.0];

fn harness() -> Harness<'static, ExplorerApp> {
    harness_of_size(SIZE)
}

fn harness_of_size(size: [f32; 2]) -> Harness<'static, ExplorerApp> {
    Harness::builder()
        .with_size(size)
        .with_max_steps(100_000)
        .renderer(WgpuTestRenderer::from_setup(gpu::wgpu_setup()))
        .build_eframe(|cc| ExplorerApp::new(cc, StartOptions::default()))
}

/// Steps the UI until the load has finished and the full-resolution view has
/// refined to its target (or `limit` passes).
fn settle(h: &mut Harness<'_, ExplorerApp>, limit: Duration) {
    let started = Instant::now();
    loop {
        h.step();
        let app = h.state();
        let done = !app.loading()
            && app.view.showing == Showing::Full
            && app.view.map_in_progress.is_none()
            && app.view.samples() >= app.view.target_samples.min(4);
        if done || started.elapsed() > limit {
            break;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    assert!(!h.state().loading(), "still loading after {limit:?}");
}

fn out_dir() -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../target/explorer-ui");
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The viewport's pixels: right of the control panel, between the menu and the
/// status bar.
fn viewport_pixels(image: &image::RgbaImage) -> Vec<[u8; 3]> {
    let (w, h) = image.dimensions();
    let mut out = Vec::new();
    for y in (h / 10)..(h * 9 / 10) {
        for x in (w * 2 / 5)..(w * 19 / 20) {
            let p = image.get_pixel(x, y).0;
            out.push([p[0], p[1], p[2]]);
        }
    }
    out
}

fn distance(a: [u8; 3], b: [u8; 3]) -> u32 {
    (0..3).map(|k| u32::from(a[k].abs_diff(b[k]))).sum()
}

#[test]
fn ambient_occlusion_from_the_panel_refines_direction_by_direction() {
    // Tall enough for the whole light panel; one sample per view (no refinement).
    let mut h = harness_of_size([1000.0, 1400.0]);
    h.state_mut().view.target_samples = 1;
    settle(&mut h, Duration::from_secs(240));
    let before = h.render().expect("render the UI");
    h.get_by_label("local occlusion (LAO)").click();
    h.run_steps(2);
    h.get_by_label("half-resolution map").click();
    h.run_steps(2);
    let lao = h.state().settings.lighting.lao;
    assert_eq!(
        h.state().settings.lighting.ambient_occlusion,
        lumivox::AmbientOcclusion::Lao
    );
    assert!(lao.progressive && lao.half_resolution);
    // Frame by frame the map gains directions until it has K, then the view refines.
    let mut seen = std::collections::BTreeSet::new();
    let started = Instant::now();
    while started.elapsed() < Duration::from_secs(240) {
        h.step();
        if let Some((_, done, _)) = h.state().view.map_in_progress {
            seen.insert(done);
        }
        if h.state().view.map_in_progress.is_none() && h.state().view.showing == Showing::Full {
            break;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    settle(&mut h, Duration::from_secs(240));
    assert!(h.state().view.error.is_none(), "{:?}", h.state().view.error);
    assert!(
        seen.len() >= 2,
        "the status showed too few partial maps: {seen:?}"
    );
    let after = h.render().expect("render the UI");
    after.save(out_dir().join("lao.png")).unwrap();

    // Dynamic ambient occlusion: the histograms are computed once, then it shows.
    h.get_by_label("dynamic (DAO)").click();
    h.run_steps(2);
    settle(&mut h, Duration::from_secs(240));
    assert!(h.state().error.is_none(), "{:?}", h.state().error);
    assert!(h.state().view.error.is_none(), "{:?}", h.state().view.error);
    assert!(h.state().dao_ms > 0.0, "no local histograms were computed");
    let dao = h.render().expect("render the UI");
    dao.save(out_dir().join("dao.png")).unwrap();
    let dao_changed = viewport_pixels(&before)
        .iter()
        .zip(viewport_pixels(&dao).iter())
        .filter(|(a, b)| distance(**a, **b) > 12)
        .count();
    assert!(dao_changed > 0, "DAO left the view unchanged");
    let changed = viewport_pixels(&before)
        .iter()
        .zip(viewport_pixels(&after).iter())
        .filter(|(a, b)| distance(**a, **b) > 12)
        .count();
    let share = changed as f64 / viewport_pixels(&before).len() as f64;
    // lavapipe, 1280x800: LAO darkens the chest's occluded parts.
    assert!(
        share > 0.02,
        "LAO changed only {:.1} % of the viewport",
        share * 100.0
    );
}

#[test]
fn the_default_volume_appears_and_a_tf_edit_changes_it() {
    let mut h = harness();
    settle(&mut h, Duration::from_secs(240));
    assert!(h.state().error.is_none(), "error: {:?}", h.state().error);
    assert!(h.state().dataset.is_some());
    let first = h.render().expect("render the UI");
    first.save(out_dir().join("default.png")).unwrap();

    // The background is the scene's; count what the volume covers.
    let bg = h.state().settings.background;
    let bg = [bg[0], bg[1], bg[2]]
        .map(|c| (lumivox_reference::display::srgb_encode(c) * 255.0).round() as u8);
    let pixels = viewport_pixels(&first);
    let covered = pixels.iter().filter(|p| distance(**p, bg) > 30).count();
    let share = covered as f64 / pixels.len() as f64;
    // lavapipe, 1280x800 window: the chest covers ~30 % of the viewport region.
    assert!(
        share > 0.10,
        "the volume covers only {:.1} % of the viewport",
        share * 100.0
    );

    // A TF edit through the UI: the bone preset hides the skin.
    h.get_by_label("ct-bone").click();
    settle(&mut h, Duration::from_secs(240));
    assert_eq!(h.state().tf.name.as_deref(), Some("ct-bone"));
    let second = h.render().expect("render the UI");
    second.save(out_dir().join("ct_bone.png")).unwrap();
    let changed = viewport_pixels(&first)
        .iter()
        .zip(viewport_pixels(&second).iter())
        .filter(|(a, b)| distance(**a, **b) > 30)
        .count();
    let share = changed as f64 / pixels.len() as f64;
    // Set on lavapipe at 1280x800: the bone preset hides the skin over most of the
    // chest, far more than the 5 % asked here.
    assert!(
        share > 0.05,
        "the TF edit changed only {:.1} % of the viewport",
        share * 100.0
    );
}

#[test]
fn a_bad_file_shows_an_error_and_keeps_the_volume() {
    let dir = out_dir();
    let bad = dir.join("not_a_volume.nii");
    std::fs::write(&bad, b"this is not a NIfTI file at all").unwrap();
    let mut h = harness();
    settle(&mut h, Duration::from_secs(240));
    h.state_mut().open(Source::Path(bad.clone()));
    settle(&mut h, Duration::from_secs(60));
    let error = h.state().error.clone().expect("an error message");
    assert!(
        error.contains("not_a_volume.nii"),
        "the message names the file: {error}"
    );
    h.step();
    h.step();
    h.get_by_label_contains("Something went wrong");
    assert!(h.state().dataset.is_some(), "the volume shown before stays");
    h.render()
        .expect("render the UI")
        .save(dir.join("bad_file.png"))
        .unwrap();
    h.get_by_label("OK").click();
    h.step();
    h.step();
    assert!(h.state().error.is_none(), "OK closes the dialog");

    // A file that does not exist, too.
    h.state_mut().open(Source::Path(dir.join("missing.nrrd")));
    settle(&mut h, Duration::from_secs(60));
    assert!(
        h.state()
            .error
            .as_deref()
            .is_some_and(|e| e.contains("missing.nrrd"))
    );
}

/// A raw file without a sidecar asks for its layout (guessed from the name),
/// opens with it, and can leave the sidecar behind so it opens directly next time.
#[test]
fn a_raw_file_without_a_sidecar_is_described_then_opened() {
    let dir = out_dir().join("raw");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("ball_24x20x16_uint8.raw");
    let sidecar_path = dir.join("ball_24x20x16_uint8.raw.json");
    let _ = std::fs::remove_file(&sidecar_path);
    let mut bytes = Vec::new();
    for z in 0..16 {
        for y in 0..20 {
            for x in 0..24 {
                let d = ((x as f32 - 12.0).powi(2)
                    + (y as f32 - 10.0).powi(2)
                    + (z as f32 - 8.0).powi(2))
                .sqrt();
                bytes.push(if d < 7.0 { 200 } else { 0 });
            }
        }
    }
    std::fs::write(&path, bytes).unwrap();

    let mut h = harness();
    settle(&mut h, Duration::from_secs(240));
    h.state_mut().open(Source::Path(path.clone()));
    h.step();
    h.step();
    let raw = h.state().raw_import.clone().expect("the raw dialog");
    assert_eq!(raw.sidecar.dims, [24, 20, 16], "guessed from the name");
    assert_eq!(raw.sidecar.dtype, "uint8");
    h.render()
        .expect("render the UI")
        .save(out_dir().join("raw_dialog.png"))
        .unwrap();
    h.get_by_label_contains("save this as").click();
    h.step();
    h.get_by_label("Open raw volume").click();
    settle(&mut h, Duration::from_secs(120));
    let app = h.state();
    assert!(app.error.is_none(), "{:?}", app.error);
    let dataset = app.dataset.as_ref().expect("the raw volume");
    assert_eq!(dataset.dims, [24, 20, 16]);
    assert!(sidecar_path.is_file(), "the sidecar was saved");
    // Now it opens without asking.
    assert!(!lumivox_explorer::loader::needs_raw_description(&path));
}

#[test]
fn the_global_light_panel_turns_it_on_progressive_in_place_of_cached_shadows() {
    let mut settings = lumivox::RenderSettings::default();
    settings.lighting.shading = lumivox::Shading::Phong;
    settings.lighting.shadows = lumivox::ShadowMode::Volume;
    let mut h = Harness::new_ui_state(
        |ui, s: &mut lumivox::RenderSettings| {
            lumivox_explorer::panels::global_light(ui, s);
        },
        settings,
    );
    h.run();
    // Off: only the checkbox.
    assert!(h.query_by_label("progressive in-scattering").is_none());
    h.get_by_label("global light propagation (key light)")
        .click();
    h.run();
    let l = &h.state().lighting;
    assert!(l.global_light.enabled && l.global_light.progressive);
    assert_eq!(l.shadows, lumivox::ShadowMode::None);
    assert!(l.validate().is_ok());
    h.get_by_label("half-resolution maps").click();
    h.run();
    assert!(h.state().lighting.global_light.half_resolution);
    assert!(h.query_by_label("progressive in-scattering").is_some());
}

#[test]
fn the_environment_panel_needs_shading_and_shows_its_settings_when_on() {
    let mut settings = lumivox::RenderSettings::default();
    settings.lighting.shading = lumivox::Shading::Phong;
    let mut h = Harness::new_ui_state(
        |ui, s: &mut lumivox::RenderSettings| {
            lumivox_explorer::panels::environment_light(ui, s);
        },
        settings,
    );
    h.run();
    assert!(h.query_by_label("shininess from gradient").is_none());
    h.get_by_label("environment light (sky)").click();
    h.run();
    assert!(h.state().lighting.environment.enabled);
    assert!(h.state().lighting.validate().is_ok());
    h.get_by_label("cone").click();
    h.run();
    assert_eq!(
        h.state().lighting.environment.sampling,
        lumivox::environment::SpecularSampling::Cone
    );
    // Without shading, keep_valid turns it off.
    let mut s = h.state().clone();
    s.lighting.shading = lumivox::Shading::None;
    lumivox_explorer::panels::keep_valid(&mut s);
    assert!(!s.lighting.environment.enabled);
}

#[test]
fn the_illumination_panel_offers_each_renderer_where_it_applies() {
    use lumivox::path_tracing::Illumination;
    let mut settings = lumivox::RenderSettings::default();
    settings.lighting.lights = vec![lumivox::Light::directional([1.0, -1.0, 0.0])];
    let mut h = Harness::new_ui_state(
        |ui, s: &mut lumivox::RenderSettings| {
            lumivox_explorer::panels::illumination(ui, s);
        },
        settings,
    );
    h.run();
    h.get_by_label("pathtrace").click();
    h.run();
    assert_eq!(h.state().illumination, Illumination::Pathtrace);
    assert!(
        !h.query_all_by_label("phase g")
            .collect::<Vec<_>>()
            .is_empty()
    );
    h.get_by_label("sky environment").click();
    h.run();
    // Without shading, the path tracer keeps its environment; validation agrees.
    let mut s = h.state().clone();
    lumivox_explorer::panels::keep_valid(&mut s);
    assert!(s.lighting.environment.enabled);
    assert!(s.validate().is_ok(), "{:?}", s.validate());
    h.get_by_label("lightmap").click();
    h.run();
    assert_eq!(h.state().illumination, Illumination::Lightmap);
    assert!(
        !h.query_all_by_label("blur cone (°)")
            .collect::<Vec<_>>()
            .is_empty()
    );
    // A mode the light map cannot light falls back to ray casting; mc-iso in the
    // iso mode turns the sky on.
    let mut s = h.state().clone();
    s.mode = lumivox::RenderMode::Mip;
    lumivox_explorer::panels::keep_valid(&mut s);
    assert_eq!(s.illumination, Illumination::Raycast);
    s.mode = lumivox::RenderMode::Iso;
    s.isosurfaces = lumivox::IsoSurface::nested(&[0.5]);
    s.illumination = Illumination::McIso;
    lumivox_explorer::panels::keep_valid(&mut s);
    assert!(s.lighting.environment.enabled);
    assert!(s.validate().is_ok(), "{:?}", s.validate());
}

/// A brick store opens for streaming under the panel's GPU budget: its blocks
/// arrive frame by frame until every selected level is shown, and the panel says
/// what it holds.
#[test]
fn a_brick_store_streams_in_under_the_budget() {
    let dir = out_dir();
    let store = dir.join("chest.bricks");
    let _ = std::fs::remove_dir_all(&store);
    let volume = lumivox::assets::default_volume().unwrap();
    let m = lumivox::multires::MultiresVolume::build(
        &volume,
        lumivox::volume::ValueRange::Data,
        &|_, _| {},
    )
    .unwrap();
    lumivox::multires::store::write(&store, &m, lumivox::multires::store::Compression::Lz4)
        .unwrap();
    let mut h = harness();
    settle(&mut h, Duration::from_secs(240));
    h.state_mut().stream_budget = 1 << 20;
    h.state_mut().open(Source::Path(store.clone()));
    let started = Instant::now();
    loop {
        h.step();
        let app = h.state();
        let complete = app
            .dataset
            .as_ref()
            .and_then(|d| d.streamed.as_ref())
            .is_some_and(|s| s.stream.is_complete() && s.selected_for.is_some());
        if complete && app.view.showing == Showing::Full {
            break;
        }
        assert!(
            started.elapsed() < Duration::from_secs(300),
            "the store does not finish streaming"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    settle(&mut h, Duration::from_secs(240));
    let app = h.state();
    assert!(app.error.is_none(), "{:?}", app.error);
    let dataset = app.dataset.as_ref().unwrap();
    let residency = dataset.gpu.multires.as_ref().unwrap();
    assert!(residency.gpu_bytes <= 1 << 20 && residency.reduction > 1.0);
    assert!(dataset.volume.is_none());
    h.get_by_label_contains("brick store, streamed");
    h.get_by_label_contains("every selected level shown");
    let image = h.render().expect("render the UI");
    image.save(dir.join("brick_store_streamed.png")).unwrap();
    let pixels = viewport_pixels(&image);
    let background = pixels[0];
    let lit = pixels
        .iter()
        .filter(|p| distance(**p, background) > 60)
        .count();
    // On lavapipe (Mesa 22.3.6) at 1280×800 the streamed chest covers roughly a
    // quarter of the viewport (brick_store_streamed.png); 2 % only rules out an
    // empty or all-means view of nothing.
    assert!(
        lit * 50 > pixels.len(),
        "{lit} of {} pixels show the volume",
        pixels.len()
    );
    std::fs::remove_dir_all(&store).unwrap();
}
