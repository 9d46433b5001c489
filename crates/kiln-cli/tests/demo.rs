//! `kiln demo` needs no input and writes every image it promises.

mod common;
use common::{run_ok, scratch};
use kiln_testkit::load_png_rgba;

#[test]
fn demo_writes_each_view_and_they_are_not_empty() {
    let dir = scratch("demo");
    let out = run_ok(&["demo", "--out", dir.to_str().unwrap(), "--size", "160x90"], &[]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    let mut images = Vec::new();
    // Minimum distinct colours: the albedo view is flat per material (four plus background).
    for (name, min_colours) in [("demo.png", 40), ("albedo.png", 5), ("normals.png", 6), ("depth.png", 40)] {
        let path = dir.join(name);
        assert!(stdout.contains(&path.display().to_string()), "demo does not say where {name} went:\n{stdout}");
        let (w, h, rgba) = load_png_rgba(&path);
        assert_eq!((w, h), (160, 90));
        // Not a flat image: the scene must show structure (many distinct colours).
        let mut colours: Vec<[u8; 4]> = rgba.chunks_exact(4).map(|p| [p[0], p[1], p[2], p[3]]).collect();
        colours.sort_unstable();
        colours.dedup();
        assert!(colours.len() >= min_colours, "{name} has only {} distinct colours", colours.len());
        images.push(rgba);
    }
    // The views differ from each other.
    for i in 0..images.len() {
        for j in i + 1..images.len() {
            assert_ne!(images[i], images[j]);
        }
    }
}
