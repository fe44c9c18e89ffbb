//! The embedded default dataset: a chest CT from LIDC-IDRI, 256×256×133, 8-bit,
//! 1.40625×1.40625×2.5 mm (see `assets/README.md` for its source and licence).

use std::path::Path;

use lumivox_scene::{Scene, SceneError};
use lumivox_volume::{RawSidecar, Volume, VolumeError};

const CHEST_DATA: &[u8] = include_bytes!("../../../assets/lidc_chest_ct_256x256x133_uint8.raw.gz");
const CHEST_SIDECAR: &str = include_str!("../../../assets/lidc_chest_ct_256x256x133_uint8.json");
const CHEST_SCENE: &str = include_str!("../../../assets/default_scene.json");

/// The name the default volume is reported under.
pub const DEFAULT_VOLUME_NAME: &str = "assets/lidc_chest_ct_256x256x133_uint8.raw.gz (embedded)";

/// Decodes the embedded chest CT.
pub fn default_volume() -> Result<Volume, VolumeError> {
    let path = Path::new(DEFAULT_VOLUME_NAME);
    RawSidecar::from_json(path, CHEST_SIDECAR)?.decode(path, CHEST_DATA)
}

/// The scene `lumivox render` uses without arguments: TF, camera and settings
/// chosen for the default volume (its `volume` entry is empty: use [`default_volume`]).
pub fn default_scene() -> Result<Scene, SceneError> {
    Scene::from_json(CHEST_SCENE, Path::new(""))
}
