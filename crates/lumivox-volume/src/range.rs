//! Which data values map to the normalised scalar range `[0, 1]`.
//!
//! - the type's range (integers) or the data's min/max (floats), the default;
//! - the data's min/max;
//! - an explicit `[lo, hi]` in data units;
//! - percentiles of the histogram, e.g. `auto` = 0.5 %–99.5 %, robust to outliers;
//! - a CT window in HU, `[level − width/2, level + width/2]`.

use serde::{Deserialize, Deserializer, Serialize, Serializer};

use crate::{Histogram, Volume};

/// Standard CT display windows (level, width) in Hounsfield units.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum CtWindow {
    Brain,
    Subdural,
    Stroke,
    Lung,
    Mediastinum,
    SoftTissue,
    Liver,
    Bone,
}

impl CtWindow {
    pub const ALL: [CtWindow; 8] = [
        Self::Brain,
        Self::Subdural,
        Self::Stroke,
        Self::Lung,
        Self::Mediastinum,
        Self::SoftTissue,
        Self::Liver,
        Self::Bone,
    ];

    /// `(level, width)` in HU.
    pub fn level_width(self) -> (f64, f64) {
        match self {
            Self::Brain => (40.0, 80.0),
            Self::Subdural => (75.0, 215.0),
            Self::Stroke => (40.0, 40.0),
            Self::Lung => (-600.0, 1500.0),
            Self::Mediastinum => (50.0, 350.0),
            Self::SoftTissue => (50.0, 400.0),
            Self::Liver => (30.0, 150.0),
            Self::Bone => (400.0, 1800.0),
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Self::Brain => "brain",
            Self::Subdural => "subdural",
            Self::Stroke => "stroke",
            Self::Lung => "lung",
            Self::Mediastinum => "mediastinum",
            Self::SoftTissue => "soft-tissue",
            Self::Liver => "liver",
            Self::Bone => "bone",
        }
    }

    pub fn range(self) -> [f64; 2] {
        let (level, width) = self.level_width();
        [level - width / 2.0, level + width / 2.0]
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum ValueRange {
    /// The type's range for integer voxels, the data's min/max for floats.
    #[default]
    Default,
    /// The data's min/max.
    Data,
    /// Explicit `[lo, hi]` in data units (e.g. HU for CT).
    Explicit([f64; 2]),
    /// Histogram percentiles `[lo, hi]`, in percent.
    Percentiles([f64; 2]),
    /// A CT window (the data must be in HU).
    Window(CtWindow),
}

impl ValueRange {
    /// `auto`: the 0.5th to 99.5th percentile.
    pub const AUTO: ValueRange = ValueRange::Percentiles([0.5, 99.5]);

    /// Parses `LO,HI`, `type`, `data`, `auto`, `pLO,HI` (percentiles) or a CT window
    /// name (`brain`, `lung`, `bone`, …, optionally as `window:NAME`).
    pub fn parse(text: &str) -> Result<Self, String> {
        let t = text.trim();
        let pair = |s: &str| -> Result<[f64; 2], String> {
            let (a, b) = s
                .split_once(',')
                .ok_or_else(|| format!("expected LO,HI in {text:?}"))?;
            let a: f64 = a
                .trim()
                .parse()
                .map_err(|_| format!("{a:?} is not a number"))?;
            let b: f64 = b
                .trim()
                .parse()
                .map_err(|_| format!("{b:?} is not a number"))?;
            if !(a.is_finite() && b.is_finite() && b > a) {
                return Err(format!("range {text:?} needs finite LO < HI"));
            }
            Ok([a, b])
        };
        let window = t.strip_prefix("window:").unwrap_or(t);
        Ok(match t {
            "type" | "default" => Self::Default,
            "data" => Self::Data,
            "auto" => Self::AUTO,
            _ if t.starts_with('p') && t.contains(',') => {
                let [a, b] = pair(&t[1..])?;
                if a < 0.0 || b > 100.0 {
                    return Err(format!("percentiles {text:?} must lie in 0..100"));
                }
                Self::Percentiles([a, b])
            }
            _ if t.contains(',') => Self::Explicit(pair(t)?),
            _ => Self::Window(CtWindow::ALL.into_iter().find(|w| w.name() == window).ok_or_else(|| {
                format!(
                    "unknown value range {text:?}: use LO,HI, type, data, auto, pLO,HI or a CT window ({})",
                    CtWindow::ALL.map(CtWindow::name).join(", ")
                )
            })?),
        })
    }

    /// The text [`ValueRange::parse`] reads back.
    pub fn to_text(&self) -> String {
        match self {
            Self::Default => "type".into(),
            Self::Data => "data".into(),
            Self::Explicit([a, b]) => format!("{a},{b}"),
            Self::Percentiles([a, b]) => format!("p{a},{b}"),
            Self::Window(w) => w.name().into(),
        }
    }

    /// The data values that map to 0 and 1, given what is known of the volume.
    pub fn resolve(&self, summary: &ValueSummary) -> [f64; 2] {
        match *self {
            Self::Default => summary.default_range,
            Self::Data => summary.data_range,
            Self::Explicit(r) => r,
            Self::Percentiles([a, b]) => {
                let lo = summary.histogram.percentile(a / 100.0);
                let hi = summary.histogram.percentile(b / 100.0);
                if hi > lo {
                    [lo, hi]
                } else {
                    summary.data_range
                }
            }
            Self::Window(w) => w.range(),
        }
    }
}

impl Serialize for ValueRange {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            Self::Explicit(r) => r.serialize(s),
            other => other.to_text().serialize(s),
        }
    }
}

