//! The WGSL kernels of lumivox.
//!
//! Shader sources live in the workspace's `shaders/` folder: one compute entry point
//! per top-level file, shared code in `common/` (include-only). They are embedded at
//! build time. A line `#import "common/x.wgsl"` is replaced by that file's text, once
//! per composed module (later imports of the same file are dropped), recursively.
//!
//! [`compose`] yields the final WGSL for an entry file; [`validate`] runs it through
//! naga with the capabilities the renderer requests, so broken shaders fail in plain
//! `cargo test`, without a GPU.

use std::collections::HashSet;

mod files {
    include!(concat!(env!("OUT_DIR"), "/shader_files.rs"));
}

/// Workgroup edge length of every 2D image kernel (8×8 is fastest on lavapipe).
pub const WORKGROUP_SIZE: u32 = 8;

/// A compute kernel: its entry file and entry point.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Kernel {
    pub file: &'static str,
    pub entry_point: &'static str,
    /// `@workgroup_size` of the entry point (checked by a test).
    pub workgroup_size: [u32; 3],
}

const IMAGE_GROUP: [u32; 3] = [WORKGROUP_SIZE, WORKGROUP_SIZE, 1];

pub const RAYCAST: Kernel = Kernel {
    file: "raycast.wgsl",
    entry_point: "raycast_main",
    workgroup_size: IMAGE_GROUP,
};
pub const FETCH_CEILING: Kernel = Kernel {
    file: "fetch_ceiling.wgsl",
    entry_point: "fetch_ceiling_main",
    workgroup_size: IMAGE_GROUP,
};
pub const DISPLAY: Kernel = Kernel {
    file: "display.wgsl",
    entry_point: "display_main",
    workgroup_size: IMAGE_GROUP,
};

pub const SHADE_DEFERRED: Kernel = Kernel {
    file: "shade_deferred.wgsl",
    entry_point: "shade_deferred_main",
    workgroup_size: IMAGE_GROUP,
};
/// One thread per brick, 4³ bricks per group.
pub const BRICK_MINMAX: Kernel = Kernel {
    file: "brick_minmax.wgsl",
    entry_point: "brick_minmax_main",
    workgroup_size: [4, 4, 4],
};
/// One thread per brick (linear index), 64 per group.
pub const BRICK_CLASSIFY: Kernel = Kernel {
    file: "brick_classify.wgsl",
    entry_point: "brick_classify_main",
    workgroup_size: [64, 1, 1],
};

/// One thread per brick, 64 per group; one pass per axis (override `AXIS`).
pub const BRICK_DISTANCE: Kernel = Kernel {
    file: "brick_distance.wgsl",
    entry_point: "brick_distance_main",
    workgroup_size: [64, 1, 1],
};

/// One thread per voxel, 4³ per group; override `FILTER` (0 central, 1 Sobel).
/// Writes rgba16float.
pub const GRADIENT_VOLUME: Kernel = Kernel {
    file: "gradient_volume.wgsl",
    entry_point: "gradient_volume_main",
    workgroup_size: [4, 4, 4],
};
/// [`GRADIENT_VOLUME`] writing rgba32float.
pub const GRADIENT_VOLUME_F32: Kernel = Kernel {
    file: "gradient_volume_f32.wgsl",
    entry_point: "gradient_volume_f32_main",
    workgroup_size: [4, 4, 4],
};
/// One thread per shadow-volume voxel, 4³ per group.
pub const SHADOW_VOLUME_RAYS: Kernel = Kernel {
    file: "shadow_volume_rays.wgsl",
    entry_point: "shadow_volume_rays_main",
    workgroup_size: [4, 4, 4],
};
/// One thread per texel of one slice; one dispatch per slice.
pub const SHADOW_VOLUME_SWEEP: Kernel = Kernel {
    file: "shadow_volume_sweep.wgsl",
    entry_point: "shadow_volume_sweep_main",
    workgroup_size: IMAGE_GROUP,
};
/// One thread per shadow-volume voxel, 8 × 8 × 1 per group.
pub const SHADOW_VOLUME_PAIRS: Kernel = Kernel {
    file: "shadow_volume_pairs.wgsl",
    entry_point: "shadow_volume_pairs_main",
    workgroup_size: IMAGE_GROUP,
};
/// One thread per shadow-map texel.
pub const SHADOW_MAP: Kernel = Kernel {
    file: "shadow_map.wgsl",
    entry_point: "shadow_map_main",
    workgroup_size: IMAGE_GROUP,
};
/// One thread per deep-shadow-map texel.
pub const DEEP_SHADOW_MAP: Kernel = Kernel {
    file: "deep_shadow_map.wgsl",
    entry_point: "deep_shadow_map_main",
    workgroup_size: IMAGE_GROUP,
};
/// One thread per LAO-map voxel, 4³ per group.
pub const LAO_MAP: Kernel = Kernel {
    file: "lao_map.wgsl",
    entry_point: "lao_map_main",
    workgroup_size: [4, 4, 4],
};

