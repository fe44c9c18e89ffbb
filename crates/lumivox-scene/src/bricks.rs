//! The brick grid over a volume, for empty-space skipping (tutorial, "Empty Space
//! Skipping"; Krüger & Westermann 2003).
//!
//! The volume is cut into bricks of `size³` voxels (the last ones along an axis may
//! be smaller). Brick `b` covers texture space `[b·size / N, min((b+1)·size, N) / N]`
//! per axis. A trilinear sample anywhere in it reads voxels `b·size − 1 ..= (b+1)·size`
//! (voxel `i`'s centre sits at `(i + ½) / N`), so each brick's min–max range is taken
//! over that range, clamped to the volume: the one-voxel apron. Every sample a ray
//! takes inside the brick then lies within `[min, max]`, and a brick whose range the
//! transfer function maps to zero opacity can be jumped over without changing a pixel.

/// The brick distance map is capped here (`brick_distance.wgsl`): a ray leaps over
/// at most a cube of `2·8 − 1` bricks at once.
pub const MAX_BRICK_DISTANCE: u32 = 8;

/// Voxels per brick edge when none is chosen.
pub const DEFAULT_BRICK_SIZE: u32 = 8;

/// The bricks of a `dims` volume.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct BrickLayout {
    pub dims: [u32; 3],
    /// Voxels per brick edge, 2 or more.
    pub size: u32,
    /// Bricks along x, y, z: `ceil(dims / size)`.
    pub grid: [u32; 3],
}

impl BrickLayout {
    pub fn new(dims: [u32; 3], size: u32) -> Self {
        let size = size.max(2);
        Self {
            dims,
            size,
            grid: dims.map(|d| d.div_ceil(size).max(1)),
        }
    }

    pub fn count(&self) -> usize {
        self.grid.iter().map(|&g| g as usize).product()
    }

    /// Linear index of brick `b` (x fastest).
    pub fn index(&self, b: [u32; 3]) -> usize {
        b[0] as usize
            + self.grid[0] as usize * (b[1] as usize + self.grid[1] as usize * b[2] as usize)
    }

    /// The voxels brick `b`'s min–max covers per axis, apron included: `[lo, hi]`.
    pub fn apron_range(&self, b: [u32; 3]) -> [[u32; 2]; 3] {
        std::array::from_fn(|a| {
            let lo = (b[a] * self.size).saturating_sub(1);
            let hi = ((b[a] + 1) * self.size).min(self.dims[a] - 1);
            [lo, hi]
        })
    }
}

/// The opacity prefix table of a baked TF (`brick_classify.wgsl`):
/// `P[k] = #{ j < k : α_j > 0 }` for `k = 0..=table.len()`.
pub fn opacity_prefix(table: &[[f32; 4]]) -> Vec<u32> {
    std::iter::once(0)
        .chain(table.iter().scan(0u32, |count, e| {
            *count += u32::from(e[3] > 0.0);
            Some(*count)
        }))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn prefix_counts_entries_with_opacity() {
        let e = |a| [0.0, 0.0, 0.0, a];
        assert_eq!(
            opacity_prefix(&[e(0.0), e(0.5), e(0.0), e(1e-3)]),
            vec![0, 0, 1, 1, 2]
        );
    }

    #[test]
    fn bricks_cover_the_volume_with_an_apron() {
        let l = BrickLayout::new([20, 8, 1], 8);
        assert_eq!(l.grid, [3, 1, 1]);
        assert_eq!(l.count(), 3);
        assert_eq!(l.apron_range([0, 0, 0]), [[0, 8], [0, 7], [0, 0]]);
        assert_eq!(l.apron_range([1, 0, 0])[0], [7, 16]);
        assert_eq!(l.apron_range([2, 0, 0])[0], [15, 19]);
        assert_eq!(l.index([2, 0, 0]), 2);
    }
}
