//! Ambient occlusion settings: local ambient occlusion (Hernell, Ljung & Ynnerman
//! 2007; tutorial, "Local Ambient Occlusion in DVR").
//!
//! LAO lights each voxel x by the light that reaches it from a sphere of radius R_Ω
//! around it, through the TF's medium. Along K directions ω_k (face centres of a
//! subdivided tetra-, octa- or icosahedron) M samples s_m = a + (m − ½) Δ,
//! Δ = (R_Ω − a) / M, give
//!
//! ```text
//! I_k(x) = Σ_{m=1..M} (1/M) (1 + c_E(s_m)) T_m       (light at each sample point)
//! I_k(x) = Π_{m=1..M} (1 − α_m) + Σ_m (1/M) c_E(s_m) T_m   (at the boundary only)
//! T_m    = Π_{i<m} (1 − α_i) · (1 − α_m)^½            (transmittance to s_m)
//! I(x)   = (1/K) Σ_k I_k(x)
//! ```
//!
//! the midpoint rule of the tutorial's `I_k = ∫_a^R 1/(R − a) (1 + c_E) e^{−∫τ} ds`,
//! with α_m the opacity of a step of Δ and c_E the TF's emission channel times its
//! colour. Samples outside the volume, the crop box or the clip planes are empty.
//! The ray caster lights a sample with `I_bias + (1 − I_bias) I(x)` read from the
//! LAO map: `g = (I_bias + (1 − I_bias) I) c α` without Phong shading, the ambient
//! term `k_a (I_bias + (1 − I_bias) I) c` with it.
//!
//! Directions are the faces of the smallest subdivided polyhedron with at least K
//! faces, ordered farthest-point first from the face nearest +z: any prefix is
//! spread over the sphere, so progressive refinement (one direction per frame,
//! `I = I_new / j + (1 − 1/j) I_stored`) looks right from the first frame. All
//! directions weigh the same (the subdivided faces' solid angles differ by < 30 %).

use glam::Vec3;
use serde::{Deserialize, Serialize};

use crate::SceneError;

/// Most LAO directions.
pub const MAX_LAO_DIRECTIONS: u32 = 64;
/// Most samples per LAO direction.
pub const MAX_LAO_SAMPLES: u32 = 64;
/// Entries of the baked emission table the LAO kernel reads.
pub const EMISSION_TABLE_LEN: usize = 256;

/// Which ambient light the ray caster uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum AmbientOcclusion {
    /// A constant ambient term.
    #[default]
    None,
    /// Local ambient occlusion from a per-voxel map ([`LocalOcclusion`]).
    Lao,
    /// Dynamic ambient occlusion from clustered local histograms
    /// ([`DynamicOcclusion`], [`crate::LocalHistograms`]).
    Dao,
}

impl AmbientOcclusion {
    pub const ALL: [AmbientOcclusion; 3] = [Self::None, Self::Lao, Self::Dao];

    /// `override AMBIENT` of the ray caster.
    pub fn shader_id(self) -> u32 {
        match self {
            Self::None => 0,
            Self::Lao => 1,
            Self::Dao => 2,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Self::None => "none",
            Self::Lao => "lao",
            Self::Dao => "dao",
        }
    }
}

impl std::str::FromStr for AmbientOcclusion {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Self::ALL
            .into_iter()
            .find(|m| m.name() == s)
            .ok_or_else(|| format!("unknown ambient occlusion {s:?} (none, lao, dao)"))
    }
}

/// The polyhedron whose subdivided faces give the LAO directions.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Polyhedron {
    /// 4, 16, 64 faces.
    Tetrahedron,
    /// 8, 32, 128 faces.
    #[default]
    Octahedron,
    /// 20, 80 faces.
    Icosahedron,
}

impl Polyhedron {
    pub const ALL: [Polyhedron; 3] = [Self::Tetrahedron, Self::Octahedron, Self::Icosahedron];

