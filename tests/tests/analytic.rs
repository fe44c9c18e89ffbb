//! Closed-form cases: slab transmittance, known extrema, and ray–box edge cases.
//! Each is checked on the GPU and in the CPU twin.

use glam::Vec3;
use lumivox::{Camera, Projection, RenderMode, RenderSettings, TransferFunction, Volume};
use lumivox_tests::{Case, volume_from_fn};

/// Orthographic camera looking down −Z at the scene origin, `height` world units tall.
fn ortho_down_z(height: f32) -> Camera {
    Camera {
        projection: Projection::Orthographic { height },
        eye: Vec3::new(0.0, 0.0, 3.0),
        target: Vec3::ZERO,
        up: Vec3::Y,
        near: 1e-3,
    }
}

fn transmittance_settings(step: f32) -> RenderSettings {
    RenderSettings {
        step_len_voxels: step,
        ert_threshold: 2.0,
        jitter: false,
        background: [0.0; 4],
        ..Default::default()
    }
}

/// 1 − alpha at the image centre, on the GPU and in the CPU twin.
fn centre_transmittance(case: &Case) -> (f32, f32) {
    let [w, h] = case.size;
    let gpu = Case::pixel(&case.gpu(), w / 2, h / 2);
    let cpu = case.cpu()[(h / 2 * w + w / 2) as usize];
    (1.0 - gpu[3], 1.0 - cpu[3])
}

/// Asserts that the centre transmittance is `expected` to 1e-3, on the GPU and in
/// the CPU twin.
fn assert_centre_transmittance(case: &Case, expected: f32, what: &str) {
    let (gpu, cpu) = centre_transmittance(case);
    assert!(
        (gpu - expected).abs() < 1e-3,
        "{what}: GPU T = {gpu}, closed form {expected}"
    );
    assert!(
        (cpu - expected).abs() < 1e-3,
        "{what}: CPU T = {cpu}, closed form {expected}"
    );
}

/// The same through a 5 × 5 image seen by `camera`, at a step that divides a voxel
/// and one that does not.
fn assert_beam_transmittance(
    volume: &Volume,
    tf: &TransferFunction,
    camera: Camera,
    expected: f32,
    what: &str,
) {
    for step in [0.5f32, 0.77] {
        let case = Case {
            volume: volume.clone(),
            tf: tf.clone(),
            camera,
            settings: transmittance_settings(step),
            size: [5, 5],
        };
        assert_centre_transmittance(&case, expected, &format!("{what}, step {step}"));
    }
}

#[test]
fn homogeneous_slab_matches_closed_form_at_every_step() {
    // 24 x 24 x 20 voxels of one value: 20 voxels deep along z.
    let volume = volume_from_fn([24, 24, 20], |_, _, _| 0.5);
    for (alpha, unit) in [(0.05f32, 1.0f32), (0.2, 2.0)] {
        let mut tf = TransferFunction::constant([1.0, 1.0, 1.0], alpha);
        tf.opacity_unit_voxels = unit;
        let expected = (1.0 - alpha).powf(20.0 / unit);
        for step in [0.3f32, 0.5, 1.0, 1.7, 3.0] {
            let case = Case {
                volume: volume.clone(),
                tf: tf.clone(),
                camera: ortho_down_z(0.5),
                settings: transmittance_settings(step),
                size: [9, 9],
            };
            let what = format!("a={alpha}, unit={unit}, step {step}");
            assert_centre_transmittance(&case, expected, &what);
        }
    }
}

#[test]
fn oblique_ray_through_slab_sees_the_longer_path() {
    // A wide, thin slab: 64 x 64 x 8. A ray tilted by θ crosses 8 / cos θ voxels.
    let volume = volume_from_fn([64, 64, 8], |_, _, _| 0.5);
    let tf = TransferFunction::constant([1.0; 3], 0.1);
    let theta = 35f32.to_radians();
    let dir = Vec3::new(theta.sin(), 0.0, -theta.cos());
    let camera = Camera {
        projection: Projection::Orthographic { height: 0.05 },
        eye: -3.0 * dir,
        target: Vec3::ZERO,
        up: Vec3::Y,
        near: 1e-3,
    };
    let expected = 0.9f32.powf(8.0 / theta.cos());
    assert_beam_transmittance(&volume, &tf, camera, expected, "tilted slab");
}

