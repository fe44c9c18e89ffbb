//! Twins of `shaders/shade_deferred.wgsl` and `shaders/common/curvature.wgsl`.

use glam::{Mat3, Mat4, Vec2, Vec3, Vec4};

use crate::raycast::{
    Inputs, camera_ray, isovalue, normalised_scalar, scene_gradient, shade_surface,
};

// ---- common/curvature.wgsl ----

#[derive(Debug, Clone, Copy)]
pub struct SurfaceDifferentials {
    pub gradient: Vec3,
    pub hessian: Mat3,
}

fn tex_from_scene3(inp: &Inputs<'_>) -> Mat3 {
    Mat3::from_mat4(Mat4::from_cols_array_2d(&inp.u.tex_from_scene))
}

pub fn surface_differentials(inp: &Inputs<'_>, p: Vec3) -> SurfaceDifferentials {
    let h = 1.0 / Vec3::from(inp.u.volume_dims);
    let e = [
        Vec3::new(h.x, 0.0, 0.0),
        Vec3::new(0.0, h.y, 0.0),
        Vec3::new(0.0, 0.0, h.z),
    ];
    let s = |q: Vec3| normalised_scalar(inp, q);
    let centre = s(p);
    let mut g_tex = Vec3::ZERO;
    let mut h_tex = [[0.0f32; 3]; 3];
    for i in 0..3 {
        let plus = s(p + e[i]);
        let minus = s(p - e[i]);
        g_tex[i] = (plus - minus) / (2.0 * h[i]);
        h_tex[i][i] = (plus - 2.0 * centre + minus) / (h[i] * h[i]);
        for j in i + 1..3 {
            let mixed = (s(p + e[i] + e[j]) - s(p + e[i] - e[j]) - s(p - e[i] + e[j])
                + s(p - e[i] - e[j]))
                / (4.0 * h[i] * h[j]);
            h_tex[i][j] = mixed;
            h_tex[j][i] = mixed;
        }
    }
    let h_tex = Mat3::from_cols_array_2d(&h_tex);
    let m = tex_from_scene3(inp);
    SurfaceDifferentials {
        gradient: m.transpose() * g_tex,
        hessian: m.transpose() * h_tex * m,
    }
}

pub fn principal_curvatures(d: &SurfaceDifferentials) -> Vec2 {
    let len = d.gradient.length();
    if len < 1e-12 {
        return Vec2::ZERO;
    }
    let n = -d.gradient / len;
    let proj = Mat3::IDENTITY - Mat3::from_cols(n * n.x, n * n.y, n * n.z);
    let g = proj * d.hessian * proj * (-1.0 / len);
    let trace = g.x_axis.x + g.y_axis.y + g.z_axis.z;
    let frobenius2 =
        g.x_axis.length_squared() + g.y_axis.length_squared() + g.z_axis.length_squared();
    let root = (2.0 * frobenius2 - trace * trace).max(0.0).sqrt();
    Vec2::new(trace + root, trace - root) * 0.5
}

pub fn scene_voxel_size(inp: &Inputs<'_>) -> f32 {
    let det = tex_from_scene3(inp).determinant().abs();
    let [nx, ny, nz] = inp.u.volume_dims;
    (nx * ny * nz * det).max(1e-30).powf(-1.0 / 3.0)
}

// ---- shade_deferred.wgsl ----

const CURVATURE_SCALE: f32 = 8.0;

pub fn nearest_surface(inp: &Inputs<'_>, s: f32) -> usize {
    let mut best = 0;
    for k in 1..inp.u.iso_count as usize {
        if (s - isovalue(inp.u, k)).abs() < (s - isovalue(inp.u, best)).abs() {
            best = k;
        }
    }
    best
}

pub fn curvature_color(mean_per_voxel: f32) -> Vec3 {
    let x = (mean_per_voxel * CURVATURE_SCALE).clamp(-1.0, 1.0);
    let white = Vec3::splat(0.92);
    if x >= 0.0 {
        white.lerp(Vec3::new(0.95, 0.2, 0.15), x)
    } else {
        white.lerp(Vec3::new(0.15, 0.35, 0.95), -x)
    }
}

/// One pixel of `shade_deferred_main`, given its G-buffer texel `hit`.
pub fn shade_deferred_main(inp: &Inputs<'_>, hit: Vec4, pixel: [u32; 2]) -> [f32; 4] {
    let u = inp.u;
    let behind = crate::raycast::behind_volume(inp, pixel);
    if hit.w < 0.0 {
        return behind.to_array();
    }
    let p = hit.truncate();
    let surface = Vec4::from(u.iso_colors[nearest_surface(inp, normalised_scalar(inp, p))]);
    let (color, gradient) = if u.curvature_color == 1 {
        let d = surface_differentials(inp, p);
        let k = principal_curvatures(&d);
        (
            curvature_color(0.5 * (k.x + k.y) * scene_voxel_size(inp)),
            d.gradient,
        )
    } else {
        (surface.truncate(), scene_gradient(inp, p))
    };
    let view_dir = camera_ray(u, pixel).dir;
    let c = match inp.light {
        Some(li) if li.shading == 1 => {
            let rotation = std::f32::consts::TAU
                * crate::raycast::pixel_random(pixel, u.frame_index ^ 0x5bd1_e995);
            let g = crate::lighting::voxel_gradient(inp, &li, p);
            crate::lighting::illuminate(inp, &li, p, g, color, view_dir, rotation, true)
        }
        _ => shade_surface(color, gradient, view_dir),
    };
    ((c * surface.w).extend(surface.w) + (1.0 - surface.w) * behind).to_array()
}
