//! Twin of `shaders/display.wgsl`: linear RGBA → exposure, tone mapping and
//! sRGB-encoded RGBA8, and the running mean of progressive refinement.

use lumivox_scene::gpu_data::DisplayUniforms;

pub fn srgb_encode(c: f32) -> f32 {
    let x = c.clamp(0.0, 1.0);
    if x <= 0.0031308 {
        x * 12.92
    } else {
        1.055 * x.powf(1.0 / 2.4) - 0.055
    }
}

/// `tone_map`: exposure, then the operator `d.tone_map` names.
pub fn tone_map(d: &DisplayUniforms, c: [f32; 3]) -> [f32; 3] {
    let x = c.map(|v| (v * d.exposure).max(0.0));
    match d.tone_map {
        1 => {
            let l = 0.2126 * x[0] + 0.7152 * x[1] + 0.0722 * x[2];
            x.map(|v| v / (1.0 + l))
        }
        2 => x.map(|v| v * (2.51 * v + 0.03) / (v * (2.43 * v + 0.59) + 0.14)),
        _ => x,
    }
}

/// One pixel of `display_main` with the default display (no exposure, clamped),
/// quantised as a write to an rgba8unorm texture.
pub fn display_main(linear: [f32; 4]) -> [u8; 4] {
    display_main_with(
        &DisplayUniforms {
            samples: 1,
            tone_map: 0,
            exposure: 1.0,
            _pad: 0,
        },
        linear,
    )
}

/// One pixel of `display_main` with exposure and tone mapping `d`.
pub fn display_main_with(d: &DisplayUniforms, linear: [f32; 4]) -> [u8; 4] {
    let [r, g, b] = tone_map(d, [linear[0], linear[1], linear[2]]);
    [
        srgb_encode(r),
        srgb_encode(g),
        srgb_encode(b),
        linear[3].clamp(0.0, 1.0),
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
