//! Local histograms for dynamic ambient occlusion (Ropinski, Meyer-Spradow,
//! Diepenbrock, Mensmann & Hinrichs 2008; tutorial, "Dynamic Ambient Occlusion").
//!
//! Once per volume, TF-independent:
//! 1. **Packed bins** by iterative splitting: from one bin over `[0, 1]`, the bin
//!    with the most mass is split at its mass median until there are j. The mass of
//!    a fine (1/256) bin of the global histogram is ln(1 + count), so that values
//!    present anywhere get bins, not just the air that fills most of a CT.
//! 2. **Local histograms**: at every `grid_step`-th voxel x, the fraction of the
//!    samples of a sphere of radius r (round in world units, samples `grid_step`
//!    voxels apart, the nearest voxel's value) in each packed bin,
//!    `LH_b(x) = #{x' ∈ S(x) : f(x') ∈ b} / #S`. Samples outside the volume are in
//!    no bin (empty space).
//! 3. **Clustering**: identical histograms are merged, then k-means (seeded by
//!    farthest points, weighted by multiplicity) reduces them to C representative
//!    histograms; each point keeps its cluster's id.
//!
//! On a TF change only [`LocalHistograms::environment`] runs: per cluster c,
//! `E_env(c) = Σ_b LH_b(c) · (τ_rgb(b) τ_α(b), τ_α(b))` with τ(b) the TF's mean over
//! bin b, C × j multiply-adds instead of a pass over the volume. The ray caster
//! interpolates E_env between the 8 nearest points; its α is the occlusion O_env.

use glam::Vec3;
use lumivox_volume::{ValueRange, Volume};

use crate::occlusion::DynamicOcclusion;
use crate::{SceneError, TransferFunction};

/// Fine bins of the global histogram the packed bins are cut from.
const FINE_BINS: usize = 256;
/// Lloyd iterations of the clustering.
const KMEANS_ITERATIONS: usize = 6;

/// Clustered local histograms of a volume (see the module header).
#[derive(Debug, Clone, PartialEq)]
pub struct LocalHistograms {
    /// What they were computed with (bias and colour bleeding do not matter).
    pub settings: DynamicOcclusion,
    pub value_range: ValueRange,
    /// Histogram points along x, y, z (`ceil(dims / grid_step)`).
    pub grid_dims: [u32; 3],
    /// j + 1 increasing normalised values, 0 first and 1 last.
    pub bin_edges: Vec<f32>,
    /// Each point's cluster, x fastest.
    pub cluster_of: Vec<u32>,
    /// Each cluster's histogram, j fractions after another.
    pub clusters: Vec<f32>,
}

/// The packed histogram of every point before clustering, for checking the
/// clustering's error.
#[derive(Debug, Clone)]
pub struct ExactHistograms {
    pub histograms: Vec<f32>,
}

/// The bins' edges by iterative splitting of the fine histogram `counts`.
pub fn packed_bin_edges(counts: &[u64], bins: usize) -> Vec<f32> {
    let mass: Vec<f64> = counts.iter().map(|&c| (1.0 + c as f64).ln()).collect();
    let mut ranges = vec![(0usize, counts.len())];
    while ranges.len() < bins {
        let heaviest = ranges
            .iter()
            .enumerate()
            .filter(|(_, r)| r.1 - r.0 >= 2)
            .max_by(|a, b| {
                let m = |r: &(usize, usize)| mass[r.0..r.1].iter().sum::<f64>();
                m(a.1).total_cmp(&m(b.1)).then(b.0.cmp(&a.0))
            })
            .map(|(i, _)| i);
        let Some(i) = heaviest else { break };
        let (a, b) = ranges[i];
        let half = mass[a..b].iter().sum::<f64>() / 2.0;
        let mut acc = 0.0;
        let mut cut = a + 1;
        for (k, m) in mass.iter().enumerate().take(b - 1).skip(a) {
            acc += m;
            cut = k + 1;
            if acc >= half {
                break;
            }
        }
        ranges[i] = (a, cut);
        ranges.insert(i + 1, (cut, b));
    }
    let mut edges: Vec<f32> = ranges
        .iter()
        .map(|r| r.0 as f32 / counts.len() as f32)
        .collect();
    edges.push(1.0);
    edges
}

fn squared_distance(a: &[f32], b: &[f32]) -> f32 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum()
}

/// The nearest of `centroids` (j values each) to `h`.
fn nearest(h: &[f32], centroids: &[f32], j: usize) -> usize {
    centroids
        .chunks_exact(j)
        .enumerate()
        .map(|(c, centroid)| (c, squared_distance(h, centroid)))
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map_or(0, |(c, _)| c)
}

