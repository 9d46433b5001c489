//! Unit tests of the lightmap layouts: planar and curved charts, kept and refused TEXCOORD_1.

use super::*;
use crate::texel::{texel_space, UvTriangle};
use glam::Vec3;
use kiln_scene::procedural::{box_primitive, plane_primitive, skinned_tube, torus, uv_sphere};
use std::collections::HashMap;

/// Charts of a generated layout: triangles joined through vertices with the same position
/// and the same UV (every chart has vertices of its own, and charts lie apart in UV, so
/// these are exactly the charts).
fn chart_ids(layout: &Layout) -> Vec<usize> {
    let p = &layout.primitive;
    let uv = p.uv1.as_ref().unwrap();
    let mut same: HashMap<([u32; 3], [u32; 2]), usize> = HashMap::new();
    let class: Vec<usize> = (0..p.positions.len())
        .map(|i| {
            let next = same.len();
            *same.entry((p.positions[i].to_array().map(f32::to_bits), uv[i].to_array().map(f32::to_bits))).or_insert(next)
        })
        .collect();
    let indices: Vec<u32> = p.indices.iter().map(|&i| class[i as usize] as u32).collect();
    let mut parent: Vec<usize> = (0..same.len()).collect();
    fn find(parent: &mut [usize], mut i: usize) -> usize {
        while parent[i] != i {
            parent[i] = parent[parent[i]];
            i = parent[i];
        }
        i
    }
    for t in indices.chunks_exact(3) {
        for k in 1..3 {
            let (a, b) = (find(&mut parent, t[0] as usize), find(&mut parent, t[k] as usize));
            parent[a.max(b)] = a.min(b);
        }
    }
    indices.chunks_exact(3).map(|t| find(&mut parent, t[0] as usize)).collect()
}

/// Conservatively rasterizes every chart and checks that no texel is touched by two, that
/// texels of different charts have at least `gap` empty texels between them and that
/// `border` texels along the layout's edges are empty. Returns the number of charts.
fn check_charts_apart(layout: &Layout, gap: u32, border: u32) -> usize {
    let charts = chart_ids(layout);
    let (w, h) = (layout.width as i64, layout.height as i64);
    let p = &layout.primitive;
    let uv = p.uv1.as_ref().unwrap();
    let mut touched = vec![std::collections::BTreeSet::new(); (w * h) as usize];
    for (t, &chart) in charts.iter().enumerate() {
        let corners = corners(&p.indices, t).map(|i| texel_space(uv[i], layout.width, layout.height));
        let Some(tri) = UvTriangle::new(corners) else { continue };
        for (x, y) in tri.touched_texels(layout.width, layout.height) {
            touched[(i64::from(y) * w + i64::from(x)) as usize].insert(chart);
        }
    }
    let owner: Vec<Option<usize>> = touched
        .into_iter()
        .enumerate()
        .map(|(i, ids)| {
            assert!(ids.len() <= 1, "texel ({}, {}) is touched by charts {ids:?}", i as i64 % w, i as i64 / w);
            ids.first().copied()
        })
        .collect();
    let r = i64::from(gap);
    for y in 0..h {
        for x in 0..w {
            let Some(c) = owner[(y * w + x) as usize] else { continue };
            for yy in (y - r).max(0)..=(y + r).min(h - 1) {
                for xx in (x - r).max(0)..=(x + r).min(w - 1) {
                    if let Some(d) = owner[(yy * w + xx) as usize] {
                        assert_eq!(c, d, "charts {c} at ({x}, {y}) and {d} at ({xx}, {yy}) are closer than {gap} texels");
                    }
                }
            }
        }
    }
    let r = i64::from(border);
    for (i, o) in owner.iter().enumerate() {
        if o.is_some() {
            let (x, y) = (i as i64 % w, i as i64 / w);
            assert!(x >= r && y >= r && x < w - r && y < h - r, "texel ({x}, {y}) is inside the border padding");
        }
    }
    charts.iter().collect::<std::collections::BTreeSet<_>>().len()
}

