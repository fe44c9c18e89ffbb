//! Every example builds and runs, and writes a picture that is not empty.

#[test]
fn render_volume_writes_a_picture() {
    let out = std::env::temp_dir().join(format!("lumivox-example-{}.png", std::process::id()));
    let status = std::process::Command::new(env!("CARGO_BIN_EXE_render_volume"))
        .arg("../assets/lidc_chest_ct_256x256x133_uint8.json")
        .arg(&out)
        .env(
            "LUMIVOX_ADAPTER",
            std::env::var("LUMIVOX_ADAPTER").unwrap_or_else(|_| "cpu".into()),
        )
        .status()
        .expect("run the example");
    assert!(status.success(), "render_volume exited with {status}");
    let img = image::open(&out)
        .expect("the example wrote a PNG")
        .to_rgba8();
    assert_eq!(img.dimensions(), (512, 512));
    let lit = img
        .pixels()
        .filter(|p| u32::from(p[0]) + u32::from(p[1]) + u32::from(p[2]) > 150)
        .count();
    assert!(
        lit > 512 * 512 / 50,
        "only {lit} bright pixels: the picture is (nearly) empty"
    );
    std::fs::remove_file(out).ok();
}

#[test]
fn needle_is_drawn_into_the_volume() {
    let out = std::env::temp_dir().join(format!("lumivox-needle-{}.png", std::process::id()));
    let status = std::process::Command::new(env!("CARGO_BIN_EXE_needle"))
        .arg(&out)
        .arg("128")
        .env(
            "LUMIVOX_ADAPTER",
            std::env::var("LUMIVOX_ADAPTER").unwrap_or_else(|_| "cpu".into()),
        )
        .status()
        .expect("run the example");
    assert!(status.success(), "needle exited with {status}");
    let img = image::open(&out).expect("a PNG").to_rgba8();
    assert_eq!(img.dimensions(), (128, 128));
    // The hub sits outside the body on the left: bright, bluish grey (b ≥ r), where
    // the volume alone leaves the dark background.
    let hub = (20..40)
        .flat_map(|x| (45..60).map(move |y| (x, y)))
        .filter(|&(x, y)| {
            let p = img.get_pixel(x, y);
            p[0] > 120 && p[2] >= p[0]
        })
        .count();
    assert!(hub > 4, "the needle's hub is missing ({hub} pixels)");
    std::fs::remove_file(out).ok();
}

#[test]
fn skipping_example_renders_the_same_picture_and_its_bricks() {
    let dir = std::env::temp_dir().join(format!("lumivox-skipping-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_skipping"))
        .arg(&dir)
        .arg("96")
        .env(
            "LUMIVOX_ADAPTER",
            std::env::var("LUMIVOX_ADAPTER").unwrap_or_else(|_| "cpu".into()),
        )
        .output()
        .expect("run the example");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("bricks of 8³ occupied"), "{stdout}");
    for name in ["skipping_dvr.png", "skipping_bricks.png"] {
        let img = image::open(dir.join(name)).expect("a PNG").to_rgba8();
        let lit = img.pixels().filter(|p| p[0] > 100).count();
        assert!(lit > 96 * 96 / 20, "{name}: only {lit} lit pixels");
    }
    std::fs::remove_dir_all(dir).ok();
}

#[test]
fn shadows_example_renders_every_mode() {
    let dir = std::env::temp_dir().join(format!("lumivox-shadows-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_shadows"))
        .arg(&dir)
        .arg("64")
        .env(
            "LUMIVOX_ADAPTER",
            std::env::var("LUMIVOX_ADAPTER").unwrap_or_else(|_| "cpu".into()),
        )
        .output()
        .expect("run the example");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let brightness = |name: &str| {
        let img = image::open(dir.join(name)).expect("a PNG").to_rgba8();
        img.pixels().map(|p| u64::from(p[1])).sum::<u64>()
    };
    // Every shadow mode darkens the scene's floor compared with no shadows.
    let unshadowed = brightness("shadows_scene_none.png");
    for mode in ["rays", "rays-opaque", "volume", "map", "deep"] {
        let b = brightness(&format!("shadows_scene_{mode}.png"));
        assert!(b < unshadowed, "{mode}: {b} not darker than {unshadowed}");
        assert!(
            brightness(&format!("shadows_chest_{mode}.png")) > 0,
            "{mode}: chest is black"
        );
    }
    for name in ["shadows_scene_colored.png", "shadows_scene_soft.png"] {
        assert!(brightness(name) > 0, "{name} is black");
    }
    std::fs::remove_dir_all(dir).ok();
}
