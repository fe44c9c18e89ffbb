//! The scene's world frame and the texture frame of a volume.
//!
//! Texture space is the unit cube `[0, 1]³` a 3D texture is sampled in; voxel
//! `i`'s centre sits at `(i + ½) / N`, so `voxel = tex · N − ½`.
//!
//! Scene space is the volume's own world space (`world_from_voxel`: spacing,
//! direction and origin) re-centred and scaled: the centre of the volume's
//! world-space bounding box goes to the origin and its largest extent becomes 1.
//! An axis-aligned volume thus fills `[−e/2, e/2]` with `e = extent / max(extent)`,
//! and spacing and orientation are kept.
//!
//! `scene_from_tex = scene_from_world · world_from_voxel · voxel_from_tex`.
//!
//! Ray steps and a TF's opacity unit are counted in *voxels*, the unit being the
//! smallest voxel side in the world (as in VTK and most ray casters): a step of ½
//! voxel is the same world distance whichever way a ray runs through an anisotropic
//! volume, so the same material is equally dense in every direction.
//! `voxels_from_tex` maps a texture-space displacement to that unit.

use glam::{Mat3, Mat4, Vec3};
use lumivox_volume::Volume;

/// Where a volume's texture cube sits in the scene.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VolumeGeometry {
    pub dims: [u32; 3],
    pub scene_from_tex: Mat4,
    /// `scene_from_world`, to place world-space things (e.g. landmarks) in the scene.
    pub scene_from_world: Mat4,
}

impl VolumeGeometry {
    pub fn of(volume: &Volume) -> Self {
        Self::new(volume.dims(), volume.world_from_voxel())
    }

    pub fn new(dims: [u32; 3], world_from_voxel: Mat4) -> Self {
        let n = Vec3::new(dims[0] as f32, dims[1] as f32, dims[2] as f32);
        let voxel_from_tex = Mat4::from_translation(Vec3::splat(-0.5)) * Mat4::from_scale(n);
        let world_from_tex = world_from_voxel * voxel_from_tex;
        let (mut lo, mut hi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
        for corner in 0..8u32 {
            let c = Vec3::new(
                (corner & 1) as f32,
                ((corner >> 1) & 1) as f32,
                ((corner >> 2) & 1) as f32,
            );
            let p = world_from_tex.transform_point3(c);
            lo = lo.min(p);
            hi = hi.max(p);
        }
        let largest = (hi - lo).max_element().max(f32::MIN_POSITIVE);
        let scene_from_world =
            Mat4::from_scale(Vec3::splat(1.0 / largest)) * Mat4::from_translation(-(lo + hi) / 2.0);
        Self {
            dims,
            scene_from_tex: scene_from_world * world_from_tex,
            scene_from_world,
        }
    }

    pub fn tex_from_scene(&self) -> Mat4 {
        self.scene_from_tex.inverse()
    }

    pub fn world_from_tex(&self) -> Mat4 {
        self.scene_from_world.inverse() * self.scene_from_tex
    }

    /// Scene units per voxel along the finest axis: the smallest voxel side.
    pub fn finest_spacing(&self) -> f32 {
        (0..3)
            .map(|i| self.scene_from_tex.col(i).truncate().length() / self.dims[i].max(1) as f32)
            .fold(f32::INFINITY, f32::min)
    }

    /// The linear map from texture-space displacements to scene space in units of
    /// the smallest voxel side: `|voxels_from_tex · d|` is `d`'s length in voxels.
    /// Texture axis k maps to its scene direction times `dims[k] · side_k / finest`;
    /// sides equal to f32 precision count as equal, so that isotropic voxels measure
    /// exactly voxel index space (`diag(dims)`, up to rotation).
    pub fn voxels_from_tex(&self) -> Mat3 {
        let finest = self.finest_spacing().max(f32::MIN_POSITIVE);
        let [x, y, z] = [0, 1, 2].map(|k| {
            let column = self.scene_from_tex.col(k).truncate();
            let n = self.dims[k].max(1) as f32;
            let ratio = column.length() / n / finest;
            let ratio = if (ratio - 1.0).abs() < 1e-5 {
                1.0
            } else {
                ratio
            };
            column.normalize_or_zero() * (n * ratio)
        });
        Mat3::from_cols(x, y, z)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use lumivox_volume::VoxelData;

    #[test]
    fn axis_aligned_volume_is_centred_with_largest_extent_one() {
        let v = Volume::new([4, 2, 2], VoxelData::U8(vec![0; 16]))
            .unwrap()
            .with_spacing(Vec3::new(1.0, 1.0, 4.0))
            .unwrap();
        let g = VolumeGeometry::of(&v);
        // extent (4, 2, 8): z is largest.
        let lo = g.scene_from_tex.transform_point3(Vec3::ZERO);
        let hi = g.scene_from_tex.transform_point3(Vec3::ONE);
        assert!(
            (lo - Vec3::new(-0.25, -0.125, -0.5)).length() < 1e-6,
            "{lo}"
        );
        assert!((hi - Vec3::new(0.25, 0.125, 0.5)).length() < 1e-6, "{hi}");
        // voxel (0,0,0)'s centre is at tex (1/8, 1/4, 1/4).
        let c = g
            .scene_from_tex
            .transform_point3(Vec3::new(0.125, 0.25, 0.25));
        assert!(
            (c - Vec3::new(-0.1875, -0.0625, -0.25)).length() < 1e-6,
            "{c}"
        );
    }

    #[test]
    fn voxels_measure_the_same_world_length_along_every_axis() {
        // 1 × 1 × 4 mm voxels: one voxel is 1 mm whichever way.
        let v = Volume::new([4, 2, 2], VoxelData::U8(vec![0; 16]))
            .unwrap()
            .with_spacing(Vec3::new(1.0, 1.0, 4.0))
            .unwrap();
        let g = VolumeGeometry::of(&v);
        let m = g.voxels_from_tex();
        // Across the box: 4 voxels along x, 2 along y, 2 · 4 = 8 along z.
        assert!(((m * Vec3::X).length() - 4.0).abs() < 1e-5);
        assert!(((m * Vec3::Y).length() - 2.0).abs() < 1e-5);
        assert!(((m * Vec3::Z).length() - 8.0).abs() < 1e-5);
        // An isotropic volume counts index-space voxels.
        let iso = VolumeGeometry::of(&Volume::new([4, 2, 2], VoxelData::U8(vec![0; 16])).unwrap());
        let d = Vec3::new(0.3, -0.2, 0.5);
        let index_space = (d * Vec3::new(4.0, 2.0, 2.0)).length();
        assert!(((iso.voxels_from_tex() * d).length() - index_space).abs() < 1e-5);
    }
}
