//! Real glTF 2.0 files from Debian's assimp-testmodels package (installed by tools/test.sh):
//! every one loads, or is refused with one line that names its file and the reason kiln
//! gives for it (issue 27, "Real files"). The table below is what each refused file gets, so a
//! file that starts failing, or a refusal whose reason changes, shows here.

use std::path::{Path, PathBuf};

const MODELS: &str = "/usr/share/assimp/models/glTF2";

/// The package's files kiln refuses, with a word of the reason each must give.
const REFUSED: [(&str, &str); 17] = [
    ("BoxTextured-glTF-techniqueWebGL/BoxTextured.gltf", "KHR_technique_webgl"),
    ("BoxWithInfinites-glTF-Binary/BoxWithInfinites.glb", "POSITION"),
    ("IncorrectVertexArrays/Cube.gltf", "POSITION"),
    ("IndexOutOfRange/AllIndicesOutOfRange.gltf", "past the vertex count"),
    ("IndexOutOfRange/IndexOutOfRange.gltf", "past the vertex count"),
    ("MissingBin/BoxTextured.gltf", "BoxTextured0.bin"),
    ("RecursiveNodes/RecursiveNodes.gltf", "cycle"),
    ("SchemaFailures/sceneWrongType.gltf", "invalid type"),
    ("TestNoRootNode/NoScene.gltf", "scene"),
    ("draco/2CylinderEngine.gltf", "Draco"),
    ("issue_3269/texcoord_crash.gltf", "TEXCOORD_0"),
    ("wrongTypes/badArray.gltf", "invalid type"),
    ("wrongTypes/badExtension.gltf", "invalid type"),
    ("wrongTypes/badNumber.gltf", "invalid type"),
    ("wrongTypes/badObject.gltf", "invalid type"),
    ("wrongTypes/badString.gltf", "invalid type"),
    ("wrongTypes/badUint.gltf", "invalid type"),
    // (Mesh_PrimitiveMode's point and line files load: those primitives are skipped, with a
    // warning.)
];

fn gltf_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<_> = std::fs::read_dir(dir).expect("a readable folder").flatten().map(|e| e.path()).collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            gltf_files(&p, out);
        } else if matches!(p.extension().and_then(|e| e.to_str()), Some("gltf" | "glb")) {
            out.push(p);
        }
    }
}

#[test]
fn every_assimp_sample_loads_or_is_refused_with_its_reason() {
    let root = Path::new(MODELS);
    assert!(root.is_dir(), "{MODELS} is missing: install Debian's assimp-testmodels (tools/test.sh does)");
    let mut files = Vec::new();
    gltf_files(root, &mut files);
    assert!(files.len() >= 40, "only {} glTF files under {MODELS}", files.len());
    let (mut loaded, mut refused) = (0, 0);
    for file in &files {
        let name = file.strip_prefix(root).unwrap().to_string_lossy().into_owned();
        let expected = REFUSED.iter().find(|(f, _)| *f == name).map(|(_, why)| *why);
        // A panic is a failure of its own: the importer must turn every problem into an error.
        let result = std::panic::catch_unwind(|| kiln_scene::load(file, &Default::default()))
            .unwrap_or_else(|_| panic!("{name}: the importer panicked"));
        match (result, expected) {
            (Ok(scene), None) => {
                loaded += 1;
                assert!(scene.warnings.iter().all(|w| !w.contains('\n')), "{name}: a warning of several lines");
            }
            (Ok(_), Some(why)) => panic!("{name} loaded, where kiln refused it ({why}) before"),
            (Err(e), Some(why)) => {
                refused += 1;
                let line = e.to_string();
                assert!(!line.contains('\n') && line.contains(&name.replace('/', std::path::MAIN_SEPARATOR_STR)), "{line}");
                assert!(line.contains(why), "{name}: the reason should name {why:?}: {line}");
            }
            (Err(e), None) => panic!("{name} is refused: {e}"),
        }
    }
    assert!(loaded >= 28 && refused >= 15, "{loaded} loaded, {refused} refused of {}", files.len());
}
