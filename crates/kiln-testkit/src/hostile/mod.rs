//! A hostile glTF corpus, generated: hand-written cases on a small valid document (a textured
//! triangle, and a skinned, animated one) and systematic mutations of the repository's real
//! assets, each labelled with what kiln must do with it.
//!
//! The corpus is deterministic (no randomness: every mutation is chosen by a fixed rule), so a
//! failure names a case that can be written again with [`write_corpus`] and looked at.
//!
//! Layout written by [`write_corpus`]:
//!
//! ```text
//! <root>/secret.bin, <root>/secret.png          files no case may read
//! <root>/cases/secret.bin, <root>/cases/secret.png   (the same, one folder up from each case)
//! <root>/cases/<case>/<main>                    the scene file, its buffers and images
//! ```
//!
//! The secret files are valid data (the triangle's buffer, a PNG), so a URI that reaches one
//! and is not refused would load; they hold [`SECRET_MARKER`], which no output may contain.

mod build;
mod compressed;
mod container;
mod data;
mod directional;
mod morph;
mod probes;
mod real;
mod reflections;
mod resources;
mod scene;

use build::{glb, triangle, Doc};
pub use build::{secret_bin, secret_png, SECRET_MARKER};
use serde_json::{json, Value};
use std::path::{Path, PathBuf};

/// What kiln must do with a case.
#[derive(Clone, Debug, PartialEq)]
pub enum Expect {
    /// `info`, `render` and `bake` all exit with status 1 and one `kiln: error:` line naming
    /// the file, holding this text (empty: any cause), and write nothing.
    Reject(&'static str),
    /// Valid: `info` and `render` must accept it (exit 0, warnings allowed); `bake` may refuse
    /// it with one clean error line where it has nothing to bake (every mesh skinned).
    Accept,
    /// Valid, or repairable: kiln may accept it (warnings allowed) or refuse it with one
    /// clean error line; never a panic, a hang or a half-written output.
    MayAccept,
}

/// One file of the corpus, with the files it names.
#[derive(Clone, Debug)]
pub struct Case {
    /// Unique and usable as a folder name.
    pub name: String,
    /// The issue's category (truncation, glb, json, references, accessors, ...).
    pub category: &'static str,
    /// What kiln must do with it.
    pub expect: Expect,
    /// The scene file, relative to the case's folder.
    pub main: String,
    /// Every file of the case (the scene file included), relative to the case's folder.
    pub files: Vec<(String, Vec<u8>)>,
    /// Symbolic links to create: (link, target), the link relative to the case's folder, the
    /// target as the link holds it.
    pub symlinks: Vec<(String, String)>,
    /// A lightmap density that gives the case's scene a small bake (a few thousand texels).
    pub texels_per_unit: f32,
}

// ---------------------------------------------------------------------------------------------
// Building cases

/// How a document is written.
#[derive(Clone, Copy, PartialEq)]
enum Form {
    /// One .glb, the buffer in its BIN chunk.
    Glb,
    /// scene.gltf with its buffer in scene.bin.
    Gltf,
}

struct Corpus {
    cases: Vec<Case>,
}

impl Corpus {
    fn push(
        &mut self,
        name: impl Into<String>,
        category: &'static str,
        expect: Expect,
        main: &str,
        files: Vec<(String, Vec<u8>)>,
        d: &Doc,
    ) {
        let name = name.into();
        assert!(name.bytes().all(|b| b.is_ascii_alphanumeric() || b == b'_' || b == b'-'), "case name {name:?} is not a plain folder name");
        assert!(!self.cases.iter().any(|c| c.name == name), "two cases are named {name}");
        let mut all = files;
        all.extend(d.files.iter().cloned());
        self.cases.push(Case {
            name,
            category,
            expect,
            main: main.into(),
            files: all,
            symlinks: d.extra.symlinks.clone(),
            texels_per_unit: d.extra.texels_per_unit,
        });
    }

    /// Writes `d` in `form` as a case.
    fn doc(&mut self, name: impl Into<String>, category: &'static str, expect: Expect, form: Form, d: &Doc) {
        match form {
            Form::Glb => {
                let mut json = d.json.clone();
                if json["buffers"].is_array() && !d.bin.is_empty() {
                    if let Some(b) = json["buffers"].get_mut(0).and_then(Value::as_object_mut) {
                        b.remove("uri");
                    }
                }
                let bytes = glb(&json, if json["buffers"].get(0).is_some_and(|b| b.get("uri").is_none()) { &d.bin } else { &[] });
                self.push(name, category, expect, "scene.glb", vec![("scene.glb".into(), bytes)], d);
            }
            Form::Gltf => {
                let mut json = d.json.clone();
                let mut files = Vec::new();
                if let Some(b) = json["buffers"].get_mut(0).and_then(Value::as_object_mut) {
                    if !b.contains_key("uri") {
                        b.insert("uri".into(), json!("scene.bin"));
                    }
                    files.push(("scene.bin".to_string(), d.bin.clone()));
                }
                files.insert(0, ("scene.gltf".into(), serde_json::to_vec_pretty(&json).unwrap()));
                self.push(name, category, expect, "scene.gltf", files, d);
            }
        }
    }

    /// The triangle mutated by `f`, written as GLB.
    fn tri(&mut self, name: &str, category: &'static str, expect: Expect, f: impl FnOnce(&mut Doc)) {
        let mut d = triangle();
        f(&mut d);
        self.doc(name, category, expect, Form::Glb, &d);
    }

