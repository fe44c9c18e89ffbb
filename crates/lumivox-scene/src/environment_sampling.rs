//! Importance sampling of an environment map, for the path tracer's next-event
//! estimation of the environment (Pharr, Jakob & Humphreys, *Physically Based
//! Rendering*, "Piecewise-Constant 2D Distributions").
//!
//! The sphere is cut into a grid of G_w × G_h cells, equal steps of longitude φ and
//! polar angle θ. Cell (c, r) gets the weight w = Ω · max(L̄, ε L̄_all): its solid
//! angle Ω = (2π / G_w)(cos θ_r − cos θ_{r+1}) times the mean luminance L̄ of the
//! map's texels in it, floored at a small share ε of the whole map's mean so that no
//! direction is impossible. Sampling draws a row from the marginal CDF of the row
//! sums, a cell from that row's conditional CDF, and then a direction uniformly in
//! the cell's solid angle (φ uniform, cos θ uniform), so the density is
//!     p(ω) = P(row) · P(cell | row) / Ω_cell.
//! The map itself is still looked up bilinearly: the grid only shapes the density,
//! and any density that is positive everywhere keeps the estimate unbiased.
//! Twin of `sample_environment` and `environment_pdf` in `shaders/common/path_tracing.wgsl`.

use glam::{Vec2, Vec3};

use crate::environment::EnvironmentMap;

/// Most cells of the grid on a side (fewer for smaller maps).
pub const IMPORTANCE_GRID: [u32; 2] = [256, 128];
/// ε: the least weight of a cell, as a share of the map's mean luminance.
pub const IMPORTANCE_FLOOR: f32 = 0.01;

/// The marginal and conditional CDFs of a map's cells.
#[derive(Debug, Clone, PartialEq)]
pub struct EnvironmentImportance {
    pub width: u32,
    pub height: u32,
    /// `height + 1` values from 0 to 1: the rows' cumulative probability.
    pub row_cdf: Vec<f32>,
    /// `width + 1` values per row, from 0 to 1: the cells' cumulative probability
    /// within the row.
    pub column_cdf: Vec<f32>,
}

fn luminance(c: [f32; 3]) -> f32 {
    0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2]
}

/// The first index i in [lo, hi) with cdf[i + 1] > x (cdf[lo] ≤ x < 1).
fn find_interval(cdf: &[f32], lo: usize, hi: usize, x: f32) -> usize {
    let (mut first, mut count) = (lo, hi - lo);
    while count > 0 {
        let step = count / 2;
        let mid = first + step;
        if cdf[mid + 1] <= x {
            first = mid + 1;
            count -= step + 1;
        } else {
            count = step;
        }
    }
    first.min(hi - 1)
}

impl EnvironmentImportance {
    pub fn new(map: &EnvironmentMap) -> Self {
        let width = map.width.min(IMPORTANCE_GRID[0]);
        let height = map.height.min(IMPORTANCE_GRID[1]);
        let (gw, gh) = (width as usize, height as usize);
        let mut sums = vec![0.0f64; gw * gh];
        let mut counts = vec![0u32; gw * gh];
        for y in 0..map.height as usize {
            let r = y * gh / map.height as usize;
            for x in 0..map.width as usize {
                let c = x * gw / map.width as usize;
                sums[r * gw + c] += f64::from(luminance(map.radiance[y * map.width as usize + x]));
                counts[r * gw + c] += 1;
            }
        }
        let means: Vec<f32> = sums
            .iter()
            .zip(&counts)
            .map(|(s, n)| (*s / f64::from((*n).max(1))) as f32)
            .collect();
        let overall = means.iter().map(|m| f64::from(*m)).sum::<f64>() / means.len() as f64;
        let floor = (IMPORTANCE_FLOOR as f64 * overall).max(1e-12) as f32;
        let mut column_cdf = Vec::with_capacity(gh * (gw + 1));
        let mut row_weights = Vec::with_capacity(gh);
        for r in 0..gh {
            let omega = Self::cell_solid_angle_of(width, height, r as u32);
            let mut total = 0.0f64;
            column_cdf.push(0.0);
            let start = column_cdf.len();
            for c in 0..gw {
                total += f64::from(means[r * gw + c].max(floor) * omega);
                column_cdf.push(total as f32);
            }
            for v in &mut column_cdf[start..] {
                *v = if total > 0.0 {
                    (f64::from(*v) / total) as f32
                } else {
                    0.0
                };
            }
            *column_cdf.last_mut().expect("a row") = 1.0;
            row_weights.push(total);
        }
        let all: f64 = row_weights.iter().sum();
        let mut row_cdf = Vec::with_capacity(gh + 1);
        let mut running = 0.0f64;
        row_cdf.push(0.0);
        for w in &row_weights {
            running += w;
            row_cdf.push((running / all) as f32);
        }
        *row_cdf.last_mut().expect("rows") = 1.0;
        Self {
            width,
            height,
            row_cdf,
            column_cdf,
        }
    }

    fn cell_solid_angle_of(width: u32, height: u32, row: u32) -> f32 {
        let pi = std::f32::consts::PI;
        let theta0 = pi * row as f32 / height as f32;
        let theta1 = pi * (row + 1) as f32 / height as f32;
        std::f32::consts::TAU / width as f32 * (theta0.cos() - theta1.cos())
    }

