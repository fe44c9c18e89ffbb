// Bind group 0 of the ray-casting kernels (see lumivox-render's raycast pass).

#import "common/raycast_uniforms.wgsl"
#import "common/tf_table.wgsl"

@group(0) @binding(0) var<uniform> raycast_uniforms: RaycastUniforms;
// The block's values for this invocation: every kernel that imports this file calls
// read_raycast_uniforms() first, and its code reads `u`, never the block, except for
// the arrays indexed by a loop over a uniform count (clip_planes, iso_values,
// iso_colors), which are read from the block (see read_raycast_uniforms).
var<private> u: RaycastUniforms;

// Reads the uniform block once, at the start of the kernel. On lavapipe (Mesa 22.3)
// a uniform read further in, inside the kernel's loops and branches, compiled to a
// gather, one load per lane with a bounds check, at every use: 73 of them in the DVR
// kernel, about a quarter of its own instructions (docs/performance.md). Read here,
// each value is one load per invocation and then lives in registers; on GPUs it is
// the same uniform load, hoisted. The arrays stay in the block: a loop over a
// uniform count indexes them, and a private array indexed so would live in scratch
// memory on a GPU (the copy's arrays are never read, so the compiler drops them).
fn read_raycast_uniforms() {
    u = raycast_uniforms;
}

// The pixel that invocation `local` of workgroup `group` renders, for kernels of
// 8 × 8 invocations over the image. Workgroup row r renders the image's tile row
//     (r · tile_row_step) mod rows,
// a permutation of the rows since the step is coprime with their count. lavapipe
// hands each of its threads one contiguous run of a dispatch's workgroups (Mesa
// 22.3: the grid's count divided by the threads), so with rows in order one thread
// rendered the top of the image and another the bottom, and the frame waited for
// the costlier half. With a step near rows · (√5 − 1) / 2 (CPU devices) every run of
// consecutive rows spreads evenly over the image, for any number of threads, while
// a row's workgroups stay neighbours (their rays read the same bricks). GPUs use 1,
// the rows in order (RaycastUniforms::tile_row_step).
fn tile_pixel(group: vec3<u32>, groups: vec3<u32>, local: vec3<u32>) -> vec2<u32> {
    let tile_row = (group.y * u.tile_row_step) % groups.y;
    return vec2<u32>(group.x, tile_row) * 8u + local.xy;
}

// The length in voxels of the texture-space displacement d. A voxel is the volume's
// smallest side in the world, so in an anisotropic volume a step or an opacity unit
// spans the same world distance in every direction (common/ray.wgsl).
fn voxels_along(d: vec3<f32>) -> f32 {
    return length(u.voxels_from_tex * d);
}

// A plain volume is stored one of two ways (VolumeLayout, fixed per pipeline):
// 0, volume_tex is its 3D texture; 1, volume_slices holds its slice pairs, layer z
// the texels of slices z and z + 1 (clamped) in r and g, so that one bilinear
// sample of a layer reads all eight corners of a trilinear sample
// (common/classify.wgsl). The other binding is then a 1-texel placeholder, and so is
// volume_slices for a multiresolution volume, whose atlas is volume_tex.
override VOLUME_LAYOUT: u32 = 0u;
@group(0) @binding(1) var volume_tex: texture_3d<f32>;
@group(0) @binding(11) var volume_slices: texture_2d_array<f32>;
@group(0) @binding(2) var linear_clamp: sampler;
// The baked transfer function: a 1D texture of TF_TABLE_LEN rgba16float texels,
// texel i holding the entry at v = i / (N − 1).
@group(0) @binding(3) var tf_table: texture_1d<f32>;
@group(0) @binding(4) var output_linear: texture_storage_2d<rgba32float, write>;
// One texel per brick: 0 where the current TF (or isovalue) may give a
// sample inside the brick any opacity (brick_classify.wgsl), else the Chebyshev
// distance in bricks to the nearest such brick (brick_distance.wgsl).
@group(0) @binding(5) var brick_distance: texture_3d<u32>;
// The first surface hit per pixel (iso, hybrid): texture-space position and ray t;
// t = −1 where there is none. Deferred shading reads it back as its G-buffer.
@group(0) @binding(6) var surface_hits: texture_storage_2d<rgba32float, write>;
// Opaque geometry the host rendered with the same camera (read when u.geometry == 1):
// its depth buffer (wgpu depth, 0 at geometry_near, 1 at geometry_far) and its
// linear, premultiplied colour.
@group(0) @binding(8) var geometry_depth: texture_depth_2d;
@group(0) @binding(9) var geometry_color: texture_2d<f32>;
