// Principal curvatures of an isosurface from the gradient g and Hessian H of the
// field (Kindlmann et al., "Curvature-Based Transfer Functions for Direct Volume
// Rendering", 2003):
//     n = −g / |g|,   P = I − n nᵀ,   G = −P H P / |g|,
//     T = trace(G),   F = |G|_F,   κ₁,₂ = (T ± √(2F² − T²)) / 2.
// g and H come from central and second differences one voxel apart in texture
// space, taken to scene space by M = tex_from_scene: g = Mᵀ g_tex, H = Mᵀ H_tex M.

#import "common/raycast_bindings.wgsl"
#import "common/classify.wgsl"

struct SurfaceDifferentials {
    gradient: vec3<f32>,  // scene space
    hessian: mat3x3<f32>, // scene space
}

fn tex_from_scene3() -> mat3x3<f32> {
    return mat3x3<f32>(u.tex_from_scene[0].xyz, u.tex_from_scene[1].xyz, u.tex_from_scene[2].xyz);
}

fn surface_differentials(p: vec3<f32>) -> SurfaceDifferentials {
    let h = 1.0 / u.volume_dims;
    let e = array<vec3<f32>, 3>(vec3<f32>(h.x, 0.0, 0.0), vec3<f32>(0.0, h.y, 0.0), vec3<f32>(0.0, 0.0, h.z));
    let centre = normalised_scalar(p);
    var g_tex = vec3<f32>(0.0);
    var h_tex = mat3x3<f32>(vec3<f32>(0.0), vec3<f32>(0.0), vec3<f32>(0.0));
    for (var i = 0u; i < 3u; i++) {
        let plus = normalised_scalar(p + e[i]);
        let minus = normalised_scalar(p - e[i]);
        g_tex[i] = (plus - minus) / (2.0 * h[i]);
        h_tex[i][i] = (plus - 2.0 * centre + minus) / (h[i] * h[i]);
        for (var j = i + 1u; j < 3u; j++) {
            let mixed = (normalised_scalar(p + e[i] + e[j]) - normalised_scalar(p + e[i] - e[j])
                - normalised_scalar(p - e[i] + e[j]) + normalised_scalar(p - e[i] - e[j]))
                / (4.0 * h[i] * h[j]);
            h_tex[i][j] = mixed;
            h_tex[j][i] = mixed;
        }
    }
    let m = tex_from_scene3();
    return SurfaceDifferentials(transpose(m) * g_tex, transpose(m) * h_tex * m);
}

// (κ₁, κ₂) in 1 / scene units, κ₁ ≥ κ₂; positive where the surface bulges towards
// lower values (a blob of high values is convex).
fn principal_curvatures(d: SurfaceDifferentials) -> vec2<f32> {
    let len = length(d.gradient);
    if len < 1e-12 {
        return vec2<f32>(0.0);
    }
    let n = -d.gradient / len;
    let identity = mat3x3<f32>(vec3<f32>(1.0, 0.0, 0.0), vec3<f32>(0.0, 1.0, 0.0), vec3<f32>(0.0, 0.0, 1.0));
    let proj = identity - mat3x3<f32>(n * n.x, n * n.y, n * n.z);
    let g = proj * d.hessian * proj * (-1.0 / len);
    let trace = g[0][0] + g[1][1] + g[2][2];
    var frobenius2 = 0.0;
    for (var c = 0u; c < 3u; c++) {
        frobenius2 += dot(g[c], g[c]);
    }
    let root = sqrt(max(2.0 * frobenius2 - trace * trace, 0.0));
    return vec2<f32>(trace + root, trace - root) * 0.5;
}

// The edge of one voxel in scene units: (N_x N_y N_z |det M|)^(−1/3).
fn scene_voxel_size() -> f32 {
    let det = abs(determinant(tex_from_scene3()));
    return pow(max(u.volume_dims.x * u.volume_dims.y * u.volume_dims.z * det, 1e-30), -1.0 / 3.0);
}
