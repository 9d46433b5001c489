//! The reflections stage against closed forms: a probe over an open floor under a uniform sky
//! sees the sky L above and, below, the floor's diffuse albedo x (1 - metallic) x its E/pi,
//! which an open plane under a uniform sky holds as L; a matte scene captures nothing unless
//! asked; the baked file reads back as a complete chain.

use glam::{Mat4, Vec3, Vec4};
use kiln_bake::{bake, BakeOptions, Directional, Reflections, Silent};
use kiln_scene::procedural::{box_primitive, plane_primitive, SceneBuilder};
use kiln_scene::reflection::FACES;
use kiln_scene::Sky;

fn quick() -> BakeOptions {
    BakeOptions {
        texels_per_unit: Some(4.0),
        bounces: 1,
        indirect_samples: 64,
        max_indirect_samples: 256,
        world_map: None,
        ..Default::default()
    }
}

/// A 4 x 4 m floor of `base` colour and `metallic` at y = 0.
fn floor_scene(base: Vec3, metallic: f32, roughness: f32) -> kiln_scene::Scene {
    floor_and_post(base, metallic, roughness, false)
}

/// [`floor_scene`], with a 2 m post in a corner when `post` (so the static bounds, and the
/// automatic probe's cell, have height).
fn floor_and_post(base: Vec3, metallic: f32, roughness: f32, post: bool) -> kiln_scene::Scene {
    let mut b = SceneBuilder::default();
    let m = b.material("floor", base.extend(1.0));
    let plane = b.mesh("floor", vec![plane_primitive(4.0, 1, Some(m))]);
    b.node("floor", Mat4::IDENTITY, Some(plane));
    if post {
        let grey = b.material("post", Vec4::new(0.5, 0.5, 0.5, 1.0));
        let post = b.mesh("post", vec![box_primitive(Vec3::new(0.1, 1.0, 0.1), Some(grey))]);
        b.node("post", Mat4::from_translation(Vec3::new(1.8, 1.0, 1.8)), Some(post));
    }
    let mut scene = b.build();
    scene.materials[m].metallic = metallic;
    scene.materials[m].roughness = roughness;
    scene
}

#[test]
fn a_probe_over_an_open_floor_sees_the_sky_and_the_floor_s_diffuse_light() {
    let l = Vec3::new(0.4, 0.5, 0.6);
    let (base, metallic) = (Vec3::new(0.8, 0.4, 0.2), 0.25);
    let scene = floor_scene(base, metallic, 1.0);
    let at = Vec3::new(0.3, 1.0, -0.2);
    let size = 16;
    let o =
        BakeOptions { sky: Some(Sky::uniform(l)), reflections: Reflections { mode: Directional::On, size, points: vec![at] }, ..quick() };
    // The point lies above the floor, inside the static bounds only if they have height:
    // a flat floor's bounds are flat, so the point is refused.
    let err = bake(&scene, &o, &Silent).err().expect("a point off the flat floor's bounds is refused").to_string();
    assert!(err.contains("lies outside the static scene's bounds"), "{err}");
    // Marked nodes are not checked against the bounds (they are the file's own places).
    let mut scene = scene;
    scene.nodes.push(kiln_scene::Node {
        world: Mat4::from_translation(at),
        in_scene: true,
        marked_reflection_probe: true,
        ..Default::default()
    });
    let o = BakeOptions { reflections: Reflections { points: Vec::new(), ..o.reflections.clone() }, ..o };
    let baked = bake(&scene, &o, &Silent).unwrap();
    assert_eq!(baked.output.reflections.len(), 1);
    let probe = &baked.output.reflections[0];
    assert_eq!(probe.levels.len(), 5, "16, 8, 4, 2, 1");
    let below = base * (1.0 - metallic) * l;
    let (mut floor_texels, mut sky_texels, mut worst) = (0, 0, 0.0f32);
    for (f, face) in FACES.iter().enumerate() {
        for y in 0..size {
            for x in 0..size {
                let d = face.texel_direction(x, y, size);
                let got = Vec3::from(probe.levels[0][f][(y * size + x) as usize]);
                if d.y > 0.0 {
                    // Nothing above: the sky, exactly.
                    assert!((got - l).abs().max_element() < 1e-6, "{face:?} {x},{y}: {got} vs the sky {l}");
                    sky_texels += 1;
                    continue;
                }
                // Where the ray meets the floor, well inside its edges (its texels' light is
                // the open plane's there).
                let hit = at + d * (at.y / -d.y);
                if hit.x.abs() > 1.6 || hit.z.abs() > 1.6 {
                    continue;
                }
                floor_texels += 1;
                worst = worst.max(((got - below) / below).abs().max_element());
            }
        }
    }
    assert!(floor_texels > 100 && sky_texels > 600, "{floor_texels} floor, {sky_texels} sky texels");
    // The bake's sky light on an open plane is within its sampling error of L.
    assert!(worst < 0.06, "worst floor texel off by {:.1}%", 100.0 * worst);
}

