//! Twin of `shaders/display.wgsl`: linear RGBA → sRGB-encoded RGBA8, and the
//! running mean of progressive refinement.

pub fn srgb_encode(c: f32) -> f32 {
    let x = c.clamp(0.0, 1.0);
    if x <= 0.0031308 {
        x * 12.92
    } else {
        1.055 * x.powf(1.0 / 2.4) - 0.055
    }
}

/// One pixel of `display_main`, quantised as a write to an rgba8unorm texture.
pub fn display_main(linear: [f32; 4]) -> [u8; 4] {
    let [r, g, b, a] = linear;
    [
        srgb_encode(r),
        srgb_encode(g),
        srgb_encode(b),
        a.clamp(0.0, 1.0),
    ]
    .map(|c| (c * 255.0).round() as u8)
}

/// The running mean `display_main` keeps: the sum of `frames` (n ≥ 1 of them) over n,
/// summed in order as the GPU adds one frame at a time.
pub fn running_mean(frames: &[&[[f32; 4]]]) -> Vec<[f32; 4]> {
    let n = frames.len().max(1) as f32;
    let mut sum = frames.first().map(|f| f.to_vec()).unwrap_or_default();
    for frame in &frames[1.min(frames.len())..] {
        for (s, c) in sum.iter_mut().zip(frame.iter()) {
            for k in 0..4 {
                s[k] += c[k];
            }
        }
    }
    sum.iter().map(|s| s.map(|v| v / n)).collect()
}
