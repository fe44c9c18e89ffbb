// Linear float image → 8-bit display image, through a running mean.
//
// Progressive refinement renders the same view again with new random offsets
// (`frame_index`) and shows the mean of the n frames so far:
//
//     S_n = S_(n−1) + C_n   (S_1 = C_1),      display = encode(S_n / n)
//
// `encode` scales colour by the exposure 2^EV, tone-maps it into [0, 1]
//     clamp     x
//     reinhard  x · L_d / L,  L_d = L / (1 + L),  L = luminance(x) (Reinhard et al. 2002)
//     aces      x (2.51 x + 0.03) / (x (2.43 x + 0.59) + 0.14)  (Narkowicz 2015)
// then clamps and applies the sRGB transfer function (IEC 61966-2-1); alpha stays
// linear. With n = 1 this is the plain conversion of the frame just rendered.
//
// For the convergence estimate it also sums each frame's squared luminance,
//     Q_n = Q_(n−1) + Y_n²,   Var[mean] ≈ (Q_n / n − (S_n,Y / n)²) / (n − 1)
// (RenderTarget::read_convergence).
//
// The sums are written only where a second frame needs them: lavapipe stores to
// (and loads from) a storage buffer at a per-lane index one lane at a time, and the
// two stores cost about 2 ms of a 512² frame on 2 CPU cores, the two loads about 5
// (docs/performance.md). So a mean's first frame only encodes (SUMS = 0: nothing
// else is read from the sums while n = 1, RenderTarget::read_mean reads the linear
// image itself). Before a second frame overwrites the linear image, one pass with
// SUMS = 1 starts the sums from it, S_1 = C_1 and Q_1 = Y_1²; the second and later
// frames add to them (SUMS = 2).

struct DisplayUniforms {
    // Frames in the mean, this one included (≥ 1).
    samples: u32,
    // ToneMap::shader_id.
    tone_map: u32,
    // 2^exposure_stops.
    exposure: f32,
    _pad: u32,
}

@group(0) @binding(0) var linear_image: texture_2d<f32>;
@group(0) @binding(1) var display_image: texture_storage_2d<rgba8unorm, write>;
@group(0) @binding(2) var<storage, read_write> running_sum: array<vec4<f32>>;
@group(0) @binding(3) var<uniform> display_uniforms: DisplayUniforms;
// Read once per invocation into `d` (see read_raycast_uniforms in
// common/raycast_bindings.wgsl).
var<private> d: DisplayUniforms;

fn read_display_uniforms() {
    d = display_uniforms;
}

@group(0) @binding(4) var<storage, read_write> running_square: array<f32>;

// 0: encode the frame only (n = 1); 1: start the sums from it; 2: add it to them
// (n > 1). Fixed per pipeline (passes::display::Sums).
override SUMS: u32 = 2u;

fn srgb_encode(c: vec3<f32>) -> vec3<f32> {
    let x = clamp(c, vec3<f32>(0.0), vec3<f32>(1.0));
    let low = x * 12.92;
    let high = 1.055 * pow(x, vec3<f32>(1.0 / 2.4)) - 0.055;
    return select(high, low, x <= vec3<f32>(0.0031308));
}

fn tone_map(c: vec3<f32>) -> vec3<f32> {
    let x = max(c * d.exposure, vec3<f32>(0.0));
    if d.tone_map == 1u {
        let l = dot(x, vec3<f32>(0.2126, 0.7152, 0.0722));
        return x / (1.0 + l);
    }
    if d.tone_map == 2u {
        return x * (2.51 * x + 0.03) / (x * (2.43 * x + 0.59) + 0.14);
    }
    return x;
}

@compute @workgroup_size(8, 8, 1)
fn display_main(@builtin(global_invocation_id) gid: vec3<u32>) {
    read_display_uniforms();
    let size = textureDimensions(linear_image);
    if any(gid.xy >= size) {
        return;
    }
    let i = gid.y * size.x + gid.x;
    let c = textureLoad(linear_image, gid.xy, 0);
    let y = dot(c.rgb, vec3<f32>(0.2126, 0.7152, 0.0722));
    var sum = c;
    var square = y * y;
    if SUMS == 2u {
        sum += running_sum[i];
        square += running_square[i];
    }
    if SUMS != 0u {
        running_sum[i] = sum;
        running_square[i] = square;
    }
    let mean = sum / f32(max(d.samples, 1u));
    if SUMS != 1u {
        textureStore(display_image, gid.xy, vec4<f32>(srgb_encode(tone_map(mean.rgb)), clamp(mean.a, 0.0, 1.0)));
    }
}