    /// The triangle mutated by `f`, written as .gltf + .bin.
    fn tri_gltf(&mut self, name: &str, category: &'static str, expect: Expect, f: impl FnOnce(&mut Doc)) {
        let mut d = triangle();
        f(&mut d);
        self.doc(name, category, expect, Form::Gltf, &d);
    }

    /// The skinned, animated triangle over a static floor, mutated by `f`, as GLB.
    fn skin(&mut self, name: &str, category: &'static str, expect: Expect, f: impl FnOnce(&mut Doc)) {
        let mut d = triangle();
        d.skinned();
        build::with_floor(&mut d);
        f(&mut d);
        self.doc(name, category, expect, Form::Glb, &d);
    }

    /// A file given as bytes.
    fn bytes(&mut self, name: &str, category: &'static str, expect: Expect, main: &str, bytes: Vec<u8>) {
        self.push(name, category, expect, main, vec![(main.into(), bytes)], &triangle());
    }
}

/// The whole corpus, hand-written cases first, then the mutations of the real assets.
pub fn corpus() -> Vec<Case> {
    let mut c = Corpus { cases: Vec::new() };
    container::valid(&mut c);
    container::truncation(&mut c);
    container::glb_headers(&mut c);
    container::json_types(&mut c);
    data::references(&mut c);
    data::accessors(&mut c);
    data::sparse(&mut c);
    data::indices_and_modes(&mut c);
    data::values(&mut c);
    scene::hierarchy(&mut c);
    scene::skins(&mut c);
    scene::animations(&mut c);
    morph::morph_targets(&mut c);
    resources::images(&mut c);
    resources::uris(&mut c);
    resources::textures_and_materials(&mut c);
    resources::extensions(&mut c);
    scene::lights(&mut c);
    scene::cameras(&mut c);
    probes::probes(&mut c);
    reflections::reflections(&mut c);
    directional::direction_pages(&mut c);
    data::buffers(&mut c);
    container::empty_scenes(&mut c);
    container::versions(&mut c);
    real::real_assets(&mut c);
    compressed::meshopt(&mut c);
    compressed::newer(&mut c);
    c.cases
}

// ---------------------------------------------------------------------------------------------
// Writing

/// Writes the corpus under `root` (emptied first): the secret files and one folder per case.
/// Returns each case's folder.
pub fn write_corpus(root: &Path, cases: &[Case]) -> std::io::Result<Vec<PathBuf>> {
    let _ = std::fs::remove_dir_all(root);
    std::fs::create_dir_all(root.join("cases"))?;
    for dir in [root.to_path_buf(), root.join("cases")] {
        std::fs::write(dir.join("secret.bin"), secret_bin())?;
        std::fs::write(dir.join("secret.png"), secret_png())?;
    }
    let abs = root.join("cases").canonicalize()?;
    let mut dirs = Vec::new();
    for case in cases {
        let dir = root.join("cases").join(&case.name);
        std::fs::create_dir_all(&dir)?;
        for (name, bytes) in &case.files {
            let path = dir.join(name);
            std::fs::create_dir_all(path.parent().unwrap())?;
            // Absolute URIs aimed at the secret need the corpus's real location.
            let bytes = if name == &case.main && contains(bytes, b"@ABS@") {
                let text = String::from_utf8_lossy(bytes).replace("@ABS@", &format!("{}/", abs.display()));
                text.into_bytes()
            } else if name == &case.main && contains(bytes, b"\"@@remove\"") {
                let mut v: Value = serde_json::from_slice(bytes).unwrap();
                v["buffers"][0].as_object_mut().unwrap().remove("uri");
                serde_json::to_vec_pretty(&v).unwrap()
            } else {
                bytes.clone()
            };
            std::fs::write(path, bytes)?;
        }
        #[cfg(unix)]
        for (link, target) in &case.symlinks {
            let path = dir.join(link);
            std::fs::create_dir_all(path.parent().unwrap())?;
            std::os::unix::fs::symlink(target, path)?;
        }
        dirs.push(dir);
    }
    Ok(dirs)
}

/// Does `hay` contain `needle`?
pub fn contains(hay: &[u8], needle: &[u8]) -> bool {
    !needle.is_empty() && hay.windows(needle.len()).any(|w| w == needle)
}

#[cfg(test)]
mod tests {
    use super::build::png_claiming;
    use super::*;

    #[test]
    fn the_corpus_is_large_named_and_deterministic() {
        let a = corpus();
        let b = corpus();
        assert!(a.len() >= 300, "only {} cases", a.len());
        assert_eq!(a.len(), b.len());
        for (x, y) in a.iter().zip(&b) {
            assert_eq!(x.name, y.name);
            assert_eq!(x.files.len(), y.files.len());
            for (f, g) in x.files.iter().zip(&y.files) {
                assert!(f == g, "{}: {} differs between two generations", x.name, f.0);
            }
        }
        let rejects = a.iter().filter(|c| matches!(c.expect, Expect::Reject(_))).count();
        assert!(rejects > a.len() / 2, "{rejects} must-reject cases of {}", a.len());
    }

    #[test]
    fn secrets_hold_the_marker_and_decode() {
        assert!(contains(&secret_bin(), SECRET_MARKER));
        let png = secret_png();
        assert!(contains(&png, SECRET_MARKER));
        assert_eq!(image::load_from_memory(&png).unwrap().width(), 2);
        assert_eq!(image::load_from_memory(&png_claiming(3, 4)).map(|i| i.width()).unwrap_or(3), 3);
    }
}
