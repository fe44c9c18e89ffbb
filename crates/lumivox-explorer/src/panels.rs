//! The technique panel: every switch of [`RenderSettings`] the renderer has.
//!
//! Each function edits part of the settings in place and says whether it changed;
//! the viewport notices changes by comparing whole frames' inputs, so these only
//! need to draw and edit. Lights are given in world space (what the scene file
//! holds); the direction gizmo shows and sets a directional light in view space:
//! the dot is where on the sphere around the volume the light comes from, seen
//! from the camera (inside the disc: the near hemisphere).

use egui::{Color32, Sense, Stroke, Vec2};
use glam::{Mat4, Vec3};
use lumivox::{
    CameraBasis, ClipPlane, CropBox, GradientFilter, IsoSurface, Light, RenderMode, RenderSettings,
    Shading, ShadowMode, ShadowVolumeBuild, VolumeGeometry,
};

/// A slider that clamps what the user drags but leaves values from a scene file
/// that lie outside its range as they are (egui's default would rewrite them).
pub fn slider<'a, N: egui::emath::Numeric>(
    value: &'a mut N,
    range: std::ops::RangeInclusive<N>,
) -> egui::Slider<'a> {
    egui::Slider::new(value, range).clamping(egui::SliderClamping::Edits)
}

/// Makes the combinations the panels allow valid: deferred shading only in the iso
/// mode and curvature only with it, shadows only with shading and a light, the
/// shadow-volume sweep only for a directional key light within its angle, global
/// light only with a light and without a cached shadow mode (picking one turns
/// global light off; turning global light on clears it), LAO settings in their
/// ranges.
pub fn keep_valid(s: &mut RenderSettings) {
    s.deferred_shading &= s.mode == RenderMode::Iso;
    s.curvature_color &= s.deferred_shading;
    s.isosurfaces.truncate(lumivox::MAX_ISOSURFACES);
    let l = &mut s.lighting;
    if l.shading == Shading::None || l.lights.is_empty() {
        l.shadows = ShadowMode::None;
    }
    let sweepable = match l.lights.first() {
        Some(Light::Point { .. }) => false,
        Some(Light::Directional {
            angular_radius_deg, ..
        }) => *angular_radius_deg <= lumivox::lighting::MAX_SWEEP_ANGLE_DEG,
        _ => true,
    };
    if !sweepable && l.shadow_volume_build == ShadowVolumeBuild::Sweep {
        l.shadow_volume_build = ShadowVolumeBuild::Auto;
    }
    if ![1, 2, 4].contains(&l.shadow_volume_downsample) {
        l.shadow_volume_downsample = 2;
    }
    if l.lights.is_empty() || l.shadows.is_cached() {
        l.global_light.enabled = false;
    }
    use lumivox::path_tracing::Illumination;
    let valid = match s.illumination {
        Illumination::Raycast => true,
        Illumination::Pathtrace => s.mode == RenderMode::Dvr,
        Illumination::Lightmap => {
            s.mode.composites()
                && matches!(l.lights.first(), Some(Light::Directional { angular_radius_deg, .. })
                    if *angular_radius_deg <= lumivox::lighting::MAX_SWEEP_ANGLE_DEG)
        }
        Illumination::McIso => s.mode == RenderMode::Iso,
    };
    if !valid {
        s.illumination = Illumination::Raycast;
    }
    if s.illumination == Illumination::Lightmap {
        l.global_light.enabled = false;
    }
    if s.illumination == Illumination::McIso {
        // Monte-Carlo iso is lit by the environment (the sky).
        l.environment.enabled = true;
        s.curvature_color = false;
    }
    let unshaded_environment = matches!(
        s.illumination,
        Illumination::Pathtrace | Illumination::McIso
    );
    l.environment.enabled &= l.shading != Shading::None || unshaded_environment;
    let lao = &mut l.lao;
    lao.directions = lao
        .directions
        .clamp(1, lumivox::occlusion::MAX_LAO_DIRECTIONS);
    lao.samples = lao.samples.clamp(1, lumivox::occlusion::MAX_LAO_SAMPLES);
    lao.radius_voxels = lao.radius_voxels.clamp(1.0, 256.0);
    lao.start_voxels = lao.start_voxels.clamp(0.0, 0.5 * lao.radius_voxels);
    lao.bias = lao.bias.clamp(0.0, 1.0);
    let dao = &mut l.dao;
    dao.radius_voxels = dao.radius_voxels.clamp(1.0, 64.0);
    dao.grid_step = dao.grid_step.clamp(1, 8);
    dao.bins = dao.bins.clamp(2, lumivox::occlusion::MAX_DAO_BINS);
    dao.clusters = dao.clusters.clamp(1, lumivox::occlusion::MAX_DAO_CLUSTERS);
    dao.bias = dao.bias.clamp(0.0, 1.0);
    dao.color_bleeding = dao.color_bleeding.clamp(0.0, 1.0);
}

