//! Deterministic procedural volumes for benchmarks and tests.

use glam::Vec3;

use crate::{Volume, VoxelData};

/// An `n³` u8 volume: a ball whose density falls off from the centre, modulated by
/// sinusoidal lobes. Smooth, not empty, and the same on every machine.
pub fn lobed_ball(n: u32) -> Volume {
    let n = n.max(1);
    let mut data = Vec::with_capacity((n as usize).pow(3));
    let inv = 1.0 / n as f32;
    for z in 0..n {
        for y in 0..n {
            for x in 0..n {
                let p = Vec3::new(x as f32 + 0.5, y as f32 + 0.5, z as f32 + 0.5) * inv * 2.0 - 1.0;
                let lobes = (p.x * 9.0).sin() * (p.y * 7.0).sin() * (p.z * 5.0).sin();
                let v = (1.0 - p.length()).max(0.0) * (0.6 + 0.4 * lobes);
                data.push((v.clamp(0.0, 1.0) * 255.0) as u8);
            }
        }
    }
    Volume::new([n, n, n], VoxelData::U8(data)).expect("dims are valid")
}

/// The normalised value at voxel (x, y, z) of `lumivox generate`'s volume of
/// `dims` voxels: nested shells 3 voxels thick every 24 voxels inside an
/// ellipsoid, crossed by a lattice of rods 2 voxels wide every 40 voxels, over a
/// faint sinusoidal medium. Detail a few voxels wide at every size, the same on
/// every machine, computed per voxel without holding the volume.
pub fn fine_detail(dims: [u32; 3], x: u32, y: u32, z: u32) -> f64 {
    let v = [x, y, z].map(|c| f64::from(c) + 0.5);
    // Position in the ellipsoid inscribed in the box, in [−1, 1].
    let p = [0, 1, 2].map(|a| 2.0 * v[a] / f64::from(dims[a]) - 1.0);
    let r = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
    if r >= 1.0 {
        return 0.0;
    }
    // Distance from the centre in voxels of the shortest axis, for the shells.
    let scale = f64::from(*dims.iter().min().expect("three axes")) / 2.0;
    let shell_phase = (r * scale / 24.0).fract() * 24.0;
    let shell = if shell_phase < 3.0 { 1.0 } else { 0.0 };
    let rod = |c: f64| ((c / 40.0).fract() * 40.0) < 2.0;
    let rods = [(0, 1), (1, 2), (0, 2)]
        .iter()
        .filter(|(a, b)| rod(v[*a]) && rod(v[*b]))
        .count() as f64;
    let medium = 0.12 + 0.06 * (v[0] * 0.21).sin() * (v[1] * 0.17).sin() * (v[2] * 0.13).sin();
    (medium + 0.5 * shell + 0.35 * rods.min(1.0)).min(1.0)
}
