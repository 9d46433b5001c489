//! A scene for reflection probe tests, built in code (no bake): two white metal spheres in a
//! baked frame and an in-memory reflection probe whose cube has its own colour and gradients
//! on every face and a tint per mip level (so a wrong face, orientation, projection or level
//! shows). kiln-render's reflections test holds it to a CPU reference; the web test holds the
//! page to kiln render on it.

use glam::{Mat4, Vec3, Vec4};
use kiln_scene::reflection::ReflectionProbe;
use kiln_scene::{rgbm, Aabb, BakedLighting, Image, LayerKind, LightmapLayer, LightmappedInstance, Scene};

/// Texels on a side of the probe's level 0 (GLES2's minimum cube map size).
pub const SIZE: u32 = 16;
/// The probe's RGBM range.
pub const RANGE: f32 = 4.0;
/// The spheres' radius.
pub const RADIUS: f32 = 1.0;
/// (centre, roughness) of the two spheres (metallic 1, white).
pub const SPHERES: [(Vec3, f32); 2] = [(Vec3::new(-1.15, 0.0, 0.0), 0.0), (Vec3::new(1.15, 0.0, 0.0), 0.55)];

/// The probe's radiance through face coordinates (`s`, `t`) of `face` on level `level`: a colour per face, a
/// gradient across it (along both face axes), and a tint per level.
pub fn radiance(face: usize, s: f32, t: f32, level: usize) -> Vec3 {
    const COLOURS: [Vec3; 6] = [
        Vec3::new(1.0, 0.25, 0.2),
        Vec3::new(0.2, 0.9, 0.3),
        Vec3::new(0.3, 0.35, 1.0),
        Vec3::new(0.9, 0.85, 0.25),
        Vec3::new(0.8, 0.3, 0.9),
        Vec3::new(0.25, 0.85, 0.9),
    ];
    let tint = [Vec3::ONE, Vec3::new(0.8, 1.0, 1.2), Vec3::new(1.2, 0.8, 1.0), Vec3::new(0.7, 0.7, 0.7), Vec3::new(1.0, 1.0, 0.5)][level];
    COLOURS[face] * (0.35 + 0.9 * s) * (0.6 + 0.5 * t) * tint
}

/// A complete chain of 16, 8, 4, 2 and 1 texels, pushed into `images`.
pub fn probe(images: &mut Vec<Image>) -> ReflectionProbe {
    let levels = (0..=SIZE.ilog2() as usize)
        .map(|k| {
            let side = SIZE >> k;
            std::array::from_fn(|f| {
                let mut rgba8 = Vec::new();
                for y in 0..side {
                    for x in 0..side {
                        let (s, t) = ((x as f32 + 0.5) / side as f32, (y as f32 + 0.5) / side as f32);
                        rgba8.extend(rgbm::encode(radiance(f, s, t, k).to_array(), RANGE));
                    }
                }
                images.push(Image { name: format!("probe level {k} face {f}"), width: side, height: side, rgba8 });
                images.len() - 1
            })
        })
        .collect();
    ReflectionProbe {
        position: Vec3::new(0.4, 0.3, -0.6),
        parallax: Some(Aabb { min: Vec3::new(-4.0, -2.5, -5.0), max: Vec3::new(4.5, 3.0, 7.0) }),
        influence: Aabb { min: Vec3::splat(-10.0), max: Vec3::splat(10.0) },
        size: SIZE,
        range: RANGE,
        levels,
    }
}

