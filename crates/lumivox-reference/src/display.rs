//! Twin of `shaders/display.wgsl`: linear RGBA → sRGB-encoded RGBA8.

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
