//! Every shadow mode, side by side: the shadow test scene (a dense sphere over a
//! receiver sphere over a floor, `lumivox::shadow_scene`) and the chest CT, each
//! lit by one directional light, with no shadows, shadow rays (semi-transparent and
//! opaque), the shadow volume, the shadow map and the deep shadow map; then coloured
//! and soft shadows on the scene.
//!
//! `cargo run -p lumivox-examples --bin shadows -- [OUT_DIR] [SIZE]` writes
//! `shadows_scene_<mode>.png`, `shadows_chest_<mode>.png`, `shadows_scene_colored.png`
//! and `shadows_scene_soft.png`, and prints the milliseconds of each frame.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, Result};
use lumivox::{
    Camera, GpuContext, GpuVolume, Light, Lighting, RenderSettings, RenderTarget, Renderer,
    Shading, ShadowMode, TransferFunction,
};

fn main() -> Result<()> {
    // Quiet on a headless machine (no Wayland session): see the README.
    // SAFETY: first thing in main, before any other thread starts.
    #[allow(unsafe_code)]
    unsafe {
        lumivox::quiet_headless_device_select()
    };
    let mut args = std::env::args().skip(1);
    let dir = PathBuf::from(args.next().unwrap_or_else(|| ".".into()));
    let edge: u32 = args
        .next()
        .map(|s| s.parse())
        .transpose()
        .context("SIZE must be a number")?
        .unwrap_or(384);
    let ctx = GpuContext::new()?;
    let mut renderer = Renderer::new(&ctx)?;
    let mut target = RenderTarget::new(&ctx, edge, edge)?;

    let scene_volume = GpuVolume::upload(&ctx, &lumivox::shadow_scene::volume(96))?;
    let scene_tf = lumivox::shadow_scene::transfer_function([0.9, 0.9, 0.9], 0.95);
    let scene_settings = |shadows| RenderSettings {
        jitter: false,
        lighting: Lighting {
            shading: Shading::Phong,
            shadows,
            lights: vec![lumivox::shadow_scene::light()],
            shadow_volume_downsample: 1,
            ..Lighting::default()
        },
        ..RenderSettings::default()
    };
    let chest = lumivox::assets::default_scene()?;
    let chest_volume = GpuVolume::upload(&ctx, &lumivox::assets::default_volume()?)?;
    let chest_tf = chest.transfer_function()?;
    let chest_settings = |shadows| {
        let mut s = chest.settings.clone();
        s.lighting.shadows = shadows;
        s.lighting.lights = vec![Light::directional([-0.4, -1.0, -0.6])];
        s
    };

    let mut render = |name: &str,
                      volume: &GpuVolume,
                      tf: &TransferFunction,
                      camera: &Camera,
                      settings: &RenderSettings|
     -> Result<()> {
        let t = Instant::now();
        let frame = renderer.render_frame(&ctx, volume, tf, camera, settings, &mut target)?;
        let ms = t.elapsed().as_secs_f64() * 1e3;
        let path = dir.join(format!("{name}.png"));
        image::save_buffer(&path, &frame.display, edge, edge, image::ColorType::Rgba8)
            .with_context(|| format!("writing {}", path.display()))?;
        println!("{name}: {ms:.0} ms (first frame, caches built)");
        Ok(())
    };
    for mode in ShadowMode::ALL {
        let name = mode.name();
        render(
            &format!("shadows_scene_{name}"),
            &scene_volume,
            &scene_tf,
            &lumivox::shadow_scene::camera(),
            &scene_settings(mode),
        )?;
        render(
            &format!("shadows_chest_{name}"),
            &chest_volume,
            &chest_tf,
            &chest.camera(),
            &chest_settings(mode),
        )?;
    }
    // Light through a red, half-transparent sphere, in a shadow volume.
    let mut colored = scene_settings(ShadowMode::Volume);
    colored.lighting.colored_shadows = 1.0;
    render(
        "shadows_scene_colored",
        &scene_volume,
        &lumivox::shadow_scene::transfer_function([1.0, 0.15, 0.1], 0.15),
        &lumivox::shadow_scene::camera(),
        &colored,
    )?;
    // A sun 6° across, sampled 16 times per shadow ray.
    let mut soft = scene_settings(ShadowMode::Rays);
    soft.lighting.soft_samples = 16;
    soft.lighting.lights = vec![Light::Directional {
        direction: lumivox::shadow_scene::LIGHT_TRAVEL,
        color: [1.0; 3],
        intensity: 1.0,
        angular_radius_deg: 6.0,
    }];
    render(
        "shadows_scene_soft",
        &scene_volume,
        &scene_tf,
        &lumivox::shadow_scene::camera(),
        &soft,
    )?;
    Ok(())
}