/// The world-space box a volume's texture cube covers.
pub fn world_bounds(geometry: &VolumeGeometry) -> (Vec3, Vec3) {
    let m = geometry.world_from_tex();
    let mut lo = Vec3::splat(f32::INFINITY);
    let mut hi = Vec3::splat(f32::NEG_INFINITY);
    for i in 0..8 {
        let corner = Vec3::new((i & 1) as f32, ((i >> 1) & 1) as f32, ((i >> 2) & 1) as f32);
        let p = m.transform_point3(corner);
        lo = lo.min(p);
        hi = hi.max(p);
    }
    (lo, hi)
}

pub fn mode_and_sampling(ui: &mut egui::Ui, s: &mut RenderSettings) -> bool {
    let mut changed = false;
    egui::ComboBox::from_label("mode")
        .selected_text(s.mode.name())
        .show_ui(ui, |ui| {
            for mode in RenderMode::ALL {
                changed |= ui
                    .selectable_value(&mut s.mode, mode, mode.name())
                    .changed();
            }
        });
    changed |= ui
        .add(
            slider(&mut s.step_len_voxels, 0.1..=4.0)
                .logarithmic(true)
                .text("step (voxels)"),
        )
        .changed();
    changed |= ui
        .checkbox(&mut s.jitter, "jitter ray starts")
        .on_hover_text("random offsets along each ray: no wood-grain bands; refined away when idle")
        .changed();
    changed |= ui.checkbox(&mut s.skip, "empty-space skipping").changed();
    changed |= ui
        .add(slider(&mut s.ert_threshold, 0.5..=1.0).text("early termination α"))
        .changed();
    let ev = lumivox::MAX_EXPOSURE_STOPS;
    changed |= ui
        .add(slider(&mut s.exposure_stops, -ev..=ev).text("exposure (stops)"))
        .changed();
    ui.horizontal(|ui| {
        ui.label("tone map");
        for t in lumivox::ToneMap::ALL {
            changed |= ui.selectable_value(&mut s.tone_map, t, t.name()).changed();
        }
    });
    changed
}

pub fn isosurfaces(ui: &mut egui::Ui, s: &mut RenderSettings, data_range: [f64; 2]) -> bool {
    let mut changed = false;
    if !s.mode.draws_isosurfaces() {
        return false;
    }
    if s.isosurfaces.is_empty() {
        let mid = (data_range[0] + 0.4 * (data_range[1] - data_range[0])) as f32;
        s.isosurfaces = IsoSurface::nested(&[mid]);
        changed = true;
    }
    let mut remove = None;
    for (i, iso) in s.isosurfaces.iter_mut().enumerate() {
        ui.horizontal(|ui| {
            changed |= ui
                .add(
                    slider(&mut iso.value, data_range[0] as f32..=data_range[1] as f32)
                        .text("value"),
                )
                .changed();
            changed |= egui::color_picker::color_edit_button_rgb(ui, &mut iso.color).changed();
            if ui
                .small_button("x")
                .on_hover_text("remove this surface")
                .clicked()
            {
                remove = Some(i);
            }
        });
        changed |= ui
            .add(slider(&mut iso.opacity, 0.0..=1.0).text("opacity"))
            .changed();
    }
    if let Some(i) = remove.filter(|_| s.isosurfaces.len() > 1) {
        s.isosurfaces.remove(i);
        changed = true;
    }
    if s.isosurfaces.len() < lumivox::MAX_ISOSURFACES && ui.button("add surface").clicked() {
        let value = (data_range[0] + 0.7 * (data_range[1] - data_range[0])) as f32;
        let mut added = IsoSurface::nested(&[value]).remove(0);
        // Outer surfaces are veils over the inner ones.
        added.opacity = 0.4;
        s.isosurfaces.push(added);
        changed = true;
    }
    if s.mode == RenderMode::Iso {
        changed |= ui
            .checkbox(&mut s.deferred_shading, "deferred shading")
            .changed();
    }
    if s.deferred_shading {
        changed |= ui
            .checkbox(&mut s.curvature_color, "colour by curvature")
            .changed();
    }
    changed
}

