//! lumivox: GPU volume ray casting with advanced illumination.
//!
//! ```no_run
//! use lumivox::{Camera, GpuContext, GpuVolume, Preset, RenderSettings, RenderTarget, Renderer};
//!
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! let volume = lumivox::assets::default_volume()?;        // or lumivox::volume::load(path)?
//! let ctx = GpuContext::new()?;                            // real GPU first, else lavapipe
//! let gpu_volume = GpuVolume::upload(&ctx, &volume)?;
//! let mut renderer = Renderer::new(&ctx)?;
//! let mut target = RenderTarget::new(&ctx, 512, 512)?;
//! let frame = renderer.render_frame(
//!     &ctx,
//!     &gpu_volume,
//!     &Preset::CtSkinBone.transfer_function(),
//!     &Camera::framing_unit_volume(),
//!     &RenderSettings::default(),
//!     &mut target,
//! )?;
//! lumivox::output::save_png(&frame, "chest.png")?;
//! # Ok(()) }
//! ```
//!
//! The crates behind it: [`volume`] (the CPU volume model and loaders),
//! `lumivox-scene` (camera, TFs, settings, scene file; re-exported at the top level),
//! `lumivox-shaders` (the WGSL kernels) and `lumivox-render` (the wgpu renderer).

pub mod assets;
mod bricking;
pub mod compare;
pub mod environment;
pub mod output;
pub mod shadow_scene;

pub use lumivox_render::{
    AdapterChoice, Convergence, Frame, GeometryLayer, GlobalLightMaps, GpuContext, GpuVolume,
    LaoProgress, PassTime, RenderError, RenderTarget, Renderer, StreamFrame, VolumeLayout,
    VolumeStream, passes, quiet_headless_device_select, wgpu,
};
/// The brick grid: layout and apron ([`lumivox_scene::bricks`]) and its GPU side.
pub mod bricks {
    pub use lumivox_render::bricks::BrickGrid;
    pub use lumivox_scene::bricks::*;
}
pub use lumivox_scene::{
    AmbientOcclusion, Camera, CameraBasis, CameraPath, ClipPlane, CropBox, DynamicOcclusion,
    EnvironmentMap, GlobalLight, GradientFilter, IsoSurface, Keyframe, Light, LightContribution,
    Lighting, LocalHistograms, LocalOcclusion, MAX_CLIP_PLANES, MAX_EXPOSURE_STOPS,
    MAX_ISOSURFACES, PathSpace, Polyhedron, Preset, Projection, RenderMode, RenderSettings, Scene,
    SceneError, Shading, ShadowMode, ShadowVolumeBuild, Sky, ToneMap, TransferFunction,
    TransferFunctionSource, VolumeGeometry, global_light, gpu_data, light_map, lighting, mc_iso,
    occlusion, path_tracing, texels,
};
/// Multiresolution volumes: blocking, TF-based level of detail, the atlas
/// (`lumivox-multires`), and how the renderer samples them
/// (`lumivox_scene::multires`).
pub mod multires {
    pub use crate::bricking::{Bricked, BrickingError, zarr_to_store};
    pub use lumivox_multires::*;
    pub use lumivox_render::MultiresResidency;
    pub use lumivox_scene::multires::*;
}
pub use lumivox_shaders as shaders;
pub use lumivox_volume as volume;
pub use lumivox_volume::{Volume, VolumeError};
/// The bytemuck and glam this crate's GPU data and camera types use, for hosts.
pub use {bytemuck, glam};
