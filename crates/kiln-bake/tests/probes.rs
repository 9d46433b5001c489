//! The probes stage against oracles: two rooms sharing a wall (one lit, one dark) must not
//! leak; a probe over an open floor under a uniform sky must hold the SH of the radiance a
//! closed form gives (sky above and around, the floor's albedo x sky below); the file keeps
//! what the bake made.

use glam::{Mat4, Vec3, Vec4};
use kiln_bake::{bake, BakeOptions, Silent};
use kiln_probes::{sh, Cursor, Radiance, Sh9};
use kiln_scene::procedural::{box_primitive, plane_primitive, SceneBuilder};
use kiln_scene::{LightMode, Sky};

fn luminance(c: Vec3) -> f32 {
    c.dot(Vec3::new(0.2126, 0.7152, 0.0722))
}

fn quick() -> BakeOptions {
    BakeOptions {
        texels_per_unit: Some(4.0),
        bounces: 2,
        indirect_samples: 32,
        max_indirect_samples: 64,
        world_map: None,
        ..Default::default()
    }
}

#[test]
fn a_dark_room_beside_a_lit_one_stays_dark() {
    // Two 4 x 3 x 4 m rooms side by side (x < 0 lit by a baked lamp, x > 0 dark), closed
    // 0.2 m slabs all round and a 0.2 m wall between them. Each room has its own floor and
    // ceiling slab: one slab under both would put lightmap texels under the wall's foot that
    // hold the lit side's light and bleed it into the dark room's lightmap (about 1% at 4
    // texels a metre), which is the lightmaps' leak, not the probes'.
    let mut b = SceneBuilder::default();
    let white = b.material("white", Vec4::new(0.8, 0.8, 0.8, 1.0));
    let slabs = [
        (Vec3::new(-2.1, -0.1, 0.0), Vec3::new(2.1, 0.1, 2.2)),
        (Vec3::new(2.1, -0.1, 0.0), Vec3::new(2.1, 0.1, 2.2)),
        (Vec3::new(-2.1, 3.1, 0.0), Vec3::new(2.1, 0.1, 2.2)),
        (Vec3::new(2.1, 3.1, 0.0), Vec3::new(2.1, 0.1, 2.2)),
        (Vec3::new(-4.1, 1.5, 0.0), Vec3::new(0.1, 1.5, 2.0)),
        (Vec3::new(4.1, 1.5, 0.0), Vec3::new(0.1, 1.5, 2.0)),
        (Vec3::new(0.0, 1.5, -2.1), Vec3::new(4.0, 1.5, 0.1)),
        (Vec3::new(0.0, 1.5, 2.1), Vec3::new(4.0, 1.5, 0.1)),
        (Vec3::new(0.0, 1.5, 0.0), Vec3::new(0.1, 1.5, 2.0)),
    ];
    for (i, (at, half)) in slabs.iter().enumerate() {
        let m = b.mesh(&format!("slab {i}"), vec![box_primitive(*half, Some(white))]);
        b.node(&format!("slab {i}"), Mat4::from_translation(*at), Some(m));
    }
    b.point_light("lamp", Vec3::new(-2.0, 2.0, 0.0), Vec3::ONE, 40.0);
    let mut scene = b.build();
    scene.lights[0].mode = LightMode::Baked;
    let baked = bake(&scene, &BakeOptions { probes: Some(Some(0.9)), ..quick() }, &Silent).unwrap();
    let field = baked.output.probes.as_ref().expect("probes");
    let stats = baked.stats.probes.as_ref().unwrap();
    assert!(stats.cut > 0, "tetrahedra across the wall are cut");
    assert_eq!(stats.probes, field.positions.len());
    let mut cursor = Cursor::default();
    let normals = [Vec3::X, Vec3::NEG_X, Vec3::Y, Vec3::NEG_Y, Vec3::Z, Vec3::NEG_Z];
    let read = |q: Vec3, cursor: &mut Cursor| {
        let s = field.sh_at(q, cursor);
        normals.iter().map(|&n| luminance(s.eval(n))).sum::<f32>()
    };
    for (lit_at, dark_at) in [
        (Vec3::new(-2.0, 1.0, 0.5), Vec3::new(2.0, 1.0, 0.5)),
        (Vec3::new(-1.0, 1.5, -1.0), Vec3::new(1.0, 1.5, -1.0)),
        (Vec3::new(-0.6, 0.8, 1.2), Vec3::new(0.6, 0.8, 1.2)),
        // Beside the wall, inside tetrahedra that span it.
        (Vec3::new(-0.2, 1.2, 0.3), Vec3::new(0.2, 1.2, 0.3)),
    ] {
        let lit = read(lit_at, &mut cursor);
        let dark = read(dark_at, &mut cursor);
        assert!(lit > 0.1, "the lit room at {lit_at} is lit: {lit}");
        assert!(dark <= 0.01 * lit, "the dark room at {dark_at}: {dark} against {lit}");
    }
}