/// Runs `f(i)` for i in `0..n` on all cores, results in order.
fn parallel_map<T: Send>(n: usize, f: impl Fn(usize) -> T + Sync) -> Vec<T> {
    let threads = std::thread::available_parallelism()
        .map_or(1, |t| t.get())
        .min(16);
    let chunk = n.div_ceil(threads).max(1);
    let f = &f;
    std::thread::scope(|s| {
        let handles: Vec<_> = (0..n)
            .step_by(chunk)
            .map(|start| {
                s.spawn(move || (start..(start + chunk).min(n)).map(f).collect::<Vec<T>>())
            })
            .collect();
        handles
            .into_iter()
            .flat_map(|h| h.join().expect("a clustering thread"))
            .collect()
    })
}

/// Weighted k-means of `points` (j values each, `weights` per point) into at most
/// `k` centroids: seeded by farthest points from the heaviest point, then Lloyd.
/// Returns the centroids and each point's centroid.
pub fn cluster(points: &[f32], weights: &[u64], j: usize, k: usize) -> (Vec<f32>, Vec<u32>) {
    let n = weights.len();
    if n <= k {
        return (points.to_vec(), (0..n as u32).collect());
    }
    let point = |i: usize| &points[i * j..(i + 1) * j];
    let heaviest = (0..n)
        .max_by_key(|&i| (weights[i], std::cmp::Reverse(i)))
        .unwrap_or(0);
    let mut centroids = point(heaviest).to_vec();
    let mut nearest_d: Vec<f32> = (0..n)
        .map(|i| squared_distance(point(i), point(heaviest)))
        .collect();
    while centroids.len() / j < k {
        let far = (0..n)
            .max_by(|&a, &b| nearest_d[a].total_cmp(&nearest_d[b]).then(b.cmp(&a)))
            .unwrap_or(0);
        if nearest_d[far] <= 0.0 {
            break;
        }
        centroids.extend_from_slice(point(far));
        for (i, d) in nearest_d.iter_mut().enumerate() {
            *d = d.min(squared_distance(point(i), point(far)));
        }
    }
    let count = centroids.len() / j;
    let mut assignment = vec![0u32; n];
    for _ in 0..KMEANS_ITERATIONS {
        assignment = parallel_map(n, |i| nearest(point(i), &centroids, j) as u32);
        let mut sums = vec![0f64; count * j];
        let mut mass = vec![0f64; count];
        for (i, &c) in assignment.iter().enumerate() {
            let w = weights[i] as f64;
            mass[c as usize] += w;
            for (s, v) in sums[c as usize * j..(c as usize + 1) * j]
                .iter_mut()
                .zip(point(i))
            {
                *s += w * f64::from(*v);
            }
        }
        for c in 0..count {
            if mass[c] > 0.0 {
                for b in 0..j {
                    centroids[c * j + b] = (sums[c * j + b] / mass[c]) as f32;
                }
            }
        }
    }
    assignment = parallel_map(n, |i| nearest(point(i), &centroids, j) as u32);
    (centroids, assignment)
}

impl LocalHistograms {
    /// Computes the clustered histograms of `volume` normalised by `value_range`.
    pub fn compute(
        volume: &Volume,
        value_range: ValueRange,
        settings: &DynamicOcclusion,
    ) -> Result<Self, SceneError> {
        Self::compute_with_exact(volume, value_range, settings).map(|(h, _)| h)
    }

