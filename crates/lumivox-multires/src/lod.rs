//! Transfer-function-based level-of-detail selection (Ljung et al. 2004).
//!
//! **Classification.** For the current TF (its baked table τ), a block is *empty*
//! when every table entry its value range reaches has zero opacity, *homogeneous*
//! when its coarsest level shows it with no visible error, and *varying* otherwise.
//! Empty blocks are not stored; homogeneous ones are stored at 1³.
//!
//! **Significance.** Level l of a block shows a fine voxel of value s with the value
//! of the level-l voxel that covers it. From the histogram summary ([`crate::blocks`])
//! the mean visible error of level l is estimated as
//!     ε_l = Σ_b h_b ΔE(τ(s̄_b), τ(s̄_{l,b})) / Σ_b h_b,
//! with s̄_b the bin's mean fine value and s̄_{l,b} the mean value level l shows the
//! bin's voxels with, ΔE the CIE L\*u\*v\* difference of the colours c·α
//! ([`crate::color`]).
//!
//! **Selection.** Every visible block starts at its coarsest level; then, greedily,
//! the refinement with the largest drop of total error per byte, Δ(h ε) / Δbytes,
//! over all finer levels of every block (so a level that alone gains little does not
//! hide a finer one that gains much), is applied while the budget allows.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use rayon::prelude::*;

use crate::MultiresError;
use crate::blocks::{BINS, Block, LEVELS, MultiresVolume, level_voxels};
use crate::color::{delta_e, sample_luv};

/// A coarsest level with at most this mean ΔE makes a block homogeneous.
pub const HOMOGENEOUS_DELTA_E: f32 = 0.05;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BlockClass {
    Empty,
    Homogeneous,
    Varying,
}

/// A block's class and the estimated mean ΔE of each level (ε_0 = 0).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LevelErrors {
    pub class: BlockClass,
    pub error: [f32; LEVELS],
}

/// The table's colour at s ∈ [0, 1], interpolated as the ray caster does.
pub fn tf_lookup(table: &[[f32; 4]], s: f32) -> [f32; 4] {
    let last = table.len() - 1;
    let x = s.clamp(0.0, 1.0) * last as f32;
    let i = (x as usize).min(last - 1);
    let f = x - i as f32;
    let (a, b) = (table[i], table[i + 1]);
    [0, 1, 2, 3].map(|k| a[k] + (b[k] - a[k]) * f)
}

/// Whether any table entry the range [lo, hi] reaches has opacity.
fn visible(table: &[[f32; 4]], lo: f32, hi: f32) -> bool {
    let last = table.len() - 1;
    let first = ((lo.clamp(0.0, 1.0) * last as f32) as usize).saturating_sub(1);
    let end = ((hi.clamp(0.0, 1.0) * last as f32) as usize + 2).min(last);
    table[first..=end].iter().any(|e| e[3] > 0.0)
}

/// The class and level errors of `block` under the TF table `table` (baked with
/// opacities per unit length: `TransferFunction::bake(None)`).
pub fn block_errors(block: &Block, table: &[[f32; 4]]) -> LevelErrors {
    let mut error = [0f32; LEVELS];
    if block.count == 0 || !visible(table, block.min, block.max) {
        return LevelErrors {
            class: BlockClass::Empty,
            error,
        };
    }
    let fine: [Option<[f32; 3]>; BINS] = std::array::from_fn(|b| {
        (block.histogram[b] > 0).then(|| sample_luv(tf_lookup(table, block.shown[0][b])))
    });
    for (l, err) in error.iter_mut().enumerate().skip(1) {
        let mut sum = 0.0f64;
        for (b, f) in fine.iter().enumerate() {
            if let Some(f) = f {
                let shown = sample_luv(tf_lookup(table, block.shown[l][b]));
                sum += f64::from(block.histogram[b]) * f64::from(delta_e(*f, shown));
            }
        }
        *err = (sum / f64::from(block.count)) as f32;
    }
    let class = if error[LEVELS - 1] <= HOMOGENEOUS_DELTA_E {
        BlockClass::Homogeneous
    } else {
        BlockClass::Varying
    };
    LevelErrors { class, error }
}

/// Every block's errors, in parallel.
pub fn all_errors(volume: &MultiresVolume, table: &[[f32; 4]]) -> Vec<LevelErrors> {
    volume
        .blocks
        .par_iter()
        .map(|b| block_errors(b, table))
        .collect()
}

/// The chosen level of every block (`None`: empty, not stored), what they take and
/// the error they leave.
#[derive(Debug, Clone, PartialEq)]
pub struct Selection {
    pub levels: Vec<Option<u8>>,
    pub bytes: u64,
    /// Σ over blocks of voxels × ε at the chosen level.
    pub total_error: f64,
    /// `total_error` over the voxels of visible blocks: the mean ΔE of a voxel.
    pub mean_error: f64,
    /// Bytes all visible blocks take at full resolution (the reduction's base).
    pub full_bytes: u64,
}

impl Selection {
    /// Full-resolution bytes over selected bytes (the data reduction ratio).
    pub fn reduction(&self) -> f64 {
        self.full_bytes as f64 / self.bytes.max(1) as f64
    }
}

