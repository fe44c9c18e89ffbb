//! Writing frames: 8-bit sRGB PNG, or linear float OpenEXR.

use std::path::Path;

use lumivox_render::Frame;

#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum OutputError {
    #[error("{path}: {source}")]
    Png {
        path: String,
        #[source]
        source: image::ImageError,
    },
    #[error("{path}: {source}")]
    Exr {
        path: String,
        #[source]
        source: exr::error::Error,
    },
    #[error("{path}: unknown image extension (use .png or .exr)")]
    UnknownExtension { path: String },
}

/// The display image as an `image` buffer.
pub fn display_image(frame: &Frame) -> image::RgbaImage {
    image::RgbaImage::from_raw(frame.width, frame.height, frame.display.clone())
        .expect("display buffer matches the frame size")
}

pub fn save_png(frame: &Frame, path: impl AsRef<Path>) -> Result<(), OutputError> {
    let path = path.as_ref();
    display_image(frame)
        .save(path)
        .map_err(|source| OutputError::Png {
            path: path.display().to_string(),
            source,
        })
}

/// Writes the linear, premultiplied RGBA as 32-bit float EXR.
pub fn save_exr(frame: &Frame, path: impl AsRef<Path>) -> Result<(), OutputError> {
    let path = path.as_ref();
    let w = frame.width as usize;
    exr::prelude::write_rgba_file(path, w, frame.height as usize, |x, y| {
        let [r, g, b, a] = frame.linear[y * w + x];
        (r, g, b, a)
    })
    .map_err(|source| OutputError::Exr {
        path: path.display().to_string(),
        source,
    })
}

/// Saves by extension: `.png` or `.exr`.
pub fn save(frame: &Frame, path: impl AsRef<Path>) -> Result<(), OutputError> {
    let path = path.as_ref();
    match path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .as_deref()
    {
        Some("png") => save_png(frame, path),
        Some("exr") => save_exr(frame, path),
        _ => Err(OutputError::UnknownExtension {
            path: path.display().to_string(),
        }),
    }
}
