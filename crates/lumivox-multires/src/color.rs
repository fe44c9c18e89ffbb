//! CIE 1976 L\*u\*v\* (D65) of linear RGB and the colour difference ΔE\*uv, the
//! error measure of the level-of-detail selection. A TF sample of colour c and
//! opacity α is seen as c·α over black (its emission per unit opacity), so
//! transparent samples differ little whatever their colour.

/// D65 white's u′, v′.
const UN: f32 = 0.197_839_82;
const VN: f32 = 0.468_336_1;

/// L\*u\*v\* of linear RGB (sRGB primaries, D65; Y = 1 is L\* = 100).
pub fn luv(rgb: [f32; 3]) -> [f32; 3] {
    let [r, g, b] = rgb.map(|c| c.max(0.0));
    let x = 0.4124 * r + 0.3576 * g + 0.1805 * b;
    let y = 0.2126 * r + 0.7152 * g + 0.0722 * b;
    let z = 0.0193 * r + 0.1192 * g + 0.9505 * b;
    let l = if y > 0.008_856 {
        116.0 * y.cbrt() - 16.0
    } else {
        903.3 * y
    };
    let d = x + 15.0 * y + 3.0 * z;
    if d <= 1e-12 {
        return [l, 0.0, 0.0];
    }
    let (u1, v1) = (4.0 * x / d, 9.0 * y / d);
    [l, 13.0 * l * (u1 - UN), 13.0 * l * (v1 - VN)]
}

/// ΔE\*uv between two L\*u\*v\* colours.
pub fn delta_e(a: [f32; 3], b: [f32; 3]) -> f32 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

/// L\*u\*v\* of a TF sample `[r, g, b, α]` seen as c·α over black.
pub fn sample_luv(rgba: [f32; 4]) -> [f32; 3] {
    luv([rgba[0] * rgba[3], rgba[1] * rgba[3], rgba[2] * rgba[3]])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn white_is_l100_neutral_and_black_is_zero() {
        let w = luv([1.0; 3]);
        assert!(
            (w[0] - 100.0).abs() < 0.05 && w[1].abs() < 0.1 && w[2].abs() < 0.1,
            "{w:?}"
        );
        assert_eq!(luv([0.0; 3]), [0.0; 3]);
        assert!((delta_e(w, luv([0.0; 3])) - 100.0).abs() < 0.1);
        // A fully transparent sample is black whatever its colour.
        assert_eq!(sample_luv([1.0, 0.0, 0.0, 0.0]), [0.0; 3]);
    }
}
