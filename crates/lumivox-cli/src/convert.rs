//! `lumivox convert IN OUT`: re-write a volume as raw + JSON sidecar (`.json`,
//! `.raw`, `.raw.gz`), NRRD (`.nrrd`) or NIfTI (`.nii`, `.nii.gz`), keeping the voxel
//! type, the values and the geometry; with `--bricked`, as a brick store (a
//! directory of 16³ blocks at five levels, see `lumivox_multires::store`) that
//! `lumivox render OUT --budget SIZE` reads block by block, optionally with every
//! level's precomputed gradients (`--gradients central|sobel`).
//!
//! `lumivox generate OUT --dims X,Y,Z` writes the procedural test volume
//! (`lumivox::volume::synthetic::fine_detail`) straight into a brick store, one slab
//! of blocks at a time, so it may be larger than memory and than any texture.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::Result;
use lumivox::GradientFilter;
use lumivox::multires::store::{Compression, StoreOptions};
use lumivox::volume::{load_with, save};

#[derive(Debug, clap::Args)]
pub struct ConvertArgs {
    pub input: PathBuf,
    pub output: PathBuf,
    /// Write a brick store (a directory) for multiresolution rendering.
    #[arg(long)]
    pub bricked: bool,
    /// With --bricked: none (default), lz4 or zstd, per block.
    #[arg(long, default_value = "none")]
    pub compression: Compression,
    /// With --bricked: also store every level's precomputed gradients, by central
    /// differences or Sobel (6 bytes a sample on disk, 8 in the GPU's gradient
    /// atlas); `render` lights from them when precomputed gradients of that filter
    /// are on (the default is central).
    #[arg(long, requires = "bricked", value_parser = crate::light_args::parse_gradient)]
    pub gradients: Option<GradientFilter>,
    #[command(flatten)]
    pub load: crate::load_args::LoadArgs,
}

impl ConvertArgs {
    fn store_options(&self) -> StoreOptions {
        StoreOptions {
            compression: self.compression,
            gradients: self.gradients,
        }
    }
}

/// How a store was written, for the summary line.
fn describe(options: StoreOptions) -> String {
    match options.gradients {
        Some(g) => format!("{}, {g:?} gradients", options.compression).to_lowercase(),
        None => options.compression.to_string(),
    }
}

fn progress_bar(what: &'static str, unit: &'static str) -> indicatif::ProgressBar {
    indicatif::ProgressBar::new(0).with_style(
        indicatif::ProgressStyle::with_template(&format!(
            "{what} {{bar:30}} {{pos}}/{{len}} {unit} {{eta}}"
        ))
        .expect("a valid template"),
    )
}

/// A `progress(done, total)` callback that moves `bar`.
fn advance(bar: &indicatif::ProgressBar) -> impl Fn(usize, usize) + Sync + '_ {
    move |done, total| {
        bar.set_length(total as u64);
        bar.set_position(done as u64);
    }
}

pub fn run(args: ConvertArgs) -> Result<()> {
    if args.bricked && lumivox::volume::load::zarr::is_zarr(&args.input) {
        return zarr_to_store(&args);
    }
    let volume = load_with(&args.input, &args.load.options())?;
    let [x, y, z] = volume.dims();
    if args.bricked {
        let t = Instant::now();
        let bar = progress_bar("blocking", "blocks");
        let m = lumivox::multires::MultiresVolume::build_with_gradients(
            &volume,
            lumivox::volume::ValueRange::Data,
            args.gradients,
            &advance(&bar),
        )?;
        bar.finish_and_clear();
        let bytes = lumivox::multires::store::write(&args.output, &m, args.compression)?;
        println!(
            "wrote the brick store {} ({x}x{y}x{z}, {} blocks, {:.1} MB of levels, {}) in {:.1} s",
            args.output.display(),
            m.blocks.len(),
            bytes as f64 / 1048576.0,
            describe(args.store_options()),
            t.elapsed().as_secs_f64()
        );
        return Ok(());
    }
    let written = save(&volume, &args.output)?;
    for path in written {
        println!(
            "wrote {} ({x}x{y}x{z} {})",
            path.display(),
            volume.voxel_type().name()
        );
    }
    Ok(())
}

#[derive(Debug, clap::Args)]
pub struct GenerateArgs {
    /// The brick store to write (a directory).
    pub output: PathBuf,
    /// Voxels per axis, e.g. 2048,2048,2048 or 4608,256,256.
    #[arg(long, value_delimiter = ',', default_value = "512,512,512")]
    pub dims: Vec<u32>,
    /// none (default), lz4 or zstd, per block.
    #[arg(long, default_value = "none")]
    pub compression: Compression,
    /// Also store every level's precomputed gradients: central or sobel.
    #[arg(long, value_parser = crate::light_args::parse_gradient)]
    pub gradients: Option<GradientFilter>,
}

pub fn generate(args: GenerateArgs) -> Result<()> {
    let dims: [u32; 3] = args
        .dims
        .as_slice()
        .try_into()
        .map_err(|_| anyhow::anyhow!("--dims takes three numbers"))?;
    let t = Instant::now();
    let bar = progress_bar("generating", "blocks");
    let bytes = lumivox::multires::store::write_procedural(
        &args.output,
        dims,
        &|x, y, z| lumivox::volume::synthetic::fine_detail(dims, x, y, z),
        StoreOptions {
            compression: args.compression,
            gradients: args.gradients,
        },
        &advance(&bar),
    )?;
    bar.finish_and_clear();
    let seconds = t.elapsed().as_secs_f64();
    let [x, y, z] = dims;
    println!(
        "wrote the brick store {} ({x}x{y}x{z}, {:.1} MB of levels, {}) in {seconds:.1} s ({:.1} MB/s)",
        args.output.display(),
        bytes as f64 / 1048576.0,
        describe(StoreOptions {
            compression: args.compression,
            gradients: args.gradients,
        }),
        bytes as f64 / 1048576.0 / seconds
    );
    Ok(())
}

/// `convert --bricked` of a Zarr image: read a slab of 16 z-slices at a time, so
/// the image may be larger than memory.
fn zarr_to_store(args: &ConvertArgs) -> Result<()> {
    let t = Instant::now();
    let bar = progress_bar("reading", "slabs");
    let options = lumivox::volume::load::zarr::ZarrOptions::from(&args.load.options());
    let bricked = lumivox::multires::zarr_to_store(
        &args.input,
        &options,
        &args.output,
        args.store_options(),
        &advance(&bar),
    )?;
    bar.finish_and_clear();
    let [x, y, z] = bricked.dims;
    let seconds = t.elapsed().as_secs_f64();
    println!(
        "wrote the brick store {} ({x}x{y}x{z} from Zarr slab by slab, values {:?}, {:.1} MB of \
         levels, {}) in {seconds:.1} s",
        args.output.display(),
        bricked.value_range,
        bricked.bytes as f64 / 1048576.0,
        describe(args.store_options()),
    );
    Ok(())
}
