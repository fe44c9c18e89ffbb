// Post-classification: interpolate the scalar trilinearly, map it to [0, 1], then
// interpolate the transfer-function table linearly at it.
//
// The table is a storage buffer, not a filtered texture: two loads and a mix cost
// far less than a texture sample on software rasterisers and no more on GPUs.

#import "common/raycast_bindings.wgsl"
#import "common/multires.wgsl"

// The raw texel at a volume texture position: the volume texture's trilinear
// sample, or a multiresolution volume's (common/multires.wgsl).
fn volume_texel(pos_in_tex: vec3<f32>) -> f32 {
    if MULTIRES != 0u {
        return multires_texel(pos_in_tex);
    }
    return textureSampleLevel(volume_tex, linear_clamp, pos_in_tex, 0.0).r;
}

fn normalised_scalar(pos_in_tex: vec3<f32>) -> f32 {
    let texel = volume_texel(pos_in_tex);
    return clamp(texel * u.value_scale + u.value_offset, 0.0, 1.0);
}

// Entry i holds v = i / (N − 1); s is already clamped to [0, 1].
fn classify(s: f32) -> vec4<f32> {
    let x = s * f32(TF_TABLE_LEN - 1u);
    let i = min(u32(x), TF_TABLE_LEN - 2u);
    let pair = tf_pairs[i];
    let a = vec4<f32>(unpack2x16float(pair.x), unpack2x16float(pair.y));
    let b = vec4<f32>(unpack2x16float(pair.z), unpack2x16float(pair.w));
    return mix(a, b, x - f32(i));
}
