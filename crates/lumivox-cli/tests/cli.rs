//! The `lumivox` binary end to end: the README's first command, `info`, `bench`,
//! and clear errors for bad input.

use std::process::{Command, Output};

fn lumivox(args: &[&str], dir: &std::path::Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_lumivox"))
        .args(args)
        .current_dir(dir)
        .env(
            "LUMIVOX_ADAPTER",
            std::env::var("LUMIVOX_ADAPTER").unwrap_or_else(|_| "cpu".into()),
        )
        .output()
        .expect("run lumivox")
}

fn temp_dir(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("lumivox-cli-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn render_without_arguments_writes_lumivox_png() {
    let dir = temp_dir("render");
    let out = lumivox(&["render", "--size", "96x80", "--frames", "2"], &dir);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for line in [
        "adapter:",
        "upload:",
        "first frame:",
        "frame: median",
        "wrote lumivox.png",
    ] {
        assert!(stdout.contains(line), "missing {line:?} in:\n{stdout}");
    }
    let img = image::open(dir.join("lumivox.png")).unwrap();
    assert_eq!((img.width(), img.height()), (96, 80));
    let out = lumivox(
        &[
            "render",
            "--size",
            "32x32",
            "--mode",
            "mip",
            "--tf",
            "grey-ramp",
            "--out",
            "x.exr",
        ],
        &dir,
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(std::fs::metadata(dir.join("x.exr")).unwrap().len() > 1000);
    std::fs::remove_dir_all(dir).ok();
}

#[test]
fn info_describes_the_default_volume() {
    let out = lumivox(&["info"], &temp_dir("info"));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success());
    assert!(
        stdout.contains("256 x 256 x 133")
            && stdout.contains("u8")
            && stdout.contains("1.40625 x 1.40625 x 2.5"),
        "{stdout}"
    );
    assert!(stdout.contains("orientation: LAI"), "{stdout}");
}

#[test]
fn bench_prints_one_json_object_per_case() {
    let out = lumivox(
        &["bench", "--size", "32", "--dims", "32", "--frames", "2"],
        &temp_dir("bench"),
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let lines: Vec<serde_json::Value> = String::from_utf8_lossy(&out.stdout)
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    let cases: Vec<&str> = lines.iter().map(|l| l["case"].as_str().unwrap()).collect();
    assert_eq!(cases, ["dvr", "fetch_ceiling", "dvr_ert", "mip"]);
    for l in &lines {
        assert!(
            l["samples_per_s"].as_f64().unwrap() > 0.0 && l["median_ms"].as_f64().unwrap() > 0.0,
            "{l}"
        );
    }
    assert!(lines[0]["ratio_to_ceiling"].as_f64().unwrap() > 0.0);
}

#[test]
fn bad_input_is_a_message_not_a_panic() {
    let dir = temp_dir("bad");
    std::fs::write(dir.join("broken.nii"), b"not a nifti file at all").unwrap();
    for args in [
        &["info", "broken.nii"][..],
        &["render", "missing.nii.gz"],
        &["render", "--tf", "nope"],
        &["render", "--size", "0x5"],
    ] {
        let out = lumivox(args, &dir);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{args:?} should fail");
        assert!(!stderr.contains("panicked"), "{args:?} panicked:\n{stderr}");
        assert!(stderr.contains("Error"), "{args:?}: {stderr}");
    }
    std::fs::remove_dir_all(dir).ok();
}

#[test]
fn convert_writes_every_format_and_info_reads_it_back() {
    let dir = temp_dir("convert");
    let chest = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../assets/lidc_chest_ct_256x256x133_uint8.json");
    for out in ["chest.nrrd", "chest.nii.gz", "copy.json"] {
        let o = lumivox(&["convert", chest.to_str().unwrap(), out], &dir);
        assert!(
            o.status.success(),
            "{out}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let info = lumivox(&["info", out], &dir);
        let text = String::from_utf8_lossy(&info.stdout);
        assert!(
            text.contains("256 x 256 x 133") && text.contains("orientation: LAI"),
            "{out}:\n{text}"
        );
    }
    let o = lumivox(&["convert", chest.to_str().unwrap(), "x.vtk"], &dir);
    assert!(!o.status.success() && String::from_utf8_lossy(&o.stderr).contains("output format"));
    std::fs::remove_dir_all(dir).ok();
}

#[test]
fn bench_skipping_reports_occupancy_and_speedup_per_dataset() {
    // The embedded chest CT only (no --data folder here), small and quick.
    let dir = temp_dir("bench-skipping");
    let out = lumivox(
        &[
            "bench",
            "--suite",
            "skipping",
            "--size",
            "48",
            "--frames",
            "1",
            "--data",
            "no-such-folder",
        ],
        &dir,
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let lines: Vec<serde_json::Value> = String::from_utf8_lossy(&out.stdout)
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), 1, "{lines:?}");
    let l = &lines[0];
    let fraction = l["occupied_fraction"].as_f64().unwrap();
    assert!(fraction > 0.0 && fraction < 1.0, "{l}");
    assert!(l["skip_speedup"].as_f64().unwrap() > 0.0, "{l}");
    assert!(l["classify_ms"].as_f64().unwrap() > 0.0, "{l}");
    assert!(l["iso_ms"].as_f64().unwrap() > 0.0, "{l}");
}

#[test]
fn iso_clip_and_crop_flags_render_and_bad_ones_are_refused() {
    let dir = temp_dir("iso");
    let ok = lumivox(
        &[
            "render",
            "--size",
            "48x48",
            "--frames",
            "1",
            "--iso",
            "60,150",
            "--clip",
            "0,200,0,0,1,0",
            "--crop",
            "0:256,0:256,10:120",
            "--out",
            "iso.png",
        ],
        &dir,
    );
    assert!(
        ok.status.success(),
        "{}",
        String::from_utf8_lossy(&ok.stderr)
    );
    assert!(dir.join("iso.png").is_file());
    let stdout = String::from_utf8_lossy(&ok.stdout);
    assert!(stdout.contains("iso"), "{stdout}");
    for bad in [
        &["render", "--mode", "iso", "--size", "8x8"][..],
        &["render", "--clip", "1,2,3", "--size", "8x8"][..],
        &["render", "--crop", "5:1,0:2,0:2", "--size", "8x8"][..],
        &["render", "--skip", "maybe", "--size", "8x8"][..],
    ] {
        let out = lumivox(bad, &dir);
        assert!(!out.status.success(), "{bad:?} should fail");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!err.contains("panicked"), "{bad:?}: {err}");
    }
}

#[test]
fn lighting_flags_render_and_bad_ones_are_refused() {
    let dir = temp_dir("lighting");
    for (shadows, out) in [("deep", "deep.png"), ("rays-opaque", "opaque.png")] {
        let ok = lumivox(
            &[
                "render",
                "--size",
                "40x40",
                "--frames",
                "1",
                "--shadows",
                shadows,
                "--light",
                "dir:-0.4,-1,-0.6",
                "--light",
                "point:0,400,0:1,0.8,0.6:0.5:20",
                "--light",
                "headlight::0.3",
                "--gradient",
                "sobel",
                "--colored-shadows",
                "0.5",
                "--out",
                out,
            ],
            &dir,
        );
        assert!(
            ok.status.success(),
            "{}",
            String::from_utf8_lossy(&ok.stderr)
        );
        assert!(dir.join(out).is_file());
    }
    for bad in [
        &["render", "--light", "spot:1,2,3", "--size", "8x8"][..],
        &["render", "--shadows", "soft", "--size", "8x8"][..],
        &[
            "render",
            "--shading",
            "none",
            "--shadows",
            "rays",
            "--size",
            "8x8",
        ][..],
        &[
            "render",
            "--shadows",
            "deep",
            "--dsm-keys",
            "40",
            "--size",
            "8x8",
        ][..],
        &["render", "--light", "dir:0,0,0", "--size", "8x8"][..],
    ] {
        let out = lumivox(bad, &dir);
        assert!(!out.status.success(), "{bad:?} should fail");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!err.contains("panicked"), "{bad:?}: {err}");
    }
}

