//! `lumivox convert IN OUT`: re-write a volume as raw + JSON sidecar (`.json`,
//! `.raw`, `.raw.gz`), NRRD (`.nrrd`) or NIfTI (`.nii`, `.nii.gz`), keeping the voxel
//! type, the values and the geometry.

use std::path::PathBuf;

use anyhow::Result;
use lumivox::volume::{load_with, save};

#[derive(Debug, clap::Args)]
pub struct ConvertArgs {
    pub input: PathBuf,
    pub output: PathBuf,
    #[command(flatten)]
    pub load: crate::load_args::LoadArgs,
}

pub fn run(args: ConvertArgs) -> Result<()> {
    let volume = load_with(&args.input, &args.load.options())?;
    let written = save(&volume, &args.output)?;
    let [x, y, z] = volume.dims();
    for path in written {
        println!(
            "wrote {} ({x}x{y}x{z} {})",
            path.display(),
            volume.voxel_type().name()
        );
    }
    Ok(())
}