#[test]
fn anisotropic_voxels_are_equally_dense_in_every_direction() {
    // 16 × 16 × 8 voxels of 1 × 1 × 2 mm: a 16 mm cube. Steps and the opacity unit
    // count the smallest side (1 mm), so every ray through the centre crosses 16 mm
    // of material as 16 voxels, whichever way it runs (in voxel index space it was
    // 8 along z).
    let volume = volume_from_fn([16, 16, 8], |_, _, _| 0.5)
        .with_spacing(Vec3::new(1.0, 1.0, 2.0))
        .unwrap();
    let tf = TransferFunction::constant([1.0; 3], 0.1);
    let tilt = 35f32.to_radians();
    for (name, towards_eye, path_mm) in [
        ("along z", Vec3::Z, 16.0f32),
        ("along x", Vec3::X, 16.0),
        (
            "35° off z",
            Vec3::new(tilt.sin(), 0.0, tilt.cos()),
            16.0 / tilt.cos(),
        ),
    ] {
        let camera = Camera {
            projection: Projection::Orthographic { height: 0.05 },
            eye: 3.0 * towards_eye,
            target: Vec3::ZERO,
            up: if towards_eye == Vec3::Z {
                Vec3::Y
            } else {
                Vec3::Z
            },
            near: 1e-3,
        };
        assert_beam_transmittance(&volume, &tf, camera, 0.9f32.powf(path_mm), name);
    }
}

/// A block of 200 inside a field of 50: known maximum and minimum along the centre ray.
fn plateau_case(mode: RenderMode) -> Case {
    let volume = volume_from_fn([21, 21, 21], |x, y, z| {
        if (9..=11).contains(&x) && (9..=11).contains(&y) && (9..=11).contains(&z) {
            200.0
        } else {
            50.0
        }
    });
    Case {
        volume,
        // Opaque, value-as-brightness: the pixel shows the projected scalar itself.
        tf: TransferFunction {
            name: None,
            points: vec![[0.0, 0.0, 0.0, 0.0, 1.0], [1.0, 1.0, 1.0, 1.0, 1.0]],
            opacity_unit_voxels: 1.0,
            emission: Vec::new(),
        },
        camera: ortho_down_z(0.9),
        settings: RenderSettings {
            mode,
            jitter: false,
            value_range: lumivox::volume::ValueRange::Explicit([0.0, 255.0]),
            background: [0.0; 4],
            ..Default::default()
        },
        size: [9, 9],
    }
}

#[test]
fn mip_and_minip_find_the_known_extrema() {
    for (mode, expected) in [
        (RenderMode::Mip, 200.0 / 255.0),
        (RenderMode::Minip, 50.0 / 255.0),
    ] {
        let case = plateau_case(mode);
        let gpu = Case::pixel(&case.gpu(), 4, 4);
        let cpu = case.cpu()[4 * 9 + 4];
        for (side, px) in [("GPU", gpu), ("CPU", cpu)] {
            // The TF table holds f16 (relative precision 2^-11): 5e-4 at these values.
            assert!(
                (px[0] - expected).abs() < 5e-4,
                "{}: {side} centre = {}, expected {expected}",
                mode.name(),
                px[0]
            );
            assert!((px[3] - 1.0).abs() < 1e-6);
        }
    }
    // Off the block, the maximum is the field value.
    let case = plateau_case(RenderMode::Mip);
    let corner = Case::pixel(&case.gpu(), 0, 0)[0];
    assert!((corner - 50.0 / 255.0).abs() < 5e-4, "corner MIP {corner}");
}

