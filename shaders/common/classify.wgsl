// Post-classification: interpolate the scalar trilinearly, map it to [0, 1], then
// interpolate the transfer-function table linearly at it.
//
// The table is the classic 1D TF texture (rgba16float) read through the linear
// sampler: the texture unit does the interpolation on GPUs, and on
// CPUs (lavapipe) its sampler fetches all lanes at once, where a storage-buffer load
// at a per-lane index goes lane by lane (2.2x slower DVR, docs/performance.md).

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

// Entry i holds v = i / (N − 1) and sits at the centre of texel i, u = (i + ½) / N,
// so v maps to u = (v (N − 1) + ½) / N, and the linear sampler interpolates the two
// entries around it; s is already clamped to [0, 1].
fn classify(s: f32) -> vec4<f32> {
    let n = f32(TF_TABLE_LEN);
    let u_tf = (s * (n - 1.0) + 0.5) / n;
    return textureSampleLevel(tf_table, linear_clamp, u_tf, 0.0);
}
