//! The shadow-volume pass: per light, the volumes the front end decided
//! (`front::shadows::VolumeSet`) into the stencil buffer with two-sided stencil
//! (`glStencilOpSeparate`), z-pass or z-fail per caster; and the debug view that draws the
//! same volumes translucent. It owns its program and the casters' GPU buffers.

use crate::front::shadows::{CasterKey, CasterMeshes, Counting, Volume, VolumeSet};
use crate::front::FrameCtx;
use crate::gpu_scene::GpuCaster;
use crate::limits::EXTRUSION_MARGIN;
use crate::passes::ProgramRecipe;
use crate::shaders::Chunk;
use crate::stats::FrameStats;
use kiln_gl::{BlendState, Capabilities, Compare, Cull, DepthState, Factor, Gl, GlError, Program, RenderState, StateCache};
use std::collections::HashMap;

const VERTEX: Chunk = Chunk { name: "volume.vert", source: include_str!("volume.vert") };
const FRAGMENT: Chunk = Chunk { name: "volume.frag", source: include_str!("volume.frag") };
const ATTRIBUTES: &[(u32, &str)] = &[(0, "a_position")];

/// The pass's one program.
pub fn recipes() -> Vec<ProgramRecipe> {
    vec![ProgramRecipe::plain("shadow-volume", &[VERTEX], &[FRAGMENT], ATTRIBUTES)]
}

/// One scene's casters: the front end's meshes and their GPU buffers, made on first use.
pub struct SceneCasters {
    /// The CPU meshes (adjacency, this frame's pose).
    pub meshes: CasterMeshes,
    buffers: HashMap<CasterKey, GpuCaster>,
}

impl SceneCasters {
    /// No casters yet, for a GPU with or without 32-bit element indices.
    pub fn new(wide_indices: bool) -> Self {
        Self { meshes: CasterMeshes::new(wide_indices), buffers: HashMap::new() }
    }

    /// The buffers of a volume's caster, made or re-posed as the mesh says.
    fn buffers(&mut self, gl: &Gl, caps: &Capabilities, key: &CasterKey) -> Result<Option<&mut GpuCaster>, GlError> {
        let Some((mesh, version)) = self.meshes.get(key) else { return Ok(None) };
        let buffers = match self.buffers.entry(*key) {
            std::collections::hash_map::Entry::Occupied(e) => e.into_mut(),
            std::collections::hash_map::Entry::Vacant(e) => e.insert(GpuCaster::new(gl, caps.element_index_uint(), mesh, version)?),
        };
        buffers.update(mesh, version);
        Ok(Some(buffers))
    }
}

/// The volume program.
pub struct ShadowVolumePass {
    program: Program,
}

/// What a volume draw needs besides the pass: the context's GL and limits, the state cache
/// and the frame's counters.
pub struct VolumeTarget<'t> {
    /// The context.
    pub gl: &'t Gl,
    /// Its limits (caster index width).
    pub caps: &'t Capabilities,
    /// The state cache.
    pub state: &'t mut StateCache,
    /// Counters for `--stats`.
    pub stats: &'t mut FrameStats,
}

impl ShadowVolumePass {
    /// Builds the program.
    pub fn new(gl: &Gl) -> Result<Self, GlError> {
        let v = recipes()[0].compose();
        Ok(Self { program: Program::new(gl, &v.name, &v.vertex, &v.fragment, v.attributes)? })
    }

    fn bind(&self, ctx: &FrameCtx, set: &VolumeSet, color: [f32; 4]) {
        self.program.use_program();
        self.program.set_mat4("u_viewProjection", &ctx.constants.view_proj.to_cols_array());
        self.program.set_vec4("u_light", set.light_world.to_array());
        self.program.set_vec4("u_color", color);
        self.program.set_f32("u_boxOn", set.box_on as u8 as f32);
        self.program.set_vec3("u_boxMin", set.box_min.to_array());
        self.program.set_vec3("u_boxMax", set.box_max.to_array());
        self.program.set_f32("u_margin", EXTRUSION_MARGIN);
    }

    /// Counts a light's volumes into the stencil, each inside its own scissor.
    pub fn count(&self, mut t: VolumeTarget, ctx: &FrameCtx, set: &VolumeSet, casters: &mut SceneCasters) -> Result<(), GlError> {
        self.bind(ctx, set, [0.0; 4]);
        for v in &set.volumes {
            if !self.draw_volume(&mut t, casters, v, &v.counting.state(v.scissor))? {
                continue;
            }
            t.stats.silhouette_quads += v.quads;
            t.stats.volume_casters += 1;
            t.stats.zfail_casters += (v.counting == Counting::ZFail) as usize;
        }
        Ok(())
    }

    /// The shadow-volumes view: a light's volumes translucent in its colour, depth tested
    /// against the scene, both faces, premultiplied into the accumulation target.
    pub fn show(&self, mut t: VolumeTarget, ctx: &FrameCtx, set: &VolumeSet, casters: &mut SceneCasters) -> Result<(), GlError> {
        let l = &ctx.lights[set.light];
        let c = l.color / l.color.max_element().max(1e-6);
        let a = 0.18;
        self.bind(ctx, set, [c.x * a, c.y * a, c.z * a, a]);
        let state = RenderState {
            depth: DepthState { test: Some(Compare::LessEqual), write: false },
            blend: Some(BlendState {
                reverse_subtract: false,
                color: (Factor::One, Factor::OneMinusSrcAlpha),
                alpha: (Factor::Zero, Factor::One),
            }),
            cull: Cull::Off,
            ..RenderState::OPAQUE
        };
        for v in &set.volumes {
            self.draw_volume(&mut t, casters, v, &state)?;
        }
        Ok(())
    }

    /// One volume under `sides` state; false where its caster has no buffers on this GPU.
    fn draw_volume(&self, t: &mut VolumeTarget, casters: &mut SceneCasters, v: &Volume, sides: &RenderState) -> Result<bool, GlError> {
        let Some(caster) = casters.buffers(t.gl, t.caps, &v.caster)? else { return Ok(false) };
        self.program.set_mat4("u_model", &v.world.to_cols_array());
        self.program.set_f32("u_reach", v.reach);
        self.program.set_f32("u_stretch", v.stretch);
        caster.draw(t.gl, t.state, sides, v);
        Ok(true)
    }
}