#[derive(Debug, PartialEq)]
struct Candidate {
    gain_per_byte: f64,
    block: usize,
    from: usize,
    to: usize,
}

impl Eq for Candidate {}

impl PartialOrd for Candidate {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Candidate {
    fn cmp(&self, other: &Self) -> Ordering {
        self.gain_per_byte
            .total_cmp(&other.gain_per_byte)
            .then_with(|| other.block.cmp(&self.block))
    }
}

fn level_bytes(l: usize, bytes_per_voxel: u64) -> u64 {
    level_voxels(l) as u64 * bytes_per_voxel
}

/// The best refinement of a block now at level `from`: the finer level with the
/// largest error drop per added byte, if it drops the error at all.
fn best_refinement(
    e: &LevelErrors,
    count: u32,
    block: usize,
    from: usize,
    bytes_per_voxel: u64,
) -> Option<Candidate> {
    (0..from)
        .filter_map(|to| {
            let gain = f64::from(e.error[from] - e.error[to]) * f64::from(count);
            let cost =
                (level_bytes(to, bytes_per_voxel) - level_bytes(from, bytes_per_voxel)) as f64;
            (gain > 0.0).then_some(Candidate {
                gain_per_byte: gain / cost,
                block,
                from,
                to,
            })
        })
        .max()
}

/// Levels for every block that minimise the total error greedily under
/// `budget_bytes`, each voxel taking `bytes_per_voxel`.
pub fn select(
    volume: &MultiresVolume,
    errors: &[LevelErrors],
    budget_bytes: u64,
    bytes_per_voxel: u64,
) -> Result<Selection, MultiresError> {
    let coarsest = LEVELS - 1;
    let mut levels: Vec<Option<u8>> = errors
        .iter()
        .map(|e| (e.class != BlockClass::Empty).then_some(coarsest as u8))
        .collect();
    let visible = levels.iter().filter(|l| l.is_some()).count() as u64;
    let needed = visible * level_bytes(coarsest, bytes_per_voxel);
    if needed > budget_bytes {
        return Err(MultiresError::BudgetTooSmall {
            needed,
            budget: budget_bytes,
        });
    }
    let mut bytes = needed;
    let mut heap: BinaryHeap<Candidate> = errors
        .iter()
        .enumerate()
        .filter(|(_, e)| e.class == BlockClass::Varying)
        .filter_map(|(i, e)| {
            best_refinement(e, volume.blocks[i].count, i, coarsest, bytes_per_voxel)
        })
        .collect();
    while let Some(c) = heap.pop() {
        let extra = level_bytes(c.to, bytes_per_voxel) - level_bytes(c.from, bytes_per_voxel);
        if bytes + extra > budget_bytes {
            // A smaller step of the same block may still fit.
            let smaller = (c.to + 1..c.from)
                .filter_map(|to| {
                    let e = &errors[c.block];
                    let gain = f64::from(e.error[c.from] - e.error[to]);
                    let cost =
                        level_bytes(to, bytes_per_voxel) - level_bytes(c.from, bytes_per_voxel);
                    (gain > 0.0 && bytes + cost <= budget_bytes).then_some(Candidate {
                        gain_per_byte: gain * f64::from(volume.blocks[c.block].count) / cost as f64,
                        block: c.block,
                        from: c.from,
                        to,
                    })
                })
                .max();
            if let Some(s) = smaller {
                heap.push(s);
            }
            continue;
        }
        bytes += extra;
        levels[c.block] = Some(c.to as u8);
        if let Some(next) = best_refinement(
            &errors[c.block],
            volume.blocks[c.block].count,
            c.block,
            c.to,
            bytes_per_voxel,
        ) {
            heap.push(next);
        }
    }
    let mut total_error = 0.0;
    let mut voxels = 0u64;
    for ((l, e), b) in levels.iter().zip(errors).zip(&volume.blocks) {
        if let Some(l) = l {
            total_error += f64::from(e.error[*l as usize]) * f64::from(b.count);
            voxels += u64::from(b.count);
        }
    }
    Ok(Selection {
        levels,
        bytes,
        total_error,
        mean_error: total_error / voxels.max(1) as f64,
        full_bytes: visible * level_bytes(0, bytes_per_voxel),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use lumivox_scene::TransferFunction;
    use lumivox_volume::{ValueRange, Volume, VoxelData};

    /// Smooth structures (spheres of varying density) over empty space.
    fn test_volume(n: u32) -> Volume {
        let mut data = Vec::with_capacity((n * n * n) as usize);
        for z in 0..n {
            for y in 0..n {
                for x in 0..n {
                    let p = [x, y, z].map(|v| v as f32 / n as f32);
                    let r =
                        ((p[0] - 0.5).powi(2) + (p[1] - 0.5).powi(2) + (p[2] - 0.5).powi(2)).sqrt();
                    let wave = (p[0] * 40.0).sin() * (p[1] * 31.0).cos();
                    let v = if r < 0.35 {
                        120.0 + 100.0 * wave * (0.35 - r) / 0.35
                    } else {
                        0.0
                    };
                    data.push(v.clamp(0.0, 255.0) as u8);
                }
            }
        }
        Volume::new([n, n, n], VoxelData::U8(data)).unwrap()
    }

    fn ramp() -> Vec<[f32; 4]> {
        TransferFunction {
            name: None,
            points: vec![
                [0.0, 0.0, 0.0, 0.0, 0.0],
                [0.2, 0.2, 0.4, 1.0, 0.0],
                [0.5, 1.0, 0.6, 0.2, 0.6],
                [1.0, 1.0, 1.0, 1.0, 1.0],
            ],
            opacity_unit_voxels: 1.0,
            emission: Vec::new(),
        }
        .bake(None)
    }

    #[test]
    fn blocks_are_classified_by_the_transfer_function() {
        let m = MultiresVolume::build(&test_volume(64), ValueRange::Default, &|_, _| {}).unwrap();
        let errors = all_errors(&m, &ramp());
        let count = |c| errors.iter().filter(|e| e.class == c).count();
        // Corners of the cube hold no sphere: empty; its inside varies.
        assert!(count(BlockClass::Empty) > 0, "{errors:?}");
        assert!(count(BlockClass::Varying) > 0);
        for e in &errors {
            assert_eq!(e.error[0], 0.0);
        }
        // A TF that is transparent everywhere empties every block.
        let clear = vec![[1.0, 1.0, 1.0, 0.0]; 1024];
        assert!(
            all_errors(&m, &clear)
                .iter()
                .all(|e| e.class == BlockClass::Empty)
        );
        // A constant block is homogeneous.
        let flat = Volume::new([16, 16, 16], VoxelData::U8(vec![200; 4096])).unwrap();
        let f = MultiresVolume::build(&flat, ValueRange::Default, &|_, _| {}).unwrap();
        assert_eq!(all_errors(&f, &ramp())[0].class, BlockClass::Homogeneous);
    }

    #[test]
    fn the_estimate_follows_the_exact_error_of_each_level() {
        let m = MultiresVolume::build(&test_volume(48), ValueRange::Default, &|_, _| {}).unwrap();
        let table = ramp();
        let (mut est, mut exact) = ([0f64; LEVELS], [0f64; LEVELS]);
        for block in &m.blocks {
            let e = block_errors(block, &table);
            for l in 1..LEVELS {
                est[l] += f64::from(e.error[l]) * f64::from(block.count);
                // Exact: every voxel against the level-l voxel that covers it.
                let mut sum = 0.0;
                for z in 0..16u32 {
                    for y in 0..16u32 {
                        for x in 0..16u32 {
                            let fine = sample_luv(tf_lookup(&table, block.value(0, x, y, z)));
                            let shown = sample_luv(tf_lookup(
                                &table,
                                block.value(l, x >> l, y >> l, z >> l),
                            ));
                            sum += f64::from(delta_e(fine, shown));
                        }
                    }
                }
                exact[l] += sum;
            }
        }
        for l in 1..LEVELS {
            let ratio = est[l] / exact[l];
            eprintln!(
                "level {l}: estimated {:.0}, exact {:.0} (ratio {ratio:.2})",
                est[l], exact[l]
            );
            // The summary averages within bins, so it under-counts slightly
            // (measured 0.85–1.00 on this volume).
            assert!((0.75..=1.05).contains(&ratio), "level {l}: {ratio}");
        }
        assert!(exact[1] < exact[2] && exact[2] < exact[3] && exact[3] < exact[4]);
    }

    #[test]
    fn the_selection_fits_the_budget_and_its_error_grows_as_the_budget_shrinks() {
        let m = MultiresVolume::build(&test_volume(64), ValueRange::Default, &|_, _| {}).unwrap();
        let errors = all_errors(&m, &ramp());
        let unlimited = select(&m, &errors, u64::MAX, 1).unwrap();
        assert_eq!(unlimited.total_error, 0.0);
        assert_eq!(
            unlimited.bytes,
            unlimited.full_bytes - {
                // Homogeneous blocks stay at 1³.
                let h = errors
                    .iter()
                    .filter(|e| e.class == BlockClass::Homogeneous)
                    .count() as u64;
                h * (4096 - 1)
            }
        );
        // Shrinking budgets: the error grows, never falls.
        let mut last = 0.0f64;
        for divisor in [1u64, 2, 4, 8, 16, 64, 256] {
            let budget = unlimited.full_bytes / divisor;
            let s = select(&m, &errors, budget, 1).unwrap();
            eprintln!(
                "budget {budget}: {} bytes, reduction {:.1}:1, mean ΔE {:.3}",
                s.bytes,
                s.reduction(),
                s.mean_error
            );
            assert!(s.bytes <= budget);
            assert!(s.mean_error + 1e-9 >= last, "{} after {last}", s.mean_error);
            last = s.mean_error;
        }
        assert!(last > 0.0);
        let e = select(&m, &errors, 1, 1).unwrap_err();
        assert!(e.to_string().contains("raise the budget"), "{e}");
    }
}
