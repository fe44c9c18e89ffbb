//! `lumivox-explorer [FILE]`: the desktop explorer.

use std::path::PathBuf;

use clap::Parser;
use lumivox_explorer::{ExplorerApp, StartOptions, native_options};

#[derive(Debug, Parser)]
#[command(
    name = "lumivox-explorer",
    version,
    about = "Explore a volume: transfer function, light, shadows, clipping."
)]
struct Args {
    /// A volume file, a DICOM or Zarr folder, or a scene JSON (default: the embedded chest CT).
    file: Option<PathBuf>,
    /// Save a screenshot of the window to this PNG once the first view has refined, then quit.
    #[arg(long)]
    screenshot: Option<PathBuf>,
    /// Window size in points, WIDTHxHEIGHT.
    #[arg(long, default_value = "1280x800", value_parser = parse_size)]
    window: [f32; 2],
}

fn parse_size(s: &str) -> Result<[f32; 2], String> {
    let (w, h) = s.split_once('x').ok_or("expected WIDTHxHEIGHT")?;
    let w: f32 = w.parse().map_err(|_| format!("bad width {w:?}"))?;
    let h: f32 = h.parse().map_err(|_| format!("bad height {h:?}"))?;
    if w < 200.0 || h < 150.0 {
        return Err("the window must be at least 200x150".into());
    }
    Ok([w, h])
}

fn main() -> anyhow::Result<()> {
    // SAFETY: first thing in main, before any thread starts.
    #[allow(unsafe_code)]
    unsafe {
        lumivox::quiet_headless_device_select()
    };
    let args = Args::parse();
    let mut options = native_options();
    options.viewport = options.viewport.with_inner_size(args.window);
    let start = StartOptions {
        file: args.file,
        screenshot: args.screenshot,
    };
    eframe::run_native(
        "lumivox explorer",
        options,
        Box::new(move |cc| Ok(Box::new(ExplorerApp::new(cc, start)))),
    )
    .map_err(|e| anyhow::anyhow!("the explorer window could not open: {e}"))
}
