// Local illumination with shadows (tutorial, "Light Interaction"). Blinn–Phong per
// light j, on the normal n = −∇s/|∇s| (facing the viewer when two-sided), with
// l_j towards the light, h_j = normalize(l_j − view direction):
//     c = k_a c_s + Σ_j V_j L_j (k_d c_s mix(1, n·l_j, w) + k_s w (n·h_j)^shininess)
// V_j is the light's transmittance to the sample, by the frame's shadow mode, and
// w = min(|∇s| / gradient_threshold, 1) fades out the directional terms where the
// gradient is too weak to be a normal, so homogeneous regions do not sparkle but
// are still lit and shadowed. The cached modes hold the first light (the key light);
// the others are unshadowed in them.

#import "common/raycast_bindings.wgsl"
#import "common/lighting_bindings.wgsl"
#import "common/classify.wgsl"
#import "common/gradients.wgsl"
#import "common/shadow_rays.wgsl"
#import "common/light_space.wgsl"
#import "common/environment.wgsl"

// AmbientOcclusion::shader_id: 0 a constant ambient light; 1 local ambient
// occlusion, light = I_bias + (1 − I_bias) · (I_occlusion + I_emitted) from the map;
// 2 dynamic ambient occlusion, light = I_bias + (1 − I_bias) · (1 − O_env + b E_rgb)
// with the environment E_env of the clustered local histograms.
override AMBIENT: u32 = 0u;

// 1: the key light's visibility is global light propagation's,
// I_bias + (1 − I_bias) · I_s from the in-scattering map (Hernell et al. 2008).
override GLOBAL: u32 = 0u;

// 1: the environment lights shaded samples, diffuse from the irradiance map and
// specular from lobe directions (common/environment.wgsl):
//     c += I_env (k_d c_s mix(D̄, D(n), w) + k_s w S)
override ENVIRONMENT: u32 = 0u;

// 1: the key light's visibility is the 3D light map's translucent light
// mix(T, I, s) (Kniss et al. 2002; lumivox_scene::light_map).
override LIGHT_MAP: u32 = 0u;

// ShadowMode::shader_id: 0 none, 1 rays, 2 opaque rays, 3 shadow volume, 4 shadow
// map, 5 deep shadow map.
override SHADOWS: u32 = 0u;

// With SHADOWS = 3: 1 reads the grey shadow volume's slice pairs (shadow_pairs,
// RaycastVariant::shadow_pairs), 0 the rgba16float 3D texture. Fixed per pipeline.
override SHADOW_PAIRS: u32 = 0u;

// The number of lights `illuminate` loops over, fixed per pipeline, so that the loop
// has a constant length and reads each light's uniforms at a constant index (the
// shader compiler unrolls it; on lavapipe a bound read from the uniforms cost 8–10%
// of a shaded frame). DYNAMIC_LIGHTS, the default for kernels that do not set it:
// light.light_count.
const DYNAMIC_LIGHTS: u32 = 0xffffffffu;
override LIGHT_COUNT: u32 = 0xffffffffu;

// How the specular term (n·h)^shininess is taken, fixed per pipeline
// (specular_power_bits): 0 by pow, as exp2(shininess · log2 x); k > 0 when the
// shininess is a whole number n < 2^k, by squaring: x^n = Π_{b : bit b of n set} x^(2^b),
// k multiplications of x by itself. On lavapipe pow cost 12% of a shaded frame, the
// squarings a fifth of that; the two agree to rounding.
override SHININESS_BITS: u32 = 0u;

fn specular_power(x: f32) -> f32 {
    if SHININESS_BITS == 0u {
        return pow(x, light.shininess);
    }
    let n = u32(light.shininess);
    var power = 1.0;
    var x_2b = x;
    for (var b = 0u; b < SHININESS_BITS; b++) {
        power = select(power, power * x_2b, ((n >> b) & 1u) != 0u);
        x_2b *= x_2b;
    }
    return power;
}

fn lights_lit() -> u32 {
    if LIGHT_COUNT == DYNAMIC_LIGHTS {
        return light.light_count;
    }
    return LIGHT_COUNT;
}

// What shading needs of the direction v a ray looks along: v itself and, for each
// directional light j, the half vector h_j = normalize(l_j − v). Both are constant
// along a ray, so h_j is computed once per ray (view_of) instead of per sample,
// where it cost about 5% of a shaded frame on lavapipe; a point light's l_j depends on
// the sample, and so its h_j is computed per sample. (The twin computes every h_j
// per sample: the same operations on the same values.)
struct View {
    dir: vec3<f32>,
    half_vectors: array<vec3<f32>, MAX_LIGHTS>,
}

fn view_of(dir: vec3<f32>) -> View {
    var view: View;
    view.dir = dir;
    for (var j = 0u; j < lights_lit(); j++) {
        view.half_vectors[j] = normalize(light.lights[j].vector.xyz - dir);
    }
    return view;
}

fn light_visibility(j: u32, p: vec3<f32>, rotation: f32) -> vec3<f32> {
    if LIGHT_MAP == 1u && j == 0u {
        return textureSampleLevel(light_map, linear_clamp, p * light.shadow_volume_scale, 0.0).rgb;
    }
    if GLOBAL == 1u && j == 0u {
        let scattered = textureSampleLevel(global_map, linear_clamp, p, 0.0).rgb;
        return vec3<f32>(light.global_bias) + (1.0 - light.global_bias) * scattered;
    }
    if SHADOWS == 1u || SHADOWS == 2u {
        return soft_transmittance(j, p, rotation, SHADOWS == 2u);
    }
    if j != 0u || SHADOWS == 0u {
        return vec3<f32>(1.0);
    }
    if SHADOWS == 3u && SHADOW_PAIRS == 1u {
        let depth = f32(light.shadow_volume_dims.z);
        return vec3<f32>(slice_pair_sample(shadow_pairs, depth, p * light.shadow_volume_scale));
    }
    if SHADOWS == 3u {
        return textureSampleLevel(shadow_volume, linear_clamp, p * light.shadow_volume_scale, 0.0).rgb;
    } else if SHADOWS == 4u {
        return vec3<f32>(shadow_map_visibility(p));
    }
    return deep_shadow_transmittance(p);
}

