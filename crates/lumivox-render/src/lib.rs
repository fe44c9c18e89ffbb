//! GPU volume ray casting on wgpu compute shaders.
//!
//! - [`GpuContext`] picks an adapter (a real GPU first, else the CPU; or as
//!   `LUMIVOX_ADAPTER` says) and opens a device with the features the kernels use.
//! - [`GpuVolume`] uploads a [`lumivox_volume::Volume`] to a filterable 3D texture
//!   and records its brick min–max grid ([`bricks`]) for empty-space skipping;
//!   a multiresolution volume is uploaded packed under a budget, or streamed from
//!   its brick store ([`VolumeStream`]).
//! - [`Renderer`] is long-lived: it owns the pipelines, the sampler and the baked
//!   transfer-function table, re-baked only when the TF, mode or step changes.
//! - [`RenderTarget`] is per image size: output textures, uniforms, readback.
//!
//! A frame is a small plan of passes (`passes::raycast`, `passes::display`); later
//! techniques add passes to it rather than rewriting it.

pub mod bricks;
mod context;
mod error;
mod geometry;
pub mod passes;
mod readback;
mod renderer;
mod stream;
mod target;
mod timing;
mod transfer_table;
mod volume_texture;

pub use context::{AdapterChoice, GpuContext, quiet_headless_device_select};
pub use error::RenderError;
pub use geometry::GeometryLayer;
pub use passes::occlusion::LaoProgress;
pub use renderer::{GlobalLightMaps, Renderer};
pub use stream::{StreamFrame, VolumeStream};
pub use target::{Convergence, Frame, RenderTarget};
pub use timing::PassTime;
pub use volume_texture::{GpuVolume, MultiresResidency, VolumeLayout};
/// The wgpu this crate is built on, for hosts that render alongside it.
pub use wgpu;