/// Every triangle's texel-space area over its surface area, which is tpu^2 when nothing stretches.
fn area_ratios(layout: &Layout) -> Vec<f64> {
    let p = &layout.primitive;
    (0..p.triangle_count())
        .filter(|&t| surface_area(p, t) > 1e-9)
        .map(|t| uv_area(p.uv1.as_ref().unwrap(), &p.indices, t) * f64::from(layout.width) * f64::from(layout.height) / surface_area(p, t))
        .collect()
}

/// Area stretch of a layout: every triangle's texel area over its surface area, divided by
/// that ratio over the whole mesh, folded so that shrinking counts like growing
/// (`max(r, 1/r)`). Returns its area-weighted mean, its worst, and the mesh's texels per
/// unit squared.
fn stretch(layout: &Layout) -> (f64, f64, f64) {
    let p = &layout.primitive;
    let tris: Vec<(f64, f64)> = (0..p.triangle_count())
        .map(|t| {
            let texels = uv_area(p.uv1.as_ref().unwrap(), &p.indices, t) * f64::from(layout.width) * f64::from(layout.height);
            (surface_area(p, t), texels)
        })
        .collect();
    let (area, texels) = tris.iter().fold((0.0, 0.0), |(a, b), (c, d)| (a + c, b + d));
    let density = texels / area;
    let (mut mean, mut worst) = (0.0, 1.0f64);
    for &(a, t) in tris.iter().filter(|(a, _)| *a > 1e-9 * area) {
        let r = t / a / density;
        let s = r.max(1.0 / r);
        mean += s * a / area;
        worst = worst.max(s);
    }
    (mean, worst, density)
}

/// The fraction of the layout's texels that the charts' surface covers.
fn utilisation(layout: &Layout) -> f64 {
    let p = &layout.primitive;
    (0..p.triangle_count()).map(|t| uv_area(p.uv1.as_ref().unwrap(), &p.indices, t)).sum()
}

/// Same triangles, same corners, same attributes in the same order.
fn check_attributes_kept(input: &Primitive, out: &Primitive) {
    assert_eq!(input.indices.len(), out.indices.len());
    for (&i, &o) in input.indices.iter().zip(&out.indices) {
        let (i, o) = (i as usize, o as usize);
        assert_eq!(input.positions[i], out.positions[o]);
        assert_eq!(input.normals[i], out.normals[o]);
        if let Some(uv0) = &input.uv0 {
            assert_eq!(uv0[i], out.uv0.as_ref().unwrap()[o]);
        }
        if let Some(inf) = &input.influences {
            let oi = out.influences.as_ref().unwrap();
            assert_eq!(&inf.weights[i * 8..i * 8 + 8], &oi.weights[o * 8..o * 8 + 8]);
            assert_eq!(&inf.joints[i * 8..i * 8 + 8], &oi.joints[o * 8..o * 8 + 8]);
        }
    }
    assert_eq!(out.uv1.as_ref().unwrap().len(), out.positions.len());
}

#[test]
fn plane_layout_matches_density() {
    // A 2 m plane at 8 texels per unit: 16 texels of surface, +1 for the half-texel
    // inset, + padding on both sides. One planar chart.
    let p = plane_primitive(2.0, 4, None);
    let layout = lightmap_layout(&p, 8.0, 2, 1024);
    assert!(layout.generated);
    assert_eq!((layout.width, layout.height), (16 + 1 + 4, 16 + 1 + 4));
    assert_eq!(check_charts_apart(&layout, 2, 2), 1);
    for r in area_ratios(&layout) {
        assert!((r / 64.0 - 1.0).abs() < 1e-4, "ratio {r}");
    }
    uv1_usable(&layout.primitive, layout.width, layout.height).unwrap();
    check_attributes_kept(&p, &layout.primitive);
    // One chart: its shared vertices are not duplicated.
    assert_eq!(layout.primitive.positions.len(), p.positions.len());
}

#[test]
fn box_charts_do_not_overlap_and_keep_padding() {
    let p = box_primitive(Vec3::new(1.0, 0.5, 0.25), None);
    for padding in [0, 1, 3] {
        let layout = lightmap_layout(&p, 16.0, padding, 1024);
        assert!(layout.generated);
        assert_eq!(check_charts_apart(&layout, padding, padding), 6);
        // In fact 2 * padding apart: every packed rectangle has its own padding.
        assert_eq!(check_charts_apart(&layout, 2 * padding, padding), 6);
        uv1_usable(&layout.primitive, layout.width, layout.height).unwrap();
        check_attributes_kept(&p, &layout.primitive);
        assert!(layout.width <= 1024 && layout.height <= 1024);
    }
}

