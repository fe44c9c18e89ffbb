// Isosurface ray casting (tutorial, "Isosurface Ray-Casting"): between consecutive
// samples s_{i−1} and s_i the surface s = v is crossed when the two lie on opposite
// sides of v. The crossing is refined by regula falsi, secant steps that keep the
// bracket,
//     t ← t_a + (t_b − t_a) · f_a / (f_a − f_b),   f = s(t) − v,
// (REFINE_STEPS of them, then one more secant), and shaded with the Blinn–Phong model
// on the gradient (central differences, common/gradients.wgsl):
//     c = k_a c_s + k_d c_s |n·l| + k_s |n·h|^shininess,
// with a headlight: l = h = −(view direction), two-sided.

#import "common/raycast_bindings.wgsl"
#import "common/ray.wgsl"
#import "common/classify.wgsl"
#import "common/gradients.wgsl"

const REFINE_STEPS: u32 = 6u;
const K_AMBIENT: f32 = 0.15;
const K_DIFFUSE: f32 = 0.75;
const K_SPECULAR: f32 = 0.3;
const SHININESS: f32 = 40.0;

fn isovalue(k: u32) -> f32 {
    return raycast_uniforms.iso_values[k / 4u][k % 4u];
}

// The surface whose isovalue is nearest to the field value s (the one a G-buffer
// hit lies on).
fn nearest_surface(s: f32) -> u32 {
    var best = 0u;
    for (var k = 1u; k < u.iso_count; k++) {
        best = select(best, k, abs(s - isovalue(k)) < abs(s - isovalue(best)));
    }
    return best;
}

// Where f = s − v changes sign in [t_a, t_b]; f_a and f_b have opposite signs.
fn refine_crossing(m: RayMarch, v: f32, t0: f32, f0: f32, t1: f32, f1: f32) -> f32 {
    var t_a = t0;
    var f_a = f0;
    var t_b = t1;
    var f_b = f1;
    for (var k = 0u; k < REFINE_STEPS; k++) {
        let t = t_a + (t_b - t_a) * f_a / (f_a - f_b);
        let f = normalised_scalar(position_at(m, t)) - v;
        if (f < 0.0) == (f_a < 0.0) {
            t_a = t;
            f_a = f;
        } else {
            t_b = t;
            f_b = f;
        }
    }
    return t_a + (t_b - t_a) * f_a / (f_a - f_b);
}

// ∇s in scene space at texture position p, by central differences.
fn scene_gradient(p: vec3<f32>) -> vec3<f32> {
    return scene_gradient_from_voxel(central_gradient(p));
}

fn shade_surface(color: vec3<f32>, gradient: vec3<f32>, view_dir: vec3<f32>) -> vec3<f32> {
    let len = length(gradient);
    let n = select(-view_dir, gradient / max(len, 1e-30), len > 1e-12);
    let l = -view_dir;
    let n_dot_l = abs(dot(n, l));
    return color * (K_AMBIENT + K_DIFFUSE * n_dot_l) + vec3<f32>(K_SPECULAR * pow(n_dot_l, SHININESS));
}
