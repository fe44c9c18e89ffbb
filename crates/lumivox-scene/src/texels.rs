//! How voxels are stored in a 3D texture, and how the kernels map a fetched texel
//! back to the normalised scalar: `s = clamp(texel · value_scale + value_offset, 0, 1)`.
//!
//! Every encoding is affine, `data = texel · data_scale + data_offset`, so a new value
//! range only changes the two uniforms ([`Texels::value_map`]), never the texture.
//!
//! | voxels | texture | texel |
//! |---|---|---|
//! | u8 | r8unorm | `v / 255` |
//! | u16 | r16unorm | `v / 65535` |
//! | i16 | r16unorm | `(v + 32768) / 65535` (exact) |
//! | f32 | r32float (needs FLOAT32_FILTERABLE) | `v`, non-finite values clamped to the range |
//! | anything, when the format above is missing | r16float | `s` over the default range |
//!
//! The CPU reference reads the same texel values ([`Texels::texel`]), so both sides
//! interpolate identical numbers.

use std::borrow::Cow;

use lumivox_volume::{Volume, VoxelData};

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum TexelFormat {
    R8Unorm,
    R16Unorm,
    R16Float,
    R32Float,
}

impl TexelFormat {
    pub fn bytes_per_texel(self) -> usize {
        match self {
            Self::R8Unorm => 1,
            Self::R16Unorm | Self::R16Float => 2,
            Self::R32Float => 4,
        }
    }
}

/// What the device can filter, which decides the texel format.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TexelCaps {
    pub norm16: bool,
    pub float32_filterable: bool,
}

impl TexelFormat {
    pub fn choose(volume: &Volume, caps: TexelCaps) -> Self {
        match volume.data() {
            VoxelData::U8(_) => Self::R8Unorm,
            VoxelData::U16(_) | VoxelData::I16(_) if caps.norm16 => Self::R16Unorm,
            VoxelData::F32(_) if caps.float32_filterable => Self::R32Float,
            _ => Self::R16Float,
        }
    }
}

/// Texture-ready voxels and the affine map back to normalised scalars.
#[derive(Debug, Clone)]
pub struct Texels<'a> {
    pub format: TexelFormat,
    pub dims: [u32; 3],
    pub bytes: Cow<'a, [u8]>,
    /// `data = texel · data_scale + data_offset`.
    pub data_scale: f64,
    pub data_offset: f64,
}

/// `[value_scale, value_offset]` such that `s = texel · scale + offset` maps data
/// value `range[0]` to 0 and `range[1]` to 1, for a texture with the given affine
/// data encoding.
pub fn value_map(data_scale: f64, data_offset: f64, range: [f64; 2]) -> [f32; 2] {
    let [lo, hi] = range;
    let width = if hi > lo { hi - lo } else { 1.0 };
    [
        (data_scale / width) as f32,
        ((data_offset - lo) / width) as f32,
    ]
}

impl<'a> Texels<'a> {
    /// Encodes `volume` in `format` (r16float quantises over the default value range).
    pub fn encode(volume: &'a Volume, format: TexelFormat) -> Self {
        // r16float holds [0, 1] over the data's own range, where its precision is best spent.
        let [lo, hi] = volume.data_range();
        let width = if hi > lo { hi - lo } else { 1.0 };
        // data = texel * texel_max - texel_zero
        let affine = |texel_max: f64, texel_zero: f64| (texel_max, -texel_zero);
        let data = volume.data();
        let (bytes, (data_scale, data_offset)): (Cow<'a, [u8]>, _) = match (format, data) {
            (TexelFormat::R8Unorm, VoxelData::U8(v)) => {
                (Cow::Borrowed(v.as_slice()), affine(255.0, 0.0))
            }
            (TexelFormat::R16Unorm, VoxelData::U16(v)) => {
                (Cow::Borrowed(bytemuck::cast_slice(v)), affine(65535.0, 0.0))
            }
            (TexelFormat::R16Unorm, VoxelData::I16(v)) => {
                let shifted: Vec<u16> = v.iter().map(|&x| (i32::from(x) + 32768) as u16).collect();
                (
                    Cow::Owned(bytemuck::cast_slice(&shifted).to_vec()),
                    affine(65535.0, 32768.0),
                )
            }
            (TexelFormat::R32Float, VoxelData::F32(v)) => {
                if v.iter().all(|x| x.is_finite()) {
                    (Cow::Borrowed(bytemuck::cast_slice(v)), affine(1.0, 0.0))
                } else {
                    let clean: Vec<f32> = v
                        .iter()
                        .map(|&x| {
                            if x.is_nan() {
                                lo as f32
                            } else {
                                x.clamp(lo as f32, hi as f32)
                            }
                        })
                        .collect();
                    (
                        Cow::Owned(bytemuck::cast_slice(&clean).to_vec()),
                        affine(1.0, 0.0),
                    )
                }
            }
            (_, data) => {
                let halves: Vec<half::f16> = (0..data.len())
                    .map(|i| {
                        let s = (data.get_f64(i) - lo) / width;
                        half::f16::from_f64(if s.is_nan() { 0.0 } else { s.clamp(0.0, 1.0) })
                    })
                    .collect();
                let bytes: Vec<u8> = halves.iter().flat_map(|h| h.to_le_bytes()).collect();
                return Self {
                    format: TexelFormat::R16Float,
                    dims: volume.dims(),
                    bytes: Cow::Owned(bytes),
                    data_scale: width,
                    data_offset: lo,
                };
            }
        };
        Self {
            format,
            dims: volume.dims(),
            bytes,
            data_scale,
            data_offset,
        }
    }

