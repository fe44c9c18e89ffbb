//! Every WGSL entry file validates with naga, every kernel's entry point and
//! workgroup size match the Rust constants, and every host uniform struct matches
//! its WGSL twin member by member.

use lumivox_shaders::{KERNELS, WORKGROUP_SIZE, files, validate};

#[test]
fn image_kernels_use_the_image_workgroup() {
    for k in [
        lumivox_shaders::RAYCAST,
        lumivox_shaders::FETCH_CEILING,
        lumivox_shaders::DISPLAY,
        lumivox_shaders::SHADE_DEFERRED,
    ] {
        assert_eq!(k.workgroup_size, [WORKGROUP_SIZE, WORKGROUP_SIZE, 1]);
    }
}

#[test]
fn every_entry_file_validates() {
    let entries: Vec<&str> = files()
        .iter()
        .map(|(p, _)| *p)
        .filter(|p| !p.starts_with("common/"))
        .collect();
    assert!(
        entries.len() >= 3,
        "expected the kernel files, found {entries:?}"
    );
    for entry in entries {
        if let Err(e) = validate(entry) {
            panic!("{e}");
        }
    }
}

#[test]
fn every_common_file_is_imported_somewhere() {
    let all: String = files().iter().map(|(_, s)| *s).collect();
    for (path, _) in files().iter().filter(|(p, _)| p.starts_with("common/")) {
        assert!(
            all.contains(&format!("#import \"{path}\"")),
            "{path} is never imported"
        );
    }
}

/// A kernel's validated module and the index of its entry point in it.
fn kernel_module(k: &lumivox_shaders::Kernel) -> (naga::Module, usize) {
    let (module, _) = validate(k.file).unwrap();
    let index = module
        .entry_points
        .iter()
        .position(|e| e.name == k.entry_point)
        .unwrap_or_else(|| panic!("{} has no entry point {}", k.file, k.entry_point));
    (module, index)
}

#[test]
fn kernels_have_their_entry_points_and_workgroup_size() {
    for k in KERNELS {
        let (module, index) = kernel_module(k);
        let ep = &module.entry_points[index];
        assert_eq!(ep.stage, naga::ShaderStage::Compute);
        assert_eq!(ep.workgroup_size, k.workgroup_size, "{}", k.file);
    }
}

/// Member names, offsets and the span of a WGSL struct.
fn wgsl_layout(module: &naga::Module, name: &str) -> (Vec<(String, u32)>, u32) {
    let ty = module
        .types
        .iter()
        .find(|(_, t)| t.name.as_deref() == Some(name))
        .unwrap_or_else(|| panic!("no WGSL struct {name}"))
        .1;
    match &ty.inner {
        naga::TypeInner::Struct { members, span } => (
            members
                .iter()
                .map(|m| (m.name.clone().unwrap_or_default(), m.offset))
                .collect(),
            *span,
        ),
        other => panic!("{name} is not a struct: {other:?}"),
    }
}

macro_rules! host_layout {
    ($ty:ty { $($field:ident),* $(,)? }) => {
        (
            vec![$((stringify!($field).to_string(), std::mem::offset_of!($ty, $field) as u32)),*],
            std::mem::size_of::<$ty>() as u32,
        )
    };
}

#[test]
fn raycast_uniforms_match_wgsl() {
    use lumivox_scene::gpu_data::RaycastUniforms;
    let (module, _) = validate("raycast.wgsl").unwrap();
    let wgsl = wgsl_layout(&module, "RaycastUniforms");
    let host = host_layout!(RaycastUniforms {
        tex_from_scene,
        eye,
        orthographic,
        forward,
        near,
        right,
        half_width,
        up,
        half_height,
        volume_dims,
        step_len_voxels,
        background,
        image_size,
        frame_index,
        jitter,
        value_scale,
        value_offset,
        ert_threshold,
        skip,
        crop_min,
        clip_count,
        crop_max,
        brick_size,
        brick_grid,
        iso_count,
        clip_planes,
        iso_values,
        iso_colors,
        deferred,
        curvature_color,
        geometry,
        iso_substeps,
        geometry_near,
        geometry_far,
        pixel_jitter,
        tile_row_step,
        voxels_from_tex,
    });
    assert_eq!(host, wgsl);
}