#[test]
fn average_of_a_linear_ramp_is_its_midpoint() {
    // Values rise linearly along z; the length-weighted mean over the ray is the middle value.
    let volume = volume_from_fn([8, 8, 64], |_, _, z| z as f32);
    let tf = TransferFunction {
        name: None,
        points: vec![[0.0, 0.0, 0.0, 0.0, 1.0], [1.0, 1.0, 1.0, 1.0, 1.0]],
        opacity_unit_voxels: 1.0,
        emission: Vec::new(),
    };
    let settings = RenderSettings {
        mode: RenderMode::Avg,
        jitter: false,
        value_range: lumivox::volume::ValueRange::Explicit([0.0, 63.0]),
        background: [0.0; 4],
        ..Default::default()
    };
    let case = Case {
        volume,
        tf,
        camera: ortho_down_z(0.05),
        settings,
        size: [3, 3],
    };
    let gpu = Case::pixel(&case.gpu(), 1, 1)[0];
    // Clamp-to-edge holds the end values for half a voxel at each end: symmetric, so the mean stays 0.5.
    assert!((gpu - 0.5).abs() < 2e-3, "average {gpu}");
}

#[test]
fn rays_parallel_to_faces_and_grazing_the_edge() {
    // Orthographic rays along −z are parallel to four faces. The view is wider than
    // the volume, so columns of pixels lie outside, on, and inside the x faces.
    let volume = volume_from_fn([16, 16, 16], |_, _, _| 0.5);
    let tf = TransferFunction::constant([1.0; 3], 0.1);
    let case = Case {
        volume,
        tf,
        camera: ortho_down_z(2.0),
        settings: transmittance_settings(0.5),
        size: [32, 32],
    };
    let frame = case.gpu();
    let cpu = case.cpu();
    let inside = 1.0 - 0.9f32.powf(16.0);
    for x in 0..32u32 {
        // Pixel centre in scene x: the volume spans [-0.5, 0.5] in a view 2 wide.
        let scene_x = ((x as f32 + 0.5) / 32.0 * 2.0 - 1.0) * 1.0;
        let a = Case::pixel(&frame, x, 16)[3];
        let c = cpu[(16 * 32 + x) as usize][3];
        assert!(a.is_finite() && c.is_finite(), "NaN at column {x}");
        if scene_x.abs() > 0.5 + 1e-3 {
            assert_eq!(a, 0.0, "column {x} (x = {scene_x}) is outside the volume");
        } else if scene_x.abs() < 0.5 - 1e-3 {
            assert!(
                (a - inside).abs() < 1e-3,
                "column {x}: alpha {a}, expected {inside}"
            );
        }
        assert!((a - c).abs() < 1e-4, "column {x}: GPU {a} vs CPU {c}");
    }
    // A ray exactly along a face plane must not produce NaN or more than the slab.
    let grazing = Case {
        camera: Camera {
            projection: Projection::Orthographic { height: 1.0 },
            eye: Vec3::new(0.5, 0.0, 3.0),
            target: Vec3::new(0.5, 0.0, 0.0),
            up: Vec3::Y,
            near: 1e-3,
        },
        size: [2, 2],
        ..case.clone()
    };
    for p in grazing.gpu().linear.iter().chain(grazing.cpu().iter()) {
        assert!(
            p.iter().all(|c| c.is_finite()) && p[3] <= inside + 1e-3,
            "grazing ray gave {p:?}"
        );
    }
}

#[test]
fn camera_inside_the_volume_starts_at_the_near_plane() {
    // 32³ unit volume spans [-0.5, 0.5]; the eye at z = 0.2 looks down −z: the ray
    // covers 0.7 - near scene units = (0.7 - near) * 32 voxels.
    let volume = volume_from_fn([32, 32, 32], |_, _, _| 0.5);
    let tf = TransferFunction::constant([1.0; 3], 0.04);
    let near = 0.05;
    let camera = Camera {
        projection: Projection::Perspective { vfov_deg: 40.0 },
        eye: Vec3::new(0.0, 0.0, 0.2),
        target: Vec3::new(0.0, 0.0, -1.0),
        up: Vec3::Y,
        near,
    };
    // An odd image size puts a pixel centre exactly on the optical axis.
    let case = Case {
        volume,
        tf,
        camera,
        settings: transmittance_settings(0.5),
        size: [7, 7],
    };
    let expected = 0.96f32.powf((0.7 - near) * 32.0);
    let (gpu, cpu) = centre_transmittance(&case);
    assert!(
        (gpu - expected).abs() < 1e-3 && (cpu - expected).abs() < 1e-3,
        "GPU {gpu}, CPU {cpu}, expected {expected}"
    );
}