    pub fn name(self) -> &'static str {
        match self {
            Self::Tetrahedron => "tetrahedron",
            Self::Octahedron => "octahedron",
            Self::Icosahedron => "icosahedron",
        }
    }

    fn triangles(self) -> Vec<[Vec3; 3]> {
        let (vertices, faces): (Vec<Vec3>, Vec<[usize; 3]>) = match self {
            Self::Tetrahedron => (
                vec![
                    Vec3::new(1.0, 1.0, 1.0),
                    Vec3::new(1.0, -1.0, -1.0),
                    Vec3::new(-1.0, 1.0, -1.0),
                    Vec3::new(-1.0, -1.0, 1.0),
                ],
                vec![[0, 1, 2], [0, 3, 1], [0, 2, 3], [1, 3, 2]],
            ),
            Self::Octahedron => (
                vec![Vec3::X, -Vec3::X, Vec3::Y, -Vec3::Y, Vec3::Z, -Vec3::Z],
                vec![
                    [0, 2, 4],
                    [2, 1, 4],
                    [1, 3, 4],
                    [3, 0, 4],
                    [2, 0, 5],
                    [1, 2, 5],
                    [3, 1, 5],
                    [0, 3, 5],
                ],
            ),
            Self::Icosahedron => {
                let t = (1.0 + 5f32.sqrt()) / 2.0;
                (
                    vec![
                        Vec3::new(-1.0, t, 0.0),
                        Vec3::new(1.0, t, 0.0),
                        Vec3::new(-1.0, -t, 0.0),
                        Vec3::new(1.0, -t, 0.0),
                        Vec3::new(0.0, -1.0, t),
                        Vec3::new(0.0, 1.0, t),
                        Vec3::new(0.0, -1.0, -t),
                        Vec3::new(0.0, 1.0, -t),
                        Vec3::new(t, 0.0, -1.0),
                        Vec3::new(t, 0.0, 1.0),
                        Vec3::new(-t, 0.0, -1.0),
                        Vec3::new(-t, 0.0, 1.0),
                    ],
                    vec![
                        [0, 11, 5],
                        [0, 5, 1],
                        [0, 1, 7],
                        [0, 7, 10],
                        [0, 10, 11],
                        [1, 5, 9],
                        [5, 11, 4],
                        [11, 10, 2],
                        [10, 7, 6],
                        [7, 1, 8],
                        [3, 9, 4],
                        [3, 4, 2],
                        [3, 2, 6],
                        [3, 6, 8],
                        [3, 8, 9],
                        [4, 9, 5],
                        [2, 4, 11],
                        [6, 2, 10],
                        [8, 6, 7],
                        [9, 8, 1],
                    ],
                )
            }
        };
        faces
            .iter()
            .map(|f| f.map(|i| vertices[i].normalize()))
            .collect()
    }

    /// The face centres (unit vectors) after `levels` 4-to-1 subdivisions on the
    /// sphere.
    pub fn face_directions(self, levels: u32) -> Vec<Vec3> {
        let mut triangles = self.triangles();
        for _ in 0..levels {
            triangles = triangles
                .iter()
                .flat_map(|&[a, b, c]| {
                    let (ab, bc, ca) = (
                        (a + b).normalize(),
                        (b + c).normalize(),
                        (c + a).normalize(),
                    );
                    [[a, ab, ca], [ab, b, bc], [ca, bc, c], [ab, bc, ca]]
                })
                .collect();
        }
        triangles
            .iter()
            .map(|[a, b, c]| (*a + *b + *c).normalize())
            .collect()
    }

    /// `k` directions: the faces of the smallest subdivision with at least `k`,
    /// farthest-point ordered from the face nearest +z, the first `k` of them.
    pub fn directions(self, k: u32) -> Vec<Vec3> {
        let k = k.clamp(1, MAX_LAO_DIRECTIONS) as usize;
        let mut levels = 0;
        let mut faces = self.face_directions(0);
        while faces.len() < k {
            levels += 1;
            faces = self.face_directions(levels);
        }
        let first = (0..faces.len())
            .max_by(|&a, &b| faces[a].z.total_cmp(&faces[b].z).then(b.cmp(&a)))
            .expect("faces");
        let mut chosen = vec![faces[first]];
        // Distance (as the largest dot product) of each face to the chosen ones.
        let mut nearest: Vec<f32> = faces.iter().map(|f| f.dot(faces[first])).collect();
        while chosen.len() < k {
            let next = (0..faces.len())
                .min_by(|&a, &b| nearest[a].total_cmp(&nearest[b]).then(a.cmp(&b)))
                .expect("faces");
            chosen.push(faces[next]);
            for (n, f) in nearest.iter_mut().zip(&faces) {
                *n = n.max(f.dot(faces[next]));
            }
        }
        chosen
    }
}

impl std::str::FromStr for Polyhedron {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Self::ALL
            .into_iter()
            .find(|m| m.name() == s)
            .ok_or_else(|| {
                format!("unknown polyhedron {s:?} (tetrahedron, octahedron, icosahedron)")
            })
    }
}

