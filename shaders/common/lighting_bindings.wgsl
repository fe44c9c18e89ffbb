// Bind group 1 of the ray-casting kernels: light and its caches. The cache-building
// kernels bind only binding 0 of it (their outputs are in group 2).

#import "common/lighting_uniforms.wgsl"

@group(1) @binding(0) var<uniform> lighting_uniforms: LightingUniforms;
// The block's values for this invocation, as `u` for the ray-casting block
// (common/raycast_bindings.wgsl): every kernel that imports this file calls
// read_lighting_uniforms() first and reads `light`. The light loops have a constant
// length in the ray-casting kernels (LIGHT_COUNT, unrolled), so `light.lights[j]`
// is read at constant indices there; the path tracer's loop over light_count runs
// once per path vertex.
var<private> light: LightingUniforms;

fn read_lighting_uniforms() {
    light = lighting_uniforms;
}

// ∇ of the raw texel value per voxel (xyz), when precomputed: the gradient volume
// (the value in w), or a multiresolution volume's gradient atlas (w unused).
@group(1) @binding(1) var gradient_tex: texture_3d<f32>;
// The key light's RGB transmittance at shadow-volume voxels (shadow_volume_*.wgsl).
@group(1) @binding(2) var shadow_volume: texture_3d<f32>;
// First-hit depth along each shadow-map texel's ray (shadow_map.wgsl).
@group(1) @binding(3) var shadow_map: texture_2d<f32>;
// dsm_keys (depth, RGB transmittance) keys per texel (deep_shadow_map.wgsl), key k
// in layer k: a lit sample reads up to 4 × dsm_keys of them, and lavapipe fetches a
// texel for all lanes at once where it loads a storage buffer lane by lane.
@group(1) @binding(4) var dsm: texture_2d_array<f32>;
// Local ambient occlusion: rgb emitted light, a occlusion light (lao_map.wgsl).
@group(1) @binding(5) var ao_map: texture_3d<f32>;
// Dynamic ambient occlusion: each histogram point's cluster, and each cluster's
// environment (rgb: bled colour c·α, a: occlusion), LocalHistograms::environment.
@group(1) @binding(6) var dao_clusters: texture_3d<u32>;
// (A 1D texture: a lit sample reads 8 at per-lane indices, which lavapipe fetches
// for all lanes at once where it loads a storage buffer lane by lane.)
@group(1) @binding(7) var dao_env: texture_1d<f32>;
// Global light propagation: the key light's in-scattered light I_s (rgb) per map
// voxel (global_light_scatter.wgsl).
@group(1) @binding(8) var global_map: texture_3d<f32>;
// Environment light: the equirectangular radiance map and its diffuse (Lambert)
// irradiance map, world directions (lumivox_scene::environment).
@group(1) @binding(9) var env_map: texture_2d<f32>;
@group(1) @binding(10) var env_irradiance: texture_2d<f32>;
// The light map: the key light's direct and forward-scattered light mixed,
// mix(T, I, s), per shadow-volume voxel (shadow_volume_sweep.wgsl, LIGHT_MAP = 1).
@group(1) @binding(11) var light_map: texture_3d<f32>;
// The grey shadow volume as slice pairs: layer z holds (T_z, T_z+1)
// (shadow_volume_pairs.wgsl; read where SHADOW_PAIRS = 1).
@group(1) @binding(12) var shadow_pairs: texture_2d_array<f32>;
