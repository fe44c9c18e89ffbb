// Local ambient occlusion map (Hernell, Ljung & Ynnerman 2007; tutorial, "Local
// Ambient Occlusion in DVR"). One thread per map voxel x; for each direction ω_k it
// adds, M samples s_m = a + (m − ½) Δ apart by Δ = (R_Ω − a) / M,
//     I_k(x) = Σ_m (1/M) (1 + c_E(s_m)) T_m          (light at each sample point)
//     I_k(x) = Π_m (1 − α_m) + Σ_m (1/M) c_E(s_m) T_m  (light at the boundary only)
//     T_m    = Π_{i<m} (1 − α_i) · (1 − α_m)^½
// the midpoint rule of I_k = ∫_a^R 1/(R − a) (1 + c_E(s)) exp(−∫_a^s τ) ds, with
// c_E = e(s) · c(s) the TF's emission channel times its colour. Samples outside the
// volume, the crop box or the clip planes are empty.
//
// A dispatch adds directions first .. first + count to the map of first directions:
//     I = (Σ_new I_k + first · I_stored) / (first + count)
// which for one direction per frame is the tutorial's progressive
// I = I_new / j + (1 − 1/j) · I_stored. Output: rgb the emitted light, a the
// occlusion light I_k; the ray caster adds them (common/illumination.wgsl).
// With skipping, voxels far from anything visible get I = 1 for one fetch.

#import "common/raycast_bindings.wgsl"
#import "common/ray.wgsl"
#import "common/classify.wgsl"
#import "common/lao_uniforms.wgsl"

@group(2) @binding(0) var lao_out: texture_storage_3d<rgba16float, write>;
@group(2) @binding(1) var lao_previous: texture_3d<f32>;
@group(2) @binding(2) var<uniform> lao_uniforms: LaoUniforms;
// Read once per invocation into `lao` (see read_raycast_uniforms in
// common/raycast_bindings.wgsl); arrays are read from the block.
var<private> lao: LaoUniforms;

fn read_lao_uniforms() {
    lao = lao_uniforms;
}

fn emission_strength(s: f32) -> f32 {
    let x = s * f32(EMISSION_TABLE_LEN - 1u);
    let i = min(u32(x), EMISSION_TABLE_LEN - 2u);
    let j = i + 1u;
    return mix(lao_uniforms.emission[i / 4u][i % 4u], lao_uniforms.emission[j / 4u][j % 4u], x - f32(i));
}

// (emitted light, occlusion light I_k) along direction k from texture position p.
fn lao_direction(p: vec3<f32>, k: u32) -> vec4<f32> {
    let tex_from_scene3 = mat3x3<f32>(u.tex_from_scene[0].xyz, u.tex_from_scene[1].xyz, u.tex_from_scene[2].xyz);
    let dir = tex_from_scene3 * lao_uniforms.directions[k].xyz;
    let delta = (lao.radius_scene - lao.start_scene) / f32(lao.samples);
    // The table's opacity is for a step of table_step_voxels voxels (voxels_along).
    let delta_steps = delta * voxels_along(dir) / lao.table_step_voxels;
    var transmittance = 1.0;
    var light_in = 0.0;
    var emitted = vec3<f32>(0.0);
    for (var m = 0u; m < lao.samples; m++) {
        let x = p + dir * (lao.start_scene + (f32(m) + 0.5) * delta);
        let s = normalised_scalar(x);
        let src = select(vec4<f32>(0.0), classify(s), kept(x));
        // τ_m = −ln(1 − α_table) · Δ / table step.
        let tau = -log(max(1.0 - src.a, 1e-6)) * delta_steps;
        let half_step = exp(-0.5 * tau);
        let t_mid = transmittance * half_step;
        light_in += t_mid;
        emitted += emission_strength(s) * src.rgb * t_mid;
        transmittance = t_mid * half_step;
    }
    let n = f32(lao.samples);
    let occlusion_light = select(light_in / n, transmittance, lao.boundary == 1u);
    return vec4<f32>(emitted / n, occlusion_light);
}

@compute @workgroup_size(4, 4, 4)
fn lao_map_main(@builtin(global_invocation_id) gid: vec3<u32>) {
    read_raycast_uniforms();
    read_lao_uniforms();
    if any(gid >= lao.map_dims) {
        return;
    }
    let p = (vec3<f32>(gid) + 0.5) / vec3<f32>(lao.map_dims);
    // Directions added: none where nothing visible reads the voxel (it keeps
    // I = 1), so that a workgroup in empty space costs one fetch.
    let added = select(0u, lao.count, read_by_visible_samples(p));
    var sum = vec4<f32>(0.0, 0.0, 0.0, f32(lao.count - added));
    for (var k = lao.first; k < lao.first + added; k++) {
        sum += lao_direction(p, k);
    }
    let stored = textureLoad(lao_previous, gid, 0);
    let blended = (sum + f32(lao.first) * stored) / f32(lao.first + lao.count);
    textureStore(lao_out, gid, blended);
}