/// Where light enters an LAO direction.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LightContribution {
    /// At every sample point (the tutorial's integral over the ray).
    #[default]
    Samples,
    /// At the sphere's boundary only: I_k is the transmittance through the sphere.
    Boundary,
}

impl LightContribution {
    pub fn name(self) -> &'static str {
        match self {
            Self::Samples => "samples",
            Self::Boundary => "boundary",
        }
    }
}

impl std::str::FromStr for LightContribution {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "samples" => Ok(Self::Samples),
            "boundary" => Ok(Self::Boundary),
            _ => Err(format!(
                "unknown light contribution {s:?} (samples, boundary)"
            )),
        }
    }
}

/// Local ambient occlusion (see the module header).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LocalOcclusion {
    /// K, 1..=[`MAX_LAO_DIRECTIONS`].
    pub directions: u32,
    pub polyhedron: Polyhedron,
    /// M, samples per direction, 1..=[`MAX_LAO_SAMPLES`].
    pub samples: u32,
    /// R_Ω in voxels of the finest axis (the sphere is round in world units).
    pub radius_voxels: f32,
    /// a: where the samples start, in the same voxels (a voxel does not occlude
    /// itself).
    pub start_voxels: f32,
    pub contribution: LightContribution,
    /// I_bias: the least light a sample gets, 0..=1.
    pub bias: f32,
    /// The map at half the volume's resolution (an eighth of the voxels).
    pub half_resolution: bool,
    /// One direction per frame, blended into the map, instead of all K at once.
    pub progressive: bool,
}

impl Default for LocalOcclusion {
    fn default() -> Self {
        Self {
            directions: 8,
            polyhedron: Polyhedron::Octahedron,
            samples: 16,
            radius_voxels: 16.0,
            start_voxels: 0.5,
            contribution: LightContribution::Samples,
            bias: 0.1,
            half_resolution: false,
            progressive: false,
        }
    }
}

impl LocalOcclusion {
    pub fn validate(&self) -> Result<(), SceneError> {
        let err = |m: String| Err(SceneError::Settings(m));
        if !(1..=MAX_LAO_DIRECTIONS).contains(&self.directions) {
            return err(format!(
                "lao directions {} must be in 1..={MAX_LAO_DIRECTIONS}",
                self.directions
            ));
        }
        if !(1..=MAX_LAO_SAMPLES).contains(&self.samples) {
            return err(format!(
                "lao samples {} must be in 1..={MAX_LAO_SAMPLES}",
                self.samples
            ));
        }
        if !(self.radius_voxels >= 1.0 && self.radius_voxels <= 256.0) {
            return err(format!(
                "lao radius_voxels {} must be in [1, 256]",
                self.radius_voxels
            ));
        }
        if !(self.start_voxels >= 0.0 && self.start_voxels < self.radius_voxels) {
            return err(format!(
                "lao start_voxels {} must be in [0, radius_voxels)",
                self.start_voxels
            ));
        }
        if !(0.0..=1.0).contains(&self.bias) {
            return err(format!("lao bias {} must be in [0, 1]", self.bias));
        }
        Ok(())
    }

    /// The map's voxels for a volume of `dims`.
    pub fn map_dims(&self, dims: [u32; 3]) -> [u32; 3] {
        if self.half_resolution {
            dims.map(|n| n.div_ceil(2).max(1))
        } else {
            dims
        }
    }
}

/// Most packed histogram bins of dynamic ambient occlusion.
pub const MAX_DAO_BINS: u32 = 32;
/// Most histogram clusters of dynamic ambient occlusion.
pub const MAX_DAO_CLUSTERS: u32 = 4096;

/// Dynamic ambient occlusion (Ropinski et al. 2008): the environment of each voxel
/// from a local histogram over a sphere, compressed to `bins` packed bins and
/// clustered into `clusters` representative histograms, so that a TF change
/// recomputes one environment per cluster and no sample of the volume
/// ([`crate::LocalHistograms`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DynamicOcclusion {
    /// The sphere's radius r, in voxels of the finest axis (round in world units).
    pub radius_voxels: f32,
    /// Volume voxels between histogram points (and between the sphere's samples).
    pub grid_step: u32,
    /// j, packed bins, 2..=[`MAX_DAO_BINS`].
    pub bins: u32,
    /// Representative histograms, 1..=[`MAX_DAO_CLUSTERS`].
    pub clusters: u32,
    /// I_bias: the least light a sample gets, 0..=1.
    pub bias: f32,
    /// How much of the environment's colour is added as bled light, 0..=1.
    pub color_bleeding: f32,
}

