// Post-classification: interpolate the scalar trilinearly, map it to [0, 1], then
// look the colour up in the linearly filtered transfer-function table.

#import "common/raycast_bindings.wgsl"

fn normalised_scalar(pos_in_tex: vec3<f32>) -> f32 {
    let texel = textureSampleLevel(volume_tex, linear_clamp, pos_in_tex, 0.0).r;
    return clamp(texel * u.value_scale + u.value_offset, 0.0, 1.0);
}

// Table entry i holds v = i / (N - 1); sample on texel centres.
fn classify(s: f32) -> vec4<f32> {
    let n = f32(textureDimensions(tf_table).x);
    let coord = (s * (n - 1.0) + 0.5) / n;
    return textureSampleLevel(tf_table, linear_clamp, vec2<f32>(coord, 0.5), 0.0);
}