pub fn shading(
    ui: &mut egui::Ui,
    s: &mut RenderSettings,
    basis: Option<&CameraBasis>,
    scene_from_world: Mat4,
) -> bool {
    let l = &mut s.lighting;
    let mut changed = false;
    ui.horizontal(|ui| {
        ui.label("shading");
        changed |= ui
            .selectable_value(&mut l.shading, Shading::None, "none")
            .changed();
        changed |= ui
            .selectable_value(&mut l.shading, Shading::Phong, "Phong")
            .changed();
    });
    if l.shading == Shading::None {
        return changed;
    }
    ui.horizontal(|ui| {
        ui.label("gradients");
        changed |= ui
            .selectable_value(&mut l.gradient, GradientFilter::Central, "central")
            .changed();
        changed |= ui
            .selectable_value(&mut l.gradient, GradientFilter::Sobel, "Sobel")
            .changed();
        changed |= ui
            .checkbox(&mut l.precomputed_gradients, "precomputed")
            .changed();
    });
    changed |= ui
        .add(slider(&mut l.ambient, 0.0..=1.0).text("ambient"))
        .changed();
    changed |= ui
        .add(slider(&mut l.diffuse, 0.0..=1.5).text("diffuse"))
        .changed();
    changed |= ui
        .add(slider(&mut l.specular, 0.0..=1.5).text("specular"))
        .changed();
    changed |= ui
        .add(
            // Whole shininesses: the kernels raise to them by squaring
            // (`SHININESS_BITS`), cheaper than `pow` on CPUs.
            slider(&mut l.shininess, 1.0..=200.0)
                .logarithmic(true)
                .step_by(1.0)
                .text("shininess"),
        )
        .changed();
    changed |= ui.checkbox(&mut l.two_sided, "two-sided").changed();

    let mut remove = None;
    for (i, light) in l.lights.iter_mut().enumerate() {
        ui.separator();
        ui.horizontal(|ui| {
            let kind = match light {
                Light::Directional { .. } => "directional",
                Light::Point { .. } => "point",
                Light::Headlight { .. } => "headlight",
            };
            ui.label(format!("light {}: {kind}", i + 1));
            if ui
                .small_button("x")
                .on_hover_text("remove this light")
                .clicked()
            {
                remove = Some(i);
            }
        });
        changed |= light_controls(ui, i, light, basis, scene_from_world);
    }
    if let Some(i) = remove {
        l.lights.remove(i);
        changed = true;
    }
    if l.lights.len() < lumivox::lighting::MAX_LIGHTS {
        ui.horizontal(|ui| {
            if ui.button("+ directional").clicked() {
                l.lights.push(Light::directional([-0.4, -1.0, -0.6]));
                changed = true;
            }
            if ui.button("+ point").clicked() {
                l.lights.push(Light::point([0.0, 300.0, 300.0]));
                changed = true;
            }
            if ui.button("+ headlight").clicked() {
                l.lights.push(Light::headlight());
                changed = true;
            }
        });
    }
    changed
}

