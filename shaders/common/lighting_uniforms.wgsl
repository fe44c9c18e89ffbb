// The lighting uniform block (bind group 1, binding 0).
// Keep in sync with `LightingUniforms` in crates/lumivox-scene/src/gpu_data.rs
// (a test compares every member offset).

// MAX_LIGHTS in crates/lumivox-scene/src/lighting.rs.
const MAX_LIGHTS: u32 = 4u;

struct GpuLight {
    // Towards the light (w = 0, unit length) or the light's position (w = 1); scene space.
    vector: vec4<f32>,
    // Colour × intensity; a: the light's size, tan(angular radius) of a directional
    // light or the radius of a point light in scene units.
    radiance: vec4<f32>,
}

struct LightingUniforms {
    lights: array<GpuLight, MAX_LIGHTS>,
    scene_from_tex: mat4x4<f32>,
    light_count: u32,
    two_sided: u32,
    // Light samples per shadow query of a light with a size.
    soft_samples: u32,
    // 1: shadow rays leap over empty bricks (the grid is classified by opacity).
    shadow_skip: u32,
    ambient: f32,
    diffuse: f32,
    specular: f32,
    shininess: f32,
    // |∇s| per voxel from which a sample is fully shaded (0: always).
    gradient_threshold: f32,
    shadow_step_voxels: f32,
    // Table opacity (for a step of table_step_voxels) at which a shadow ray is blocked.
    opaque_alpha: f32,
    colored_shadows: f32,
    // Shadow map and deep shadow map: the key light's rays in texture space. Parallel:
    // texel (a, b) ∈ [−1, 1]² starts at light_origin + extent (a U + b V) and runs
    // along W. Perspective: from light_origin along normalize(W + extent (a U + b V)).
    light_origin: vec3<f32>,
    light_perspective: u32,
    light_u: vec3<f32>,
    light_extent: f32,
    light_v: vec3<f32>,
    map_size: u32,
    light_w: vec3<f32>,
    dsm_keys: u32,
    // Volume texture coordinates → shadow-volume texture coordinates.
    shadow_volume_scale: vec3<f32>,
    pcf_radius: u32,
    // The shadow volume's voxels, and the sweep's axis (0, 1, 2) through them.
    shadow_volume_dims: vec3<u32>,
    sweep_axis: u32,
    // Volume voxels per shadow-volume voxel.
    shadow_volume_downsample: f32,
    // Shadow-map depth bias along the light ray, in texture units.
    map_bias: f32,
    dsm_epsilon: f32,
    // Opaque shadow rays start this far (voxels) from the sample.
    opaque_bias_voxels: f32,
    // I_bias of local or dynamic ambient occlusion: light = I_bias + (1 − I_bias) · I.
    ao_bias: f32,
    // Dynamic ambient occlusion: the share of the environment's colour bled in.
    ao_bleeding: f32,
    // I_bias of global light propagation: the key light's visibility is
    // I_bias + (1 − I_bias) · I_s.
    global_bias: f32,
    // The step (voxels) the TF table's opacities are for: the ray step when the
    // mode composites, the TF's opacity unit otherwise.
    table_step_voxels: f32,
    // Dynamic ambient occlusion: histogram point g = p · dao_grid_scale −
    // dao_grid_offset at texture position p.
    dao_grid_scale: vec3<f32>,
    dao_grid_offset: f32,
    // Environment light: the map's mean radiance × intensity (the diffuse light
    // where the gradient is too weak for a normal), the intensity, specular
    // directions per sample and frame, 0 lobe / 1 cone sampling, 1: the lobe's
    // exponent follows the gradient, and the cone blend's α.
    env_mean: vec3<f32>,
    env_intensity: f32,
    env_samples: u32,
    env_sampling: u32,
    env_gradient_shininess: u32,
    env_cone_alpha: f32,
    // Light map: s, the scattering share, and tan θ_blur (lumivox_scene::light_map).
    light_map_scattering: f32,
    light_map_spread: f32,
    _lm_pad0: u32,
    _lm_pad1: u32,
}
