//! `lumivox`: render volumes to PNG/EXR, inspect them, and benchmark the kernels.

mod bench;
mod bench_global;
mod bench_light;
mod bench_multires;
mod bench_occlusion;
mod bench_scattering;
mod bench_stream;
mod convert;
mod info;
mod light_args;
mod load_args;
mod render;

use clap::{Parser, Subcommand};

#[derive(Debug, Parser)]
#[command(
    name = "lumivox",
    version,
    about = "GPU volume ray casting with advanced illumination"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Render a scene or a volume to an image (no input: the embedded chest CT).
    Render(Box<render::RenderArgs>),
    /// Print a volume's dims, type, geometry, value range and histogram.
    Info(info::InfoArgs),
    /// Measure kernel throughput; prints one JSON object per case.
    Bench(bench::BenchArgs),
    /// Re-write a volume as raw + JSON sidecar, NRRD or NIfTI, or (--bricked) as a
    /// brick store for multiresolution rendering.
    Convert(convert::ConvertArgs),
    /// Write the procedural test volume (fine detail at any size) as a brick store.
    Generate(convert::GenerateArgs),
}

fn main() -> anyhow::Result<()> {
    // SAFETY: first thing in main, before any thread starts.
    #[allow(unsafe_code)]
    unsafe {
        lumivox::quiet_headless_device_select()
    };
    match Cli::parse().command {
        Command::Render(args) => render::run(*args),
        Command::Info(args) => info::run(args),
        Command::Bench(args) => bench::run(args),
        Command::Convert(args) => convert::run(args),
        Command::Generate(args) => convert::generate(args),
    }
}
