// The host's mesh pipeline in the needle example: a lit, opaque mesh in linear,
// premultiplied colour, with depth, drawn with lumivox's camera matrices.

struct Frame {
    clip_from_scene: mat4x4<f32>,
    eye: vec4<f32>,
    color: vec4<f32>,
}

@group(0) @binding(0) var<uniform> frame: Frame;

struct VertexOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
}

@vertex
fn vs_main(@location(0) position: vec3<f32>, @location(1) normal: vec3<f32>) -> VertexOut {
    var out: VertexOut;
    out.clip = frame.clip_from_scene * vec4<f32>(position, 1.0);
    out.position = position;
    out.normal = normal;
    return out;
}

@fragment
fn fs_main(v: VertexOut) -> @location(0) vec4<f32> {
    let n = normalize(v.normal);
    let l = normalize(frame.eye.xyz - v.position);
    let diffuse = abs(dot(n, l));
    let specular = pow(diffuse, 60.0);
    let c = frame.color.rgb * (0.2 + 0.7 * diffuse) + vec3<f32>(0.5 * specular);
    return vec4<f32>(c, 1.0);
}
