use std::path::PathBuf;

/// Invalid cameras, transfer functions, settings or scene files.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SceneError {
    #[error("camera: {0}")]
    Camera(String),
    #[error("transfer function: {0}")]
    TransferFunction(String),
    #[error("unknown transfer-function preset {name:?}; presets: {known}")]
    UnknownPreset { name: String, known: String },
    #[error("render settings: {0}")]
    Settings(String),
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{path}: {source}")]
    Json {
        path: PathBuf,
        #[source]
        source: serde_json::Error,
    },
    #[error(transparent)]
    Volume(#[from] lumivox_volume::VolumeError),
}
