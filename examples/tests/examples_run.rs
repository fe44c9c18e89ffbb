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