/// One thread per global-light segment-map voxel, 4³ per group.
pub const GLOBAL_LIGHT_SEGMENTS: Kernel = Kernel {
    file: "global_light_segments.wgsl",
    entry_point: "global_light_segments_main",
    workgroup_size: [4, 4, 4],
};

/// One thread per shadow-volume-representation voxel, 4³ per group.
pub const GLOBAL_LIGHT_SVR: Kernel = Kernel {
    file: "global_light_svr.wgsl",
    entry_point: "global_light_svr_main",
    workgroup_size: [4, 4, 4],
};

/// One thread per in-scattering-map voxel, 4³ per group.
pub const GLOBAL_LIGHT_SCATTER: Kernel = Kernel {
    file: "global_light_scatter.wgsl",
    entry_point: "global_light_scatter_main",
    workgroup_size: [4, 4, 4],
};

/// One path per pixel and frame (the volumetric path tracer).
pub const PATHTRACE: Kernel = Kernel {
    file: "pathtrace.wgsl",
    entry_point: "pathtrace_main",
    workgroup_size: IMAGE_GROUP,
};

/// Monte-Carlo iso ray casting's shading pass, one thread per pixel.
pub const MC_ISO: Kernel = Kernel {
    file: "mc_iso.wgsl",
    entry_point: "mc_iso_main",
    workgroup_size: IMAGE_GROUP,
};

/// One thread per brick (linear index), 64 per group.
pub const BRICK_MAJORANT: Kernel = Kernel {
    file: "brick_majorant.wgsl",
    entry_point: "brick_majorant_main",
    workgroup_size: [64, 1, 1],
};

/// Every kernel the renderer builds pipelines for.
pub const KERNELS: &[Kernel] = &[
    RAYCAST,
    FETCH_CEILING,
    DISPLAY,
    SHADE_DEFERRED,
    BRICK_MINMAX,
    BRICK_CLASSIFY,
    BRICK_DISTANCE,
    GRADIENT_VOLUME,
    GRADIENT_VOLUME_F32,
    SHADOW_VOLUME_RAYS,
    SHADOW_VOLUME_SWEEP,
    SHADOW_VOLUME_PAIRS,
    SHADOW_MAP,
    DEEP_SHADOW_MAP,
    LAO_MAP,
    GLOBAL_LIGHT_SEGMENTS,
    GLOBAL_LIGHT_SVR,
    GLOBAL_LIGHT_SCATTER,
    PATHTRACE,
    BRICK_MAJORANT,
    MC_ISO,
];

#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ShaderError {
    #[error("no shader file {0:?} (known: {1})")]
    MissingFile(String, String),
    #[error("{file}:{line}: malformed #import (expected #import \"path.wgsl\")")]
    BadImport { file: String, line: usize },
    #[error("{file}: WGSL parse error:\n{message}")]
    Parse { file: String, message: String },
    #[error("{file}: WGSL validation error:\n{message}")]
    Validation { file: String, message: String },
}

