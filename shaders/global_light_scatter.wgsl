// In-scattering of the key light (Hernell et al. 2008; tutorial, "In-scattering").
// One thread per map voxel s0; for each direction ω_j, M samples
// s_m = s0 + m Δ ω_j, Δ = R_Ω / M, composite the direct light they receive:
//     I_j(s0) = (1/M) Σ_m I_d(s_m) Π_{i<m} (1 − α(s_i))
// with α from the TF table for a step Δ (coloured like the shadows). Directions are
// weighted by the Henyey–Greenstein phase function of the angle between ω_j and
// the way to the light, φ_j = HG(ω_j · l), so the map holds the weighted mean
//     I_s = Σ_j φ_j I_j / Σ_j φ_j            (rgb; a: Σ_j φ_j so far).
// A dispatch adds directions first .. first + count to a map of `first`:
//     I_s = (W_stored I_stored + Σ_new φ_j I_j) / (W_stored + Σ_new φ_j)
// which for g = 0 and one direction per frame is the tutorial's progressive
// I = I_new / j + (1 − 1/j) I_stored. With skipping, voxels no visible sample reads
// get I_s = 1 for one fetch.

#import "common/global_light.wgsl"
#import "common/classify.wgsl"

fn henyey_greenstein(cos_theta: f32) -> f32 {
    let g = gl.anisotropy;
    return (1.0 - g * g) / pow(max(1.0 + g * g - 2.0 * g * cos_theta, 1e-6), 1.5);
}

fn scatter_direction(p: vec3<f32>, j: u32) -> vec3<f32> {
    let dir = tex_from_scene3() * global_uniforms.directions[j].xyz;
    let delta = gl.radius_scene / f32(gl.samples);
    // The table's opacity is for a step of table_step_voxels voxels (voxels_along).
    let delta_steps = delta * voxels_along(dir) / gl.table_step_voxels;
    var transmittance = vec3<f32>(1.0);
    var light_in = vec3<f32>(0.0);
    for (var m = 0u; m < gl.samples; m++) {
        let x = p + dir * (f32(m) * delta);
        light_in += direct_light(x) * transmittance;
        let src = select(vec4<f32>(0.0), classify(normalised_scalar(x)), kept(x));
        let tau = -log(max(1.0 - src.a, 1e-6)) * delta_steps;
        transmittance *= exp(-tau * chroma_factors(src.rgb));
    }
    return light_in / f32(gl.samples);
}

@compute @workgroup_size(4, 4, 4)
fn global_light_scatter_main(@builtin(global_invocation_id) gid: vec3<u32>) {
    read_raycast_uniforms();
    read_lighting_uniforms();
    read_global_uniforms();
    if any(gid >= gl.map_dims) {
        return;
    }
    let p = map_voxel_position(gid);
    if !read_by_visible_samples(p) {
        textureStore(global_out, gid, vec4<f32>(1.0, 1.0, 1.0, 0.0));
        return;
    }
    let l = to_light(0u, p, 0u, 1u, 0.0).xyz;
    var sum = vec3<f32>(0.0);
    var weight = 0.0;
    for (var j = gl.first; j < gl.first + gl.count; j++) {
        let w = henyey_greenstein(dot(global_uniforms.directions[j].xyz, l));
        sum += w * scatter_direction(p, j);
        weight += w;
    }
    var stored = vec4<f32>(0.0);
    if gl.first > 0u {
        stored = textureLoad(scatter_previous, gid, 0);
    }
    let total = stored.a + weight;
    textureStore(global_out, gid, vec4<f32>((stored.a * stored.rgb + sum) / max(total, 1e-20), total));
}