// E_env at texture position p: the 8 nearest histogram points' cluster
// environments, trilinearly weighted.
fn dao_environment(p: vec3<f32>) -> vec4<f32> {
    let last = vec3<i32>(textureDimensions(dao_clusters)) - 1;
    let g = p * light.dao_grid_scale - light.dao_grid_offset;
    let base = floor(g);
    let f = g - base;
    var e = vec4<f32>(0.0);
    for (var k = 0u; k < 8u; k++) {
        let o = vec3<u32>(k & 1u, (k >> 1u) & 1u, k >> 2u);
        let cell = clamp(vec3<i32>(base) + vec3<i32>(o), vec3<i32>(0), last);
        let w = select(1.0 - f, f, o == vec3<u32>(1u));
        e += w.x * w.y * w.z * textureLoad(dao_env, textureLoad(dao_clusters, cell, 0).r, 0);
    }
    return e;
}

// The ambient light at texture position p. On an isosurface the sphere's inner
// half is the surface's own material, so dynamic ambient occlusion takes the
// outer half's occupancy, O_env = clamp(2 α_env − 1, 0, 1).
fn ambient_light(p: vec3<f32>, on_surface: bool) -> vec3<f32> {
    if AMBIENT == 0u {
        return vec3<f32>(1.0);
    }
    if AMBIENT == 2u {
        let e = dao_environment(p);
        let occlusion = select(e.a, clamp(2.0 * e.a - 1.0, 0.0, 1.0), on_surface);
        return vec3<f32>(light.ao_bias)
            + (1.0 - light.ao_bias) * (vec3<f32>(1.0 - occlusion) + light.ao_bleeding * e.rgb);
    }
    let lao = textureSampleLevel(ao_map, linear_clamp, p, 0.0);
    return vec3<f32>(light.ao_bias) + (1.0 - light.ao_bias) * (lao.rgb + vec3<f32>(lao.a));
}

// The lit colour of a sample of colour `base` at texture position p (on an
// isosurface or not); `fetched` is its gradient from fetch_sample, used when the
// pipeline reads precomputed ones.
fn illuminate(p: vec3<f32>, fetched: vec3<f32>, base: vec3<f32>, view: View, rotation: f32, on_surface: bool) -> vec3<f32> {
    let view_dir = view.dir;
    var g_voxel = fetched;
    if GRADIENT != 2u {
        g_voxel = voxel_gradient(p);
    }
    let g = scene_gradient_from_voxel(g_voxel);
    let len = length(g);
    var n = select(-view_dir, -g / max(len, 1e-30), len > 1e-12);
    if light.two_sided == 1u && dot(n, view_dir) > 0.0 {
        n = -n;
    }
    let w = select(
        1.0,
        clamp(length(g_voxel) / max(light.gradient_threshold, 1e-30), 0.0, 1.0),
        light.gradient_threshold > 0.0,
    );
    var c = light.ambient * ambient_light(p, on_surface) * base;
    if ENVIRONMENT == 1u {
        let diffuse = mix(light.env_mean, light.env_intensity * env_lookup(env_irradiance, n), w);
        let shininess = select(
            light.shininess,
            1.0 + (light.shininess - 1.0) * w,
            light.env_gradient_shininess == 1u,
        );
        let specular = light.env_intensity * env_specular(n, view_dir, shininess, rotation);
        c += light.diffuse * diffuse * base + light.specular * w * specular;
    }
    for (var j = 0u; j < lights_lit(); j++) {
        let l = to_light(j, p, 0u, 1u, 0.0).xyz;
        let n_dot_l = max(dot(n, l), 0.0);
        let h = select(view.half_vectors[j], normalize(l - view_dir), is_point_light(j));
        let specular = select(0.0, specular_power(max(dot(n, h), 0.0)), n_dot_l > 0.0);
        let visibility = light_visibility(j, p, rotation);
        c += visibility * light.lights[j].radiance.rgb
            * (light.diffuse * mix(1.0, n_dot_l, w) * base + vec3<f32>(light.specular * w * specular));
    }
    return c;
}

// A classified sample's colour: lit when shading is on and it has any opacity;
// without shading, ambient occlusion alone lights it (g = light · c · α), or with
// global light or the light map the gradient-free g = (k_a A + k_d L_0 V_0) · c · α
// of the key light.
fn sample_color(p: vec3<f32>, smp: Sample, src: vec4<f32>, m: RayMarch, view: View) -> vec3<f32> {
    if src.a <= 0.0 {
        return src.rgb;
    }
    if SHADING == 0u && (GLOBAL == 1u || LIGHT_MAP == 1u) {
        let key = light.diffuse * light.lights[0].radiance.rgb * light_visibility(0u, p, 0.0);
        return (light.ambient * ambient_light(p, false) + key) * src.rgb;
    }
    if SHADING == 0u {
        return ambient_light(p, false) * src.rgb;
    }
    // A multiresolution volume's gradient atlas did not come with the value: fetch
    // it now, for lit samples only.
    var g = smp.gradient;
    if GRADIENT == 2u && MULTIRES != 0u {
        g = voxel_gradient(p);
    }
    return illuminate(p, g, src.rgb, view, m.rotation, false);
}