fn light_controls(
    ui: &mut egui::Ui,
    index: usize,
    light: &mut Light,
    basis: Option<&CameraBasis>,
    scene_from_world: Mat4,
) -> bool {
    let mut changed = false;
    match light {
        Light::Directional {
            direction,
            color,
            intensity,
            angular_radius_deg,
        } => {
            ui.horizontal(|ui| {
                if let Some(b) = basis {
                    changed |= direction_gizmo(ui, index, direction, b, scene_from_world);
                }
                ui.vertical(|ui| {
                    changed |= egui::color_picker::color_edit_button_rgb(ui, color).changed();
                    changed |= ui
                        .add(slider(intensity, 0.0..=3.0).text("intensity"))
                        .changed();
                    changed |= ui
                        .add(slider(angular_radius_deg, 0.0..=20.0).text("size (°)"))
                        .on_hover_text("angular radius of the light: soft shadows")
                        .changed();
                });
            });
        }
        Light::Point {
            position,
            color,
            intensity,
            radius,
        } => {
            ui.horizontal(|ui| {
                ui.label("at (mm)");
                for c in position.iter_mut() {
                    changed |= ui.add(egui::DragValue::new(c).speed(2.0)).changed();
                }
            });
            ui.horizontal(|ui| {
                changed |= egui::color_picker::color_edit_button_rgb(ui, color).changed();
                changed |= ui
                    .add(slider(intensity, 0.0..=3.0).text("intensity"))
                    .changed();
            });
            changed |= ui
                .add(slider(radius, 0.0..=50.0).text("radius (mm)"))
                .changed();
        }
        Light::Headlight { color, intensity } => {
            ui.horizontal(|ui| {
                changed |= egui::color_picker::color_edit_button_rgb(ui, color).changed();
                changed |= ui
                    .add(slider(intensity, 0.0..=3.0).text("intensity"))
                    .changed();
            });
        }
    }
    changed
}

/// A disc to drag a directional light's origin on, in view space.
fn direction_gizmo(
    ui: &mut egui::Ui,
    index: usize,
    direction: &mut [f32; 3],
    basis: &CameraBasis,
    scene_from_world: Mat4,
) -> bool {
    let size = 84.0;
    let (rect, response) = ui.allocate_exact_size(Vec2::splat(size), Sense::click_and_drag());
    let response = response.on_hover_text(format!(
        "light {}: drag to set where it comes from, as seen from the camera",
        index + 1
    ));
    let centre = rect.center();
    let radius = size * 0.45;
    // The light comes from −direction; in view space x = right, y = up, z = towards the eye.
    let from_scene = -scene_from_world
        .transform_vector3(Vec3::from(*direction))
        .normalize_or_zero();
    let view = Vec3::new(
        from_scene.dot(basis.right),
        from_scene.dot(basis.up),
        -from_scene.dot(basis.forward),
    );
    let mut changed = false;
    if let Some(p) = response.interact_pointer_pos()
        && (response.dragged() || response.clicked())
    {
        let mut x = (p.x - centre.x) / radius;
        let mut y = (centre.y - p.y) / radius;
        let r2 = x * x + y * y;
        if r2 > 1.0 {
            let r = r2.sqrt();
            x /= r;
            y /= r;
        }
        let z = (1.0 - x * x - y * y).max(0.0).sqrt();
        let from = x * basis.right + y * basis.up - z * basis.forward;
        let world = scene_from_world
            .inverse()
            .transform_vector3(-from)
            .normalize_or_zero();
        if world.length() > 0.0 {
            *direction = world.to_array();
            changed = true;
        }
    }
    let painter = ui.painter_at(rect);
    painter.circle(
        centre,
        radius,
        Color32::from_gray(35),
        Stroke::new(1.0, Color32::GRAY),
    );
    let dot = centre + Vec2::new(view.x, -view.y) * radius;
    let behind = view.z < 0.0;
    painter.circle(
        dot,
        5.0,
        if behind {
            Color32::TRANSPARENT
        } else {
            Color32::YELLOW
        },
        Stroke::new(1.5, Color32::YELLOW),
    );
    painter.line_segment([centre, dot], Stroke::new(1.0, Color32::from_gray(120)));
    changed
}