#[test]
fn a_camera_path_renders_numbered_frames() {
    let dir = temp_dir("path");
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../examples/trachea_fly_through.json");
    let text = std::fs::read_to_string(&path).unwrap();
    // The example's path, shortened to 3 frames.
    let short = text.replace("\"frames\": 24", "\"frames\": 3");
    assert_ne!(short, text, "the example path sets \"frames\": 24");
    std::fs::write(dir.join("path.json"), short).unwrap();
    let out = lumivox(
        &[
            "render",
            "--path",
            "path.json",
            "--iso",
            "20",
            "--size",
            "32x32",
            "--out",
            "fly.png",
        ],
        &dir,
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for i in 0..3 {
        let frame = image::open(dir.join(format!("fly_{i:04}.png")))
            .unwrap()
            .to_rgba8();
        // Inside the airway every ray hits its wall: no background pixel.
        let lit = frame.pixels().filter(|p| p[0] > 60).count();
        assert!(lit > 32 * 32 / 2, "frame {i}: only {lit} lit pixels");
    }
    assert!(!dir.join("fly_0003.png").exists());
    std::fs::write(dir.join("bad.json"), r#"{"frames": 2, "keyframes": []}"#).unwrap();
    let bad = lumivox(&["render", "--path", "bad.json", "--size", "8x8"], &dir);
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stderr).contains("at least 2"));
}

