// Volumetric path tracing of the TF's medium, one path per pixel and frame
// (lumivox_scene::path_tracing; tutorial, "Monte-Carlo Ray-Casting").
//
// From the camera, delta tracking finds the next real collision. There the path's
// throughput β is multiplied by the albedo c, and next-event estimation adds
//     β · Σ_j I_j f(μ_j) T_j                               (lights: f = 4π p_HG)
//     β · w_e · L_e(ω) p(ω) T(ω) / p_e(ω),  ω ~ p_e        (environment)
// with T by ratio tracking. The path then scatters into ω' ~ p (the phase
// function, so β is unchanged); when it escapes the volume it adds
// β · w_p · L_e(ω') with multiple-importance weights w_e = p_e² / (p_e² + p²),
// w_p = p² / (p_e² + p²) (the power heuristic). Russian roulette ends long paths.
// At the last allowed bounce the environment estimate takes weight 1, so
// max_bounces = 1 is exact single scattering. A camera ray that meets nothing
// shows what is behind the volume; alpha is whether it met the medium.

#import "common/path_tracing.wgsl"
#import "common/shadow_rays.wgsl"
#import "common/environment.wgsl"

fn tex_dir(scene_dir: vec3<f32>) -> vec3<f32> {
    return (u.tex_from_scene * vec4<f32>(scene_dir, 0.0)).xyz;
}

// Where a ray from texture position p along texture direction d leaves the kept
// box and planes.
fn exit_t(p: vec3<f32>, d: vec3<f32>) -> f32 {
    return clip_segment(p, d, intersect_box(p, d, u.crop_min, u.crop_max)).y;
}

fn shadow_ray_transmittance(p: vec3<f32>, scene_dir: vec3<f32>, distance: f32, state: ptr<function, u32>) -> f32 {
    let d = tex_dir(scene_dir);
    let t1 = min(exit_t(p, d), distance);
    return transmittance(p, d, 0.0, t1, voxels_along(d), state);
}

// Next-event estimation at texture position p for a path arriving along scene
// direction d_in; `last`: no bounce follows, so the environment takes it all.
fn direct_light(p: vec3<f32>, d_in: vec3<f32>, last: bool, state: ptr<function, u32>) -> vec3<f32> {
    var sum = vec3<f32>(0.0);
    for (var j = 0u; j < light.light_count; j++) {
        let n = select(1u, max(light.soft_samples, 1u), light.lights[j].radiance.a > 0.0);
        let k = min(u32(next_random(state) * f32(n)), n - 1u);
        let to = to_light(j, p, k, n, PT_TAU * next_random(state));
        let tr = shadow_ray_transmittance(p, to.xyz, to.w, state);
        sum += light.lights[j].radiance.rgb * phase_hg(dot(to.xyz, d_in)) * tr;
    }
    if pt.environment == 1u {
        let xi = vec2<f32>(next_random(state), next_random(state));
        let e = sample_environment(xi);
        let p_phase = phase_pdf(dot(e.dir, d_in));
        let w = select(power_heuristic(e.pdf, p_phase), 1.0, last);
        let tr = shadow_ray_transmittance(p, e.dir, 3.4e38, state);
        if e.pdf > 0.0 {
            sum += pt.env_intensity * env_lookup(env_map, e.dir) * (p_phase / e.pdf) * w * tr;
        }
    }
    return sum;
}

@compute @workgroup_size(8, 8, 1)
fn pathtrace_main(
    @builtin(workgroup_id) group: vec3<u32>,
    @builtin(num_workgroups) groups: vec3<u32>,
    @builtin(local_invocation_id) local: vec3<u32>,
) {
    read_raycast_uniforms();
    read_lighting_uniforms();
    read_path_uniforms();
    let pixel = tile_pixel(group, groups, local);
    if any(pixel >= u.image_size) {
        return;
    }
    var state = rng_seed(pixel, u.frame_index);
    let jitter = vec2<f32>(next_random(&state), next_random(&state));
    let ray = camera_ray_at(pixel, jitter);
    var p = (u.tex_from_scene * vec4<f32>(ray.origin, 1.0)).xyz;
    var d_scene = ray.dir;
    var d = tex_dir(d_scene);
    var seg = clip_segment(p, d, intersect_box(p, d, u.crop_min, u.crop_max));
    if u.geometry == 1u {
        seg.y = min(seg.y, geometry_t(pixel, ray));
    }
    var t0 = max(seg.x, ray.t_near);
    var t1 = seg.y;
    var radiance = vec3<f32>(0.0);
    var throughput = vec3<f32>(1.0);
    var met_medium = false;
    // The density of the direction the path last scattered into.
    var scatter_pdf = 0.0;
    for (var bounce = 0u; bounce < pt.max_bounces; bounce++) {
        let t = sample_collision(p, d, t0, t1, voxels_along(d), &state);
        if t < 0.0 {
            if bounce > 0u && pt.environment == 1u {
                let w = power_heuristic(scatter_pdf, environment_pdf(d_scene));
                radiance += throughput * w * pt.env_intensity * env_lookup(env_map, d_scene);
            }
            break;
        }
        met_medium = met_medium || bounce == 0u;
        p = p + d * t;
        throughput *= medium_at(p).rgb;
        let last = bounce + 1u >= pt.max_bounces;
        radiance += throughput * direct_light(p, d_scene, last, &state);
        if last {
            break;
        }
        let next = sample_phase(d_scene, next_random(&state), next_random(&state));
        scatter_pdf = phase_pdf(dot(next, d_scene));
        if bounce + 1u >= pt.roulette_bounces {
            let q = min(max(max(throughput.r, throughput.g), throughput.b), 0.95);
            if next_random(&state) >= q {
                break;
            }
            throughput /= q;
        }
        d_scene = next;
        d = tex_dir(d_scene);
        t0 = 0.0;
        t1 = exit_t(p, d);
    }
    let behind = select(behind_volume(pixel), vec4<f32>(0.0, 0.0, 0.0, 1.0), met_medium);
    textureStore(output_linear, pixel, vec4<f32>(radiance, 0.0) + behind);
}
