// The grey shadow volume as slice pairs, for CPU devices (VolumeLayout::SlicePairs):
// layer z of a 2D array holds the transmittance of slices z and min(z + 1, D − 1),
//     pairs(x, y, z) = (T(x, y, z), T(x, y, min(z + 1, D − 1))),
// so that a lit sample's trilinear lookup of T is one bilinear sample of layer ⌊z⌋
// and a lerp (shadow_pair_transmittance in common/illumination.wgsl, as
// slice_pair_texel in common/classify.wgsl reads the volume). lavapipe's sampler
// reads eight texels of eight bytes for a 3D rgba16float sample and four here.
// Grey shadows only (colored_shadows = 0, where T_r = T_g = T_b): two slices of RGB
// would not fit in one texel.

// It binds only its own group (its pipeline reads neither the volume nor the
// lighting uniforms).

@group(0) @binding(0) var shadow_in: texture_3d<f32>;
@group(0) @binding(1) var pairs_out: texture_storage_2d_array<rg32float, write>;

@compute @workgroup_size(8, 8, 1)
fn shadow_volume_pairs_main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let dims = textureDimensions(shadow_in);
    if any(gid >= dims) {
        return;
    }
    let here = vec3<i32>(gid);
    let next = vec3<i32>(here.xy, min(here.z + 1, i32(dims.z) - 1));
    let t = vec2<f32>(textureLoad(shadow_in, here, 0).r, textureLoad(shadow_in, next, 0).r);
    textureStore(pairs_out, here.xy, here.z, vec4<f32>(t, 0.0, 0.0));
}