#[test]
fn volume_behind_the_camera_and_empty_volumes_show_the_background() {
    let background = [0.2, 0.3, 0.4, 1.0];
    let settings = RenderSettings {
        background,
        jitter: false,
        ..Default::default()
    };
    let volume = volume_from_fn([8, 8, 8], |_, _, _| 1.0);
    let away = Camera {
        projection: Projection::Perspective { vfov_deg: 60.0 },
        eye: Vec3::new(0.0, 0.0, 2.0),
        target: Vec3::new(0.0, 0.0, 5.0),
        up: Vec3::Y,
        near: 1e-3,
    };
    let behind = Case {
        volume,
        tf: TransferFunction::constant([1.0; 3], 0.5),
        camera: away,
        settings: settings.clone(),
        size: [8, 8],
    };
    // A volume whose every value maps to zero opacity.
    let empty = Case {
        volume: volume_from_fn([8, 8, 8], |_, _, _| 0.0),
        tf: TransferFunction {
            name: None,
            points: vec![[0.0, 1.0, 1.0, 1.0, 0.0], [0.5, 1.0, 1.0, 1.0, 1.0]],
            opacity_unit_voxels: 1.0,
            emission: Vec::new(),
        },
        camera: ortho_down_z(1.0),
        settings: RenderSettings {
            value_range: lumivox::volume::ValueRange::Explicit([0.0, 1.0]),
            ..settings
        },
        size: [8, 8],
    };
    for (name, case) in [("behind", behind), ("empty", empty)] {
        let gpu = case.gpu();
        for p in gpu.linear.iter().chain(case.cpu().iter()) {
            assert_eq!(*p, background, "{name}: expected the background everywhere");
        }
    }
}

#[test]
fn one_voxel_thick_volume_is_one_voxel_of_absorption() {
    let volume = volume_from_fn([8, 8, 1], |_, _, _| 0.5);
    let tf = TransferFunction::constant([1.0; 3], 0.3);
    for step in [0.25f32, 0.5, 2.0] {
        let case = Case {
            volume: volume.clone(),
            tf: tf.clone(),
            camera: ortho_down_z(0.5),
            settings: transmittance_settings(step),
            size: [5, 5],
        };
        let (gpu, cpu) = centre_transmittance(&case);
        assert!(
            (gpu - 0.7).abs() < 1e-3 && (cpu - 0.7).abs() < 1e-3,
            "step {step}: GPU {gpu}, CPU {cpu}, expected 0.7"
        );
    }
}

/// Transmittance of every pixel of the 9 × 9 image, GPU and CPU twin.
fn all_transmittances(case: &Case) -> (Vec<f32>, Vec<f32>) {
    let gpu = case.gpu().linear.iter().map(|p| 1.0 - p[3]).collect();
    let cpu = case.cpu().iter().map(|p| 1.0 - p[3]).collect();
    (gpu, cpu)
}