#[test]
fn lighting_uniforms_match_wgsl() {
    use lumivox_scene::gpu_data::{GpuLight, LightingUniforms};
    for file in [
        "raycast.wgsl",
        "shadow_volume_rays.wgsl",
        "shadow_volume_sweep.wgsl",
        "shadow_map.wgsl",
        "deep_shadow_map.wgsl",
    ] {
        let (module, _) = validate(file).unwrap();
        let host = host_layout!(GpuLight { vector, radiance });
        assert_eq!(host, wgsl_layout(&module, "GpuLight"), "{file}");
        let host = host_layout!(LightingUniforms {
            lights,
            scene_from_tex,
            light_count,
            two_sided,
            soft_samples,
            shadow_skip,
            ambient,
            diffuse,
            specular,
            shininess,
            gradient_threshold,
            shadow_step_voxels,
            opaque_alpha,
            colored_shadows,
            light_origin,
            light_perspective,
            light_u,
            light_extent,
            light_v,
            map_size,
            light_w,
            dsm_keys,
            shadow_volume_scale,
            pcf_radius,
            shadow_volume_dims,
            sweep_axis,
            shadow_volume_downsample,
            map_bias,
            dsm_epsilon,
            opaque_bias_voxels,
            ao_bias,
            ao_bleeding,
            global_bias,
            table_step_voxels,
            dao_grid_scale,
            dao_grid_offset,
            env_mean,
            env_intensity,
            env_samples,
            env_sampling,
            env_gradient_shininess,
            env_cone_alpha,
            light_map_scattering,
            light_map_spread,
            _lm_pad0,
            _lm_pad1,
        });
        assert_eq!(host, wgsl_layout(&module, "LightingUniforms"), "{file}");
    }
}

#[test]
fn lao_uniforms_match_wgsl() {
    use lumivox_scene::gpu_data::LaoUniforms;
    let (module, _) = validate("lao_map.wgsl").unwrap();
    let host = host_layout!(LaoUniforms {
        directions,
        emission,
        map_dims,
        first,
        count,
        samples,
        boundary,
        radius_scene,
        start_scene,
        table_step_voxels,
        _pad1,
        _pad2,
    });
    assert_eq!(host, wgsl_layout(&module, "LaoUniforms"));
}

#[test]
fn display_uniforms_match_wgsl() {
    use lumivox_scene::gpu_data::DisplayUniforms;
    let (module, _) = validate("display.wgsl").unwrap();
    let host = host_layout!(DisplayUniforms {
        samples,
        tone_map,
        exposure,
        _pad,
    });
    assert_eq!(host, wgsl_layout(&module, "DisplayUniforms"));
}

#[test]
fn global_uniforms_match_wgsl() {
    use lumivox_scene::gpu_data::GlobalUniforms;
    for file in [
        "global_light_segments.wgsl",
        "global_light_svr.wgsl",
        "global_light_scatter.wgsl",
    ] {
        let (module, _) = validate(file).unwrap();
        let host = host_layout!(GlobalUniforms {
            directions,
            map_dims,
            first,
            svr_dims,
            count,
            samples,
            segment_scene,
            radius_scene,
            anisotropy,
            table_step_voxels,
            svr_downsample,
            _pad1,
            _pad2,
        });
        assert_eq!(host, wgsl_layout(&module, "GlobalUniforms"), "{file}");
    }
}

#[test]
fn path_uniforms_match_wgsl() {
    use lumivox_scene::gpu_data::PathUniforms;
    let (module, _) = validate("pathtrace.wgsl").unwrap();
    let host = host_layout!(PathUniforms {
        anisotropy,
        max_bounces,
        roulette_bounces,
        environment,
        env_intensity,
        env_grid_w,
        env_grid_h,
        sigma_per_depth,
    });
    assert_eq!(host, wgsl_layout(&module, "PathUniforms"));
}

#[test]
fn mc_iso_uniforms_match_wgsl() {
    use lumivox_scene::gpu_data::McIsoUniforms;
    let (module, _) = validate("mc_iso.wgsl").unwrap();
    let host = host_layout!(McIsoUniforms {
        secondary,
        max_events,
        squared_absorption,
        _pad0,
        translucency,
        absorption,
        lobe_exponent,
        _pad1,
    });
    assert_eq!(host, wgsl_layout(&module, "McIsoUniforms"));
}

#[test]
fn brick_uniforms_match_wgsl() {
    use lumivox_scene::gpu_data::BrickUniforms;
    for file in [
        "brick_minmax.wgsl",
        "brick_classify.wgsl",
        "brick_distance.wgsl",
    ] {
        let (module, _) = validate(file).unwrap();
        let wgsl = wgsl_layout(&module, "BrickUniforms");
        let host = host_layout!(BrickUniforms {
            volume_dims,
            brick_size,
            brick_grid,
            classify_by,
            value_scale,
            value_offset,
            iso_count,
            _pad0,
            iso_values,
        });
        assert_eq!(host, wgsl, "{file}");
    }
}

