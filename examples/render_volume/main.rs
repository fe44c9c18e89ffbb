//! Render a volume with lumivox in a few lines.
//!
//! `cargo run -p lumivox-examples --bin render_volume -- [VOLUME] [OUT.png]`
//! Without arguments it renders the embedded chest CT to `render_volume.png`.

use lumivox::{Camera, GpuContext, GpuVolume, Preset, RenderSettings, RenderTarget, Renderer};

fn main() -> anyhow::Result<()> {
    // Quiet on a headless machine (no Wayland session): see the README.
    // SAFETY: first thing in main, before any other thread starts.
    #[allow(unsafe_code)]
    unsafe {
        lumivox::quiet_headless_device_select()
    };
    let mut args = std::env::args().skip(1);
    let volume = match args.next() {
        Some(path) => lumivox::volume::load(path)?,
        None => lumivox::assets::default_volume()?,
    };
    let out = args.next().unwrap_or_else(|| "render_volume.png".into());

    let ctx = GpuContext::new()?; // a real GPU if there is one, else lavapipe
    let gpu_volume = GpuVolume::upload(&ctx, &volume)?;
    let mut renderer = Renderer::new(&ctx)?;
    let mut target = RenderTarget::new(&ctx, 512, 512)?;
    let frame = renderer.render_frame(
        &ctx,
        &gpu_volume,
        &Preset::CtSkinBone.transfer_function(),
        &Camera::framing_unit_volume(),
        &RenderSettings::default(),
        &mut target,
    )?;
    lumivox::output::save_png(&frame, &out)?;
    println!("wrote {out} on {}", ctx.adapter_summary());
    Ok(())
}
