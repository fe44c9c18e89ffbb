//! Empty-space skipping, shown: renders the chest CT with skipping on and off (the
//! same picture, timed), then the bricks the `ct-bone` transfer function keeps,
//! as a volume of their own.
//!
//! `cargo run -p lumivox-examples --bin skipping -- [OUT_DIR] [SIZE]` writes
//! `skipping_dvr.png` and `skipping_bricks.png`.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, Result, ensure};
use lumivox::glam::{Mat4, Vec3};
use lumivox::volume::VoxelData;
use lumivox::{
    GpuContext, GpuVolume, Preset, RenderSettings, RenderTarget, Renderer, TransferFunction, Volume,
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
        .unwrap_or(512);
    let ctx = GpuContext::new()?;
    let volume = lumivox::assets::default_volume()?;
    let scene = lumivox::assets::default_scene()?;
    let camera = scene.camera();
    let tf = Preset::CtBone.transfer_function();
    let gv = GpuVolume::upload(&ctx, &volume)?;
    let mut renderer = Renderer::new(&ctx)?;
    let mut target = RenderTarget::new(&ctx, edge, edge)?;

    let mut frames = Vec::new();
    for skip in [true, false] {
        let settings = RenderSettings {
            skip,
            ..scene.settings.clone()
        };
        renderer.render_frame(&ctx, &gv, &tf, &camera, &settings, &mut target)?;
        let t = Instant::now();
        let frame = renderer.render_frame(&ctx, &gv, &tf, &camera, &settings, &mut target)?;
        frames.push((frame, t.elapsed().as_secs_f64() * 1e3));
    }
    ensure!(
        frames[0].0.display == frames[1].0.display,
        "skipping changed the picture"
    );
    lumivox::output::save(&frames[0].0, dir.join("skipping_dvr.png"))?;

    // The occupancy grid as a volume: one voxel per brick, placed over its brick.
    let occupancy = gv.bricks.read_occupancy(&ctx)?;
    let layout = gv.bricks.layout;
    let occupied = occupancy.iter().filter(|&&o| o != 0).count();
    let b = layout.size as f32;
    let world_from_brick = volume.world_from_voxel()
        * Mat4::from_translation(Vec3::splat((b - 1.0) / 2.0))
        * Mat4::from_scale(Vec3::splat(b));
    let bricks = Volume::new(
        layout.grid,
        VoxelData::U8(
            occupancy
                .iter()
                .map(|&o| if o != 0 { 255 } else { 0 })
                .collect(),
        ),
    )?
    .with_world_from_voxel(world_from_brick)?;
    let brick_tf = TransferFunction::from_json(
        r#"{"points": [[0, 1,0.55,0.2, 0], [0.45, 1,0.55,0.2, 0], [0.55, 1,0.6,0.25, 0.05], [1, 1,0.65,0.3, 0.05]]}"#,
    )?;
    let gv_bricks = GpuVolume::upload(&ctx, &bricks)?;
    let frame = renderer.render_frame(
        &ctx,
        &gv_bricks,
        &brick_tf,
        &camera,
        &RenderSettings {
            skip: false,
            ..scene.settings.clone()
        },
        &mut target,
    )?;
    lumivox::output::save(&frame, dir.join("skipping_bricks.png"))?;
    println!(
        "{occupied} of {} bricks of {}³ occupied ({:.1}%); frame with skipping {:.0} ms, without {:.0} ms; wrote {} and {}",
        occupancy.len(),
        layout.size,
        100.0 * occupied as f64 / occupancy.len() as f64,
        frames[0].1,
        frames[1].1,
        dir.join("skipping_dvr.png").display(),
        dir.join("skipping_bricks.png").display()
    );
    Ok(())
}
