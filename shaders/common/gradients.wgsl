// The gradient ∇s, the normal of local illumination (tutorial, "Light Interaction":
// gradients from central differences or a precomputed gradient volume).
//
// Central differences, one voxel apart (6 fetches):
//     ∂s/∂x ≈ (s(x + 1) − s(x − 1)) / 2
// The 3×3×3 Sobel operator smooths across the other two axes with weights
// w = (1, 2, 1) (26 fetches):
//     ∂s/∂x ≈ Σ_{j,k} w_j w_k (s(x + 1, j, k) − s(x − 1, j, k)) / 32
// A precomputed volume (gradient_volume*.wgsl, either filter at voxel centres) costs
// one trilinear fetch, which also brings the sample's value (illumination.wgsl's
// fetch_sample). A multiresolution volume's precomputed gradients are its gradient
// atlas (lumivox_multires::blocks: each level's the mean of the finer ones),
// sampled as its values are (common/multires.wgsl); a sample then takes its value
// from the value atlas (16 bits) and, only if it is lit, ∇ from the gradient atlas:
// two fetches where on-the-fly differences take seven. All three give ∇s in voxel index space: normalised value per
// voxel; scene_gradient_from_voxel turns it into scene space for the lighting. (The
// on-the-fly filters differentiate the value clamped to the window, the precomputed
// volume the unclamped one: where the window saturates, say in bone above it, the
// former see a flat field and the latter the data's edges.)

#import "common/raycast_bindings.wgsl"
#import "common/lighting_bindings.wgsl"
#import "common/classify.wgsl"

// 0 central differences, 1 Sobel, 2 the precomputed volume; fixed per pipeline.
override GRADIENT: u32 = 0u;
// 0: unshaded (emission–absorption), 1: Blinn–Phong with the frame's lights.
override SHADING: u32 = 0u;

// A sample's normalised value and, when the pipeline reads precomputed gradients, its
// gradient per voxel (zero otherwise: computed later, if the sample is lit).
struct Sample {
    s: f32,
    gradient: vec3<f32>,
}

// The precomputed ∇s (xyz) at texture position p: the gradient volume's (with the
// value in w) or the gradient atlas's.
fn gradient_volume_sample(p: vec3<f32>) -> vec4<f32> {
    if MULTIRES != 0u {
        return multires_fetch(gradient_tex, p, GRADIENT_MEAN);
    }
    return textureSampleLevel(gradient_tex, linear_clamp, p, 0.0);
}

// One fetch for both where the gradient volume is read: it carries the value in w.
// (A multiresolution volume's gradient atlas does not: sample_color fetches ∇.)
fn fetch_sample(p: vec3<f32>) -> Sample {
    if SHADING == 1u && GRADIENT == 2u && MULTIRES == 0u {
        let t = gradient_volume_sample(p);
        return Sample(clamp(t.w * u.value_scale + u.value_offset, 0.0, 1.0), t.xyz * u.value_scale);
    }
    return Sample(normalised_scalar(p), vec3<f32>(0.0));
}

fn central_gradient(p: vec3<f32>) -> vec3<f32> {
    let h = 1.0 / u.volume_dims;
    let dx = vec3<f32>(h.x, 0.0, 0.0);
    let dy = vec3<f32>(0.0, h.y, 0.0);
    let dz = vec3<f32>(0.0, 0.0, h.z);
    return 0.5 * vec3<f32>(
        normalised_scalar(p + dx) - normalised_scalar(p - dx),
        normalised_scalar(p + dy) - normalised_scalar(p - dy),
        normalised_scalar(p + dz) - normalised_scalar(p - dz),
    );
}

fn sobel_weight(offset: i32) -> f32 {
    return select(1.0, 2.0, offset == 0);
}

fn sobel_gradient(p: vec3<f32>) -> vec3<f32> {
    let h = 1.0 / u.volume_dims;
    var g = vec3<f32>(0.0);
    for (var k = -1; k <= 1; k++) {
        for (var j = -1; j <= 1; j++) {
            for (var i = -1; i <= 1; i++) {
                if i == 0 && j == 0 && k == 0 {
                    continue;
                }
                let s = normalised_scalar(p + vec3<f32>(f32(i), f32(j), f32(k)) * h);
                // Each axis differentiates along itself and smooths along the others.
                g += s * vec3<f32>(
                    f32(i) * sobel_weight(j) * sobel_weight(k),
                    f32(j) * sobel_weight(i) * sobel_weight(k),
                    f32(k) * sobel_weight(i) * sobel_weight(j),
                );
            }
        }
    }
    return g / 32.0;
}

// ∇s per voxel at texture position p (a separate fetch; lit DVR samples get theirs
// with the value from fetch_sample).
fn voxel_gradient(p: vec3<f32>) -> vec3<f32> {
    if GRADIENT == 2u {
        return gradient_volume_sample(p).xyz * u.value_scale;
    } else if GRADIENT == 1u {
        return sobel_gradient(p);
    }
    return central_gradient(p);
}

// Per voxel → per texture unit (× dims) → scene space (∇_scene = (tex_from_scene)ᵀ ∇_tex).
fn scene_gradient_from_voxel(g: vec3<f32>) -> vec3<f32> {
    let m = mat3x3<f32>(u.tex_from_scene[0].xyz, u.tex_from_scene[1].xyz, u.tex_from_scene[2].xyz);
    return transpose(m) * (g * u.volume_dims);
}
