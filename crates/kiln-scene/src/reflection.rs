//! Reflection probes (`KILN_reflection_probes`, docs/FORMAT.md): cube maps of the baked scene's
//! radiance seen from a point, prefiltered by roughness into mip levels, for the specular half
//! of baked light (issue 27, cubic environment mapping).
//!
//! This module is the one definition the bake (which captures them), the importer, the
//! renderer and the page share: the cube's face order and texel directions (GLES2's, section
//! 3.7.5 of the ES 2.0 specification, so a face uploaded as stored samples as the CPU does),
//! the roughness of each mip level, the box projection, and a CPU sampler that is the tests'
//! reference for what the GPU samples.
//!
//! A texel holds outgoing radiance in linear RGB, in the units of `emissiveFactor` and of a
//! lightmap texel's E/pi (a white Lambertian wall whose texel holds E/pi = x shows radiance x).

use crate::{rgbm, Aabb, Image};
use glam::Vec3;

/// The six faces in GL's order (`GL_TEXTURE_CUBE_MAP_POSITIVE_X + i`).
pub const FACES: [CubeFace; 6] = [CubeFace::PosX, CubeFace::NegX, CubeFace::PosY, CubeFace::NegY, CubeFace::PosZ, CubeFace::NegZ];

/// One face of a cube map, named by its major axis.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CubeFace {
    /// +X
    PosX,
    /// -X
    NegX,
    /// +Y
    PosY,
    /// -Y
    NegY,
    /// +Z
    PosZ,
    /// -Z
    NegZ,
}

impl CubeFace {
    /// Its index in [`FACES`] (and the offset from `GL_TEXTURE_CUBE_MAP_POSITIVE_X`).
    pub fn index(self) -> usize {
        FACES.iter().position(|f| *f == self).expect("every face is in FACES")
    }

    /// The unnormalised direction through face coordinates `s`, `t` in [0, 1], where (0, 0)
    /// is the first texel of the face's image as uploaded (GL's row 0, kiln's image row 0 at
    /// the top: `Image::rgba8` is uploaded as is). The inverse of [`face_coords`]. From the
    /// ES 2.0 specification's table 3.21: sc = 2s - 1, tc = 2t - 1 against the major axis.
    pub fn direction(self, s: f32, t: f32) -> Vec3 {
        let sc = 2.0 * s - 1.0;
        let tc = 2.0 * t - 1.0;
        match self {
            CubeFace::PosX => Vec3::new(1.0, -tc, -sc),
            CubeFace::NegX => Vec3::new(-1.0, -tc, sc),
            CubeFace::PosY => Vec3::new(sc, 1.0, tc),
            CubeFace::NegY => Vec3::new(sc, -1.0, -tc),
            CubeFace::PosZ => Vec3::new(sc, -tc, 1.0),
            CubeFace::NegZ => Vec3::new(-sc, -tc, -1.0),
        }
    }

    /// The unit direction through the centre of texel (`x`, `y`) of a face `size` texels on
    /// a side: what a capture renders into that texel.
    pub fn texel_direction(self, x: u32, y: u32, size: u32) -> Vec3 {
        let s = (x as f32 + 0.5) / size as f32;
        let t = (y as f32 + 0.5) / size as f32;
        self.direction(s, t).normalize()
    }
}

/// The face a direction `d` (not zero) samples and its face coordinates (s, t) in [0, 1], as
/// GL selects them: the major axis is the component of largest magnitude (ties go to X, then
/// Y, as the specification leaves them to the implementation; only edges are affected).
pub fn face_coords(d: Vec3) -> (CubeFace, f32, f32) {
    let a = d.abs();
    let (face, sc, tc, ma) = if a.x >= a.y && a.x >= a.z {
        if d.x >= 0.0 {
            (CubeFace::PosX, -d.z, -d.y, a.x)
        } else {
            (CubeFace::NegX, d.z, -d.y, a.x)
        }
    } else if a.y >= a.z {
        if d.y >= 0.0 {
            (CubeFace::PosY, d.x, d.z, a.y)
        } else {
            (CubeFace::NegY, d.x, -d.z, a.y)
        }
    } else if d.z >= 0.0 {
        (CubeFace::PosZ, d.x, -d.y, a.z)
    } else {
        (CubeFace::NegZ, -d.x, -d.y, a.z)
    };
    (face, 0.5 * (sc / ma + 1.0), 0.5 * (tc / ma + 1.0))
}

/// The roughness mip level `level` of `levels` was prefiltered for: linear in roughness,
/// level 0 a mirror (roughness 0) and the last level roughness 1. The renderer's LOD for a
/// surface of roughness r is the inverse, [`level_for_roughness`].
pub fn level_roughness(level: usize, levels: usize) -> f32 {
    if levels <= 1 {
        0.0
    } else {
        level as f32 / (levels - 1) as f32
    }
}