#[test]
fn clip_planes_and_crop_box_cut_the_slab_exactly_and_without_jitter_noise() {
    use lumivox::{ClipPlane, CropBox};
    // 20 voxels deep; voxel k's centre at world z = k, so the slab spans z ∈ [−½, 19½].
    let volume = volume_from_fn([24, 24, 20], |_, _, _| 0.5);
    let tf = TransferFunction::constant([1.0; 3], 0.1);
    let jittered = |clip_planes: Vec<ClipPlane>, crop: Option<CropBox>| RenderSettings {
        jitter: true,
        step_len_voxels: 0.7,
        clip_planes,
        crop,
        ..transmittance_settings(0.7)
    };
    let plane_at = |z: f32, nz: f32| ClipPlane {
        point: [0.0, 0.0, z],
        normal: [0.0, 0.0, nz],
    };
    let cases = [
        // Keep z ≤ 9.5: 10 voxels.
        (vec![plane_at(9.5, -1.0)], None, 10.0),
        // Keep 3.25 ≤ z ≤ 9.5, two planes facing each other: 6.25 voxels.
        (vec![plane_at(9.5, -1.0), plane_at(3.25, 1.0)], None, 6.25),
        // Crop voxels 5..12 in z: 7 voxels.
        (
            vec![],
            Some(CropBox {
                min: [0.0, 0.0, 5.0],
                max: [24.0, 24.0, 12.0],
            }),
            7.0,
        ),
        // Both: the crop's 5..12 cut at z ≤ 9.5 keeps 4.5 ..< 9.5: 5 voxels.
        (
            vec![plane_at(9.5, -1.0)],
            Some(CropBox {
                min: [0.0, 0.0, 5.0],
                max: [24.0, 24.0, 12.0],
            }),
            5.0,
        ),
    ];
    for (planes, crop, depth) in cases {
        let case = Case {
            volume: volume.clone(),
            tf: tf.clone(),
            camera: ortho_down_z(0.5),
            settings: jittered(planes.clone(), crop),
            size: [9, 9],
        };
        let expected = 0.9f32.powf(depth);
        let (gpu, cpu) = all_transmittances(&case);
        for (name, t) in [("GPU", &gpu), ("CPU", &cpu)] {
            for &v in t {
                assert!(
                    (v - expected).abs() < 1e-3,
                    "{name} {planes:?} {crop:?}: T = {v}, closed form {expected} (depth {depth})"
                );
            }
        }
    }
}

#[test]
fn a_crop_box_leaves_the_cropped_part_empty() {
    use lumivox::CropBox;
    let volume = volume_from_fn([24, 24, 20], |_, _, _| 0.5);
    let case = Case {
        volume,
        tf: TransferFunction::constant([1.0; 3], 0.1),
        camera: ortho_down_z(0.8),
        settings: RenderSettings {
            // Only the left half in x.
            crop: Some(CropBox {
                min: [0.0, 0.0, 0.0],
                max: [12.0, 24.0, 20.0],
            }),
            ..transmittance_settings(0.5)
        },
        size: [16, 16],
    };
    let frame = case.gpu();
    // The volume spans the middle 0.6 of the 0.8-tall view, centred; x < 0 is kept.
    let left = Case::pixel(&frame, 5, 8);
    let right = Case::pixel(&frame, 10, 8);
    assert!(left[3] > 0.8, "kept half: alpha {}", left[3]);
    assert_eq!(right[3], 0.0, "cropped half must be empty");
}

/// A sphere of radius R = 14 voxels as a linear distance field, value
/// 0.5 + (R − r) / 20, cut at 0.5. The refined first hit of every ray must be the
/// root of the trilinear field along that ray to 1e-3 voxels (the root found here by
/// 60 bisections of the twin's own field), and on the analytic sphere to within the
/// interpolation error of a distance field on a unit grid (< 0.03 voxels; 0.018
/// measured on llvmpipe, Mesa 22.3.6).
const SPHERE_DIMS: u32 = 40;
const SPHERE_CENTRE: f32 = 19.5;
const SPHERE_RADIUS: f32 = 14.0;

