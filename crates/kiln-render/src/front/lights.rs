//! The frame's lights in world space: what each shader needs of it, how far it reaches, and
//! the screen rectangle it can touch.

use crate::settings::FrameSettings;
use glam::{Vec3, Vec4};
use kiln_gl::Rect;
use kiln_scene::{LightKind, LightMode, Scene, SpotFalloff};
use kiln_shadow::{light_cutoff_distance, light_scissor, Sphere};

/// A light of the frame, in world space.
#[derive(Clone, Debug)]
pub struct FrameLight {
    /// How it was baked (a baked file's lights take their light from its layers).
    pub mode: LightMode,
    /// Position with w = 1, or the direction towards a directional light with w = 0.
    pub world: Vec4,
    /// Its 16 packed floats for `shaders/lights.glsl`.
    pub packed: [f32; 16],
    /// Its colour (not times intensity): the shadow-volume view tints with it.
    pub color: Vec3,
    /// The sphere beyond which it adds less than half an 8-bit step (infinite: directional).
    pub reach: f32,
    /// Its screen bounds, `None` when entirely off screen.
    pub scissor: Option<Rect>,
}

impl FrameLight {
    /// Can a caster with these bounds shadow anything this light reaches?
    pub fn reaches(&self, caster: &Sphere) -> bool {
        kiln_shadow::frame::VolumeLight { world: self.world, reach: self.reach }.reaches(caster)
    }
}

/// The scene's lights in `--light N` order, with their reach and screen scissor. A baked
/// file's recorded light modes win over the lights' own (`--light-mode` may have overridden
/// them at bake time); the shadow-mask view shows a light's shadow however faint the light is
/// there, so it takes every light at infinite reach over the whole screen.
pub fn frame_lights(scene: &Scene, frame: &FrameSettings) -> Vec<FrameLight> {
    let aspect = frame.width as f32 / frame.height as f32;
    let view_proj = frame.camera.projection.matrix(aspect) * frame.camera.view;
    // Half an 8-bit step of outgoing radiance at the chosen exposure, as irradiance.
    let threshold = 0.5 / 255.0 * std::f32::consts::PI / 2f32.powf(frame.exposure_ev);
    let baked_modes = scene.baked.as_ref().map(|b| &b.light_modes);
    let full_screen = Rect { x: 0, y: 0, width: frame.width as i32, height: frame.height as i32 };
    scene
        .light_instances()
        .iter()
        .enumerate()
        .map(|(i, li)| {
            let l = &scene.lights[li.light];
            let to_light = -li.direction;
            let c = l.color * l.intensity;
            let (world, mut reach) = match l.kind {
                LightKind::Directional => (to_light.extend(0.0), f32::INFINITY),
                _ => (li.position.extend(1.0), light_cutoff_distance(c.max_element(), l.range, l.attenuation, threshold)),
            };
            let (cos_outer, cos_inner) = match l.kind {
                LightKind::Spot { inner_cone, outer_cone } => spot_edges(l.spot_falloff, inner_cone, outer_cone),
                _ => (-2.0, 1.0),
            };
            let [kc, kl, kq] = l.attenuation.unwrap_or([0.0; 3]);
            let p = if world.w == 0.0 { to_light } else { li.position };
            #[rustfmt::skip]
            let packed = [
                p.x, p.y, p.z, world.w,
                c.x, c.y, c.z, l.range.unwrap_or(0.0),
                to_light.x, to_light.y, to_light.z, cos_outer,
                kc, kl, kq, cos_inner,
            ];
            let mut scissor = light_scissor(&view_proj, &frame.camera.view, li.position, reach, frame.width, frame.height).map(to_rect);
            if frame.view == crate::View::ShadowMask {
                reach = f32::INFINITY;
                scissor = Some(full_screen);
            }
            let mode = baked_modes.and_then(|m| m.get(i).copied()).unwrap_or(l.mode);
            FrameLight { mode, world, packed, color: l.color, reach, scissor }
        })
        .collect()
}

/// A spot's two edges as lights.glsl reads them: cos(outer cone), and the inner edge of the
/// smooth step. glTF's cone steps up to cos(inner cone). Blender's (what its files mean, and
/// what kiln-bake's `spot_cone` bakes) steps over its blend (1 - inner / outer) of the way
/// from cos(outer) to 1 and is also times the cosine to the axis; that is said by the inner
/// edge plus 4 (edges lie in [-1, 1], so the shader tells the two apart by att.w > 2).
fn spot_edges(falloff: SpotFalloff, inner_cone: f32, outer_cone: f32) -> (f32, f32) {
    let e0 = outer_cone.cos();
    match falloff {
        SpotFalloff::Gltf => (e0, inner_cone.cos()),
        SpotFalloff::Blender => {
            let blend = if outer_cone > 0.0 { (1.0 - inner_cone / outer_cone).clamp(0.0, 1.0) } else { 0.0 };
            (e0, e0 + blend * (1.0 - e0) + BLENDER_SPOT)
        }
    }
}

/// What [`spot_edges`] adds to a Blender spot's inner edge (lights.glsl takes it off).
const BLENDER_SPOT: f32 = 4.0;

/// kiln-shadow's rectangle as a GL state rectangle.
pub fn to_rect(r: kiln_shadow::ScissorRect) -> Rect {
    Rect { x: r.x, y: r.y, width: r.width, height: r.height }
}

/// A GL state rectangle as kiln-shadow's.
pub fn to_scissor(r: Rect) -> kiln_shadow::ScissorRect {
    kiln_shadow::ScissorRect { x: r.x, y: r.y, width: r.width, height: r.height }
}