/// The (fractional) mip level to sample for `roughness` in [0, 1] from `levels` levels.
pub fn level_for_roughness(roughness: f32, levels: usize) -> f32 {
    roughness.clamp(0.0, 1.0) * levels.saturating_sub(1) as f32
}

/// Box projection (parallax correction): the direction from the probe at `probe` to where
/// the ray from the surface point `p` along `r` leaves the box, so that a probe's cube,
/// captured at one point, reflects the room's walls where they are. `p` outside the box (or
/// `r` zero) gives `r` itself.
pub fn box_projected(probe: Vec3, parallax: &Aabb, p: Vec3, r: Vec3) -> Vec3 {
    let inside = p.cmpge(parallax.min).all() && p.cmple(parallax.max).all();
    if !inside || r == Vec3::ZERO {
        return r;
    }
    // The far plane on each axis along r, then the nearest of the three exits.
    let exit = |r: f32, lo: f32, hi: f32, p: f32| {
        if r > 0.0 {
            (hi - p) / r
        } else if r < 0.0 {
            (lo - p) / r
        } else {
            f32::INFINITY
        }
    };
    let t = exit(r.x, parallax.min.x, parallax.max.x, p.x).min(exit(r.y, parallax.min.y, parallax.max.y, p.y)).min(exit(
        r.z,
        parallax.min.z,
        parallax.max.z,
        p.z,
    ));
    p + r * t - probe
}

/// One reflection probe of a baked file.
#[derive(Clone, Debug, PartialEq)]
pub struct ReflectionProbe {
    /// Where the cube was captured (world space).
    pub position: Vec3,
    /// The box its reflections are projected onto ([`box_projected`]); `None`: the cube is
    /// treated as infinitely far (no parallax correction).
    pub parallax: Option<Aabb>,
    /// The world-space region whose surfaces read this probe (a surface reads the probe
    /// whose influence holds it and whose position is nearest; outside every influence, the
    /// nearest probe).
    pub influence: Aabb,
    /// Texels on a side of level 0 (a power of two, so GLES2 can mipmap it).
    pub size: u32,
    /// The RGBM range its texels are encoded with (plain form, [`rgbm::encode`]).
    pub range: f32,
    /// Per mip level, from `size` down halving, the six faces' images (indices into
    /// `Scene::images`, in [`FACES`] order), each `size >> level` square, RGBM RGBA8.
    /// Level k is prefiltered for roughness [`level_roughness`]`(k, levels.len())`.
    pub levels: Vec<[usize; 6]>,
}

impl ReflectionProbe {
    /// Whether `p` lies in the probe's influence.
    pub fn influences(&self, p: Vec3) -> bool {
        p.cmpge(self.influence.min).all() && p.cmple(self.influence.max).all()
    }

    /// The probe's linear radiance towards `-d` (seen looking along `d`) at mip `level`,
    /// bilinear within the face with edges clamped, as GLES2 filters a cube without seamless
    /// filtering; `images` is `Scene::images`. The tests' reference for the GPU's fetch.
    pub fn sample_level(&self, images: &[Image], d: Vec3, level: usize) -> Vec3 {
        let level = level.min(self.levels.len().saturating_sub(1));
        let (face, s, t) = face_coords(d);
        let image = &images[self.levels[level][face.index()]];
        let texel = |x: i64, y: i64| {
            let x = x.clamp(0, image.width as i64 - 1) as u32;
            let y = y.clamp(0, image.height as i64 - 1) as u32;
            Vec3::from(rgbm::decode(image.pixel(x, y), self.range))
        };
        let fx = s * image.width as f32 - 0.5;
        let fy = t * image.height as f32 - 0.5;
        let (x0, y0) = (fx.floor(), fy.floor());
        let (ax, ay) = (fx - x0, fy - y0);
        let (x0, y0) = (x0 as i64, y0 as i64);
        let top = texel(x0, y0).lerp(texel(x0 + 1, y0), ax);
        let bottom = texel(x0, y0 + 1).lerp(texel(x0 + 1, y0 + 1), ax);
        top.lerp(bottom, ay)
    }

    /// [`Self::sample_level`] at a fractional level, blending the two nearest (trilinear).
    pub fn sample(&self, images: &[Image], d: Vec3, level: f32) -> Vec3 {
        let lo = level.max(0.0).floor();
        let a = level.max(0.0) - lo;
        let lo = lo as usize;
        let near = self.sample_level(images, d, lo);
        if a <= 0.0 || lo + 1 >= self.levels.len() {
            return near;
        }
        near.lerp(self.sample_level(images, d, lo + 1), a)
    }
}

