//! HDR environment maps from and to OpenEXR (equirectangular, linear RGB; see
//! [`lumivox_scene::environment`] for the layout, the generated sky and the
//! irradiance filtering).

use std::path::Path;

pub use lumivox_scene::environment::*;

#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum EnvironmentError {
    #[error("{path}: {source}")]
    Exr {
        path: String,
        #[source]
        source: exr::error::Error,
    },
    #[error("{path}: {message}")]
    Invalid { path: String, message: String },
}

/// Reads the first RGB(A) layer of an OpenEXR file as an equirectangular
/// environment (alpha is ignored). The header's size is checked before the
/// pixels are allocated; negative and non-finite radiance is refused.
pub fn load_exr(path: impl AsRef<Path>) -> Result<EnvironmentMap, EnvironmentError> {
    let path = path.as_ref();
    let name = path.display().to_string();
    let exr_err = |source| EnvironmentError::Exr {
        path: name.clone(),
        source,
    };
    let invalid = |message: String| EnvironmentError::Invalid {
        path: name.clone(),
        message,
    };
    let meta = exr::meta::MetaData::read_from_file(path, false).map_err(exr_err)?;
    if meta.headers.is_empty() {
        return Err(invalid("no layer".into()));
    }
    // Every layer, since the first one with RGB channels is the one read.
    let max = MAX_ENVIRONMENT_SIZE as usize;
    for header in &meta.headers {
        let size = header.layer_size;
        if size.0 == 0 || size.1 == 0 || size.0 > max || size.1 > max {
            return Err(invalid(format!(
                "a layer of {} × {} texels; an environment map has 1..={max} on a side",
                size.0, size.1
            )));
        }
    }
    let image = exr::prelude::read_first_rgba_layer_from_file(
        path,
        |resolution, _| {
            (
                resolution.0,
                vec![[0.0_f32; 3]; resolution.0 * resolution.1],
            )
        },
        |(width, pixels): &mut (usize, Vec<[f32; 3]>), pos, (r, g, b, _a): (f32, f32, f32, f32)| {
            pixels[pos.1 * *width + pos.0] = [r, g, b];
        },
    )
    .map_err(exr_err)?;
    let size = image.layer_data.size;
    let (_, radiance) = image.layer_data.channel_data.pixels;
    EnvironmentMap::new(size.0 as u32, size.1 as u32, radiance).map_err(|e| invalid(e.to_string()))
}

/// Writes an environment map as 32-bit float RGBA OpenEXR (alpha 1).
pub fn save_exr(map: &EnvironmentMap, path: impl AsRef<Path>) -> Result<(), EnvironmentError> {
    let path = path.as_ref();
    let w = map.width as usize;
    exr::prelude::write_rgba_file(path, w, map.height as usize, |x, y| {
        let [r, g, b] = map.radiance[y * w + x];
        (r, g, b, 1.0_f32)
    })
    .map_err(|source| EnvironmentError::Exr {
        path: path.display().to_string(),
        source,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_generated_sky_survives_an_exr_round_trip() {
        let sky = lumivox_scene::Sky::default().render(64, 32);
        let dir = std::env::temp_dir().join(format!("lumivox-env-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("sky.exr");
        save_exr(&sky, &path).unwrap();
        let back = load_exr(&path).unwrap();
        assert_eq!((back.width, back.height), (64, 32));
        assert_eq!(back.radiance, sky.radiance);
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn bad_files_give_clear_errors() {
        let dir = std::env::temp_dir().join(format!("lumivox-env-bad-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let missing = load_exr(dir.join("missing.exr")).unwrap_err().to_string();
        assert!(missing.contains("missing.exr"), "{missing}");
        let junk = dir.join("junk.exr");
        std::fs::write(&junk, b"not an exr file at all").unwrap();
        let err = load_exr(&junk).unwrap_err().to_string();
        assert!(err.contains("junk.exr"), "{err}");
        // A valid file cut short.
        let sky = lumivox_scene::Sky::default().render(32, 16);
        let cut = dir.join("cut.exr");
        save_exr(&sky, &cut).unwrap();
        let bytes = std::fs::read(&cut).unwrap();
        std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
        assert!(load_exr(&cut).is_err());
        std::fs::remove_dir_all(&dir).ok();
    }
}