    /// [`LocalHistograms::compute`], also returning every point's histogram before
    /// clustering.
    pub fn compute_with_exact(
        volume: &Volume,
        value_range: ValueRange,
        settings: &DynamicOcclusion,
    ) -> Result<(Self, ExactHistograms), SceneError> {
        settings.validate()?;
        let dims = volume.dims();
        let half_step = (settings.grid_step - 1) / 2;
        if dims.iter().any(|&n| n <= half_step) {
            return Err(SceneError::Settings(format!(
                "dao grid_step {} is too large for a volume of {dims:?} voxels; lower it",
                settings.grid_step
            )));
        }
        let [lo, hi] = volume.normalization_range(value_range);
        let span = if hi > lo { hi - lo } else { 1.0 };
        let [nx, ny, nz] = dims.map(|n| n as usize);
        let normalised: Vec<f32> = (0..nx * ny * nz)
            .map(|i| {
                let (x, y, z) = (i % nx, (i / nx) % ny, i / (nx * ny));
                let v = volume.get(x as u32, y as u32, z as u32);
                (((v - lo) / span) as f32).clamp(0.0, 1.0)
            })
            .collect();
        let fine = |s: f32| ((s * FINE_BINS as f32) as usize).min(FINE_BINS - 1);
        let mut counts = vec![0u64; FINE_BINS];
        for &s in &normalised {
            counts[fine(s)] += 1;
        }
        let j = settings.bins as usize;
        let bin_edges = packed_bin_edges(&counts, j);
        let j = bin_edges.len() - 1;
        let mut packed_of_fine = vec![0usize; FINE_BINS];
        for (f, p) in packed_of_fine.iter_mut().enumerate() {
            let v = f as f32 / FINE_BINS as f32;
            *p = bin_edges[1..]
                .iter()
                .take_while(|&&e| e <= v)
                .count()
                .min(j - 1);
        }
        // The sphere's offsets, `grid_step` voxels apart, within r in world units.
        let spacing: Vec3 = volume.spacing();
        let finest = spacing.min_element().max(f32::MIN_POSITIVE);
        let radius_world = settings.radius_voxels * finest;
        let step = settings.grid_step as i64;
        let reach = (radius_world / spacing).ceil();
        let mut offsets = Vec::new();
        let r = |a: f32| (a / step as f32).ceil() as i64;
        for k in -r(reach.z)..=r(reach.z) {
            for jj in -r(reach.y)..=r(reach.y) {
                for i in -r(reach.x)..=r(reach.x) {
                    let d = [i * step, jj * step, k * step];
                    let world = Vec3::new(d[0] as f32, d[1] as f32, d[2] as f32) * spacing;
                    if world.length() <= radius_world {
                        offsets.push(d);
                    }
                }
            }
        }
        let grid_dims = dims.map(|n| n.div_ceil(settings.grid_step));
        let [gx, gy, gz] = grid_dims.map(|n| n as usize);
        let total = offsets.len() as f32;
        let half = (step - 1) / 2;
        let histograms: Vec<Vec<f32>> = parallel_map(gz, |z| {
            let mut out = vec![0f32; gx * gy * j];
            let mut h = vec![0u32; j];
            for y in 0..gy {
                for x in 0..gx {
                    h.fill(0);
                    let c = [
                        (x as i64) * step + half,
                        (y as i64) * step + half,
                        (z as i64) * step + half,
                    ];
                    for d in &offsets {
                        let p = [c[0] + d[0], c[1] + d[1], c[2] + d[2]];
                        if p.iter()
                            .zip(&dims)
                            .any(|(&q, &n)| q < 0 || q >= i64::from(n))
                        {
                            continue;
                        }
                        let voxel = p[0] as usize + nx * (p[1] as usize + ny * p[2] as usize);
                        h[packed_of_fine[fine(normalised[voxel])]] += 1;
                    }
                    let at = (y * gx + x) * j;
                    for b in 0..j {
                        out[at + b] = h[b] as f32 / total;
                    }
                }
            }
            out
        });
        let exact: Vec<f32> = histograms.into_iter().flatten().collect();
        // Merge identical histograms, then cluster the distinct ones.
        let mut index: std::collections::HashMap<Vec<u32>, usize> = Default::default();
        let mut distinct = Vec::new();
        let mut weights = Vec::new();
        let mut distinct_of = Vec::with_capacity(gx * gy * gz);
        for h in exact.chunks_exact(j) {
            let key: Vec<u32> = h.iter().map(|v| v.to_bits()).collect();
            let next = weights.len();
            let id = *index.entry(key).or_insert_with(|| {
                distinct.extend_from_slice(h);
                weights.push(0u64);
                next
            });
            weights[id] += 1;
            distinct_of.push(id);
        }
        let (clusters, assignment) = cluster(&distinct, &weights, j, settings.clusters as usize);
        let cluster_of = distinct_of.iter().map(|&d| assignment[d]).collect();
        Ok((
            Self {
                settings: *settings,
                value_range,
                grid_dims,
                bin_edges,
                cluster_of,
                clusters,
            },
            ExactHistograms { histograms: exact },
        ))
    }

    pub fn bins(&self) -> usize {
        self.bin_edges.len() - 1
    }

    pub fn cluster_count(&self) -> usize {
        self.clusters.len() / self.bins()
    }

    /// Whether these histograms serve a frame with `settings` (bias and colour
    /// bleeding aside) and `value_range`.
    pub fn matches(&self, settings: &DynamicOcclusion, value_range: ValueRange) -> bool {
        let strip = |s: &DynamicOcclusion| DynamicOcclusion {
            bias: 0.0,
            color_bleeding: 0.0,
            ..*s
        };
        strip(&self.settings) == strip(settings) && self.value_range == value_range
    }

    /// Per packed bin, the TF's mean `(c α, α)` over the bin's values (α per opacity
    /// unit, not corrected for a step).
    pub fn bin_classes(&self, tf: &TransferFunction) -> Vec<[f32; 4]> {
        const SAMPLES: usize = 8;
        self.bin_edges
            .windows(2)
            .map(|e| {
                let mut sum = [0f32; 4];
                for k in 0..SAMPLES {
                    let v = e[0] + (e[1] - e[0]) * (k as f32 + 0.5) / SAMPLES as f32;
                    let [r, g, b, a] = tf.eval(v);
                    let a = a.clamp(0.0, 1.0);
                    for (s, x) in sum.iter_mut().zip([r * a, g * a, b * a, a]) {
                        *s += x / SAMPLES as f32;
                    }
                }
                sum
            })
            .collect()
    }