pub fn shadows(ui: &mut egui::Ui, s: &mut RenderSettings) -> bool {
    let l = &mut s.lighting;
    let mut changed = false;
    if l.shading == Shading::None {
        ui.label("shadows need Phong shading");
        return false;
    }
    egui::ComboBox::from_label("shadows")
        .selected_text(l.shadows.name())
        .show_ui(ui, |ui| {
            for mode in ShadowMode::ALL {
                changed |= ui
                    .selectable_value(&mut l.shadows, mode, mode.name())
                    .changed();
            }
        });
    match l.shadows {
        ShadowMode::None => {}
        ShadowMode::Rays | ShadowMode::RaysOpaque => {
            changed |= ui
                .add(slider(&mut l.shadow_step_voxels, 0.25..=4.0).text("shadow step"))
                .changed();
        }
        ShadowMode::Volume => {
            ui.horizontal(|ui| {
                ui.label("downsample");
                for d in [1, 2, 4] {
                    changed |= ui
                        .selectable_value(&mut l.shadow_volume_downsample, d, d.to_string())
                        .changed();
                }
            });
            egui::ComboBox::from_label("build")
                .selected_text(format!("{:?}", l.shadow_volume_build).to_lowercase())
                .show_ui(ui, |ui| {
                    for b in [
                        ShadowVolumeBuild::Auto,
                        ShadowVolumeBuild::Sweep,
                        ShadowVolumeBuild::Rays,
                    ] {
                        let name = format!("{b:?}").to_lowercase();
                        changed |= ui
                            .selectable_value(&mut l.shadow_volume_build, b, name)
                            .changed();
                    }
                });
        }
        ShadowMode::Map | ShadowMode::Deep => {
            let mut size = l.shadow_map_size;
            egui::ComboBox::from_label("map size")
                .selected_text(size.to_string())
                .show_ui(ui, |ui| {
                    for n in [128, 256, 512, 1024, 2048] {
                        ui.selectable_value(&mut size, n, n.to_string());
                    }
                });
            if size != l.shadow_map_size {
                l.shadow_map_size = size;
                changed = true;
            }
            changed |= ui
                .add(slider(&mut l.pcf_radius, 0..=4).text("PCF radius"))
                .changed();
            if l.shadows == ShadowMode::Deep {
                changed |= ui
                    .add(slider(&mut l.dsm_keys, 2..=lumivox::lighting::MAX_DSM_KEYS).text("keys"))
                    .changed();
                changed |= ui
                    .add(
                        slider(&mut l.dsm_epsilon, 0.001..=0.1)
                            .logarithmic(true)
                            .text("ε"),
                    )
                    .changed();
            }
        }
    }
    if l.shadows != ShadowMode::None {
        changed |= ui
            .add(
                slider(&mut l.soft_samples, 1..=lumivox::lighting::MAX_SOFT_SAMPLES)
                    .text("soft samples"),
            )
            .changed();
        changed |= ui
            .add(slider(&mut l.colored_shadows, 0.0..=1.0).text("coloured shadows"))
            .changed();
    }
    changed
}

/// Ambient light: constant or local ambient occlusion with its settings. The map
/// refines one direction per frame (the view renders until it has them all).
pub fn ambient_occlusion(ui: &mut egui::Ui, s: &mut RenderSettings) -> bool {
    use lumivox::{AmbientOcclusion, LightContribution, Polyhedron};
    let l = &mut s.lighting;
    let mut changed = false;
    ui.horizontal(|ui| {
        ui.label("ambient light");
        for (a, text) in [
            (AmbientOcclusion::None, "constant"),
            (AmbientOcclusion::Lao, "local occlusion (LAO)"),
            (AmbientOcclusion::Dao, "dynamic (DAO)"),
        ] {
            if ui
                .selectable_value(&mut l.ambient_occlusion, a, text)
                .changed()
            {
                changed = true;
                // Interactive: the map refines a direction per frame.
                l.lao.progressive |= a == AmbientOcclusion::Lao;
            }
        }
    });
    if l.ambient_occlusion == AmbientOcclusion::None {
        return changed;
    }
    if l.ambient_occlusion == AmbientOcclusion::Dao {
        let dao = &mut l.dao;
        ui.small("local histograms are computed once per volume and these four settings; a TF edit only re-weighs the clusters");
        changed |= ui
            .add(slider(&mut dao.radius_voxels, 2.0..=32.0).text("sphere radius (voxels)"))
            .changed();
        changed |= ui
            .add(slider(&mut dao.grid_step, 1..=8).text("histogram spacing (voxels)"))
            .changed();
        changed |= ui
            .add(slider(&mut dao.bins, 2..=lumivox::occlusion::MAX_DAO_BINS).text("bins"))
            .changed();
        changed |= ui
            .add(
                slider(&mut dao.clusters, 1..=lumivox::occlusion::MAX_DAO_CLUSTERS)
                    .logarithmic(true)
                    .text("clusters"),
            )
            .changed();
        changed |= ui
            .add(slider(&mut dao.bias, 0.0..=1.0).text("I_bias"))
            .changed();
        changed |= ui
            .add(slider(&mut dao.color_bleeding, 0.0..=1.0).text("colour bleeding"))
            .changed();
        return changed;
    }
    let lao = &mut l.lao;
    changed |= ui
        .add(
            slider(
                &mut lao.directions,
                1..=lumivox::occlusion::MAX_LAO_DIRECTIONS,
            )
            .text("directions K"),
        )
        .changed();
    egui::ComboBox::from_label("directions from")
        .selected_text(lao.polyhedron.name())
        .show_ui(ui, |ui| {
            for p in Polyhedron::ALL {
                changed |= ui
                    .selectable_value(&mut lao.polyhedron, p, p.name())
                    .changed();
            }
        });
    changed |= ui
        .add(slider(&mut lao.samples, 1..=lumivox::occlusion::MAX_LAO_SAMPLES).text("samples M"))
        .changed();
    changed |= ui
        .add(slider(&mut lao.radius_voxels, 2.0..=64.0).text("radius R (voxels)"))
        .changed();
    changed |= ui
        .add(slider(&mut lao.bias, 0.0..=1.0).text("I_bias"))
        .changed();
    ui.horizontal(|ui| {
        ui.label("light enters");
        for c in [LightContribution::Samples, LightContribution::Boundary] {
            changed |= ui
                .selectable_value(&mut lao.contribution, c, c.name())
                .changed();
        }
    });
    changed |= ui
        .checkbox(&mut lao.half_resolution, "half-resolution map")
        .changed();
    changed |= ui
        .checkbox(&mut lao.progressive, "progressive (a direction per frame)")
        .changed();
    if s.lighting.shading == Shading::None {
        ui.small("without shading, LAO alone lights the samples");
    }
    changed
}

