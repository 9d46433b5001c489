//! GPU limits are honoured, not trusted: lightmap pages larger than the texture limit are
//! scaled to fit with a warning (uploaded as they are they would come out black), and the
//! picture stays close to the full-size one.

use crate::common::{run_ok, scratch};
use kiln_testkit::{asset, load_png_rgba};

#[test]
fn lightmap_pages_over_the_texture_limit_are_scaled_with_a_warning() {
    let dir = scratch("gl-limits");
    let baked = dir.join("cornell.baked.glb");
    let src = asset("CornellBox/CornellBox.glb");
    let quick = ["--samples", "16", "--area-samples", "8", "--bounces", "1", "--no-world-maps", "--max-page", "512"];
    run_ok(&[&["bake", src.to_str().unwrap(), "-o", baked.to_str().unwrap()][..], &quick[..]].concat(), &[]);
    let render = |name: &str, env: &[(&str, &str)]| {
        let out = dir.join(name);
        let args =
            ["render", baked.to_str().unwrap(), "-o", out.to_str().unwrap(), "--size", "96x72", "--exposure", "0", "--tonemap", "none"];
        let run = run_ok(&args, env);
        (String::from_utf8_lossy(&run.stderr).into_owned(), load_png_rgba(&out).2)
    };
    let (full_log, full) = render("full.png", &[]);
    assert!(!full_log.contains("texture limit"), "no scaling without a limit:\n{full_log}");
    let (small_log, small) = render("small.png", &[("KILN_MAX_TEXTURE_SIZE", "128")]);
    assert!(small_log.contains("more than this GPU's texture limit of 128: scaled to"), "a warning says what was scaled:\n{small_log}");
    let lit = |img: &[u8]| img.chunks_exact(4).filter(|p| p[3] > 0 && p[..3].iter().any(|&c| c > 8)).count();
    assert!(lit(&full) > 1000, "the full-size bake lights the room");
    assert!(lit(&small) * 10 >= lit(&full) * 9, "the scaled pages still light the room ({} vs {} pixels)", lit(&small), lit(&full));
    let diff: f64 = full.iter().zip(&small).map(|(a, b)| (*a as f64 - *b as f64).abs()).sum::<f64>() / full.len() as f64;
    assert!(diff < 6.0, "scaled lightmaps stay close to full size: mean difference {diff:.2}/255");
}
