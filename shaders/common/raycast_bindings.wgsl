// Bind group 0 of the ray-casting kernels (see lumivox-render's raycast pass).

#import "common/raycast_uniforms.wgsl"

@group(0) @binding(0) var<uniform> u: RaycastUniforms;
@group(0) @binding(1) var volume_tex: texture_3d<f32>;
@group(0) @binding(2) var linear_clamp: sampler;
@group(0) @binding(3) var tf_table: texture_2d<f32>;
@group(0) @binding(4) var output_linear: texture_storage_2d<rgba32float, write>;
