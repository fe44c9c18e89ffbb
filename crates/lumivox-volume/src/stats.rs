//! Histograms and value summaries, for `lumivox info` and automatic ranges.

use crate::Volume;

/// A histogram of the finite data values over `[lo, hi]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Histogram {
    pub lo: f64,
    pub hi: f64,
    pub counts: Vec<u64>,
}

impl Histogram {
    /// Bins the finite voxel values of `volume` over its data range.
    pub fn of(volume: &Volume, bins: usize) -> Self {
        let bins = bins.max(1);
        let [lo, hi] = volume.data_range();
        let mut counts = vec![0u64; bins];
        let width = (hi - lo).max(f64::MIN_POSITIVE);
        let data = volume.data();
        for i in 0..data.len() {
            let v = data.get_f64(i);
            if v.is_finite() {
                let b = (((v - lo) / width) * bins as f64) as usize;
                counts[b.min(bins - 1)] += 1;
            }
        }
        Self { lo, hi, counts }
    }

    pub fn total(&self) -> u64 {
        self.counts.iter().sum()
    }

    /// The value below which `p` (0..=1) of the samples fall, linear within a bin.
    pub fn percentile(&self, p: f64) -> f64 {
        let total = self.total();
        if total == 0 {
            return self.lo;
        }
        let target = p.clamp(0.0, 1.0) * total as f64;
        let width = (self.hi - self.lo) / self.counts.len() as f64;
        let mut seen = 0.0;
        for (i, &c) in self.counts.iter().enumerate() {
            let next = seen + c as f64;
            if next >= target && c > 0 {
                let frac = ((target - seen) / c as f64).clamp(0.0, 1.0);
                return self.lo + width * (i as f64 + frac);
            }
            seen = next;
        }
        self.hi
    }
}

/// Mean, standard deviation and percentiles of a volume's finite values.
#[derive(Debug, Clone, PartialEq)]
pub struct ValueStats {
    pub min: f64,
    pub max: f64,
    pub mean: f64,
    pub std_dev: f64,
    pub p01: f64,
    pub p50: f64,
    pub p99: f64,
    pub non_finite: usize,
}

impl ValueStats {
    pub fn of(volume: &Volume) -> Self {
        let data = volume.data();
        let (mut sum, mut sum_sq, mut n) = (0.0f64, 0.0f64, 0u64);
        for i in 0..data.len() {
            let v = data.get_f64(i);
            if v.is_finite() {
                sum += v;
                sum_sq += v * v;
                n += 1;
            }
        }
        let mean = if n > 0 { sum / n as f64 } else { 0.0 };
        let var = if n > 0 {
            (sum_sq / n as f64 - mean * mean).max(0.0)
        } else {
            0.0
        };
        let hist = Histogram::of(volume, 4096);
        let [min, max] = volume.data_range();
        Self {
            min,
            max,
            mean,
            std_dev: var.sqrt(),
            p01: hist.percentile(0.01),
            p50: hist.percentile(0.5),
            p99: hist.percentile(0.99),
            non_finite: volume.non_finite_count(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::VoxelData;

    #[test]
    fn histogram_counts_and_percentiles() {
        let data: Vec<u8> = (0..100).collect();
        let v = Volume::new([100, 1, 1], VoxelData::U8(data)).unwrap();
        let h = Histogram::of(&v, 10);
        assert_eq!(h.total(), 100);
        assert!(h.counts.iter().all(|&c| c == 10 || c == 9 || c == 11));
        assert!((h.percentile(0.5) - 49.5).abs() < 1.5);
        let s = ValueStats::of(&v);
        assert!((s.mean - 49.5).abs() < 1e-9);
        assert_eq!((s.min, s.max), (0.0, 99.0));
    }
}
