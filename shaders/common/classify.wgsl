// Post-classification: interpolate the scalar trilinearly, map it to [0, 1], then
// look the transfer function up in its baked table at the nearest entry.
//
// The table is the classic 1D TF texture (rgba16float). With TF_TABLE_LEN = 4096
// entries the nearest entry is at most 1/8190 away from the value, below what an
// 8-bit volume resolves (1/255), so a linear filter between entries changes no
// image (docs/performance.md: RMS 0.0001-0.0002 against the linearly filtered 1024
// table on the three peer scenes). A texel load is a texture read, which lavapipe
// fetches for all lanes at once (a storage-buffer load at a per-lane index goes
// lane by lane: 2.2x slower DVR), and one texel is half the work of the filtered
// two: plain DVR went from 0.63 to 0.69-0.73 of the fetch-only ceiling.

#import "common/raycast_bindings.wgsl"
#import "common/multires.wgsl"

// The raw texel at a volume texture position: the volume texture's trilinear
// sample, or a multiresolution volume's (common/multires.wgsl).
fn volume_texel(pos_in_tex: vec3<f32>) -> f32 {
    if MULTIRES != 0u {
        return multires_texel(pos_in_tex);
    }
    if VOLUME_LAYOUT == 1u {
        return slice_pair_texel(pos_in_tex);
    }
    return textureSampleLevel(volume_tex, linear_clamp, pos_in_tex, 0.0).r;
}

// The same trilinear sample from slice pairs: with z = p_z · D − ½ the position
// between slice centres (clamped to [0, D − 1], as the sampler clamps to the edge)
// and k = ⌊z⌋, layer k's bilinear sample at p_xy gives the slices' values
// (v_k, v_k+1), and
//     v(p) = (1 − f) · v_k + f · v_k+1,   f = z − k.
// lavapipe's sampler reads four texels for it where a 3D sample reads eight, and the
// weight f is f32 where the 3D sampler's is 8-bit fixed point.
fn slice_pair_texel(pos_in_tex: vec3<f32>) -> f32 {
    return slice_pair_sample(volume_slices, u.volume_dims.z, pos_in_tex);
}

// The trilinear sample at p of slice pairs of `depth` slices (the volume's, or the
// shadow volume's: shadow_volume_pairs.wgsl).
fn slice_pair_sample(pairs: texture_2d_array<f32>, depth: f32, p: vec3<f32>) -> f32 {
    let z = clamp(p.z * depth - 0.5, 0.0, depth - 1.0);
    let k = floor(z);
    let pair = textureSampleLevel(pairs, linear_clamp, p.xy, i32(k), 0.0).rg;
    return mix(pair.x, pair.y, z - k);
}

fn normalised_scalar(pos_in_tex: vec3<f32>) -> f32 {
    let texel = volume_texel(pos_in_tex);
    return clamp(texel * u.value_scale + u.value_offset, 0.0, 1.0);
}

// Entry i holds v = i / (N − 1), so the entry nearest v is i = ⌊v (N − 1) + ½⌋,
// which lies in 0 ..= N − 1 since s is already clamped to [0, 1].
fn classify(s: f32) -> vec4<f32> {
    let nearest_entry = i32(s * f32(TF_TABLE_LEN - 1u) + 0.5);
    return textureLoad(tf_table, nearest_entry, 0);
}
