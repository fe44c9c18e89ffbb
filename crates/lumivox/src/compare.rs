//! Perceptual comparison of rendered images: CIE L*a*b* (D65) of sRGB pixels and
//! the CIE 1976 colour difference ΔE*ab, the metric of the image tests and of the
//! approximations' error table (`lumivox bench --suite scattering`).

fn srgb_to_linear(c: f32) -> f32 {
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

/// CIE L*a*b* (D65) of an sRGB8 pixel.
pub fn srgb8_to_lab(p: [u8; 3]) -> [f32; 3] {
    let [r, g, b] = p.map(|c| srgb_to_linear(f32::from(c) / 255.0));
    let x = (0.4124 * r + 0.3576 * g + 0.1805 * b) / 0.95047;
    let y = 0.2126 * r + 0.7152 * g + 0.0722 * b;
    let z = (0.0193 * r + 0.1192 * g + 0.9505 * b) / 1.08883;
    let f = |t: f32| {
        if t > 0.008856 {
            t.cbrt()
        } else {
            7.787 * t + 16.0 / 116.0
        }
    };
    let (fx, fy, fz) = (f(x), f(y), f(z));
    [116.0 * fy - 16.0, 500.0 * (fx - fy), 200.0 * (fy - fz)]
}

/// Per-pixel CIE76 ΔE*ab between two RGBA8 images of equal size.
pub fn delta_e(a: &image::RgbaImage, b: &image::RgbaImage) -> Vec<f32> {
    a.pixels()
        .zip(b.pixels())
        .map(|(p, q)| {
            let (l1, l2) = (
                srgb8_to_lab([p[0], p[1], p[2]]),
                srgb8_to_lab([q[0], q[1], q[2]]),
            );
            ((l1[0] - l2[0]).powi(2) + (l1[1] - l2[1]).powi(2) + (l1[2] - l2[2]).powi(2)).sqrt()
        })
        .collect()
}

/// The mean ΔE*ab of two RGBA8 images of equal size.
pub fn mean_delta_e(a: &image::RgbaImage, b: &image::RgbaImage) -> f32 {
    let d = delta_e(a, b);
    d.iter().sum::<f32>() / d.len().max(1) as f32
}

/// The mean ΔE*ab over the pixels that show something in either image (alpha
/// above 1 %): the error of what was rendered, not diluted by the background.
pub fn mean_delta_e_covered(a: &image::RgbaImage, b: &image::RgbaImage) -> f32 {
    let d = delta_e(a, b);
    let (sum, n) = d
        .iter()
        .zip(a.pixels().zip(b.pixels()))
        .filter(|(_, (p, q))| p[3] > 2 || q[3] > 2)
        .fold((0.0f64, 0usize), |(s, n), (e, _)| {
            (s + f64::from(*e), n + 1)
        });
    (sum / n.max(1) as f64) as f32
}
