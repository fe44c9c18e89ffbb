// The precomputed gradient volume: ∇ of the raw texel value per voxel at every voxel
// centre, by central differences or Sobel (common/gradients.wgsl has the formulas),
// with neighbours clamped at the border. Stored as rgba16float (xyz: ∇, w: |∇|) and
// read trilinearly by the ray caster, so Phong shading costs one fetch, not 6 or 26.
// Built once per volume and filter.

#import "common/raycast_bindings.wgsl"

// 0 central differences, 1 Sobel.
override FILTER: u32 = 0u;

@group(2) @binding(0) var gradient_out: texture_storage_3d<rgba16float, write>;

fn texel(i: vec3<i32>) -> f32 {
    let last = vec3<i32>(u.volume_dims) - 1;
    return textureLoad(volume_tex, clamp(i, vec3<i32>(0), last), 0).r;
}

fn weight(offset: i32) -> f32 {
    return select(1.0, 2.0, offset == 0);
}

@compute @workgroup_size(4, 4, 4)
fn gradient_volume_main(@builtin(global_invocation_id) gid: vec3<u32>) {
    if any(vec3<f32>(gid) >= u.volume_dims) {
        return;
    }
    let c = vec3<i32>(gid);
    var g = vec3<f32>(0.0);
    if FILTER == 1u {
        for (var k = -1; k <= 1; k++) {
            for (var j = -1; j <= 1; j++) {
                for (var i = -1; i <= 1; i++) {
                    let s = texel(c + vec3<i32>(i, j, k));
                    g += s * vec3<f32>(
                        f32(i) * weight(j) * weight(k),
                        f32(j) * weight(i) * weight(k),
                        f32(k) * weight(i) * weight(j),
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
    textureStore(gradient_out, c, vec4<f32>(g, length(g)));
}
