//! Empty-space skipping: the brick grid and its classification match their CPU
//! twins exactly, a TF change reclassifies without re-reading the volume, and
//! skipping leaves the picture unchanged on the shared datasets with their presets.

use lumivox::texels::{TexelFormat, Texels};
use lumivox::{GpuVolume, Preset, RenderSettings, RenderTarget, Renderer, Scene, TransferFunction};
use lumivox_reference::bricks::{brick_minmax, frame_bricks};
use lumivox_tests::{delta_e, gpu, renderer, workspace_root};

fn shared(name: &str) -> lumivox::Volume {
    let path = workspace_root().join("../shared/data").join(name);
    lumivox::volume::load(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

#[test]
fn brick_ranges_and_occupancy_match_the_cpu_twin_and_follow_the_tf() {
    let ctx = gpu();
    // Odd dims: partial bricks on every axis; 6³ bricks to exercise a non-default size.
    let ball = lumivox::volume::synthetic::lobed_ball(45);
    let volume =
        lumivox_tests::volume_from_fn([45, 38, 29], |x, y, z| ball.get(x, y + 3, z + 8) as f32);
    let gv = GpuVolume::upload_with_bricks(ctx, &volume, 6).unwrap();
    let layout = gv.bricks.layout;
    assert_eq!(layout.grid, [8, 7, 5]);
    let texels = Texels::encode(&volume, TexelFormat::choose(&volume, ctx.texel_caps()));
    let cpu_minmax = brick_minmax(&texels, &layout);
    assert_eq!(gv.bricks.read_minmax(ctx).unwrap(), cpu_minmax);

    let scene = Scene::default();
    let mut target = RenderTarget::new(ctx, 16, 16).unwrap();
    let mut r = renderer();
    let mut occupancy_for = |tf: &TransferFunction, settings: &RenderSettings| {
        r.render_frame(ctx, &gv, tf, &scene.camera(), settings, &mut target)
            .unwrap();
        let gpu_occupancy = gv.bricks.read_occupancy(ctx).unwrap();
        let u = Renderer::uniforms(&gv, &scene.camera(), settings, [16, 16]).unwrap();
        let table = Renderer::transfer_table(tf, settings);
        let (occupancy, distance) = frame_bricks(&texels, &layout, &u, &table, settings.mode);
        assert_eq!(
            gpu_occupancy, occupancy,
            "GPU and CPU classification differ"
        );
        assert_eq!(
            gv.bricks.read_distance(ctx).unwrap(),
            distance,
            "GPU and CPU distance maps differ"
        );
        gpu_occupancy.iter().filter(|&&o| o != 0).count()
    };
    let settings = RenderSettings::default();
    // Opaque only above 0.6: the core; everything above 0.05: nearly the whole ball.
    let core = TransferFunction::from_json(
        r#"{"points": [[0, 0,0,0,0], [0.6, 1,1,1,0], [0.7, 1,1,1,0.5], [1, 1,1,1,1]]}"#,
    )
    .unwrap();
    let wide = TransferFunction::from_json(
        r#"{"points": [[0, 0,0,0,0], [0.05, 1,1,1,0], [0.1, 1,1,1,0.2], [1, 1,1,1,1]]}"#,
    )
    .unwrap();
    let n_core = occupancy_for(&core, &settings);
    let n_wide = occupancy_for(&wide, &settings);
    assert!(
        0 < n_core && n_core < n_wide && n_wide < layout.count(),
        "occupied bricks: core {n_core}, wide {n_wide}, of {}",
        layout.count()
    );
    // A new value range reclassifies too.
    let narrowed = RenderSettings {
        value_range: lumivox::volume::ValueRange::Explicit([0.0, 0.5]),
        ..settings.clone()
    };
    assert!(occupancy_for(&core, &narrowed) > n_core);
}

/// Skipping on vs off on the shared datasets with their presets, 192², default
/// camera, jitter on: the samples taken are the same ones, so the images agree to
/// rounding. The issue's bound is mean ΔE ≤ 0.5 and max ≤ 3; measured on llvmpipe
/// (Mesa 22.3.6): 0 everywhere.
#[test]
fn skipping_does_not_change_the_image() {
    let ctx = gpu();
    let cases = [
        ("bonsai_256x256x256_uint8.nii.gz", Preset::Generic),
        ("engine_256x256x128_uint8.nii.gz", Preset::Generic),
        ("lidc_chest_ct_256x256x133_uint8.raw.gz", Preset::CtBone),
    ];
    for (name, preset) in cases {
        let volume = if name.starts_with("lidc") {
            lumivox::assets::default_volume().unwrap()
        } else {
            shared(name)
        };
        let gv = GpuVolume::upload(ctx, &volume).unwrap();
        let scene = Scene::default();
        let tf = preset.transfer_function();
        let mut target = RenderTarget::new(ctx, 192, 192).unwrap();
        let iso = |skip| RenderSettings {
            skip,
            mode: lumivox::RenderMode::Iso,
            isosurfaces: lumivox::IsoSurface::nested(&[60.0, 140.0]),
            ..RenderSettings::default()
        };
        let mut render_with = |settings: RenderSettings| {
            let frame = renderer()
                .render_frame(ctx, &gv, &tf, &scene.camera(), &settings, &mut target)
                .unwrap();
            lumivox::output::display_image(&frame)
        };
        // Iso surfaces: the same crossings are found with and without skipping.
        let (iso_on, iso_off) = (render_with(iso(true)), render_with(iso(false)));
        let d = delta_e(&iso_on, &iso_off);
        let max = d.iter().copied().fold(0.0, f32::max);
        assert!(
            max <= 3.0,
            "{name}: skipping changes the iso image: max ΔE {max}"
        );
        let mut render = |skip| {
            let settings = RenderSettings {
                skip,
                ..RenderSettings::default()
            };
            let frame = renderer()
                .render_frame(ctx, &gv, &tf, &scene.camera(), &settings, &mut target)
                .unwrap();
            lumivox::output::display_image(&frame)
        };
        let (on, off) = (render(true), render(false));
        let lit = off
            .pixels()
            .filter(|p| p[0] as u32 + p[1] as u32 + p[2] as u32 > 60)
            .count();
        assert!(lit > 192 * 192 / 20, "{name}: the image is nearly empty");
        let d = delta_e(&on, &off);
        let mean = d.iter().sum::<f32>() / d.len() as f32;
        let max = d.iter().copied().fold(0.0, f32::max);
        assert!(
            mean <= 0.5 && max <= 3.0,
            "{name}: skipping changes the image: mean ΔE {mean}, max {max}"
        );
        let occupied = gv.bricks.read_occupancy(ctx).unwrap();
        let fraction = occupied.iter().filter(|&&o| o != 0).count() as f32 / occupied.len() as f32;
        eprintln!("{name}: occupied {fraction:.3}, mean ΔE {mean}, max {max}");
        assert!(fraction < 1.0, "{name}: no brick is empty");
    }
}
