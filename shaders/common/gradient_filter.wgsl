// The precomputed gradient volume's texel at voxel c: ∇ of the raw texel value per
// voxel (xyz), by central differences or Sobel (common/gradients.wgsl has the
// formulas) with neighbours clamped at the border, and the raw value itself (w), so
// that a lit sample needs a single fetch for both. Built once per volume and filter
// (gradient_volume*.wgsl).

#import "common/raycast_bindings.wgsl"
#import "common/multires.wgsl"

// 0 central differences, 1 Sobel.
override FILTER: u32 = 0u;

fn texel(i: vec3<i32>) -> f32 {
    let last = vec3<i32>(u.volume_dims) - 1;
    let c = clamp(i, vec3<i32>(0), last);
    if MULTIRES != 0u {
        return multires_texel((vec3<f32>(c) + 0.5) / u.volume_dims);
    }
    if VOLUME_LAYOUT == 1u {
        return textureLoad(volume_slices, c.xy, c.z, 0).r;
    }
    return textureLoad(volume_tex, c, 0).r;
}

fn sobel_weight_of(offset: i32) -> f32 {
    return select(1.0, 2.0, offset == 0);
}

fn gradient_texel(c: vec3<i32>) -> vec4<f32> {
    var g = vec3<f32>(0.0);
    if FILTER == 1u {
        for (var k = -1; k <= 1; k++) {
            for (var j = -1; j <= 1; j++) {
                for (var i = -1; i <= 1; i++) {
                    let s = texel(c + vec3<i32>(i, j, k));
                    g += s * vec3<f32>(
                        f32(i) * sobel_weight_of(j) * sobel_weight_of(k),
                        f32(j) * sobel_weight_of(i) * sobel_weight_of(k),
                        f32(k) * sobel_weight_of(i) * sobel_weight_of(j),
                    );
                }
            }
        }
        g /= 32.0;
    } else {
        g = 0.5 * vec3<f32>(
            texel(c + vec3<i32>(1, 0, 0)) - texel(c - vec3<i32>(1, 0, 0)),
            texel(c + vec3<i32>(0, 1, 0)) - texel(c - vec3<i32>(0, 1, 0)),
            texel(c + vec3<i32>(0, 0, 1)) - texel(c - vec3<i32>(0, 0, 1)),
        );
    }
    return vec4<f32>(g, texel(c));
}