/// All embedded shader files, by path relative to `shaders/`.
pub fn files() -> &'static [(&'static str, &'static str)] {
    files::FILES
}

/// The raw text of one shader file.
pub fn source(path: &str) -> Result<&'static str, ShaderError> {
    files::FILES
        .iter()
        .find(|(p, _)| *p == path)
        .map(|(_, s)| *s)
        .ok_or_else(|| {
            ShaderError::MissingFile(
                path.into(),
                files::FILES
                    .iter()
                    .map(|(p, _)| *p)
                    .collect::<Vec<_>>()
                    .join(", "),
            )
        })
}

/// The entry file with every `#import` resolved.
pub fn compose(entry: &str) -> Result<String, ShaderError> {
    let mut out = String::new();
    let mut seen = HashSet::new();
    compose_into(entry, &mut seen, &mut out)?;
    Ok(out)
}

fn compose_into(
    path: &str,
    seen: &mut HashSet<String>,
    out: &mut String,
) -> Result<(), ShaderError> {
    if !seen.insert(path.to_owned()) {
        return Ok(());
    }
    let text = source(path)?;
    for (n, line) in text.lines().enumerate() {
        match line.trim_start().strip_prefix("#import") {
            Some(rest) => {
                let target = rest
                    .trim()
                    .strip_prefix('"')
                    .and_then(|r| r.strip_suffix('"'))
                    .ok_or_else(|| ShaderError::BadImport {
                        file: path.into(),
                        line: n + 1,
                    })?;
                compose_into(target, seen, out)?;
            }
            None => {
                out.push_str(line);
                out.push('\n');
            }
        }
    }
    Ok(())
}

/// Parses WGSL into a naga module.
pub fn parse(file: &str, wgsl: &str) -> Result<naga::Module, ShaderError> {
    naga::front::wgsl::parse_str(wgsl).map_err(|e| ShaderError::Parse {
        file: file.into(),
        message: e.emit_to_string(wgsl),
    })
}

/// The shader capabilities the kernels use beyond core WebGPU. The renderer only
/// opens adapters that grant them (`unpack2x16float` needs f16-in-f32 support:
/// wgpu's `DownlevelFlags::SHADER_F16_IN_F32`, present on Vulkan, Metal and DX12).
pub const REQUIRED_CAPABILITIES: naga::valid::Capabilities =
    naga::valid::Capabilities::SHADER_FLOAT16_IN_FLOAT32;

/// Composes, parses and validates an entry file with [`REQUIRED_CAPABILITIES`],
/// exactly what the renderer requests.
pub fn validate(entry: &str) -> Result<(naga::Module, naga::valid::ModuleInfo), ShaderError> {
    let wgsl = compose(entry)?;
    let module = parse(entry, &wgsl)?;
    let info =
        naga::valid::Validator::new(naga::valid::ValidationFlags::all(), REQUIRED_CAPABILITIES)
            .validate(&module)
            .map_err(|e| ShaderError::Validation {
                file: entry.into(),
                message: e.emit_to_string(&wgsl),
            })?;
    Ok((module, info))
}

/// Writes every composed entry file to `dir`, for reading or external tools.
pub fn dump_composed(dir: &std::path::Path) -> std::io::Result<()> {
    std::fs::create_dir_all(dir)?;
    for k in KERNELS {
        let text = compose(k.file).map_err(std::io::Error::other)?;
        std::fs::write(dir.join(k.file), text)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn imports_are_resolved_once() {
        let text = compose(RAYCAST.file).unwrap();
        assert!(!text.contains("#import"));
        assert_eq!(text.matches("struct RaycastUniforms").count(), 1);
    }

    #[test]
    fn missing_files_are_reported() {
        assert!(matches!(
            compose("nope.wgsl"),
            Err(ShaderError::MissingFile(..))
        ));
    }
}
