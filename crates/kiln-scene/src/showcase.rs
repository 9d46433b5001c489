//! Scenes made in code to show what kiln draws: the demo's courtyard with surfaces as authored
//! files have them. Built on [`crate::procedural`]'s parts (which know nothing of this module).

use crate::procedural::{self, box_primitive, tile_normal_map, tile_orm_map, uv_sphere, SceneBuilder};
use crate::Scene;
use glam::{Mat4, Vec3, Vec4};

/// The demo's courtyard ([`procedural::courtyard`]) with surfaces as authored files have them
/// (issue 27): a brushed-metal chest of normal-mapped panels with a packed
/// occlusion-roughness-metal map, and a polished metal sphere on a plinth
/// where the camera sees them, so the demo shows normal maps under baked light, specular and,
/// where the bake captures a reflection probe, the courtyard mirrored.
pub fn authored_courtyard() -> Scene {
    let mut b = SceneBuilder::from_scene(procedural::courtyard());
    // The chest's panels: the tile maps once over each box face (their UVs run 0..1 per face),
    // joints darkened. The chest is dynamic, lit per pixel (its mixed lights by the light model,
    // the rest from the probes), where its normal map always shows: on lightmapped statics the
    // courtyard's four mixed lights' layers leave no texture unit of GLES2's eight for the
    // direction page and the normal map in the base pass (`units::directional_fits`), and a
    // walker's shadow on a normal-mapped static shows the joints brighter than around it (the
    // take-out and the base pass turn the mixed lights' layers differently there; not found yet).
    let panels_normal = b.texture(tile_normal_map(512, 4, 8.0), 1.0);
    let panels_orm = b.texture(tile_orm_map(512, 4, 0.5, (0.3, 0.55), 1.0), 1.0);
    let plinth_stone = b.material("plinth", Vec4::new(0.5, 0.5, 0.52, 1.0));
    b.material_mut(plinth_stone).roughness = 0.6;
    let chrome = b.material("polished metal", Vec4::new(0.95, 0.93, 0.88, 1.0));
    let m = b.material_mut(chrome);
    (m.metallic, m.roughness) = (1.0, 0.08);
    let brushed = b.material("brushed metal", Vec4::new(0.75, 0.6, 0.45, 1.0));
    let m = b.material_mut(brushed);
    (m.metallic, m.roughness) = (0.9, 1.0);
    m.normal_texture = Some(panels_normal);
    m.metallic_roughness_texture = Some(panels_orm);
    m.occlusion_texture = Some(panels_orm);
    let plinth = b.mesh("plinth", vec![box_primitive(Vec3::new(0.35, 0.25, 0.35), Some(plinth_stone))]);
    b.node("plinth", Mat4::from_translation(Vec3::new(2.6, 0.25, -0.6)), Some(plinth));
    let sphere = b.mesh("metal-sphere", vec![uv_sphere(0.32, 32, 64, Some(chrome))]);
    b.node("metal-sphere", Mat4::from_translation(Vec3::new(2.6, 0.82, -0.6)), Some(sphere));
    let chest = b.mesh("metal-chest", vec![box_primitive(Vec3::new(0.45, 0.3, 0.3), Some(brushed))]);
    let chest = b.node("metal-chest", Mat4::from_translation(Vec3::new(0.9, 0.3, 2.7)) * Mat4::from_rotation_y(-0.5), Some(chest));
    let mut scene = b.build();
    scene.nodes[chest].marked_dynamic = true;
    scene
}
