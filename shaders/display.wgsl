// Linear float image → 8-bit display image: clamp to [0, 1] and apply the sRGB
// transfer function (IEC 61966-2-1) to colour; alpha stays linear.

@group(0) @binding(0) var linear_image: texture_2d<f32>;
@group(0) @binding(1) var display_image: texture_storage_2d<rgba8unorm, write>;

fn srgb_encode(c: vec3<f32>) -> vec3<f32> {
    let x = clamp(c, vec3<f32>(0.0), vec3<f32>(1.0));
    let low = x * 12.92;
    let high = 1.055 * pow(x, vec3<f32>(1.0 / 2.4)) - 0.055;
    return select(high, low, x <= vec3<f32>(0.0031308));
}

@compute @workgroup_size(8, 8, 1)
fn display_main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let size = textureDimensions(linear_image);
    if any(gid.xy >= size) {
        return;
    }
    let c = textureLoad(linear_image, gid.xy, 0);
    textureStore(display_image, gid.xy, vec4<f32>(srgb_encode(c.rgb), clamp(c.a, 0.0, 1.0)));
}