#[test]
fn tf_table_length_matches_the_host() {
    for file in ["raycast.wgsl", "brick_classify.wgsl"] {
        let (module, _) = validate(file).unwrap();
        let (_, c) = module
            .constants
            .iter()
            .find(|(_, c)| c.name.as_deref() == Some("TF_TABLE_LEN"))
            .expect("TF_TABLE_LEN in WGSL");
        match module.global_expressions[c.init] {
            naga::Expression::Literal(naga::Literal::U32(n)) => {
                assert_eq!(n as usize, lumivox_scene::TF_TABLE_LEN)
            }
            ref other => panic!("TF_TABLE_LEN is not a u32 literal: {other:?}"),
        }
    }
}

#[test]
fn brick_distance_cap_matches_the_host() {
    let (module, _) = validate("brick_distance.wgsl").unwrap();
    let (_, c) = module
        .constants
        .iter()
        .find(|(_, c)| c.name.as_deref() == Some("MAX_BRICK_DISTANCE"))
        .expect("MAX_BRICK_DISTANCE in WGSL");
    match module.global_expressions[c.init] {
        naga::Expression::Literal(naga::Literal::I32(n)) => {
            assert_eq!(n as u32, lumivox_scene::bricks::MAX_BRICK_DISTANCE)
        }
        ref other => panic!("MAX_BRICK_DISTANCE is not an i32 literal: {other:?}"),
    }
}

/// The private copies of uniform blocks (`u`, `light`): globals in the private
/// space whose type is that of a uniform block the module binds, each with its block.
fn private_copies(
    module: &naga::Module,
) -> Vec<(
    naga::Handle<naga::GlobalVariable>,
    naga::Handle<naga::GlobalVariable>,
)> {
    let globals = &module.global_variables;
    let mut pairs = Vec::new();
    for (copy, c) in globals.iter() {
        if c.space != naga::AddressSpace::Private {
            continue;
        }
        if let Some((block, _)) = globals
            .iter()
            .find(|(_, b)| b.space == naga::AddressSpace::Uniform && b.ty == c.ty)
        {
            pairs.push((copy, block));
        }
    }
    pairs
}

/// Whether `f` stores the whole block into the copy: `copy = block;`.
fn copies_block(
    f: &naga::Function,
    copy: naga::Handle<naga::GlobalVariable>,
    block: naga::Handle<naga::GlobalVariable>,
) -> bool {
    f.body.iter().any(|s| match s {
        naga::Statement::Store { pointer, value } => {
            matches!(f.expressions[*pointer], naga::Expression::GlobalVariable(g) if g == copy)
                && matches!(f.expressions[*value], naga::Expression::Load { pointer: p }
                    if matches!(f.expressions[p], naga::Expression::GlobalVariable(g) if g == block))
        }
        _ => false,
    })
}

/// Kernels read each uniform block once, first, into its private copy
/// (common/raycast_bindings.wgsl says why): the entry point's leading calls include
/// the one that copies it, and the rest of the code reads the copy. Only the block's
/// array members (indexed by loops over uniform counts) are read from the block.
#[test]
fn kernels_read_their_uniform_blocks_once_first() {
    let mut checked = 0;
    for k in KERNELS {
        let (module, index) = kernel_module(k);
        let ep = &module.entry_points[index];
        let leading_calls: Vec<&naga::Function> = ep
            .function
            .body
            .iter()
            .filter(|s| !matches!(s, naga::Statement::Emit(_)))
            .map_while(|s| match s {
                naga::Statement::Call { function, .. } => Some(&module.functions[*function]),
                _ => None,
            })
            .collect();
        for (copy, block) in private_copies(&module) {
            let name = module.global_variables[copy]
                .name
                .clone()
                .unwrap_or_default();
            assert!(
                leading_calls.iter().any(|f| copies_block(f, copy, block)),
                "{}: {} does not begin by reading `{name}` from its uniform block",
                k.file,
                k.entry_point
            );
            checked += 1;
            let members = match &module.types[module.global_variables[block].ty].inner {
                naga::TypeInner::Struct { members, .. } => members.clone(),
                other => panic!("uniform block of `{name}` is not a struct: {other:?}"),
            };
            let functions = module
                .functions
                .iter()
                .map(|(_, f)| f)
                .chain(std::iter::once(&ep.function));
            for f in functions {
                for (_, e) in f.expressions.iter() {
                    if let naga::Expression::AccessIndex { base, index } = e
                        && matches!(f.expressions[*base], naga::Expression::GlobalVariable(g) if g == block)
                    {
                        let member = &members[*index as usize];
                        assert!(
                            matches!(module.types[member.ty].inner, naga::TypeInner::Array { .. }),
                            "{}: {} reads {:?} from the uniform block; read it from `{name}`",
                            k.file,
                            f.name.as_deref().unwrap_or(k.entry_point),
                            member.name
                        );
                    }
                }
            }
        }
    }
    assert!(
        checked >= 20,
        "expected the ray-casting kernels' copies, checked {checked}"
    );
}