/// Global light propagation of the key light (Hernell et al. 2008). Moving the
/// light rebuilds the segments and the SVR and restarts the in-scattering, which
/// refines a direction per frame.
pub fn global_light(ui: &mut egui::Ui, s: &mut RenderSettings) -> bool {
    let l = &mut s.lighting;
    let g = &mut l.global_light;
    let mut changed = false;
    if ui
        .checkbox(&mut g.enabled, "global light propagation (key light)")
        .changed()
    {
        changed = true;
        // Interactive: the in-scattering refines a direction per frame; the key
        // light's cached shadows give way to the global light's.
        g.progressive |= g.enabled;
        if g.enabled && l.shadows.is_cached() {
            l.shadows = ShadowMode::None;
        }
    }
    if !g.enabled {
        return changed;
    }
    changed |= ui
        .add(slider(&mut g.segment_voxels, 2.0..=32.0).text("segment length L (voxels)"))
        .changed();
    changed |= ui
        .add(slider(&mut g.svr_downsample, 1..=16).text("SVR voxels per side (volume voxels)"))
        .changed();
    changed |= ui
        .add(
            slider(
                &mut g.directions,
                1..=lumivox::occlusion::MAX_LAO_DIRECTIONS,
            )
            .text("in-scattering directions J"),
        )
        .changed();
    changed |= ui
        .add(
            slider(
                &mut g.samples,
                1..=lumivox::global_light::MAX_SCATTER_SAMPLES,
            )
            .text("in-scattering samples M"),
        )
        .changed();
    changed |= ui
        .add(slider(&mut g.radius_voxels, 1.0..=64.0).text("in-scattering radius (voxels)"))
        .changed();
    let g_max = lumivox::global_light::MAX_ANISOTROPY;
    changed |= ui
        .add(slider(&mut g.anisotropy, -g_max..=g_max).text("phase anisotropy g"))
        .changed();
    changed |= ui
        .add(slider(&mut g.bias, 0.0..=1.0).text("global I_bias"))
        .changed();
    changed |= ui
        .checkbox(&mut g.half_resolution, "half-resolution maps")
        .changed();
    changed |= ui
        .checkbox(&mut g.progressive, "progressive in-scattering")
        .changed();
    ui.small("move the key light in Shading: the segments and the SVR follow it");
    changed
}

