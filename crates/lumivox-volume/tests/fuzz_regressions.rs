//! Replays every committed fuzz seed and every saved crash input through its
//! parser (`fuzz/corpus/NAME/`, `fuzz/regressions/NAME/`): none may panic.

use std::path::Path;

use lumivox_volume::fuzzing::TARGETS;

#[test]
fn seeds_and_regressions_do_not_panic() {
    let fuzz = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fuzz");
    let mut replayed = 0;
    for (name, target) in TARGETS {
        for dir in ["corpus", "regressions"] {
            let Ok(entries) = std::fs::read_dir(fuzz.join(dir).join(name)) else {
                continue;
            };
            for entry in entries {
                let path = entry.unwrap().path();
                let bytes = std::fs::read(&path).unwrap();
                let outcome = std::panic::catch_unwind(|| target(&bytes));
                assert!(outcome.is_ok(), "{name}: {} panics", path.display());
                // Every prefix too: truncation is the commonest corruption.
                for cut in [0, 1, 4, 64, 347, 348, 352, 540, bytes.len() / 2] {
                    if cut < bytes.len() {
                        assert!(
                            std::panic::catch_unwind(|| target(&bytes[..cut])).is_ok(),
                            "{name}: {} cut at {cut} panics",
                            path.display()
                        );
                    }
                }
                replayed += 1;
            }
        }
    }
    assert!(
        replayed >= 10,
        "only {replayed} fuzz inputs found under {}",
        fuzz.display()
    );
}