impl Default for DynamicOcclusion {
    fn default() -> Self {
        Self {
            radius_voxels: 8.0,
            grid_step: 2,
            bins: 16,
            clusters: 256,
            bias: 0.1,
            color_bleeding: 0.0,
        }
    }
}

impl DynamicOcclusion {
    pub fn validate(&self) -> Result<(), SceneError> {
        let err = |m: String| Err(SceneError::Settings(m));
        if !(self.radius_voxels >= 1.0 && self.radius_voxels <= 64.0) {
            return err(format!(
                "dao radius_voxels {} must be in [1, 64]",
                self.radius_voxels
            ));
        }
        if !(1..=8).contains(&self.grid_step) {
            return err(format!("dao grid_step {} must be in 1..=8", self.grid_step));
        }
        if !(2..=MAX_DAO_BINS).contains(&self.bins) {
            return err(format!(
                "dao bins {} must be in 2..={MAX_DAO_BINS}",
                self.bins
            ));
        }
        if !(1..=MAX_DAO_CLUSTERS).contains(&self.clusters) {
            return err(format!(
                "dao clusters {} must be in 1..={MAX_DAO_CLUSTERS}",
                self.clusters
            ));
        }
        if !(0.0..=1.0).contains(&self.bias) || !(0.0..=1.0).contains(&self.color_bleeding) {
            return err(format!(
                "dao bias {} and color_bleeding {} must be in [0, 1]",
                self.bias, self.color_bleeding
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn subdivisions_have_the_expected_faces() {
        for (p, counts) in [
            (Polyhedron::Tetrahedron, [4, 16, 64]),
            (Polyhedron::Octahedron, [8, 32, 128]),
            (Polyhedron::Icosahedron, [20, 80, 320]),
        ] {
            for (level, n) in counts.into_iter().enumerate() {
                let faces = p.face_directions(level as u32);
                assert_eq!(faces.len(), n, "{p:?} level {level}");
                // A closed polyhedron's face normals (nearly equal areas) balance.
                let sum: Vec3 = faces.iter().copied().sum();
                assert!(sum.length() / n as f32 <= 1e-3, "{p:?} {level}: {sum}");
            }
        }
    }

    #[test]
    fn direction_prefixes_spread_over_the_sphere() {
        for p in Polyhedron::ALL {
            for k in [1, 2, 5, 8, 13, 32, 64] {
                let d = p.directions(k);
                assert_eq!(d.len(), k as usize);
                assert!(d.iter().all(|v| (v.length() - 1.0).abs() < 1e-5));
                if k >= 8 {
                    // Spread: the mean direction is short, unlike a cluster's.
                    let mean: Vec3 = d.iter().copied().sum::<Vec3>() / k as f32;
                    assert!(mean.length() < 0.35, "{p:?} {k}: {mean}");
                }
                for (i, a) in d.iter().enumerate() {
                    for b in &d[i + 1..] {
                        assert!(a.dot(*b) < 0.9999, "{p:?} {k}: a repeated direction");
                    }
                }
            }
            assert!(p.directions(1)[0].z > 0.5);
            // The second direction is the farthest from the first.
            let d = p.directions(2);
            assert!(d[0].dot(d[1]) < -0.3, "{p:?}");
        }
    }

    #[test]
    fn settings_are_validated() {
        LocalOcclusion::default().validate().unwrap();
        for bad in [
            LocalOcclusion {
                directions: 0,
                ..Default::default()
            },
            LocalOcclusion {
                directions: 65,
                ..Default::default()
            },
            LocalOcclusion {
                samples: 0,
                ..Default::default()
            },
            LocalOcclusion {
                radius_voxels: f32::NAN,
                ..Default::default()
            },
            LocalOcclusion {
                start_voxels: 20.0,
                ..Default::default()
            },
            LocalOcclusion {
                bias: 1.5,
                ..Default::default()
            },
        ] {
            assert!(bad.validate().is_err(), "{bad:?}");
        }
        assert_eq!(
            LocalOcclusion {
                half_resolution: true,
                ..Default::default()
            }
            .map_dims([5, 4, 1]),
            [3, 2, 1]
        );
    }
}