#[test]
fn a_probe_over_an_open_floor_holds_the_closed_form_sky_and_floor() {
    let l = Vec3::new(0.4, 0.5, 0.6);
    let albedo = 0.5;
    let mut b = SceneBuilder::default();
    let grey = b.material("grey", Vec4::new(albedo, albedo, albedo, 1.0));
    let plane = b.mesh("floor", vec![plane_primitive(4.0, 1, Some(grey))]);
    b.node("floor", Mat4::IDENTITY, Some(plane));
    let probe = b.node("probe", Mat4::from_translation(Vec3::new(0.3, 1.0, -0.2)), None);
    let mut scene = b.build();
    scene.nodes[probe].marked_probe = true;
    scene.nodes[probe].in_scene = true;
    let o = BakeOptions { probes: Some(None), sky: Some(Sky::uniform(l)), ..quick() };
    let baked = bake(&scene, &o, &Silent).unwrap();
    let field = baked.output.probes.as_ref().expect("probes");
    let at = Vec3::new(0.3, 1.0, -0.2);
    let i = field.positions.iter().position(|p| p.distance(at) < 1e-5).expect("the marked probe");
    // The oracle: sky L everywhere but the 4 x 4 m square below, which sheds albedo x L (an
    // open plane under a uniform sky holds E/pi = L), projected by the test itself.
    let mut r = Radiance::default();
    let n = 40000;
    for d in sh::sphere_directions(n) {
        let on_floor = d.y < 0.0 && {
            let t = -at.y / d.y;
            let p = at + d * t;
            p.x.abs() <= 2.0 && p.z.abs() <= 2.0
        };
        r.add(d, if on_floor { l * albedo } else { l }, 4.0 * std::f32::consts::PI / n as f32);
    }
    let want = Sh9::from_radiance(&r, &sh::sphere_directions(512));
    for d in sh::sphere_directions(64) {
        let (got, exp) = (field.sh[i].eval(d), want.eval(d));
        assert!((got - exp).abs().max_element() <= 0.03 * exp.max_element(), "towards {d}: {got} vs {exp}");
    }
}

/// A baked GLB with its JSON changed by `f`.
fn with_json(glb: &[u8], f: impl FnOnce(&mut serde_json::Value)) -> Vec<u8> {
    let len = u32::from_le_bytes(glb[12..16].try_into().unwrap()) as usize;
    let mut json: serde_json::Value = serde_json::from_slice(&glb[20..20 + len]).unwrap();
    f(&mut json);
    let mut text = serde_json::to_vec(&json).unwrap();
    text.resize(text.len().div_ceil(4) * 4, b' ');
    let rest = &glb[20 + len..];
    let mut out = b"glTF".to_vec();
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&((20 + text.len() + rest.len()) as u32).to_le_bytes());
    out.extend_from_slice(&(text.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&text);
    out.extend_from_slice(rest);
    out
}

