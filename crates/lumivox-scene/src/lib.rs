//! What a lumivox frame is made of, independent of any GPU:
//!
//! - [`Camera`]: perspective or orthographic, from eye, target and up;
//! - [`TransferFunction`]: piecewise-linear `[v, r, g, b, a]` control points, baked
//!   into a table with opacity correction for the step length;
//! - [`RenderSettings`] (with [`Lighting`]: lights, shading, shadows) and the JSON
//!   [`Scene`] file;
//! - [`CameraPath`]: keyframed fly-throughs (virtual endoscopy);
//! - [`bricks`]: the brick grid behind empty-space skipping;
//! - [`VolumeGeometry`]: where the volume sits in the scene's world frame;
//! - [`texels`]: how voxels are stored in a 3D texture and mapped back to `[0, 1]`;
//! - [`gpu_data`]: the uniform blocks, byte-identical to their WGSL twins.
//!
//! The GPU renderer and the CPU reference both build their frames from these types,
//! so the two cannot drift apart in anything but the kernels themselves.

pub mod bricks;
mod camera;
pub mod environment;
pub mod environment_sampling;
mod error;
mod frame;
pub mod global_light;
mod global_light_data;
pub mod gpu_data;
mod light_data;
pub mod light_map;
pub mod lighting;
mod local_histograms;
pub mod mc_iso;
pub mod multires;
pub mod occlusion;
mod occlusion_data;
mod path;
mod path_data;
pub mod path_tracing;
mod scene;
mod settings;
pub mod texels;
mod transfer;

pub use camera::{Camera, CameraBasis, Projection};
pub use environment::{EnvironmentMap, Sky};
pub use error::SceneError;
pub use frame::VolumeGeometry;
pub use global_light::GlobalLight;
pub use lighting::{
    GradientFilter, Light, Lighting, MAX_LIGHTS, MAX_SWEEP_ANGLE_DEG, Shading, ShadowMode,
    ShadowVolumeBuild,
};
pub use local_histograms::LocalHistograms;
pub use occlusion::{
    AmbientOcclusion, DynamicOcclusion, LightContribution, LocalOcclusion, Polyhedron,
};
pub use path::{CameraPath, Keyframe, PathSpace};
pub use scene::{Scene, TransferFunctionSource};
pub use settings::{
    ClipPlane, CropBox, IsoSurface, MAX_CLIP_PLANES, MAX_EXPOSURE_STOPS, MAX_ISOSURFACES,
    RenderMode, RenderSettings, ToneMap,
};
pub use transfer::{Preset, TF_TABLE_LEN, TransferFunction};