#[test]
fn generated_charts_are_isometric() {
    for (p, tpu) in [
        (box_primitive(Vec3::new(1.0, 0.5, 0.25), None), 16.0f32),
        (plane_primitive(3.0, 3, None), 5.0),
        (skinned_tube(2, 5, 7, 2).meshes[0].primitives[0].clone(), 40.0),
    ] {
        let layout = lightmap_layout(&p, tpu, 2, 4096);
        let want = f64::from(tpu * tpu);
        for r in area_ratios(&layout) {
            assert!((r / want - 1.0).abs() < 1e-3, "texel area / surface area {r}, want {want}");
        }
    }
}

#[test]
fn rotated_chart_is_turned_to_its_smallest_box() {
    // A 1 x 1 square rotated 30 degrees in its plane: the chart must come back axis-aligned.
    let mut p = plane_primitive(1.0, 1, None);
    let rot = glam::Quat::from_rotation_y(std::f32::consts::FRAC_PI_6);
    for v in &mut p.positions {
        *v = rot * *v;
    }
    let layout = lightmap_layout(&p, 10.0, 1, 256);
    // Axis-aligned: 10 texels (+1 inset, +1 for rounding noise) + padding; turned 30
    // degrees it would need 13.7.
    assert!(layout.width <= 14 && layout.height <= 14, "{}x{}", layout.width, layout.height);
}

#[test]
fn overlapping_uv1_is_regenerated() {
    // Every quad of the plane maps onto the whole unit square: they all overlap.
    let mut p = plane_primitive(2.0, 2, None);
    p.uv1 = p.uv0.clone();
    let err = uv1_usable(&p, 16, 16).unwrap_err().to_string();
    assert!(err.contains("overlap"), "{err}");
    let layout = lightmap_layout(&p, 8.0, 2, 1024);
    assert!(layout.generated);
    assert_ne!(layout.primitive.uv1, p.uv1);
    uv1_usable(&layout.primitive, layout.width, layout.height).unwrap();
    check_attributes_kept(&p, &layout.primitive);
    check_charts_apart(&layout, 2, 2);
}

#[test]
fn good_uv1_is_kept() {
    // One quad over the unit square: 4 m^2 at 8 texels per unit -> a 16 x 16 square.
    let mut p = plane_primitive(2.0, 1, None);
    p.uv1 = p.uv0.clone();
    uv1_usable(&p, 16, 16).unwrap();
    let layout = lightmap_layout(&p, 8.0, 2, 1024);
    assert!(!layout.generated);
    assert_eq!((layout.width, layout.height), (16, 16));
    assert_eq!(layout.primitive.uv1, p.uv1);
    assert_eq!(layout.primitive.indices, p.indices);
    // Clamped to [4, max_size].
    assert_eq!(lightmap_layout(&p, 0.5, 2, 1024).width, 4);
    assert_eq!(lightmap_layout(&p, 100.0, 2, 64).width, 64);

    // A generated layout is itself good: fed back at the same density it is kept.
    let boxed = lightmap_layout(&box_primitive(Vec3::splat(0.5), None), 16.0, 2, 1024);
    let again = lightmap_layout(&boxed.primitive, 16.0, 2, 1024);
    assert!(!again.generated);
    assert_eq!(again.primitive.uv1, boxed.primitive.uv1);
}

#[test]
fn bad_uv1_is_rejected() {
    let mut p = plane_primitive(2.0, 1, None);
    p.uv1 = Some(p.uv0.as_ref().unwrap().iter().map(|t| *t * 1.5).collect());
    assert!(uv1_usable(&p, 16, 16).unwrap_err().to_string().contains("outside"));
    // All corners on one line: collapsed.
    p.uv1 = Some(p.uv0.as_ref().unwrap().iter().map(|t| Vec2::new(t.x, 0.5)).collect());
    assert!(uv1_usable(&p, 16, 16).is_err());
    p.uv1 = Some(vec![Vec2::ZERO; 3]);
    assert!(uv1_usable(&p, 16, 16).unwrap_err().to_string().contains("entries"));
    p.uv1 = None;
    assert!(uv1_usable(&p, 16, 16).is_err());
    assert!(lightmap_layout(&p, 8.0, 1, 64).generated);
}