/// The probe a surface point `p` reads from `probes`: the nearest whose influence holds `p`,
/// else the nearest of all; `None` when there are none.
pub fn probe_for(probes: &[ReflectionProbe], p: Vec3) -> Option<usize> {
    let nearest = |inside: bool| {
        probes
            .iter()
            .enumerate()
            .filter(|(_, probe)| !inside || probe.influences(p))
            .min_by(|a, b| a.1.position.distance_squared(p).total_cmp(&b.1.position.distance_squared(p)))
            .map(|(i, _)| i)
    };
    nearest(true).or_else(|| nearest(false))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_texel_direction_maps_back_to_its_face_and_texel() {
        let size = 8;
        for face in FACES {
            for y in 0..size {
                for x in 0..size {
                    let d = face.texel_direction(x, y, size);
                    let (f, s, t) = face_coords(d);
                    assert_eq!(f, face, "texel {x},{y} of {face:?}");
                    assert!((s * size as f32 - (x as f32 + 0.5)).abs() < 1e-4);
                    assert!((t * size as f32 - (y as f32 + 0.5)).abs() < 1e-4);
                }
            }
        }
    }

    #[test]
    fn faces_follow_gl_s_table() {
        // ES 2.0 table 3.21: on +X, s grows towards -Z and t towards -Y; on +Y, s towards +X
        // and t towards +Z; on -Z, s towards -X.
        assert!(CubeFace::PosX.direction(1.0, 0.5).z < 0.0);
        assert!(CubeFace::PosX.direction(0.5, 1.0).y < 0.0);
        assert!(CubeFace::PosY.direction(1.0, 0.5).x > 0.0);
        assert!(CubeFace::PosY.direction(0.5, 1.0).z > 0.0);
        assert!(CubeFace::NegZ.direction(1.0, 0.5).x < 0.0);
        assert_eq!(face_coords(Vec3::Y).0, CubeFace::PosY);
        assert_eq!(face_coords(-Vec3::Z).0, CubeFace::NegZ);
    }

    #[test]
    fn box_projection_aims_at_the_wall_the_reflection_hits() {
        let room = Aabb { min: Vec3::new(-2.0, 0.0, -2.0), max: Vec3::new(2.0, 3.0, 2.0) };
        let probe = Vec3::new(0.0, 1.5, 0.0);
        // From a point near the +X wall looking along +X, the wall is right there: the
        // projected direction from the probe points at (2, 1.5, 0), i.e. +X.
        let d = box_projected(probe, &room, Vec3::new(1.5, 1.5, 0.0), Vec3::X);
        assert!((d - Vec3::new(2.0, 0.0, 0.0)).length() < 1e-5);
        // Looking diagonally up from a corner point, the ceiling is hit first.
        let d = box_projected(probe, &room, Vec3::new(1.0, 2.5, 1.0), Vec3::new(0.0, 1.0, 1.0));
        assert!((d - (Vec3::new(1.0, 3.0, 1.5) - probe)).length() < 1e-5);
        // Outside the box nothing is projected.
        assert_eq!(box_projected(probe, &room, Vec3::new(5.0, 1.0, 0.0), Vec3::X), Vec3::X);
    }

    #[test]
    fn the_sampler_reads_the_face_a_direction_points_at() {
        let size = 4;
        let mut images = Vec::new();
        let colours = [Vec3::X, Vec3::Y, Vec3::Z, Vec3::ONE, Vec3::new(0.5, 0.0, 0.0), Vec3::new(0.0, 0.25, 0.0)];
        let faces: [usize; 6] = std::array::from_fn(|i| {
            let px = rgbm::encode(colours[i].to_array(), 2.0);
            images.push(Image { name: format!("face {i}"), width: size, height: size, rgba8: px.repeat((size * size) as usize) });
            i
        });
        let probe = ReflectionProbe {
            position: Vec3::ZERO,
            parallax: None,
            influence: Aabb { min: Vec3::splat(-1.0), max: Vec3::splat(1.0) },
            size,
            range: 2.0,
            levels: vec![faces],
        };
        for (i, face) in FACES.iter().enumerate() {
            let d = face.direction(0.3, 0.7);
            assert!((probe.sample(&images, d, 0.0) - colours[i]).length() < 0.01, "{face:?}");
        }
        assert_eq!(probe_for(std::slice::from_ref(&probe), Vec3::splat(5.0)), Some(0));
        assert_eq!(probe_for(&[], Vec3::ZERO), None);
    }

    #[test]
    fn levels_span_roughness_zero_to_one() {
        assert_eq!(level_roughness(0, 5), 0.0);
        assert_eq!(level_roughness(4, 5), 1.0);
        assert_eq!(level_for_roughness(0.5, 5), 2.0);
        assert_eq!(level_for_roughness(2.0, 5), 4.0);
    }
}