/// The sphere of radius 14 voxels as a linear distance field, 0.5 + (R − r) / 20,
/// cut at 0.5 by one opaque isosurface and seen from an orbit camera at 24².
fn sphere_case(settings: RenderSettings) -> Case {
    let centre = Vec3::splat(SPHERE_CENTRE);
    let n = SPHERE_DIMS;
    let volume = volume_from_fn([n, n, n], |x, y, z| {
        let r = (Vec3::new(x as f32, y as f32, z as f32) - centre).length();
        0.5 + (SPHERE_RADIUS - r) / 20.0
    });
    Case {
        volume,
        tf: TransferFunction::grey_ramp(),
        camera: Camera::orbit(Vec3::ZERO, 2.2, 25.0, 15.0, 30.0),
        settings: RenderSettings {
            mode: RenderMode::Iso,
            value_range: lumivox::volume::ValueRange::Explicit([0.0, 1.0]),
            isosurfaces: vec![lumivox::IsoSurface {
                value: 0.5,
                color: [1.0; 3],
                opacity: 1.0,
            }],
            ..settings
        },
        size: [24, 24],
    }
}

#[test]
fn sphere_iso_hits_are_refined_to_a_thousandth_of_a_voxel() {
    use lumivox_reference::raycast as twin;
    let case = sphere_case(RenderSettings {
        step_len_voxels: 0.8,
        ..Default::default()
    });
    let (n, centre, radius) = (SPHERE_DIMS, Vec3::splat(SPHERE_CENTRE), SPHERE_RADIUS);
    let (gpu_hits, _) = case.surface_hits(lumivox_tests::gpu());
    case.with_twin(|inputs| {
    let u = inputs.u;
    let voxels_per_tex = Vec3::splat(n as f32);
    let (mut hits, mut worst_root, mut worst_sphere) = (0, 0.0f32, 0.0f32);
    for (index, hit) in gpu_hits.iter().enumerate() {
        if hit[3] < 0.0 {
            continue;
        }
        hits += 1;
        let pixel = [index as u32 % case.size[0], index as u32 / case.size[0]];
        let m = twin::setup_march(u, pixel);
        let f = |t: f32| twin::normalised_scalar(inputs, twin::position_at(&m, t)) - 0.5;
        // The bracketing step: the first sample past the surface.
        let mut k = 0;
        while f(twin::step_t(&m, k)) < 0.0 {
            k += 1;
        }
        let (mut a, mut b) = (twin::step_t(&m, k - 1), twin::step_t(&m, k));
        for _ in 0..60 {
            let mid = 0.5 * (a + b);
            if f(mid) < 0.0 { a = mid } else { b = mid }
        }
        let to_voxels = |t: f32| twin::position_at(&m, t) * voxels_per_tex - 0.5;
        let root = to_voxels(0.5 * (a + b));
        let found = to_voxels(hit[3]);
        worst_root = worst_root.max((found - root).length());
        worst_sphere = worst_sphere.max(((found - centre).length() - radius).abs());
    }
    assert!(hits > 100, "only {hits} rays hit the sphere");
    assert!(
        worst_root < 1e-3,
        "refined hits are up to {worst_root} voxels from the field's root"
    );
    assert!(
        worst_sphere < 0.03,
        "refined hits are up to {worst_sphere} voxels from the sphere"
    );
    eprintln!(
        "sphere: {hits} hits, root error {worst_root:.2e}, sphere error {worst_sphere:.2e} voxels"
    );
    });
}

/// Only the modes with surfaces store hits; after a frame in another mode on the
/// same target the hits read as none, not as the last iso frame's.
#[test]
fn surface_hits_read_as_none_after_a_mode_without_surfaces() {
    let ctx = lumivox_tests::gpu();
    let case = sphere_case(RenderSettings::default());
    let gv = lumivox::GpuVolume::upload(ctx, &case.volume).unwrap();
    let [w, h] = case.size;
    let mut target = lumivox::RenderTarget::new(ctx, w, h).unwrap();
    let mut r = lumivox_tests::renderer();
    let mut render = |settings: &RenderSettings, target: &mut lumivox::RenderTarget| {
        r.render(ctx, &gv, &case.tf, &case.camera, settings, target)
            .unwrap();
        target.read_surface(ctx).unwrap()
    };
    let none = vec![[0.0, 0.0, 0.0, -1.0]; (w * h) as usize];
    let iso_hits = render(&case.settings, &mut target)
        .iter()
        .filter(|hit| hit[3] >= 0.0)
        .count();
    assert!(iso_hits > 100, "only {iso_hits} rays hit the sphere");
    let dvr = RenderSettings {
        mode: RenderMode::Dvr,
        ..case.settings.clone()
    };
    assert_eq!(render(&dvr, &mut target), none);
    assert!(
        render(&case.settings, &mut target)
            .iter()
            .any(|hit| hit[3] >= 0.0)
    );
}