#[test]
fn shared_edges_and_vertices_are_not_overlaps() {
    // A fan of 8 triangles around a centre that sits exactly on a texel centre, with
    // edges running through texel centres (all exact in binary at 8 x 8).
    let c = Vec2::new(4.5, 4.5);
    let mut p = Primitive::default();
    let mut uv = vec![c];
    p.positions.push(Vec3::new(c.x, 0.0, c.y));
    for k in 0..8 {
        let a = k as f32 * std::f32::consts::FRAC_PI_4;
        let q = c + Vec2::new(a.cos(), a.sin()).round() * 3.0;
        uv.push(q);
        p.positions.push(Vec3::new(q.x, 0.0, q.y));
    }
    for k in 0..8u32 {
        p.indices.extend_from_slice(&[0, 1 + k, 1 + (k + 1) % 8]);
    }
    p.normals = vec![Vec3::Y; p.positions.len()];
    p.uv1 = Some(uv.iter().map(|q| *q / 8.0).collect());
    uv1_usable(&p, 8, 8).unwrap();
    // The same fan with one triangle doubled does overlap.
    p.indices.extend_from_slice(&[0, 1, 2]);
    assert!(uv1_usable(&p, 8, 8).unwrap_err().to_string().contains("overlap"));
}

#[test]
fn duplicated_faces_get_charts_of_their_own() {
    let mut p = plane_primitive(2.0, 2, None);
    let dup = p.indices[..6].to_vec();
    p.indices.extend_from_slice(&dup);
    let layout = lightmap_layout(&p, 8.0, 2, 1024);
    uv1_usable(&layout.primitive, layout.width, layout.height).unwrap();
    check_attributes_kept(&p, &layout.primitive);
    // The plane's chart plus the two copies, each moved out on its own.
    assert_eq!(check_charts_apart(&layout, 2, 2), 3);
}

#[test]
fn humanoid_layout_is_valid() {
    let p = kiln_scene::procedural::humanoid(glam::Vec4::ONE).meshes[0].primitives[0].clone();
    let layout = lightmap_layout(&p, 64.0, 2, 2048);
    assert!(layout.generated);
    let charts = check_charts_apart(&layout, 2, 2);
    assert!(charts > 15 && charts <= p.triangle_count(), "{charts} charts");
    uv1_usable(&layout.primitive, layout.width, layout.height).unwrap();
    check_attributes_kept(&p, &layout.primitive);
    // Its limbs are smooth capsules: curved charts, close to the asked density.
    let (mean, worst, density) = stretch(&layout);
    assert!(mean < 1.1 && worst < 2.0, "area stretch: mean {mean}, worst {worst}");
    assert!((density / (64.0 * 64.0) - 1.0).abs() < 0.05, "{density} texels per unit^2");
}

#[test]
fn shrinks_to_fit_max_size() {
    // 100 m at 8 texels per unit would be 800 texels; 64 is all there is.
    let p = plane_primitive(100.0, 10, None);
    let layout = lightmap_layout(&p, 8.0, 2, 64);
    assert!(layout.width <= 64 && layout.height <= 64, "{}x{}", layout.width, layout.height);
    assert!(layout.width >= 40, "shrunk far more than needed: {}", layout.width);
    uv1_usable(&layout.primitive, layout.width, layout.height).unwrap();
    // Many charts (a box at a high density) with a non-power-of-two limit.
    let layout = lightmap_layout(&box_primitive(Vec3::splat(1.0), None), 100.0, 2, 100);
    assert!(layout.width <= 100 && layout.height <= 100);
    check_charts_apart(&layout, 2, 2);
}

#[test]
fn curved_skinned_mesh_gets_many_separate_charts() {
    let p = skinned_tube(3, 6, 8, 3).meshes[0].primitives[0].clone();
    let layout = lightmap_layout(&p, 32.0, 2, 1024);
    assert!(layout.generated);
    // Each of the 8 sides is one flat strip of quads: one chart per side.
    assert_eq!(check_charts_apart(&layout, 2, 2), 8);
    uv1_usable(&layout.primitive, layout.width, layout.height).unwrap();
    check_attributes_kept(&p, &layout.primitive);
}

