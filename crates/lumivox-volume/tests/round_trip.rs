//! Property test: every writable format reads back the volume it was given:
//! voxel type, values and `world_from_voxel`.

use glam::{Mat3, Vec3};
use lumivox_volume::{Volume, VoxelData, load, save};
use proptest::prelude::*;

fn volume_strategy() -> impl Strategy<Value = Volume> {
    let dims = (1u32..6, 1u32..6, 1u32..5);
    (
        dims,
        0u8..4,
        any::<u64>(),
        (0.1f32..4.0, 0.1f32..4.0, 0.1f32..4.0),
        (-3.0f32..3.0, -3.0f32..3.0),
        (-500.0f32..500.0, -500.0f32..500.0, -500.0f32..500.0),
    )
        .prop_map(
            |((x, y, z), ty, seed, (sx, sy, sz), (a, b), (ox, oy, oz))| {
                let n = (x * y * z) as usize;
                let mut state = seed | 1;
                let mut next = move || {
                    state ^= state << 13;
                    state ^= state >> 7;
                    state ^= state << 17;
                    state
                };
                let data = match ty {
                    0 => VoxelData::U8((0..n).map(|_| next() as u8).collect()),
                    1 => VoxelData::U16((0..n).map(|_| next() as u16).collect()),
                    2 => VoxelData::I16((0..n).map(|_| next() as i16).collect()),
                    _ => VoxelData::F32(
                        (0..n)
                            .map(|_| (next() % 100_000) as f32 * 0.37 - 9000.0)
                            .collect(),
                    ),
                };
                Volume::new([x, y, z], data)
                    .unwrap()
                    .with_geometry(
                        Vec3::new(sx, sy, sz),
                        Vec3::new(ox, oy, oz),
                        Mat3::from_rotation_z(a) * Mat3::from_rotation_x(b),
                    )
                    .unwrap()
            },
        )
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn every_writable_format_round_trips(volume in volume_strategy()) {
        let dir = std::env::temp_dir().join(format!("lumivox-roundtrip-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        for name in ["v.nrrd", "v.nii", "v.nii.gz", "v.json", "w.raw", "x.raw.gz"] {
            let path = dir.join(name);
            let written = save(&volume, &path).unwrap();
            prop_assert!(written.iter().all(|p| p.is_file()), "{name}: {written:?}");
            let back = load(&path).unwrap_or_else(|e| panic!("{name}: {e}"));
            prop_assert_eq!(back.dims(), volume.dims(), "{}", name);
            prop_assert_eq!(back.data(), volume.data(), "{}", name);
            prop_assert!(back.world_from_voxel().abs_diff_eq(volume.world_from_voxel(), 1e-3), "{name}: {} vs {}", back.world_from_voxel(), volume.world_from_voxel());
        }
        std::fs::remove_dir_all(&dir).ok();
    }
}

#[test]
fn colour_and_labels_keep_their_kind_through_every_format_that_holds_them() {
    use lumivox_volume::VolumeKind;
    let dir = std::env::temp_dir().join(format!("lumivox-kinds-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let rgb = Volume::with_components([2, 2, 1], 3, VoxelData::U8((0..12).collect())).unwrap();
    let labels = Volume::new([2, 2, 1], VoxelData::U16(vec![0, 3, 3, 9]))
        .unwrap()
        .with_kind(VolumeKind::Labels)
        .unwrap();
    for (volume, names) in [
        (&rgb, &["c.nrrd", "c.nii", "c.json"][..]),
        (&labels, &["l.nii.gz", "l.json"][..]),
    ] {
        for name in names {
            save(volume, dir.join(name)).unwrap();
            let back = load(dir.join(name)).unwrap_or_else(|e| panic!("{name}: {e}"));
            assert_eq!(
                (back.kind(), back.components()),
                (volume.kind(), volume.components()),
                "{name}"
            );
            assert_eq!(back.data(), volume.data(), "{name}");
        }
    }
    let vec2 = Volume::with_components([1, 1, 1], 2, VoxelData::F32(vec![1.0, 2.0])).unwrap();
    assert!(
        save(&vec2, dir.join("v.nii")).is_err(),
        "NIfTI has no interleaved vector form"
    );
    std::fs::remove_dir_all(&dir).ok();
}

fn axis_aligned_strategy() -> impl Strategy<Value = Volume> {
    (
        volume_strategy(),
        (0.1f32..4.0, 0.1f32..4.0, 0.1f32..4.0),
        (-500.0f32..500.0, -500.0f32..500.0, -500.0f32..500.0),
    )
        .prop_map(|(v, (sx, sy, sz), (ox, oy, oz))| {
            v.with_geometry(Vec3::new(sx, sy, sz), Vec3::new(ox, oy, oz), Mat3::IDENTITY)
                .unwrap()
        })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    /// OME-Zarr holds scale and translation only, so it round-trips axis-aligned volumes.
    #[test]
    fn ome_zarr_round_trips_axis_aligned_volumes(volume in axis_aligned_strategy()) {
        let dir = std::env::temp_dir().join(format!("lumivox-zarr-rt-{}.zarr", std::process::id()));
        std::fs::remove_dir_all(&dir).ok();
        save(&volume, &dir).unwrap();
        let back = load(&dir).unwrap();
        prop_assert_eq!(back.data(), volume.data());
        prop_assert!(back.world_from_voxel().abs_diff_eq(volume.world_from_voxel(), 1e-3));
        std::fs::remove_dir_all(&dir).ok();
    }
}
