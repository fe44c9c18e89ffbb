//! Options shared by every command that opens a volume.

use lumivox::volume::LoadOptions;

#[derive(Debug, Clone, clap::Args)]
pub struct LoadArgs {
    /// Frame of a 4D image (0-based).
    #[arg(long, default_value_t = 0)]
    pub frame: u64,
    /// DICOM series of a folder: SeriesInstanceUID, #N (1-based) or a description substring.
    #[arg(long)]
    pub series: Option<String>,
}

impl LoadArgs {
    pub fn options(&self) -> LoadOptions {
        LoadOptions {
            frame: self.frame,
            series: self.series.clone(),
        }
    }
}