/// Environment light (the generated sky) on shaded samples: diffuse from its
/// irradiance map, specular from sampled lobe directions, new ones each refined
/// frame.
pub fn environment_light(ui: &mut egui::Ui, s: &mut RenderSettings) -> bool {
    use lumivox::environment::{MAX_ENVIRONMENT_SAMPLES, SpecularSampling};
    let shaded = s.lighting.shading != Shading::None;
    let e = &mut s.lighting.environment;
    let mut changed = ui
        .add_enabled(
            shaded,
            egui::Checkbox::new(&mut e.enabled, "environment light (sky)"),
        )
        .on_disabled_hover_text("needs shading")
        .changed();
    if !e.enabled {
        return changed;
    }
    changed |= ui
        .add(slider(&mut e.intensity, 0.0..=4.0).text("environment intensity"))
        .changed();
    changed |= ui
        .add(slider(&mut e.samples, 0..=MAX_ENVIRONMENT_SAMPLES).text("specular directions"))
        .changed();
    ui.horizontal(|ui| {
        ui.label("specular sampling");
        for m in SpecularSampling::ALL {
            changed |= ui.selectable_value(&mut e.sampling, m, m.name()).changed();
        }
    });
    changed |= ui
        .checkbox(&mut e.shininess_from_gradient, "shininess from gradient")
        .changed();
    changed
}

/// Who lights the frame: the mode's ray casting, the path tracer (DVR), the light
/// map (DVR, hybrid; a directional key light) or Monte-Carlo iso (iso), with each
/// one's settings. The stochastic ones refine while the view is idle.
pub fn illumination(ui: &mut egui::Ui, s: &mut RenderSettings) -> bool {
    use lumivox::path_tracing::{Illumination, MAX_PHASE_ANISOTROPY};
    let mut changed = false;
    let directional_key = matches!(s.lighting.lights.first(), Some(Light::Directional { .. }));
    ui.horizontal_wrapped(|ui| {
        ui.label("illumination");
        for m in Illumination::ALL {
            let (ok, why) = match m {
                Illumination::Raycast => (true, ""),
                Illumination::Pathtrace => (s.mode == RenderMode::Dvr, "needs the dvr mode"),
                Illumination::Lightmap => (
                    s.mode.composites() && directional_key,
                    "needs dvr or hybrid and a directional key light",
                ),
                Illumination::McIso => (s.mode == RenderMode::Iso, "needs the iso mode"),
            };
            ui.add_enabled_ui(ok, |ui| {
                changed |= ui
                    .selectable_value(&mut s.illumination, m, m.name())
                    .on_disabled_hover_text(why)
                    .changed();
            });
        }
    });
    match s.illumination {
        Illumination::Raycast => {}
        Illumination::Pathtrace => {
            let p = &mut s.path_tracing;
            changed |= ui
                .add(
                    slider(
                        &mut p.anisotropy,
                        -MAX_PHASE_ANISOTROPY..=MAX_PHASE_ANISOTROPY,
                    )
                    .text("phase g"),
                )
                .changed();
            changed |= ui
                .add(slider(&mut p.max_bounces, 1..=256).text("max bounces (1: single)"))
                .changed();
            changed |= ui
                .checkbox(&mut s.lighting.environment.enabled, "sky environment")
                .changed();
            ui.small("lights: Shading's lights; noise falls as 1/√samples");
        }
        Illumination::Lightmap => {
            let m = &mut s.lighting.light_map;
            changed |= ui
                .add(slider(&mut m.scattering, 0.0..=1.0).text("scattering (0: shadows)"))
                .changed();
            changed |= ui
                .add(
                    slider(&mut m.blur_deg, 0.0..=lumivox::light_map::MAX_BLUR_DEG)
                        .text("blur cone (°)"),
                )
                .changed();
        }
        Illumination::McIso => {
            use lumivox::mc_iso::{MAX_EVENTS, MAX_SECONDARY};
            let m = &mut s.mc_iso;
            changed |= ui
                .add(slider(&mut m.secondary, 1..=MAX_SECONDARY).text("secondary rays"))
                .changed();
            changed |= ui
                .add(slider(&mut m.translucency, 0.0..=1.0).text("translucency"))
                .changed();
            changed |= ui
                .add(slider(&mut m.absorption, 0.0..=1.0).text("absorption / voxel"))
                .changed();
            changed |= ui
                .add(slider(&mut m.lobe_exponent, 0.0..=64.0).text("scattering lobe exponent"))
                .changed();
            changed |= ui
                .add(slider(&mut m.max_events, 1..=MAX_EVENTS).text("scattering events"))
                .changed();
            changed |= ui
                .checkbox(&mut m.squared_absorption, "absorption in = out (squared)")
                .changed();
            ui.small("lit by the sky; each refined frame is a new primary ray per pixel");
        }
    }
    changed
}

