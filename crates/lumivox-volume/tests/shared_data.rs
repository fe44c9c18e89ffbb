//! The real datasets in `../shared/data` (beside the repository) load with the
//! dims, types and spacing their README gives, and decode to its sha256 sums.
//! Outside CI a missing folder is reported and the test returns; under CI
//! (`CI` set) it must be there.

use std::path::{Path, PathBuf};

use lumivox_volume::{RawSidecar, VoxelType, load};
use sha2::{Digest, Sha256};

fn data_dir() -> Option<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data");
    if dir.is_dir() {
        return Some(dir);
    }
    assert!(
        std::env::var_os("CI").is_none(),
        "CI must provide the shared datasets at {}",
        dir.display()
    );
    eprintln!("SKIPPED: no shared datasets at {}", dir.display());
    None
}

fn sha256_hex(bytes: &[u8]) -> String {
    Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

#[test]
fn nifti_datasets_load_with_their_documented_geometry() {
    let Some(dir) = data_dir() else { return };
    let cases = [
        (
            "bonsai_256x256x256_uint8.nii.gz",
            [256, 256, 256],
            [1.0, 1.0, 1.0],
        ),
        (
            "engine_256x256x128_uint8.nii.gz",
            [256, 256, 128],
            [1.0, 1.0, 1.0],
        ),
        (
            "stroke_t1_124x160x140_uint8.nii.gz",
            [124, 160, 140],
            [1.0, 1.0, 1.0],
        ),
    ];
    for (file, dims, spacing) in cases {
        let v = load(dir.join(file)).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(v.dims(), dims, "{file}");
        assert_eq!(v.voxel_type(), VoxelType::U8, "{file}");
        let s = v.spacing();
        assert!(
            (s.x - spacing[0]).abs() < 1e-3
                && (s.y - spacing[1]).abs() < 1e-3
                && (s.z - spacing[2]).abs() < 1e-3,
            "{file}: spacing {s}"
        );
        assert!(v.data_range()[1] > v.data_range()[0], "{file} is constant");
    }
}

#[test]
fn raw_datasets_decode_to_their_checksums() {
    let Some(dir) = data_dir() else { return };
    let cases = [
        (
            "neghip_66x66x66_uint8.raw.gz",
            [66, 66, 66],
            "u8",
            [1.0; 3],
            "a8032bb45132a1a87a0ef5989c37f7946fa42846c6016af5dddbbdb6fd3ec4cc",
        ),
        (
            "hydrogen_64x64x64_float32.raw.gz",
            [64, 64, 64],
            "f32",
            [1.0; 3],
            "789756a94c4e8b43d04f7f89455f568d2fdb8dcb2d2170b75e078edc1b56d0b2",
        ),
        (
            "lidc_chest_ct_256x256x133_uint8.raw.gz",
            [256, 256, 133],
            "u8",
            [1.40625, 1.40625, 2.5],
            "d697a46dadafc1b2e08b9c088e7e78b905c3ddfa602f397992f54cd593ec8b25",
        ),
    ];
    for (file, dims, dtype, spacing, sha) in cases {
        let sidecar = RawSidecar {
            file: None,
            dims,
            dtype: dtype.into(),
            spacing,
            endianness: Default::default(),
            origin: [0.0; 3],
            direction: None,
            header_bytes: 0,
            components: 1,
            kind: None,
        };
        let bytes = std::fs::read(dir.join(file)).unwrap();
        let v = sidecar
            .decode(&dir.join(file), &bytes)
            .unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(v.dims(), dims.map(|d| d as u32));
        assert_eq!(
            sha256_hex(v.data().as_bytes()),
            sha,
            "{file}: decoded voxels differ from the README's checksum"
        );
    }
}

#[test]
fn the_embedded_default_is_the_shared_chest_ct() {
    let Some(dir) = data_dir() else { return };
    let ours = std::fs::read(
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../assets/lidc_chest_ct_256x256x133_uint8.raw.gz"),
    )
    .unwrap();
    let shared = std::fs::read(dir.join("lidc_chest_ct_256x256x133_uint8.raw.gz")).unwrap();
    assert_eq!(ours, shared);
}

#[test]
fn nrrd_flair_and_nifti_t1_of_one_subject_share_their_geometry() {
    // Same subject, same grid: the oblique LPS NRRD, converted to RAS, must land
    // exactly where the NIfTI's sform puts the T1. A mirrored reader would flip
    // the sign of the first two rows.
    let Some(dir) = data_dir() else { return };
    let flair = load(dir.join("stroke_flair_124x160x140_uint8.nrrd")).unwrap();
    let t1 = load(dir.join("stroke_t1_124x160x140_uint8.nii.gz")).unwrap();
    assert_eq!(flair.dims(), [124, 160, 140]);
    assert_eq!(flair.voxel_type(), VoxelType::U8);
    let (a, b) = (flair.world_from_voxel(), t1.world_from_voxel());
    assert!(
        a.abs_diff_eq(b, 1e-3),
        "FLAIR world_from_voxel\n{a}\ndiffers from T1\n{b}"
    );
    // The volume is oblique: its first axis is not a world axis.
    let d = flair.direction();
    assert!(d.x_axis.x < 0.999 && d.x_axis.x > 0.99, "{d}");
    // RAS: +x is the patient's right. Voxel i grows to the right here.
    assert!(d.x_axis.x > 0.0);
}

#[test]
fn frog_labels_inflate_past_a_stale_compressed_size() {
    let Some(dir) = data_dir() else { return };
    let v = load(dir.join("frog_tissue_labels_500x470x136_uint8_mhd/frogtissue.mhd")).unwrap();
    assert_eq!(v.dims(), [500, 470, 136]);
    let s = v.spacing();
    assert!((s.z - 1.5).abs() < 1e-6 && (s.x - 1.0).abs() < 1e-6, "{s}");
    assert_eq!(
        sha256_hex(v.data().as_bytes()),
        "c8e8ece072131691d0f9a7718883c26d7cd1d5854372408ac5d3c954ed48c196"
    );
    assert_eq!(v.data_range(), [0.0, 29.0]);
}

#[test]
fn dicom_ct_series_is_ordered_by_position() {
    let Some(dir) = data_dir() else { return };
    let v = load(dir.join("ct_head_quarter_64x64x93_int16_dicom")).unwrap();
    assert_eq!(v.dims(), [64, 64, 93]);
    assert_eq!(v.voxel_type(), VoxelType::I16);
    let s = v.spacing();
    assert!(
        (s.x - 3.2).abs() < 1e-4 && (s.y - 3.2).abs() < 1e-4 && (s.z - 1.5).abs() < 1e-4,
        "{s}"
    );
    // ImagePositionPatient z runs 0..138 in 1.5 mm steps (file names do not sort that way).
    let m = v.world_from_voxel();
    assert!(
        m.w_axis.z.abs() < 1e-4 && (m.z_axis.z - 1.5).abs() < 1e-4,
        "{m}"
    );
    assert_eq!(v.data_range(), [0.0, 3926.0]);
    assert_eq!(v.data().len() * 2, 64 * 64 * 93 * 2);
}

#[test]
fn enhanced_multiframe_mr_reads_its_functional_groups() {
    let Some(dir) = data_dir() else { return };
    let v = load(dir.join("mr_phantom_enhanced_multiframe_64x64x6_uint16.dcm")).unwrap();
    assert_eq!(v.dims(), [64, 64, 6]);
    assert_eq!(v.voxel_type(), VoxelType::U16);
    let s = v.spacing();
    assert!(
        (s.x - 3.375).abs() < 1e-4 && (s.y - 3.375).abs() < 1e-4 && (s.z - 2.4).abs() < 1e-3,
        "{s}"
    );
}

#[test]
fn nanovdb_smoke_inflates_from_blosc_and_densifies() {
    let Some(dir) = data_dir() else { return };
    let v = load(dir.join("smoke_sparse_float32_blosc.nvdb")).unwrap();
    // Index bbox (1,2,1)-(111,223,112).
    assert_eq!(v.dims(), [111, 222, 112]);
    assert_eq!(v.origin(), glam::Vec3::new(1.0, 2.0, 1.0));
    assert_eq!(v.voxel_type(), VoxelType::F32);
    let [lo, hi] = v.data_range();
    assert!(lo >= 0.0 && (hi - 5.71).abs() < 0.01, "range {lo}..{hi}");
    // 1,049,275 active voxels; a few of them may hold exactly 0.
    let nonzero = (0..v.voxel_count())
        .filter(|&i| v.data().get_f64(i) != 0.0)
        .count();
    assert!(
        (1_000_000..=1_049_275).contains(&nonzero),
        "{nonzero} non-zero voxels"
    );
}
