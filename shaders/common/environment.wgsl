// Environment light (tutorial, Rezk-Salama's part, "Environment Light",
// "Sampling a Specular Lobe"). Maps are equirectangular over world directions
// (scene space differs from world space by a scale and a shift only): texel
// (x, y) of W × H looks along φ = −2π (x + ½) / W from +X (towards −Y),
// θ = π (y + ½) / H from +Z.
// Twin: lumivox_scene::environment (lookup, sample_phong_lobe, cone blend).

#import "common/raycast_bindings.wgsl"
#import "common/lighting_bindings.wgsl"
#import "common/hash.wgsl"

const TAU: f32 = 6.28318530718;
const PI: f32 = 3.14159265359;

fn env_texel(map: texture_2d<f32>, x: i32, y: i32) -> vec3<f32> {
    let size = vec2<i32>(textureDimensions(map));
    let wx = ((x % size.x) + size.x) % size.x;
    let wy = clamp(y, 0, size.y - 1);
    return textureLoad(map, vec2<i32>(wx, wy), 0).rgb;
}

// Bilinear radiance towards the unit direction d: wraps in longitude, clamps at
// the poles.
fn env_lookup(map: texture_2d<f32>, d: vec3<f32>) -> vec3<f32> {
    let size = vec2<f32>(textureDimensions(map));
    var u = -atan2(d.y, d.x) / TAU;
    u = u - floor(u);
    let v = acos(clamp(d.z, -1.0, 1.0)) / PI;
    let x = u * size.x - 0.5;
    let y = v * size.y - 0.5;
    let x0 = floor(x);
    let y0 = floor(y);
    let f = vec2<f32>(x - x0, y - y0);
    let i = vec2<i32>(i32(x0), i32(y0));
    let top = mix(env_texel(map, i.x, i.y), env_texel(map, i.x + 1, i.y), f.x);
    let bottom = mix(env_texel(map, i.x, i.y + 1), env_texel(map, i.x + 1, i.y + 1), f.x);
    return mix(top, bottom, f.y);
}

fn basis_t(n: vec3<f32>) -> vec3<f32> {
    let helper = select(vec3<f32>(1.0, 0.0, 0.0), vec3<f32>(0.0, 1.0, 0.0), abs(n.x) > 0.7);
    return normalize(cross(n, helper));
}

// The k-th of n points: Hammersley, shifted by (r1, r2) modulo 1 (a new shift per
// pixel and frame).
fn env_xi(k: u32, n: u32, shift: vec2<f32>) -> vec2<f32> {
    let h = vec2<f32>((f32(k) + 0.5) / f32(n), f32(reverseBits(k)) / 4294967296.0);
    return fract(h + shift);
}

// The per-pixel shift, from the bits of the pixel's rotation.
fn env_shift(rotation: f32) -> vec2<f32> {
    let a = pcg_hash(bitcast<u32>(rotation));
    let b = pcg_hash(a);
    return vec2<f32>(f32(a >> 8u), f32(b >> 8u)) * (1.0 / 16777216.0);
}

// A direction of the specular lobe around r (lobe importance sampling with
// exponent `shininess`, or the cone blend).
fn env_lobe_direction(r: vec3<f32>, shininess: f32, xi: vec2<f32>) -> vec3<f32> {
    let t = basis_t(r);
    let b = cross(r, t);
    let phi = TAU * xi.y;
    if light.env_sampling == 1u {
        // p uniform on the sphere, into r's hemisphere, blended towards r.
        let z = 1.0 - 2.0 * xi.x;
        let s = sqrt(max(1.0 - z * z, 0.0));
        var p = vec3<f32>(s * cos(phi), s * sin(phi), z);
        p = select(p, -p, dot(r, p) < 0.0);
        return normalize(light.env_cone_alpha * r + (1.0 - light.env_cone_alpha) * p);
    }
    let cos_theta = pow(xi.x, 1.0 / (shininess + 1.0));
    let sin_theta = sqrt(max(1.0 - cos_theta * cos_theta, 0.0));
    return sin_theta * cos(phi) * t + sin_theta * sin(phi) * b + cos_theta * r;
}

// S: the mean radiance over env_samples lobe directions around the reflection of
// view_dir at n (directions below the surface bring none).
fn env_specular(n: vec3<f32>, view_dir: vec3<f32>, shininess: f32, rotation: f32) -> vec3<f32> {
    let r = normalize(view_dir - 2.0 * dot(n, view_dir) * n);
    let shift = env_shift(rotation);
    var sum = vec3<f32>(0.0);
    for (var k = 0u; k < light.env_samples; k++) {
        let d = env_lobe_direction(r, shininess, env_xi(k, light.env_samples, shift));
        sum += select(vec3<f32>(0.0), env_lookup(env_map, d), dot(n, d) > 0.0);
    }
    return sum / f32(max(light.env_samples, 1u));
}