/// A brick store with precomputed gradients: `generate --gradients` writes them,
/// a lit render under a budget lights from their atlas (and leaves them on disk
/// when it does not), `--stream` brings them in too, and misused flags are
/// refused with a message.
#[test]
fn a_brick_store_with_gradients_lights_from_its_gradient_atlas() {
    let dir = temp_dir("gradients");
    let run = |args: &[&str]| {
        let out = lumivox(args, &dir);
        let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
        assert!(
            out.status.success(),
            "{args:?}: {stdout}{}",
            String::from_utf8_lossy(&out.stderr)
        );
        stdout
    };
    let wrote = run(&[
        "generate",
        "g.bricks",
        "--dims",
        "48,32,40",
        "--compression",
        "lz4",
        "--gradients",
        "central",
    ]);
    assert!(wrote.contains("central gradients"), "{wrote}");
    assert!(dir.join("g.bricks/gradient0.bin").is_file());
    let lit = [
        "render",
        "g.bricks",
        "--budget",
        "1MB",
        "--shading",
        "phong",
        "--size",
        "32x32",
        "--frames",
        "1",
    ];
    let stdout = run(&[&lit[..], &["--out", "lit.png"]].concat());
    assert!(
        stdout.contains("the store's precomputed Central gradients (gradient atlas)"),
        "{stdout}"
    );
    assert!(stdout.contains("Central gradient atlas"), "{stdout}");
    let stdout = run(&[&lit[..], &["--stream", "--out", "streamed.png"]].concat());
    assert!(stdout.contains("(gradient atlas)"), "{stdout}");
    for (extra, out) in [
        (&["--precomputed-gradients", "off"][..], "fly.png"),
        (&["--gradient", "sobel"][..], "sobel.png"),
    ] {
        let stdout = run(&[&lit[..], extra, &["--out", out]].concat());
        assert!(stdout.contains("left on disk"), "{extra:?}: {stdout}");
        assert!(!stdout.contains("gradient atlas\n"), "{stdout}");
    }
    // A store brings its own gradients.
    let out = lumivox(&[&lit[..], &["--multires-gradients"]].concat(), &dir);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("--bricked --gradients"), "{err}");
    for bad in [
        // --gradients belongs to --bricked.
        &["convert", "a.nrrd", "b.nrrd", "--gradients", "central"][..],
        &[
            "convert",
            "a.nrrd",
            "b.bricks",
            "--bricked",
            "--gradients",
            "laplace",
        ][..],
        // --multires-gradients needs a budget.
        &["render", "--multires-gradients", "--size", "8x8"][..],
    ] {
        let out = lumivox(bad, &dir);
        assert!(!out.status.success(), "{bad:?} should fail");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!err.contains("panicked"), "{bad:?}: {err}");
    }
    let out = lumivox(
        &[
            "render",
            "--budget",
            "1MB",
            "--multires-gradients",
            "--shading",
            "none",
            "--size",
            "8x8",
        ],
        &dir,
    );
    // …and a frame lit from them.
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("--shading phong"), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}
