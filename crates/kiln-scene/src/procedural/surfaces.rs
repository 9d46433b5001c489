//! Textures made in code for the procedural scenes' authored surfaces (issue 27): bevelled
//! tiles' tangent-space normal map and their packed occlusion-roughness-metal map, so the demo
//! and the benchmarks show normal maps, specular and occlusion without an asset.

use crate::Image;
use glam::Vec3;

/// The height (0 groove .. 1 top) of a square tile pattern at texel-space point (x, y) of an
/// image `size` texels wide holding `tiles` x `tiles` tiles: flat tops, bevels of `bevel`
/// (a fraction of a tile) falling to the joints.
fn tile_height(x: f32, y: f32, size: u32, tiles: u32, bevel: f32) -> f32 {
    let cell = size as f32 / tiles as f32;
    let edge = |v: f32| {
        let f = (v / cell).rem_euclid(1.0);
        // Distance to the nearest joint, in tiles; the bevel's profile is a smoothstep.
        let d = f.min(1.0 - f) / bevel;
        let t = d.clamp(0.0, 1.0);
        t * t * (3.0 - 2.0 * t)
    };
    edge(x).min(edge(y))
}

/// A tangent-space normal map (glTF's convention: +X towards +u, +Y up the image, +Z out of
/// the surface; RGB = n * 0.5 + 0.5) of `tiles` x `tiles` bevelled tiles, `size` texels on a
/// side, its bevels `depth` texels deep. It repeats seamlessly (wrap mode REPEAT).
pub fn tile_normal_map(size: u32, tiles: u32, depth: f32) -> Image {
    let bevel = 0.12;
    let mut rgba8 = Vec::with_capacity((size * size * 4) as usize);
    for y in 0..size {
        for x in 0..size {
            let (fx, fy) = (x as f32 + 0.5, y as f32 + 0.5);
            let h = |dx: f32, dy: f32| depth * tile_height(fx + dx, fy + dy, size, tiles, bevel);
            // Central differences; the image's y runs down, the map's +Y up.
            let du = (h(0.5, 0.0) - h(-0.5, 0.0)) / 1.0;
            let dv_up = (h(0.0, -0.5) - h(0.0, 0.5)) / 1.0;
            let n = Vec3::new(-du, -dv_up, 1.0).normalize();
            let q = |c: f32| ((c * 0.5 + 0.5) * 255.0).round().clamp(0.0, 255.0) as u8;
            rgba8.extend_from_slice(&[q(n.x), q(n.y), q(n.z), 255]);
        }
    }
    Image { name: "procedural tile normals".into(), width: size, height: size, rgba8 }
}

/// The same tiles' packed map (glTF's ORM: R occlusion, G roughness, B metallic): joints
/// occluded to `joint_occlusion`, tops' roughness varying per tile between `roughness.0` and
/// `roughness.1` (a fixed hash of the tile, so every run makes the same bytes), metallic
/// `metallic` everywhere.
pub fn tile_orm_map(size: u32, tiles: u32, joint_occlusion: f32, roughness: (f32, f32), metallic: f32) -> Image {
    let cell = size as f32 / tiles as f32;
    let mut rgba8 = Vec::with_capacity((size * size * 4) as usize);
    for y in 0..size {
        for x in 0..size {
            let h = tile_height(x as f32 + 0.5, y as f32 + 0.5, size, tiles, 0.12);
            let (tx, ty) = ((x as f32 / cell) as u32, (y as f32 / cell) as u32);
            let hash = ((tx.wrapping_mul(73_856_093) ^ ty.wrapping_mul(19_349_663)) % 1024) as f32 / 1023.0;
            let occlusion = joint_occlusion + (1.0 - joint_occlusion) * h;
            let rough = roughness.0 + (roughness.1 - roughness.0) * hash;
            let q = |c: f32| (c * 255.0).round().clamp(0.0, 255.0) as u8;
            rgba8.extend_from_slice(&[q(occlusion), q(rough), q(metallic), 255]);
        }
    }
    Image { name: "procedural tile occlusion-roughness-metal".into(), width: size, height: size, rgba8 }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn normal(img: &Image, x: u32, y: u32) -> Vec3 {
        let p = img.pixel(x, y);
        Vec3::new(p[0] as f32, p[1] as f32, p[2] as f32) / 127.5 - Vec3::ONE
    }

    #[test]
    fn tops_face_out_and_bevels_lean_away_from_the_joints() {
        let img = tile_normal_map(64, 4, 4.0);
        // A tile's centre is flat.
        assert!(normal(&img, 8, 8).z > 0.99);
        // Just right of the joint at x = 16 the surface climbs to the right: its normal leans
        // to -u (towards the joint, away from the rising slope); just left of it to +u.
        assert!(normal(&img, 17, 8).x < -0.2, "{:?}", normal(&img, 17, 8));
        assert!(normal(&img, 14, 8).x > 0.2, "{:?}", normal(&img, 14, 8));
        // Below the joint at y = 16 (image down) the surface climbs downwards: +Y is up the
        // image, so the normal leans up (+Y).
        assert!(normal(&img, 8, 17).y > 0.2, "{:?}", normal(&img, 8, 17));
        // Every texel is a unit vector within 8-bit rounding.
        for y in 0..64 {
            for x in 0..64 {
                assert!((normal(&img, x, y).length() - 1.0).abs() < 0.02);
            }
        }
    }

    #[test]
    fn the_packed_map_darkens_joints_and_keeps_its_ranges() {
        let img = tile_orm_map(64, 4, 0.5, (0.3, 0.7), 0.0);
        assert!(img.pixel(16, 8)[0] < 160 && img.pixel(8, 8)[0] == 255);
        for p in img.rgba8.chunks_exact(4) {
            assert!((76..=179).contains(&p[1]) && p[2] == 0, "{p:?}");
        }
    }
}
