// The per-frame uniform block of the ray-casting kernels.
// Keep in sync with `RaycastUniforms` in crates/lumivox-scene/src/gpu_data.rs
// (a test compares every member offset).

struct RaycastUniforms {
    tex_from_scene: mat4x4<f32>,
    eye: vec3<f32>,
    orthographic: u32,
    forward: vec3<f32>,
    near: f32,
    right: vec3<f32>,
    half_width: f32,
    up: vec3<f32>,
    half_height: f32,
    volume_dims: vec3<f32>,
    step_len_voxels: f32,
    background: vec4<f32>,
    image_size: vec2<u32>,
    frame_index: u32,
    jitter: u32,
    value_scale: f32,
    value_offset: f32,
    ert_threshold: f32,
    // 1: jump over bricks the occupancy grid marks empty (common/bricks.wgsl).
    skip: u32,
    // The kept part of the texture cube: the crop box, in texture space.
    crop_min: vec3<f32>,
    // How many of clip_planes are in use (0 to 6).
    clip_count: u32,
    crop_max: vec3<f32>,
    // Voxels per brick edge.
    brick_size: u32,
    // Bricks along x, y, z.
    brick_grid: vec3<u32>,
    // How many isosurfaces (iso and hybrid modes), 0 to 8.
    iso_count: u32,
    // Half-spaces p · (x, y, z, 1) ≥ 0 that are kept, in texture space.
    clip_planes: array<vec4<f32>, 6>,
    // Normalised isovalues, four per vector.
    iso_values: array<vec4<f32>, 2>,
    // Colour (rgb) and opacity (a) of each isosurface.
    iso_colors: array<vec4<f32>, 8>,
    // 1: deferred iso shading (RENDER_MODE 6 fills the G-buffer only).
    deferred: u32,
    // 1: shade_deferred.wgsl colours by mean curvature.
    curvature_color: u32,
    // 1: rays stop at the host's geometry depth and composite over its colour.
    geometry: u32,
    // Iso mode: parts each step is cut into inside bricks that hold a surface.
    iso_substeps: u32,
    // The near and far planes of the geometry's depth buffer.
    geometry_near: f32,
    geometry_far: f32,
    // 1: camera rays pass through a random point of their pixel each frame.
    pixel_jitter: u32,
    // Workgroup row r renders tile row (r · tile_row_step) mod rows (tile_pixel in
    // common/raycast_bindings.wgsl); coprime with the rows.
    tile_row_step: u32,
    // Voxels per texture unit along each texture axis, as a linear map: the
    // length of voxels_from_tex · d is texture displacement d's length in voxels,
    // the unit being the volume's smallest voxel side in the world
    // (VolumeGeometry::voxels_from_tex). Steps and opacity units are measured in it.
    voxels_from_tex: mat3x3<f32>,
}