    /// The uniforms that map this texture's texels to `[0, 1]` over `range`.
    pub fn value_map(&self, range: [f64; 2]) -> [f32; 2] {
        value_map(self.data_scale, self.data_offset, range)
    }

    /// The value a texture fetch of texel `index` (linear, X fastest) returns.
    #[inline]
    pub fn texel(&self, index: usize) -> f32 {
        let b = &self.bytes;
        match self.format {
            TexelFormat::R8Unorm => f32::from(b[index]) / 255.0,
            TexelFormat::R16Unorm => {
                f32::from(u16::from_le_bytes([b[2 * index], b[2 * index + 1]])) / 65535.0
            }
            TexelFormat::R16Float => {
                half::f16::from_le_bytes([b[2 * index], b[2 * index + 1]]).to_f32()
            }
            TexelFormat::R32Float => {
                f32::from_le_bytes(b[4 * index..4 * index + 4].try_into().expect("4 bytes"))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn normalised(t: &Texels<'_>, range: [f64; 2], i: usize) -> f32 {
        let [scale, offset] = t.value_map(range);
        (t.texel(i) * scale + offset).clamp(0.0, 1.0)
    }

    #[test]
    fn every_format_maps_the_range_to_unit() {
        let caps = TexelCaps {
            norm16: true,
            float32_filterable: true,
        };
        let none = TexelCaps {
            norm16: false,
            float32_filterable: false,
        };
        let vols = [
            Volume::new([3, 1, 1], VoxelData::U8(vec![10, 60, 110])).unwrap(),
            Volume::new([3, 1, 1], VoxelData::U16(vec![10, 60, 110])).unwrap(),
            Volume::new([3, 1, 1], VoxelData::I16(vec![10, 60, 110])).unwrap(),
            Volume::new([3, 1, 1], VoxelData::F32(vec![10.0, 60.0, 110.0])).unwrap(),
        ];
        for v in &vols {
            for c in [caps, none] {
                let f = TexelFormat::choose(v, c);
                let t = Texels::encode(v, f);
                for (i, want) in [0.0, 0.5, 1.0].into_iter().enumerate() {
                    let got = normalised(&t, [10.0, 110.0], i);
                    assert!(
                        (got - want).abs() < 2e-3,
                        "{:?} {f:?}: {got} vs {want}",
                        v.voxel_type()
                    );
                }
            }
        }
    }

    #[test]
    fn non_finite_floats_are_clamped() {
        let v = Volume::new(
            [4, 1, 1],
            VoxelData::F32(vec![f32::NAN, f32::INFINITY, 0.0, 2.0]),
        )
        .unwrap();
        for format in [TexelFormat::R32Float, TexelFormat::R16Float] {
            let t = Texels::encode(&v, format);
            let got: Vec<f32> = (0..4).map(|i| normalised(&t, [0.0, 2.0], i)).collect();
            assert_eq!(got, [0.0, 1.0, 0.0, 1.0], "{format:?}");
        }
    }
}