/// The normals a clip plane can take from the buttons.
const AXES: [(&str, [f32; 3]); 6] = [
    ("+X", [1.0, 0.0, 0.0]),
    ("-X", [-1.0, 0.0, 0.0]),
    ("+Y", [0.0, 1.0, 0.0]),
    ("-Y", [0.0, -1.0, 0.0]),
    ("+Z", [0.0, 0.0, 1.0]),
    ("-Z", [0.0, 0.0, -1.0]),
];

pub fn clipping(
    ui: &mut egui::Ui,
    s: &mut RenderSettings,
    geometry: &VolumeGeometry,
    basis: Option<&CameraBasis>,
) -> bool {
    let mut changed = false;
    let (lo, hi) = world_bounds(geometry);
    let centre = (lo + hi) * 0.5;
    let mut remove = None;
    for (i, plane) in s.clip_planes.iter_mut().enumerate() {
        let mut moved = false;
        let n = Vec3::from(plane.normal).normalize_or_zero();
        // Where the plane sits between the box's extremes along its normal.
        let reach = ((hi - lo) * 0.5).dot(n.abs()).max(1e-3);
        let mut t = ((Vec3::from(plane.point) - centre).dot(n) / reach * 0.5 + 0.5).clamp(0.0, 1.0);
        ui.horizontal(|ui| {
            ui.label(format!("plane {}", i + 1));
            for (name, axis) in AXES {
                if ui.selectable_label(plane.normal == axis, name).clicked() {
                    plane.normal = axis;
                    moved = true;
                }
            }
            if let Some(b) = basis
                && ui
                    .small_button("view")
                    .on_hover_text("face the camera")
                    .clicked()
            {
                plane.normal = (-b.forward).to_array();
                moved = true;
            }
            if ui.small_button("x").clicked() {
                remove = Some(i);
            }
        });
        moved |= ui.add(slider(&mut t, 0.0..=1.0).text("position")).changed();
        let n = Vec3::from(plane.normal).normalize_or_zero();
        let reach = ((hi - lo) * 0.5).dot(n.abs()).max(1e-3);
        let point = centre + n * ((t - 0.5) * 2.0 * reach);
        if moved {
            plane.point = point.to_array();
            changed = true;
        }
    }
    if let Some(i) = remove {
        s.clip_planes.remove(i);
        changed = true;
    }
    if s.clip_planes.len() < lumivox::MAX_CLIP_PLANES && ui.button("add clip plane").clicked() {
        s.clip_planes.push(ClipPlane {
            point: centre.to_array(),
            normal: [0.0, -1.0, 0.0],
        });
        changed = true;
    }

    ui.separator();
    let dims = geometry.dims.map(|d| d as f32);
    let mut crop_on = s.crop.is_some();
    if ui.checkbox(&mut crop_on, "crop box").changed() {
        s.crop = crop_on.then_some(CropBox {
            min: [0.0; 3],
            max: dims,
        });
        changed = true;
    }
    if let Some(crop) = &mut s.crop {
        for (axis, name) in ["x", "y", "z"].iter().enumerate() {
            ui.horizontal(|ui| {
                ui.label(*name);
                let max = dims[axis];
                changed |= ui
                    .add(slider(&mut crop.min[axis], 0.0..=max).show_value(false))
                    .changed();
                changed |= ui
                    .add(slider(&mut crop.max[axis], 0.0..=max).show_value(false))
                    .changed();
                ui.small(format!("{:.0}–{:.0}", crop.min[axis], crop.max[axis]));
            });
            if crop.min[axis] >= crop.max[axis] {
                crop.min[axis] = (crop.max[axis] - 1.0).max(0.0);
                crop.max[axis] = crop.max[axis].max(crop.min[axis] + 1.0);
            }
        }
    }
    changed
}