    /// A direction drawn with density [`EnvironmentImportance::pdf`] from ξ ∈ [0, 1)²,
    /// and that density.
    pub fn sample(&self, xi: Vec2) -> (Vec3, f32) {
        let (gw, gh) = (self.width as usize, self.height as usize);
        let r = find_interval(&self.row_cdf, 0, gh, xi.x);
        let row_p = self.row_cdf[r + 1] - self.row_cdf[r];
        let lo = r * (gw + 1);
        let c = find_interval(&self.column_cdf, lo, lo + gw, xi.y) - lo;
        let cell_p = self.column_cdf[lo + c + 1] - self.column_cdf[lo + c];
        // Where in the cell, from the part of ξ left over.
        let fx = ((xi.y - self.column_cdf[lo + c]) / cell_p.max(1e-30)).clamp(0.0, 1.0);
        let fy = ((xi.x - self.row_cdf[r]) / row_p.max(1e-30)).clamp(0.0, 1.0);
        let pi = std::f32::consts::PI;
        let cos0 = (pi * r as f32 / gh as f32).cos();
        let cos1 = (pi * (r + 1) as f32 / gh as f32).cos();
        let cos_theta = cos0 + (cos1 - cos0) * fy;
        let u = (c as f32 + fx) / gw as f32;
        let v = cos_theta.clamp(-1.0, 1.0).acos() / pi;
        let omega = Self::cell_solid_angle_of(self.width, self.height, r as u32);
        (EnvironmentMap::direction(u, v), row_p * cell_p / omega)
    }

    /// The density (per steradian) of [`EnvironmentImportance::sample`] at the unit
    /// direction d.
    pub fn pdf(&self, d: Vec3) -> f32 {
        let (u, v) = EnvironmentMap::coordinates(d);
        let (gw, gh) = (self.width as usize, self.height as usize);
        let c = ((u * gw as f32) as usize).min(gw - 1);
        let r = ((v * gh as f32) as usize).min(gh - 1);
        let lo = r * (gw + 1);
        let p = (self.row_cdf[r + 1] - self.row_cdf[r])
            * (self.column_cdf[lo + c + 1] - self.column_cdf[lo + c]);
        p / Self::cell_solid_angle_of(self.width, self.height, r as u32)
    }

    /// What the GPU holds: the row CDF, then the rows' column CDFs.
    pub fn gpu_words(&self) -> Vec<f32> {
        let mut words = self.row_cdf.clone();
        words.extend_from_slice(&self.column_cdf);
        words
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Sky;

    #[test]
    fn density_integrates_to_one_and_matches_the_samples() {
        let map = Sky::default().render(128, 64);
        let imp = EnvironmentImportance::new(&map);
        // ∫ p dω over a fine grid of directions.
        let (n_phi, n_theta) = (512, 256);
        let mut integral = 0.0f64;
        let mut radiance_integral = Vec3::ZERO;
        for j in 0..n_theta {
            for i in 0..n_phi {
                let u = (i as f32 + 0.5) / n_phi as f32;
                let v = (j as f32 + 0.5) / n_theta as f32;
                let d = EnvironmentMap::direction(u, v);
                let omega = std::f32::consts::TAU / n_phi as f32 * std::f32::consts::PI
                    / n_theta as f32
                    * (std::f32::consts::PI * v).sin();
                integral += f64::from(imp.pdf(d) * omega);
                radiance_integral += map.lookup(d) * omega;
            }
        }
        assert!((integral - 1.0).abs() < 0.01, "∫p = {integral}");
        // A sample's returned density is the density at its direction, and the
        // estimate ∫ L dω ≈ mean(L / p) matches the integral over the fine grid.
        // (Pseudo-random points: Hammersley's regular first coordinate aliases
        // with the row grid.)
        let n = 400_000;
        let mut state = 12345u64;
        let mut random = || {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (state >> 40) as f32 / 16_777_216.0
        };
        let mut estimate = Vec3::ZERO;
        let mut mismatched = 0;
        for _ in 0..n {
            let (d, p) = imp.sample(Vec2::new(random(), random()));
            assert!((d.length() - 1.0).abs() < 1e-4);
            let q = imp.pdf(d);
            // (A direction on a cell border may round into the neighbour.)
            mismatched += usize::from((p - q).abs() > 1e-3 * q.max(1e-3));
            estimate += map.lookup(d) / p;
        }
        assert!(
            mismatched < n / 1000,
            "{mismatched} samples off their density"
        );
        let estimate = estimate / n as f32;
        let exact = radiance_integral;
        let err = ((estimate - exact) / exact).abs().max_element();
        assert!(err < 0.015, "∫L dω {estimate} vs {exact}");
    }

    #[test]
    fn a_uniform_map_is_sampled_uniformly() {
        let imp = EnvironmentImportance::new(&EnvironmentMap::uniform([2.0; 3]));
        let (_, p) = imp.sample(Vec2::new(0.3, 0.7));
        assert!((p - 1.0 / (4.0 * std::f32::consts::PI)).abs() < 1e-5, "{p}");
    }
}
