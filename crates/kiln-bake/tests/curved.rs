//! Curved meshes through the whole bake: a smooth sphere under a directional light gets few
//! charts, its texels follow the closed form (no faceting), and bilinear lookups on both sides
//! of every chart seam agree (no seam); eight subdivided spheres fit far fewer texels than
//! planar charts gave them.

use glam::{Mat4, Quat, Vec2, Vec3, Vec4};
use kiln_bake::{bake, BakeOptions, Baked, Silent};
use kiln_scene::procedural::{uv_sphere, SceneBuilder};
use kiln_scene::{LayerKind, LightKind, LightMode, Primitive, Scene};
use std::collections::HashMap;

/// The sun's direction of travel and its illuminance.
const SUN: Vec3 = Vec3::new(-0.4, -1.0, -0.6);
const LUX: f32 = 3.0;

/// `spheres` smooth spheres of radius 1 (each its own mesh) in a row, lit by the sun.
fn spheres(count: usize, rings: u32, segments: u32) -> Scene {
    let mut b = SceneBuilder::default();
    let white = b.material("white", Vec4::new(0.8, 0.8, 0.8, 1.0));
    for i in 0..count {
        let mesh = b.mesh(&format!("sphere.{i}"), vec![uv_sphere(1.0, rings, segments, Some(white))]);
        b.node(&format!("sphere.{i}"), Mat4::from_translation(Vec3::new(3.0 * i as f32, 0.0, 0.0)), Some(mesh));
    }
    b.point_light("sun", Vec3::ZERO, Vec3::ONE, LUX);
    let mut scene = b.build();
    scene.lights[0].kind = LightKind::Directional;
    scene.lights[0].mode = LightMode::Baked;
    let n = scene.nodes.iter().position(|n| n.light.is_some()).unwrap();
    let q = Quat::from_rotation_arc(Vec3::NEG_Z, SUN.normalize());
    scene.nodes[n].local = Mat4::from_quat(q);
    scene.nodes[n].trs.rotation = q;
    scene.update_world_transforms();
    scene
}

fn direct_only(tpu: f32) -> BakeOptions {
    BakeOptions { texels_per_unit: Some(tpu), bounces: 0, supersample: 2, world_map: None, ..Default::default() }
}

/// The baked layer of a node's lightmap: bilinear lookups at its TEXCOORD_1.
struct Lookup<'a> {
    texels: &'a [[f32; 3]],
    size: (u32, u32),
    scale_offset: Vec4,
}

impl Lookup<'_> {
    fn new<'a>(baked: &'a Baked, node: usize) -> Lookup<'a> {
        let out = &baked.output;
        let inst = out.instances.iter().find(|i| i.node == node).expect("the node is lightmapped");
        let layer = &out.layers.iter().find(|(k, _)| *k == LayerKind::Baked).unwrap().1[inst.page];
        Lookup { texels: layer, size: out.page_sizes[inst.page], scale_offset: inst.scale_offset }
    }

    /// E/pi (red) at TEXCOORD_1 `uv`, filtered as a GPU does (texel centres at half-integers,
    /// clamped at the page's edges).
    fn bilinear(&self, uv: Vec2) -> f32 {
        let so = self.scale_offset;
        let (w, h) = self.size;
        let t = (uv * Vec2::new(so.x, so.y) + Vec2::new(so.z, so.w)) * Vec2::new(w as f32, h as f32) - 0.5;
        let (x0, y0) = (t.x.floor(), t.y.floor());
        let (fx, fy) = (t.x - x0, t.y - y0);
        let at = |x: f32, y: f32| {
            let (x, y) = ((x as i64).clamp(0, w as i64 - 1), (y as i64).clamp(0, h as i64 - 1));
            self.texels[(y * w as i64 + x) as usize][0]
        };
        let top = at(x0, y0) * (1.0 - fx) + at(x0 + 1.0, y0) * fx;
        let bottom = at(x0, y0 + 1.0) * (1.0 - fx) + at(x0 + 1.0, y0 + 1.0) * fx;
        top * (1.0 - fy) + bottom * fy
    }
}

/// The closed form: E/pi of a unit sphere's point `p` (its own normal) under the sun.
fn closed_form(p: Vec3) -> f32 {
    LUX * p.normalize().dot(-SUN.normalize()).max(0.0) / std::f32::consts::PI
}

/// Chart seams: every edge whose two triangles give its ends different TEXCOORD_1, as
/// (position, uv on one side, uv on the other) for both ends.
fn seams(p: &Primitive) -> Vec<[(Vec3, Vec2, Vec2); 2]> {
    let uv = p.uv1.as_ref().unwrap();
    let key = |i: u32| p.positions[i as usize].to_array().map(f32::to_bits);
    let mut sides: HashMap<_, Vec<[u32; 2]>> = HashMap::new();
    for t in p.indices.chunks_exact(3) {
        for (a, b) in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])] {
            let (a, b) = if key(a) <= key(b) { (a, b) } else { (b, a) };
            if key(a) != key(b) {
                sides.entry((key(a), key(b))).or_default().push([a, b]);
            }
        }
    }
    let mut out: Vec<_> = sides
        .values()
        .filter(|s| s.len() == 2 && (uv[s[0][0] as usize] != uv[s[1][0] as usize] || uv[s[0][1] as usize] != uv[s[1][1] as usize]))
        .map(|s| [0, 1].map(|k| (p.positions[s[0][k] as usize], uv[s[0][k] as usize], uv[s[1][k] as usize])))
        .collect();
    out.sort_by(|a, b| a[0].0.to_array().partial_cmp(&b[0].0.to_array()).unwrap());
    out
}