#[test]
fn matte_scenes_capture_nothing_unless_asked_and_glossy_ones_do() {
    let o = BakeOptions { sky: Some(Sky::uniform(Vec3::ONE)), ..quick() };
    // glTF's default roughness (1) and Blender's (0.5): no probes, the bake as before.
    for roughness in [1.0, 0.5] {
        let baked = bake(&floor_and_post(Vec3::splat(0.5), 0.0, roughness, true), &o, &Silent).unwrap();
        assert!(baked.output.reflections.is_empty() && baked.stats.reflections.is_none(), "roughness {roughness}");
    }
    let baked = bake(&floor_and_post(Vec3::splat(0.5), 1.0, 0.2, true), &o, &Silent).unwrap();
    assert_eq!(baked.output.reflections.len(), 1, "one room-sized cell: one probe");
    let r = &baked.output.reflections[0];
    assert_eq!(r.size, kiln_bake::DEFAULT_REFLECTION_SIZE);
    assert_eq!(r.levels.len(), 8);
    let b = r.parallax.expect("a parallax box");
    assert!(b.min.cmpge(r.influence.min).all() && b.max.cmple(r.influence.max).all(), "the parallax box lies in the probe's cell");
    let stats = baked.stats.reflections.as_ref().unwrap();
    assert_eq!(stats.probes, 1);
    assert_eq!(stats.bytes, r.pngs.iter().flatten().map(Vec::len).sum::<usize>());
    let off = BakeOptions { reflections: Reflections { mode: Directional::Off, ..Default::default() }, ..o };
    assert!(bake(&floor_and_post(Vec3::splat(0.5), 1.0, 0.2, true), &off, &Silent).unwrap().output.reflections.is_empty());
}

#[test]
fn the_baked_file_reads_back_every_level_of_every_probe() {
    let dir = std::env::temp_dir().join(format!("kiln-reflections-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let input = dir.join("in.glb");
    std::fs::write(&input, kiln_scene::to_glb(&floor_and_post(Vec3::splat(0.5), 1.0, 0.0, true))).unwrap();
    let scene = kiln_scene::load(&input, &Default::default()).unwrap();
    let o = BakeOptions {
        sky: Some(Sky::uniform(Vec3::new(0.2, 0.3, 0.9))),
        reflections: Reflections { size: 8, ..Default::default() },
        ..quick()
    };
    let baked = bake(&scene, &o, &Silent).unwrap();
    let bytes = kiln_bake::output::write_baked_glb(&input, &baked.output).unwrap();
    let out = dir.join("baked.glb");
    std::fs::write(&out, &bytes).unwrap();
    let back = kiln_scene::load(&out, &Default::default()).unwrap();
    let probes = &back.baked.as_ref().unwrap().reflection_probes;
    assert_eq!(probes.len(), 1);
    let (p, c) = (&probes[0], &baked.output.reflections[0]);
    assert_eq!((p.position, p.influence, p.parallax, p.size, p.levels.len()), (c.position, c.influence, c.parallax, 8, 4));
    // Each face texel decodes to what the bake captured, within RGBM's step.
    for (k, level) in p.levels.iter().enumerate() {
        for (f, &image) in level.iter().enumerate() {
            let img = &back.images[image];
            assert_eq!((img.width, img.height), (8 >> k, 8 >> k));
            for (t, want) in c.levels[k][f].iter().enumerate() {
                let got = kiln_scene::rgbm::decode(img.pixel(t as u32 % img.width, t as u32 / img.width), p.range);
                assert!((Vec3::from(got) - Vec3::from(*want)).abs().max_element() <= p.range / 255.0, "level {k} face {f} texel {t}");
            }
        }
    }
    // Re-baking the baked file replaces the probes (no faces of the first bake left behind).
    let again = dir.join("again.glb");
    std::fs::write(&again, kiln_bake::output::write_baked_glb(&out, &baked.output).unwrap()).unwrap();
    let twice = kiln_scene::load(&again, &Default::default()).unwrap();
    assert_eq!(twice.baked.as_ref().unwrap().reflection_probes.len(), 1);
    assert_eq!(twice.images.len(), back.images.len(), "the first bake's faces were dropped");
    std::fs::remove_dir_all(&dir).ok();
}