    /// `E_env` of histograms (j values each) for `tf`: per histogram
    /// `Σ_b LH_b (τ_rgb(b) τ_α(b), τ_α(b))`.
    pub fn environment_of(histograms: &[f32], classes: &[[f32; 4]]) -> Vec<[f32; 4]> {
        let j = classes.len();
        histograms
            .chunks_exact(j)
            .map(|h| {
                let mut e = [0f32; 4];
                for (w, class) in h.iter().zip(classes) {
                    for c in 0..4 {
                        e[c] += w * class[c];
                    }
                }
                e
            })
            .collect()
    }

    /// Every cluster's environment for `tf`: what a TF change recomputes.
    pub fn environment(&self, tf: &TransferFunction) -> Vec<[f32; 4]> {
        Self::environment_of(&self.clusters, &self.bin_classes(tf))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use lumivox_volume::VoxelData;

    #[test]
    fn iterative_splitting_follows_the_mass() {
        let mut counts = vec![0u64; 256];
        counts[10] = 1_000_000;
        counts[200..210].fill(50);
        let edges = packed_bin_edges(&counts, 8);
        assert_eq!(edges.len(), 9);
        assert_eq!((edges[0], edges[8]), (0.0, 1.0));
        assert!(edges.windows(2).all(|w| w[0] < w[1]), "{edges:?}");
        // The values present get bins of their own: one edge isolates each cluster.
        assert!(
            edges
                .iter()
                .any(|&e| (10.0 / 256.0..=11.0 / 256.0).contains(&e))
        );
        assert!(
            edges
                .iter()
                .filter(|&&e| e > 190.0 / 256.0 && e < 215.0 / 256.0)
                .count()
                >= 2
        );
    }

    #[test]
    fn kmeans_keeps_distinct_points_and_merges_near_ones() {
        let points = [0.0, 1.0, 0.01, 0.99, 1.0, 0.0, 0.98, 0.02];
        let weights = [1, 1, 1, 1];
        let (c, a) = cluster(&points, &weights, 2, 2);
        assert_eq!(c.len(), 4);
        assert_eq!(a[0], a[1]);
        assert_eq!(a[2], a[3]);
        assert_ne!(a[0], a[2]);
        let (c, a) = cluster(&points, &weights, 2, 8);
        assert_eq!((c.len(), a), (8, vec![0, 1, 2, 3]));
    }

    #[test]
    fn histograms_count_the_sphere_and_a_tf_change_needs_no_volume() {
        // Left half 1, right half 0: points on the left see mostly 1s.
        let n = 16u32;
        let data: Vec<f32> = (0..n * n * n)
            .map(|i| if i % n < n / 2 { 1.0 } else { 0.0 })
            .collect();
        let volume = Volume::new([n; 3], VoxelData::F32(data)).unwrap();
        let settings = DynamicOcclusion {
            radius_voxels: 3.0,
            grid_step: 1,
            bins: 4,
            clusters: 8,
            ..Default::default()
        };
        let (h, exact) =
            LocalHistograms::compute_with_exact(&volume, ValueRange::Data, &settings).unwrap();
        assert_eq!(h.grid_dims, [n; 3]);
        assert!(h.cluster_count() <= 8);
        let j = h.bins();
        for hist in exact.histograms.chunks_exact(j) {
            let sum: f32 = hist.iter().sum();
            assert!(sum <= 1.0 + 1e-5 && sum > 0.1, "{sum}");
        }
        let opaque_ones = TransferFunction {
            name: None,
            points: vec![
                [0.0, 1.0, 1.0, 1.0, 0.0],
                [0.9, 1.0, 1.0, 1.0, 0.0],
                [1.0, 1.0, 1.0, 1.0, 1.0],
            ],
            opacity_unit_voxels: 1.0,
            emission: Vec::new(),
        };
        let env = h.environment(&opaque_ones);
        let at = |x: u32| {
            env[h.cluster_of[((n / 2) * n + n / 2) as usize * n as usize + x as usize] as usize][3]
        };
        // Deep in the 1s, at the border, deep in the 0s (inside the volume's middle).
        assert!(
            at(1) > 0.55 && at(n / 2 - 1) > at(n / 2) && at(n - 2) < 0.05,
            "{} {} {}",
            at(1),
            at(n / 2),
            at(n - 2)
        );
        assert!(h.matches(
            &DynamicOcclusion {
                bias: 0.5,
                ..settings
            },
            ValueRange::Data
        ));
        assert!(!h.matches(
            &DynamicOcclusion {
                radius_voxels: 4.0,
                ..settings
            },
            ValueRange::Data
        ));
    }
}
