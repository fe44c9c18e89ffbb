//! The CPU side of a lumivox volume: a regular grid of scalars with its geometry.
//!
//! A [`Volume`] holds `dims` voxels of one [`VoxelType`], stored X fastest, and a
//! `world_from_voxel` matrix that maps a voxel *index* (the centre of voxel `i` sits
//! at index coordinate `i`) to world space, e.g. the scanner's RAS or LPS millimetres.
//! Spacing, origin and direction are read back from that one matrix, so they can
//! never disagree with it.
//!
//! Scalars reach the renderer *normalised*: `s = (v - lo) / (hi - lo)` over a chosen
//! [`ValueRange`]. By default that is the voxel type's range for integers and the
//! data's min/max for floats; percentiles (`auto`) and CT windows in HU are there too.
//!
//! Loaders ([`load`]) check every size a header claims against the file before they
//! allocate, and return a typed [`VolumeError`] naming the file, never a panic.
//! This crate has no GPU code.

mod error;
pub mod fuzzing;
pub mod load;
pub mod progress;
mod range;
mod stats;
pub mod synthetic;
mod volume;
pub mod write;

pub use error::VolumeError;
pub use load::{Format, LoadOptions, RawSidecar, load, load_bytes, load_with};
pub use range::{CtWindow, ValueRange, ValueSummary};
pub use stats::{Histogram, ValueStats};
pub use volume::{Volume, VolumeKind, VoxelData, VoxelType};
pub use write::save;