/// On a sphere of radius R both principal curvatures are 1/R. Measured at the GPU's
/// deferred G-buffer hits with the twin's differentials (the GPU's own curvature
/// colouring is compared with the twin in gpu_vs_cpu.rs): within 10% of 1/R, for
/// R = 14 voxels (bound set on llvmpipe, Mesa 22.3.6; the error is the finite
/// differences over a trilinear field, the same on any device).
#[test]
fn sphere_curvature_is_one_over_its_radius() {
    use lumivox_reference::deferred::{
        principal_curvatures, scene_voxel_size, surface_differentials,
    };
    let case = sphere_case(RenderSettings {
        deferred_shading: true,
        curvature_color: true,
        ..Default::default()
    });
    let radius = SPHERE_RADIUS;
    let (hits, _) = case.surface_hits(lumivox_tests::gpu());
    case.with_twin(|inputs| {
        let voxel = scene_voxel_size(inputs);
        let mut count = 0;
        for hit in hits.iter().filter(|h| h[3] >= 0.0) {
            let d = surface_differentials(inputs, Vec3::from_slice(&hit[..3]));
            let k = principal_curvatures(&d) * voxel;
            for kappa in [k.x, k.y] {
                assert!(
                    (kappa * radius - 1.0).abs() < 0.1,
                    "curvature {kappa} per voxel, expected 1/{radius}"
                );
            }
            count += 1;
        }
        assert!(count > 100, "only {count} hits");
    });
}

/// A shell about 1.2 voxels thick (value 1 − |r − R| / 1.2, cut at 0.5) seen through
/// 3-voxel steps: plain stepping jumps over it on 15% of the rays (measured on
/// llvmpipe); adaptive sampling (4 parts per step inside bricks that hold the surface)
/// finds it on the rays a dense 0.25-voxel march finds, on the GPU and in the twin.
#[test]
fn adaptive_sampling_finds_a_shell_thinner_than_a_step() {
    use lumivox::IsoSurface;
    let n = 40u32;
    let centre = Vec3::splat(19.5);
    let radius = 14.0f32;
    let volume = volume_from_fn([n, n, n], |x, y, z| {
        let r = (Vec3::new(x as f32, y as f32, z as f32) - centre).length();
        (1.0 - (r - radius).abs() / 1.2).max(0.0)
    });
    let coverage = |step: f32, substeps: u32| {
        let case = Case {
            volume: volume.clone(),
            tf: TransferFunction::grey_ramp(),
            camera: ortho_down_z(1.0),
            settings: RenderSettings {
                mode: RenderMode::Iso,
                value_range: lumivox::volume::ValueRange::Explicit([0.0, 1.0]),
                isosurfaces: vec![IsoSurface {
                    value: 0.5,
                    color: [1.0; 3],
                    opacity: 1.0,
                }],
                step_len_voxels: step,
                iso_substeps: substeps,
                jitter: false,
                background: [0.0; 4],
                ..Default::default()
            },
            size: [32, 32],
        };
        let (gpu, cpu) = case.surface_hits(lumivox_tests::gpu());
        let hits = |h: &[[f32; 4]]| h.iter().filter(|p| p[3] >= 0.0).count();
        assert_eq!(hits(&gpu), hits(&cpu), "GPU and twin find different hits");
        hits(&gpu)
    };
    let dense = coverage(0.25, 1);
    let (plain, adaptive) = (coverage(3.0, 1), coverage(3.0, 4));
    assert!(
        adaptive as f32 >= 0.98 * dense as f32 && (plain as f32) < 0.9 * adaptive as f32,
        "hits: plain {plain}, adaptive {adaptive}, dense {dense}"
    );
}