#[test]
fn a_sunlit_sphere_has_no_seams_and_no_facets() {
    let scene = spheres(1, 16, 32);
    let baked = bake(&scene, &direct_only(32.0), &Silent).unwrap();
    let node = scene.nodes.iter().position(|n| n.mesh.is_some()).unwrap();
    let lookup = Lookup::new(&baked, node);
    let prim = &baked.output.primitives[&(0, 0)];
    let seams = seams(prim);
    assert!(seams.len() > 20, "{} seam edges", seams.len());
    let peak = LUX / std::f32::consts::PI;
    let (mut checked, mut worst, mut worst_at) = (0, 0.0f32, Vec3::ZERO);
    let mut facet_error = (0.0f64, 0usize);
    for [(pa, a0, b0), (pb, a1, b1)] in &seams {
        for t in [0.1f32, 0.3, 0.5, 0.7, 0.9] {
            let p = pa.lerp(*pb, t);
            let want = closed_form(p);
            // Away from the terminator, where the faceted sphere shadows its smooth normals.
            if want < 0.2 * peak {
                continue;
            }
            let (x, y) = (lookup.bilinear(a0.lerp(*a1, t)), lookup.bilinear(b0.lerp(*b1, t)));
            let diff = (x - y).abs() / x.max(y);
            if diff > worst {
                (worst, worst_at) = (diff, p);
            }
            facet_error.0 += f64::from(((x + y) * 0.5 - want).abs() / want);
            facet_error.1 += 1;
            checked += 1;
        }
    }
    let facet_error = facet_error.0 / facet_error.1 as f64;
    // Away from the seams too: every triangle's centre against the closed form.
    let uv = prim.uv1.as_ref().unwrap();
    let (mut sum, mut lit) = (0.0f64, 0);
    for t in prim.indices.chunks_exact(3) {
        let centre = |f: &dyn Fn(usize) -> Vec3| (f(t[0] as usize) + f(t[1] as usize) + f(t[2] as usize)) / 3.0;
        let p = centre(&|i| prim.positions[i]);
        let want = closed_form(p);
        if want >= 0.2 * peak {
            let at = centre(&|i| uv[i].extend(0.0)).truncate();
            sum += f64::from((lookup.bilinear(at) - want).abs() / want);
            lit += 1;
        }
    }
    let centre_error = sum / lit as f64;
    assert!(centre_error < 0.02, "triangle centres off the closed form by {:.1}% on average", 100.0 * centre_error);
    println!(
        "{} seam edges, {checked} points: worst difference across a seam {:.2}% at {worst_at}; mean error against the closed form {:.2}% there, {:.2}% at triangle centres",
        seams.len(),
        100.0 * worst,
        100.0 * facet_error,
        100.0 * centre_error
    );
    assert!(checked > 100, "{checked} seam points checked");
    assert!(worst < 0.03, "bilinear lookups across a seam differ by {:.1}% at {worst_at}", 100.0 * worst);
    assert!(facet_error < 0.02, "seam points off the closed form by {:.1}% on average", 100.0 * facet_error);
}

#[test]
fn eight_subdivided_spheres_share_one_page() {
    // 8 x 6,272 triangles at the automatic density (262,144 texels of surface). Planar charts
    // (one padded chart per quad, each mesh rounded up to 512 x 512) took 2 pages of
    // 1024 x 1024: 12.5% of the texels were surface. Curved charts take 234 x 260 per
    // mesh, 54% surface, and one page.
    let scene = spheres(8, 50, 64);
    assert_eq!(scene.triangle_count(), 8 * 6272);
    let o = BakeOptions { texels_per_unit: None, area_samples: 1, supersample: 1, ..direct_only(1.0) };
    let baked = bake(&scene, &o, &Silent).unwrap();
    let pages = &baked.output.page_sizes;
    let page_area: f64 = pages.iter().map(|&(w, h)| f64::from(w) * f64::from(h)).sum();
    let layout_area: f64 = baked
        .output
        .instances
        .iter()
        .map(|i| f64::from(i.scale_offset.x * pages[i.page].0 as f32) * f64::from(i.scale_offset.y * pages[i.page].1 as f32))
        .sum();
    let surface = surface_texels(&scene, &baked);
    println!(
        "{} page(s) {pages:?}; surface {surface:.0} texels: {:.1}% of the layouts, {:.1}% of the pages",
        pages.len(),
        100.0 * surface / layout_area,
        100.0 * surface / page_area
    );
    assert_eq!(pages.len(), 1, "{pages:?}");
    assert!(surface / layout_area > 0.5, "{:.1}% of the layouts is surface", 100.0 * surface / layout_area);
    assert!(surface / page_area > 0.24, "{:.1}% of the page is surface", 100.0 * surface / page_area);
}

/// The texel area the lightmapped surfaces cover, over every instance.
fn surface_texels(scene: &Scene, baked: &Baked) -> f64 {
    let out = &baked.output;
    let mut sum = 0.0;
    for inst in &out.instances {
        let (w, h) = out.page_sizes[inst.page];
        let scale = Vec2::new(inst.scale_offset.x * w as f32, inst.scale_offset.y * h as f32);
        let mesh = scene.nodes[inst.node].mesh.unwrap();
        for p in out.primitives.range((mesh, 0)..(mesh + 1, 0)).map(|(_, p)| p) {
            let uv = p.uv1.as_ref().unwrap();
            for t in p.indices.chunks_exact(3) {
                let [a, b, c] = [0, 1, 2].map(|k| uv[t[k] as usize] * scale);
                sum += f64::from((b - a).perp_dot(c - a).abs() * 0.5);
            }
        }
    }
    sum
}
