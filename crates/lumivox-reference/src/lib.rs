//! CPU twins of the lumivox kernels.
//!
//! Each function here mirrors the WGSL function of the same name, in the same order
//! and with the same loop shapes, so a difference between GPU and CPU images points
//! at one line. They take the same inputs as the GPU: the texels as uploaded
//! ([`lumivox_scene::texels::Texels`]), the TF table as baked, and the uniform block
//! ([`RaycastUniforms`]) byte for byte. Meant for small volumes and images (tests),
//! not for speed.
//!
//! | module | WGSL |
//! |---|---|
//! | [`raycast`] | `shaders/raycast.wgsl`, `common/ray.wgsl`, `common/bricks.wgsl`, `common/classify.wgsl`, `common/hash.wgsl`; `fetch_ceiling.wgsl` |
//! | [`lighting`] | `common/gradients.wgsl`, `common/shadow_rays.wgsl`, `common/light_space.wgsl`, `common/illumination.wgsl` |
//! | [`shadows`] | `shadow_volume_rays.wgsl`, `shadow_volume_sweep.wgsl`, `shadow_map.wgsl`, `deep_shadow_map.wgsl`, `gradient_volume.wgsl` |
//! | [`occlusion`] | `lao_map.wgsl`, the ambient light of `common/illumination.wgsl` |
//! | [`global_light`] | `global_light_segments.wgsl`, `global_light_svr.wgsl`, `global_light_scatter.wgsl`, `common/global_light.wgsl` |
//! | [`path_tracing`] | `shaders/pathtrace.wgsl`, `common/path_tracing.wgsl`, `shaders/brick_majorant.wgsl` |
//! | [`mc_iso`] | `shaders/mc_iso.wgsl` |
//! | [`deferred`] | `shaders/shade_deferred.wgsl`, `common/curvature.wgsl` |
//! | [`bricks`] | `shaders/brick_minmax.wgsl`, `shaders/brick_classify.wgsl` |
//! | [`display`] | `shaders/display.wgsl` |

pub mod bricks;
pub mod deferred;
pub mod display;
pub mod global_light;
pub mod lighting;
pub mod mc_iso;
pub mod occlusion;
pub mod path_tracing;
pub mod raycast;
pub mod shadows;

pub use lumivox_scene::gpu_data::RaycastUniforms;
