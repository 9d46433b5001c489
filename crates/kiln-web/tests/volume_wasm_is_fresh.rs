//! The page's volume module is committed as built (crates/kiln-web/page/kiln_web.wasm), so
//! that kiln builds without the wasm32 target. This fails while the file is not what
//! tools/build-wasm.sh builds from the source today: run the script and commit its output.

use std::path::Path;
use std::process::Command;

#[test]
fn the_committed_volume_module_is_what_the_source_builds() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let out = std::env::temp_dir().join(format!("kiln-web-{}.wasm", std::process::id()));
    let status = Command::new("bash")
        .arg(root.join("tools/build-wasm.sh"))
        .arg(&out)
        .current_dir(&root)
        // A target directory of its own: the outer cargo holds the test build's.
        .env("KILN_WASM_TARGET_DIR", root.join("target/wasm"))
        .status()
        .expect("cannot run bash");
    assert!(
        status.success(),
        "tools/build-wasm.sh failed: it needs the wasm32 target (rustup target add wasm32-unknown-unknown; tools/test.sh adds it)"
    );
    let built = std::fs::read(&out).unwrap();
    let _ = std::fs::remove_file(&out);
    assert!(
        built == kiln_web::VOLUME_WASM,
        "crates/kiln-web/page/kiln_web.wasm is stale ({} bytes committed, {} built): run tools/build-wasm.sh and commit it",
        kiln_web::VOLUME_WASM.len(),
        built.len()
    );
}