#[test]
fn empty_primitive_gives_an_empty_layout() {
    let layout = lightmap_layout(&Primitive::default(), 8.0, 2, 1024);
    assert!(layout.generated && layout.primitive.indices.is_empty());
    assert_eq!((layout.width, layout.height), (4, 4));
}

/// Checks a curved mesh's layout: generated, valid, apart, within `max_charts` charts, at
/// least `min_use` of its texels used and the stretch bounded; prints the figures.
fn check_curved(name: &str, p: &Primitive, tpu: f32, max_charts: usize, min_use: f64) -> Layout {
    let layout = lightmap_layout(p, tpu, 2, 4096);
    assert!(layout.generated);
    uv1_usable(&layout.primitive, layout.width, layout.height).unwrap();
    check_attributes_kept(p, &layout.primitive);
    let charts = check_charts_apart(&layout, 3, 2);
    let used = utilisation(&layout);
    let (mean, worst, density) = stretch(&layout);
    println!(
        "{name}: {} triangles, {charts} charts, {}x{}, {:.1}% used, stretch mean {mean:.3} worst {worst:.3}, {:.3} of the asked density",
        p.triangle_count(),
        layout.width,
        layout.height,
        100.0 * used,
        density / f64::from(tpu * tpu)
    );
    assert!(charts <= max_charts, "{name}: {charts} charts");
    assert!(used >= min_use, "{name}: {:.1}% of the layout used", 100.0 * used);
    assert!(mean < 1.1 && worst < 1.5, "{name}: area stretch mean {mean}, worst {worst}");
    assert!((density / f64::from(tpu * tpu) - 1.0).abs() < 0.05, "{name}: {density} texels per unit^2");
    layout
}

#[test]
fn uv_sphere_unwraps_into_few_charts() {
    // Planar charts made this 512 charts in 256x249 texels, 20% used.
    check_curved("sphere", &uv_sphere(1.0, 16, 32, None), 32.0, 8, 0.5);
}

#[test]
fn torus_unwraps_into_few_charts() {
    // Planar charts made this 1152 charts in 512x184 texels, 15% used.
    check_curved("torus", &torus(1.0, 0.35, 48, 24, None), 32.0, 12, 0.45);
}

#[test]
fn flat_faced_meshes_keep_planar_charts() {
    let tube = skinned_tube(3, 6, 8, 3).meshes[0].primitives[0].clone();
    for p in [box_primitive(Vec3::ONE, None), plane_primitive(2.0, 4, None), tube] {
        assert!(!super::curved::is_curved(&p));
    }
    assert!(super::curved::is_curved(&uv_sphere(1.0, 8, 16, None)));
}

#[test]
fn curved_layouts_are_deterministic() {
    let p = uv_sphere(1.0, 24, 48, None);
    let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap().install(|| lightmap_layout(&p, 40.0, 2, 1024));
    let three = rayon::ThreadPoolBuilder::new().num_threads(3).build().unwrap().install(|| lightmap_layout(&p, 40.0, 2, 1024));
    assert_eq!((one.width, one.height), (three.width, three.height));
    assert_eq!(one.primitive.indices, three.primitive.indices);
    let bits = |l: &Layout| l.primitive.uv1.as_ref().unwrap().iter().map(|t| t.to_array().map(f32::to_bits)).collect::<Vec<_>>();
    assert_eq!(bits(&one), bits(&three));
}

#[test]
fn curved_layout_shrinks_to_fit_max_size() {
    let p = uv_sphere(10.0, 16, 32, None);
    // 10 m at 32 texels per unit would be thousands of texels a side.
    let layout = lightmap_layout(&p, 32.0, 2, 256);
    assert!(layout.width <= 256 && layout.height <= 256, "{}x{}", layout.width, layout.height);
    assert!(layout.width.max(layout.height) >= 200, "shrunk far more than needed: {}x{}", layout.width, layout.height);
    uv1_usable(&layout.primitive, layout.width, layout.height).unwrap();
    assert!(check_charts_apart(&layout, 3, 2) <= 12);
}