/// Two white metal spheres in a baked frame with the probe: lightmapped on a one-texel page
/// when `lightmapped`, else marked dynamic.
pub fn reflection_spheres(lightmapped: bool) -> Scene {
    let mut b = kiln_scene::procedural::SceneBuilder::default();
    let mut nodes = Vec::new();
    for (i, (centre, _)) in SPHERES.iter().enumerate() {
        let m = b.material(&format!("metal {i}"), Vec4::ONE);
        let mut sphere = kiln_scene::procedural::uv_sphere(RADIUS, 96, 192, Some(m));
        sphere.uv1 = sphere.uv0.clone();
        let mesh = b.mesh(&format!("sphere {i}"), vec![sphere]);
        nodes.push(b.node(&format!("sphere {i}"), Mat4::from_translation(*centre), Some(mesh)));
    }
    // A light, so that no headlight shines on the dynamic spheres; the bake has no layer of
    // it and no world map, so its passes draw nothing on them.
    b.point_light("lamp", Vec3::new(0.0, 20.0, 0.0), Vec3::ONE, 1.0);
    let mut scene = b.build();
    for (i, (_, roughness)) in SPHERES.iter().enumerate() {
        scene.materials[i].metallic = 1.0;
        scene.materials[i].roughness = *roughness;
        scene.nodes[nodes[i]].marked_dynamic = !lightmapped;
    }
    let page = scene.images.len();
    scene.images.push(Image { name: "page".into(), width: 4, height: 4, rgba8: rgbm::encode([0.5; 3], 1.0).repeat(16) });
    let probe = probe(&mut scene.images);
    let instances = if lightmapped {
        nodes.iter().map(|&node| LightmappedInstance { node, page: 0, scale_offset: Vec4::new(1.0, 1.0, 0.0, 0.0) }).collect()
    } else {
        Vec::new()
    };
    scene.baked = Some(BakedLighting {
        rgbm_range: 1.0,
        layers: vec![LightmapLayer { kind: LayerKind::Baked, pages: vec![page], range: 1.0 }],
        page_sizes: vec![(4, 4)],
        instances,
        world_maps: Vec::new(),
        light_modes: Vec::new(),
        sky: None,
        probes: None,
        directional: Vec::new(),
        soft_directional: Vec::new(),
        reflection_probes: vec![probe],
    });
    scene
}

/// The camera the tests look at the spheres from.
pub fn reflection_camera(width: u32, height: u32) -> crate::OracleCamera {
    crate::OracleCamera {
        eye: Vec3::new(0.3, 0.9, 3.6),
        target: Vec3::ZERO,
        up: Vec3::Y,
        fov_y: 40f32.to_radians(),
        near: 0.1,
        width,
        height,
    }
}

/// What a pixel sees: its sphere, the normal, the view and the box-projected R.
pub struct Hit {
    /// The sphere (index into [`SPHERES`]).
    pub sphere: usize,
    /// The unit normal.
    pub normal: Vec3,
    /// The unit vector towards the eye.
    pub view: Vec3,
    /// R = reflect(-view, normal), box-projected by the probe.
    pub dir: Vec3,
}

/// What the centre of pixel (x, y) of `cam` sees of the analytic spheres, if anything.
pub fn reflected(cam: &crate::OracleCamera, probe: &ReflectionProbe, x: u32, y: u32) -> Option<Hit> {
    let d = cam.ray_direction(x, y).normalize();
    let mut best: Option<(f32, usize)> = None;
    for (i, (c, _)) in SPHERES.iter().enumerate() {
        let oc = cam.eye - *c;
        let b = oc.dot(d);
        let disc = b * b - (oc.length_squared() - RADIUS * RADIUS);
        if disc > 0.0 {
            let t = -b - disc.sqrt();
            if t > 0.0 && best.is_none_or(|(bt, _)| t < bt) {
                best = Some((t, i));
            }
        }
    }
    let (t, sphere) = best?;
    let point = cam.eye + d * t;
    let normal = (point - SPHERES[sphere].0).normalize();
    let r = d - 2.0 * d.dot(normal) * normal;
    Some(Hit {
        sphere,
        normal,
        view: -d,
        dir: kiln_scene::reflection::box_projected(probe.position, probe.parallax.as_ref().unwrap(), point, r),
    })
}
