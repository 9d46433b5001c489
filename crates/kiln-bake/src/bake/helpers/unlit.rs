//! KHR_materials_unlit in the bake. An unlit surface shows its base colour whatever lights
//! it, as Cycles' emission shader does (Blender's importer builds unlit materials from one),
//! so the bake treats it as that: it glows with its base colour factor times its base colour
//! texture (not its vertex colours, which emitters do not read), in the file's own units; it
//! reflects no light, and still blocks light, casting shadows. The renderer draws it unlit, so its own lightmap texels are never shown.

use glam::Vec4;
use kiln_scene::Scene;

/// `scene` with each unlit material turned into an emitter that reflects nothing, or `None`
/// when it has no unlit material (the scene is then baked as it is, uncopied).
pub(crate) fn as_emitters(scene: &Scene) -> Option<Scene> {
    if !scene.materials.iter().any(|m| m.unlit) {
        return None;
    }
    let mut s = scene.clone();
    for m in s.materials.iter_mut().filter(|m| m.unlit) {
        m.emissive = m.base_color.truncate();
        m.emissive_texture = m.base_color_texture;
        // Black but for alpha, which alpha-masked cut-outs still read.
        m.base_color = Vec4::new(0.0, 0.0, 0.0, m.base_color.w);
    }
    Some(s)
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;
    use kiln_scene::Material;

    #[test]
    fn unlit_materials_glow_with_their_base_colour_and_reflect_nothing() {
        let mut scene = Scene::default();
        assert!(as_emitters(&scene).is_none(), "no unlit material: no copy");
        let base = Vec4::new(0.9, 0.3, 0.1, 0.5);
        scene.materials.push(Material { base_color: base, unlit: true, emissive: Vec3::ONE, ..Default::default() });
        scene.materials.push(Material { base_color: base, ..Default::default() });
        let s = as_emitters(&scene).unwrap();
        assert_eq!(s.materials[0].emissive, base.truncate());
        assert_eq!(s.materials[0].base_color, Vec4::new(0.0, 0.0, 0.0, 0.5));
        assert_eq!(s.materials[1], scene.materials[1], "lit materials are left as they are");
    }
}
