// Deferred isosurface shading (tutorial, "Deferred Isosurface Shading"): the ray pass
// (raycast.wgsl, RENDER_MODE 6) only finds and refines each pixel's first hit and
// stores its texture-space position and t; this pass, once per pixel, takes the
// gradient (and with curvature colouring the Hessian) there and shades it with
// Blinn–Phong: the fixed headlight model of the forward iso mode, or with SHADING = 1
// the frame's lights and shadows (common/illumination.wgsl), as the forward pass
// would light the same hit. Its cost depends on the pixels, not on how many steps
// the rays took.
//
// The surface hit is the one whose isovalue is nearest to the field at the hit.
// Curvature colouring maps the mean curvature in 1/voxel, (κ₁ + κ₂)/2 · voxel,
// times CURVATURE_SCALE to blue (concave) – white (flat) – red (convex).

#import "common/raycast_bindings.wgsl"
#import "common/ray.wgsl"
#import "common/isosurface.wgsl"
#import "common/curvature.wgsl"
#import "common/illumination.wgsl"
#import "common/hash.wgsl"

// The G-buffer: surface_hits of the ray pass, read here.
@group(0) @binding(7) var gbuffer: texture_2d<f32>;

// A mean curvature of 1 / (8 voxels) is full red or blue.
const CURVATURE_SCALE: f32 = 8.0;

fn curvature_color(mean_per_voxel: f32) -> vec3<f32> {
    let x = clamp(mean_per_voxel * CURVATURE_SCALE, -1.0, 1.0);
    let white = vec3<f32>(0.92);
    return select(mix(white, vec3<f32>(0.15, 0.35, 0.95), -x), mix(white, vec3<f32>(0.95, 0.2, 0.15), x), x >= 0.0);
}

@compute @workgroup_size(8, 8, 1)
fn shade_deferred_main(
    @builtin(workgroup_id) group: vec3<u32>,
    @builtin(num_workgroups) groups: vec3<u32>,
    @builtin(local_invocation_id) local: vec3<u32>,
) {
    read_raycast_uniforms();
    read_lighting_uniforms();
    let pixel = tile_pixel(group, groups, local);
    if any(pixel >= u.image_size) {
        return;
    }
    let hit = textureLoad(gbuffer, vec2<i32>(pixel), 0);
    let behind = behind_volume(pixel);
    var out = behind;
    if hit.w >= 0.0 {
        let p = hit.xyz;
        let surface = raycast_uniforms.iso_colors[nearest_surface(normalised_scalar(p))];
        var color = surface.rgb;
        var gradient = vec3<f32>(0.0);
        if u.curvature_color == 1u {
            let d = surface_differentials(p);
            let k = principal_curvatures(d);
            color = curvature_color(0.5 * (k.x + k.y) * scene_voxel_size());
            gradient = d.gradient;
        } else {
            gradient = scene_gradient(p);
        }
        let view_dir = camera_ray(pixel).dir;
        var c: vec3<f32>;
        if SHADING == 1u {
            let rotation = 6.2831853 * pixel_random(pixel, u.frame_index ^ 0x5bd1e995u);
            c = illuminate(p, voxel_gradient(p), color, view_of(view_dir), rotation, true);
        } else {
            c = shade_surface(color, gradient, view_dir);
        }
        out = vec4<f32>(c * surface.a, surface.a) + (1.0 - surface.a) * behind;
    }
    textureStore(output_linear, pixel, out);
}