#[test]
fn the_baked_file_keeps_the_probes_validator_clean_and_refuses_hostile_ones() {
    let dir = std::env::temp_dir().join(format!("kiln-probes-file-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let mut b = SceneBuilder::default();
    let grey = b.material("grey", Vec4::new(0.5, 0.5, 0.5, 1.0));
    let floor = b.mesh("floor", vec![plane_primitive(4.0, 1, Some(grey))]);
    b.node("floor", Mat4::IDENTITY, Some(floor));
    let cube = b.mesh("box", vec![box_primitive(Vec3::new(0.5, 1.0, 0.5), Some(grey))]);
    b.node("box", Mat4::from_translation(Vec3::new(0.0, 1.0, 0.0)), Some(cube));
    let scene = b.build();
    let input = dir.join("in.glb");
    std::fs::write(&input, kiln_scene::to_glb(&scene)).unwrap();
    let scene = kiln_scene::load(&input, &Default::default()).unwrap();
    let o = BakeOptions { probes: Some(Some(0.7)), sky: Some(Sky::uniform(Vec3::ONE)), ..quick() };
    let baked = bake(&scene, &o, &Silent).unwrap();
    let field = baked.output.probes.clone().expect("probes");
    // Probes inside the box were moved out or dropped: none is left inside it.
    for p in &field.positions {
        assert!(!(p.x.abs() < 0.5 && p.z.abs() < 0.5 && p.y > 0.0 && p.y < 2.0), "probe {p} inside the box");
    }
    let glb = kiln_bake::output::write_baked_glb(&input, &baked.output).unwrap();
    let path = dir.join("baked.glb");
    std::fs::write(&path, &glb).unwrap();
    if let Some(report) = kiln_testkit::validate_gltf(&[&path]) {
        assert_eq!(kiln_testkit::validator_counts(&report, &path), (0, 0), "{report}");
    }
    let back = kiln_scene::load(&path, &Default::default()).unwrap();
    let read = back.baked.as_ref().unwrap().probes.as_ref().expect("probes read back");
    assert_eq!(read.tets, field.tets);
    assert_eq!(read.neighbors, field.neighbors);
    assert_eq!(read.positions, field.positions, "positions keep every f32 bit");
    assert_eq!(read.sh, field.sh);
    // A file without probes has no extension.
    let plain =
        kiln_bake::output::write_baked_glb(&input, &kiln_bake::output::BakeOutput { probes: None, ..baked.output.clone() }).unwrap();
    assert!(!String::from_utf8_lossy(&plain).contains("KILN_light_probes"));

    type Edit = fn(&mut serde_json::Value);
    let cases: Vec<(Edit, &str)> = vec![
        (|j| j["extensions"]["KILN_light_probes"]["tetrahedra"][5] = serde_json::json!(100000), "names probe 100000"),
        (
            |j| {
                let t = &mut j["extensions"]["KILN_light_probes"]["tetrahedra"];
                let (a, b) = (t[0].clone(), t[1].clone());
                t[0] = b;
                t[1] = a;
            },
            "degenerate or inverted",
        ),
        (|j| j["extensions"]["KILN_light_probes"]["sh"][7] = serde_json::json!(1e300), "not all finite"),
        (|j| j["extensions"]["KILN_light_probes"]["sh"][7] = serde_json::json!("NaN"), "sh[7] is not a number"),
        (|j| j["extensions"]["KILN_light_probes"]["neighbors"] = serde_json::json!([-1, -1, -1]), "not a multiple of 4"),
        (
            |j| {
                let n = j["extensions"]["KILN_light_probes"]["neighbors"].as_array_mut().unwrap();
                let k = n.iter().position(|v| v.as_i64() != Some(-1)).unwrap();
                n[k] = serde_json::json!(-1);
            },
            "adjacency disagrees",
        ),
        (|j| j["extensions"]["KILN_light_probes"]["cuts"] = serde_json::json!([[0, 0, 0, 0, 1]]), "cut plane"),
        (|j| j["extensions"]["KILN_light_probes"]["version"] = serde_json::json!(7), "version must be 1"),
    ];
    for (edit, needle) in cases {
        let bad = dir.join("hostile.glb");
        std::fs::write(&bad, with_json(&glb, edit)).unwrap();
        let e = kiln_scene::load(&bad, &Default::default()).expect_err("a hostile probe field was accepted").to_string();
        assert!(e.contains(needle) && e.contains("KILN_light_probes"), "{e:?} does not say {needle:?}");
        assert!(!e.contains('\n'), "{e:?}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// The 12 triangles of the box `lo`..`hi`, written out from its corners (not from the scene).
fn box_triangles(lo: Vec3, hi: Vec3) -> Vec<[Vec3; 3]> {
    let corner = |i: usize| Vec3::new([lo.x, hi.x][i & 1], [lo.y, hi.y][(i >> 1) & 1], [lo.z, hi.z][(i >> 2) & 1]);
    let faces = [[0, 1, 3, 2], [4, 5, 7, 6], [0, 1, 5, 4], [2, 3, 7, 6], [0, 2, 6, 4], [1, 3, 7, 5]];
    faces.iter().flat_map(|f| [[corner(f[0]), corner(f[1]), corner(f[2])], [corner(f[0]), corner(f[2]), corner(f[3])]]).collect()
}

#[test]
fn probes_crowd_near_geometry_stay_out_of_solids_and_on_their_side_of_a_wall() {
    // A 4 x 2 x 4 m floor with a 1 x 2 x 1 block in its middle and a 0.1 m wall at x = 1.5,
    // probes at 1 m: the refined grid ([`kiln_probes::place`]) put probes at a quarter of
    // the spacing beside the block and the wall. Expected from the solids' corners: every
    // refined place outside both solids is kept where it is (none moved across the wall),
    // and none of the probes is inside a solid.
    let mut b = SceneBuilder::default();
    let grey = b.material("grey", Vec4::new(0.5, 0.5, 0.5, 1.0));
    let floor = b.mesh("floor", vec![plane_primitive(4.0, 1, Some(grey))]);
    b.node("floor", Mat4::IDENTITY, Some(floor));
    let block = (Vec3::new(-0.5, 0.0, -0.5), Vec3::new(0.5, 2.0, 0.5));
    let wall = (Vec3::new(1.45, 0.0, -2.0), Vec3::new(1.55, 2.0, 2.0));
    for (name, (lo, hi)) in [("block", block), ("wall", wall)] {
        let m = b.mesh(name, vec![box_primitive((hi - lo) * 0.5, Some(grey))]);
        b.node(name, Mat4::from_translation((lo + hi) * 0.5), Some(m));
    }
    let scene = b.build();
    let o = BakeOptions { probes: Some(Some(1.0)), sky: Some(Sky::uniform(Vec3::ONE)), ..quick() };
    let baked = bake(&scene, &o, &Silent).unwrap();
    let field = baked.output.probes.as_ref().expect("probes");

    let d = Vec3::new(2.0, 0.0, 2.0);
    let mut triangles = vec![[-d, Vec3::new(2.0, 0.0, -2.0), d], [-d, d, Vec3::new(-2.0, 0.0, 2.0)]];
    triangles.extend(box_triangles(block.0, block.1));
    triangles.extend(box_triangles(wall.0, wall.1));
    let placed = kiln_probes::place::refined_grid(Vec3::new(-2.0, 0.0, -2.0), Vec3::new(2.0, 2.0, 2.0), 1.0, &triangles);
    let inside = |p: Vec3, (lo, hi): (Vec3, Vec3)| p.cmpgt(lo).all() && p.cmplt(hi).all();
    let solid = |p: Vec3| inside(p, block) || inside(p, wall);
    let quarter = placed.iter().filter(|p| p.cell == 0.25).count();
    assert!(quarter > placed.len() / 2, "{quarter} of {} probes at a quarter of the spacing", placed.len());
    for p in &field.positions {
        assert!(!solid(*p), "probe {p} inside a solid");
    }
    for p in placed.iter().filter(|p| !solid(p.at)) {
        assert!(field.positions.contains(&p.at), "the probe placed at {} outside the solids was moved or dropped", p.at);
    }
    // Those placed inside a solid left it by at most half their cell, or went.
    let moved = field.positions.len() - placed.iter().filter(|p| !solid(p.at)).count();
    assert!(moved <= placed.iter().filter(|p| solid(p.at)).count());
}
