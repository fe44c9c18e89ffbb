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
    /// Resolution level of an OME-Zarr image (0: full resolution).
    #[arg(long, default_value_t = 0)]
    pub level: usize,
    /// Sub-region of a Zarr image in voxels: X0:X1,Y0:Y1,Z0:Z1 (half-open).
    #[arg(long, value_parser = parse_region)]
    pub region: Option<Region>,
    /// What the values mean when the file cannot say: scalar, labels or color.
    #[arg(long, value_parser = parse_kind)]
    pub kind: Option<lumivox::volume::VolumeKind>,
}

fn parse_kind(text: &str) -> Result<lumivox::volume::VolumeKind, String> {
    use lumivox::volume::VolumeKind;
    [VolumeKind::Scalar, VolumeKind::Labels, VolumeKind::Color]
        .into_iter()
        .find(|k| k.name() == text)
        .ok_or_else(|| format!("unknown kind {text:?} (scalar, labels, color)"))
}

/// `[x, y, z]` voxel ranges.
pub type Region = [std::ops::Range<u64>; 3];

fn parse_region(text: &str) -> Result<Region, String> {
    let parts: Vec<&str> = text.split(',').collect();
    let [x, y, z] = parts.as_slice() else {
        return Err("expected X0:X1,Y0:Y1,Z0:Z1".into());
    };
    let range = |p: &str| -> Result<std::ops::Range<u64>, String> {
        let (a, b) = p
            .split_once(':')
            .ok_or_else(|| format!("{p:?}: expected START:END"))?;
        let (a, b): (u64, u64) = (
            a.trim()
                .parse()
                .map_err(|_| format!("{a:?} is not a number"))?,
            b.trim()
                .parse()
                .map_err(|_| format!("{b:?} is not a number"))?,
        );
        if b <= a {
            return Err(format!("{p:?}: END must exceed START"));
        }
        Ok(a..b)
    };
    Ok([range(x)?, range(y)?, range(z)?])
}

impl LoadArgs {
    pub fn options(&self) -> LoadOptions {
        LoadOptions {
            frame: self.frame,
            series: self.series.clone(),
            level: self.level,
            region: self.region.clone(),
            kind: self.kind,
        }
    }
}