impl<'de> Deserialize<'de> for ValueRange {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        #[derive(Deserialize)]
        #[serde(untagged)]
        enum Repr {
            Pair([f64; 2]),
            Text(String),
        }
        match Repr::deserialize(d)? {
            Repr::Pair([a, b]) => {
                Self::parse(&format!("{a},{b}")).map_err(serde::de::Error::custom)
            }
            Repr::Text(t) => Self::parse(&t).map_err(serde::de::Error::custom),
        }
    }
}

/// What a range needs to know of a volume, computed once (e.g. at upload).
#[derive(Debug, Clone, PartialEq)]
pub struct ValueSummary {
    pub default_range: [f64; 2],
    pub data_range: [f64; 2],
    pub histogram: Histogram,
}

impl ValueSummary {
    /// Bins used for percentile ranges.
    pub const BINS: usize = 4096;

    pub fn of(volume: &Volume) -> Self {
        let data_range = volume.data_range();
        Self {
            default_range: volume.voxel_type().integer_range().unwrap_or(data_range),
            data_range,
            histogram: Histogram::of(volume, Self::BINS),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::VoxelData;

    #[test]
    fn parses_every_form_and_round_trips_text() {
        assert_eq!(
            ValueRange::parse("-1024,3071").unwrap(),
            ValueRange::Explicit([-1024.0, 3071.0])
        );
        assert_eq!(ValueRange::parse("auto").unwrap(), ValueRange::AUTO);
        assert_eq!(
            ValueRange::parse("p2,98").unwrap(),
            ValueRange::Percentiles([2.0, 98.0])
        );
        assert_eq!(
            ValueRange::parse("window:lung").unwrap(),
            ValueRange::Window(CtWindow::Lung)
        );
        assert_eq!(
            ValueRange::parse("bone")
                .unwrap()
                .resolve(&ValueSummary::of(
                    &Volume::new([1, 1, 1], VoxelData::U8(vec![0])).unwrap()
                )),
            [-500.0, 1300.0]
        );
        for r in [
            ValueRange::Default,
            ValueRange::Data,
            ValueRange::AUTO,
            ValueRange::Explicit([1.0, 2.0]),
            ValueRange::Window(CtWindow::Brain),
        ] {
            assert_eq!(ValueRange::parse(&r.to_text()).unwrap(), r);
            let json = serde_json::to_string(&r).unwrap();
            assert_eq!(
                serde_json::from_str::<ValueRange>(&json).unwrap(),
                r,
                "{json}"
            );
        }
        for bad in ["3,1", "nope", "p-1,50", "1,x"] {
            assert!(ValueRange::parse(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn percentiles_ignore_outliers() {
        let mut data: Vec<f32> = (0..1000).map(|i| i as f32 / 1000.0).collect();
        data[0] = -1e6;
        data[999] = 1e6;
        let v = Volume::new([1000, 1, 1], VoxelData::F32(data)).unwrap();
        let [lo, hi] = ValueRange::Percentiles([1.0, 99.0]).resolve(&ValueSummary::of(&v));
        assert_eq!(ValueRange::Data.resolve(&ValueSummary::of(&v)), [-1e6, 1e6]);
        // With 4096 bins over ±1e6, a bin is ~490 wide: the percentiles land in the central bin.
        assert!(lo > -1000.0 && hi < 1000.0, "[{lo}, {hi}]");
    }
}
