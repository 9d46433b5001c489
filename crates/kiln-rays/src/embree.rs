//! Intel Embree 3 as the ray caster, loaded at run time when the system has it (Debian:
//! `libembree3-3`; `libembree-dev` is not needed). kiln-raybench measured it 3.5-4.6x faster
//! per core than kiln's own BVH on the bake's bounce and shadow rays, with the same answers.
//!
//! It is opened with `libloading` rather than linked (the `embree` crate links at build time),
//! so kiln builds and runs on machines without it, falling back to its own BVH: the few entry
//! points and structs it needs are declared here from Embree 3's `rtcore_*.h`.
//! `KILN_RAYS=native` forces kiln's own BVH (the one choice that gives the same bits on every
//! machine); `KILN_RAYS=embree` makes a missing Embree an error message on stderr, once.

use crate::{NearHit, TriangleInfo};
use glam::Vec3;
use std::ffi::{c_char, c_int, c_uint, c_void};
use std::sync::OnceLock;

type Device = *mut c_void;
type SceneHandle = *mut c_void;
type Geometry = *mut c_void;

#[repr(C)]
struct RtcIntersectContext {
    flags: c_uint,
    filter: Option<unsafe extern "C" fn(*const FilterArgs)>,
    inst_id: [c_uint; 1],
}

#[repr(C, align(16))]
#[derive(Clone, Copy)]
struct RtcRay {
    org: [f32; 3],
    tnear: f32,
    dir: [f32; 3],
    time: f32,
    tfar: f32,
    mask: c_uint,
    id: c_uint,
    flags: c_uint,
}

#[repr(C, align(16))]
#[derive(Clone, Copy)]
struct RtcHit {
    ng: [f32; 3],
    u: f32,
    v: f32,
    prim_id: c_uint,
    geom_id: c_uint,
    inst_id: [c_uint; 1],
}

#[repr(C, align(16))]
struct RtcRayHit {
    ray: RtcRay,
    hit: RtcHit,
}

#[repr(C)]
struct FilterArgs {
    valid: *mut c_int,
    geometry_user_ptr: *mut c_void,
    context: *const RtcIntersectContext,
    ray: *mut RtcRay,
    hit: *mut RtcHit,
    n: c_uint,
}

const INVALID_ID: c_uint = u32::MAX;
const GEOMETRY_TYPE_TRIANGLE: c_uint = 0;
const BUFFER_TYPE_INDEX: c_uint = 0;
const BUFFER_TYPE_VERTEX: c_uint = 1;
const FORMAT_UINT3: c_uint = 0x5003;
const FORMAT_FLOAT3: c_uint = 0x9003;
/// Watertight triangle tests (a ray through a shared edge is not lost, as in kiln's own test),
/// and a filter per query for cut-outs and culling.
const SCENE_FLAGS: c_uint = (1 << 2) | (1 << 3);
const BUILD_QUALITY_HIGH: c_uint = 2;
const CONTEXT_FLAG_COHERENT: c_uint = 1;

/// The entry points, resolved once.
struct Api {
    _lib: libloading::Library,
    device: Device,
    release_device: unsafe extern "C" fn(Device),
    device_error: unsafe extern "C" fn(Device) -> c_uint,
    new_scene: unsafe extern "C" fn(Device) -> SceneHandle,
    release_scene: unsafe extern "C" fn(SceneHandle),
    set_scene_flags: unsafe extern "C" fn(SceneHandle, c_uint),
    set_scene_build_quality: unsafe extern "C" fn(SceneHandle, c_uint),
    new_geometry: unsafe extern "C" fn(Device, c_uint) -> Geometry,
    release_geometry: unsafe extern "C" fn(Geometry),
    set_shared_buffer: unsafe extern "C" fn(Geometry, c_uint, c_uint, c_uint, *const c_void, usize, usize, usize),
    commit_geometry: unsafe extern "C" fn(Geometry),
    attach_geometry: unsafe extern "C" fn(SceneHandle, Geometry) -> c_uint,
    commit_scene: unsafe extern "C" fn(SceneHandle),
    intersect1: unsafe extern "C" fn(SceneHandle, *mut RtcIntersectContext, *mut RtcRayHit),
    occluded1: unsafe extern "C" fn(SceneHandle, *mut RtcIntersectContext, *mut RtcRay),
}

// SAFETY: an Embree device and its committed scenes may be used from any thread at once (the
// ray queries are thread-safe); the handles are only released on drop.
unsafe impl Send for Api {}
unsafe impl Sync for Api {}

impl Drop for Api {
    fn drop(&mut self) {
        // SAFETY: the device was made by this library and every scene holds `&'static Api`, so
        // none outlives it (a static is never dropped in practice).
        unsafe { (self.release_device)(self.device) }
    }
}

fn library_names() -> &'static [&'static str] {
    if cfg!(target_os = "macos") {
        &["libembree3.3.dylib", "libembree3.dylib"]
    } else if cfg!(windows) {
        &["embree3.dll"]
    } else {
        &["libembree3.so.3", "libembree3.so"]
    }
}

impl Api {
    fn load() -> Result<Api, String> {
        let mut last = String::new();
        for name in library_names() {
            // SAFETY: loading Embree runs its initialisers, which have no preconditions.
            match unsafe { libloading::Library::new(name) } {
                Ok(lib) => return Self::resolve(lib),
                Err(e) => last = e.to_string(),
            }
        }
        Err(format!("Embree 3 is not installed (Debian: apt-get install libembree3-3): {last}"))
    }

    fn resolve(lib: libloading::Library) -> Result<Api, String> {
        macro_rules! sym {
            ($name:literal) => {
                // SAFETY: the types are those of Embree 3's headers for this symbol.
                *unsafe { lib.get(concat!($name, "\0").as_bytes()) }.map_err(|e| format!("Embree: {}: {e}", $name))?
            };
        }
        let new_device: unsafe extern "C" fn(*const c_char) -> Device = sym!("rtcNewDevice");
        // SAFETY: a null config asks for the defaults.
        let device = unsafe { new_device(std::ptr::null()) };
        if device.is_null() {
            return Err("Embree: rtcNewDevice failed (a CPU without SSE2?)".into());
        }
        Ok(Api {
            release_device: sym!("rtcReleaseDevice"),
            device_error: sym!("rtcGetDeviceError"),
            new_scene: sym!("rtcNewScene"),
            release_scene: sym!("rtcReleaseScene"),
            set_scene_flags: sym!("rtcSetSceneFlags"),
            set_scene_build_quality: sym!("rtcSetSceneBuildQuality"),
            new_geometry: sym!("rtcNewGeometry"),
            release_geometry: sym!("rtcReleaseGeometry"),
            set_shared_buffer: sym!("rtcSetSharedGeometryBuffer"),
            commit_geometry: sym!("rtcCommitGeometry"),
            attach_geometry: sym!("rtcAttachGeometry"),
            commit_scene: sym!("rtcCommitScene"),
            intersect1: sym!("rtcIntersect1"),
            occluded1: sym!("rtcOccluded1"),
            device,
            _lib: lib,
        })
    }
}

/// Embree when it can be had and `KILN_RAYS` does not say `native`.
fn api() -> Option<&'static Api> {
    static API: OnceLock<Option<Api>> = OnceLock::new();
    API.get_or_init(|| {
        let wanted = std::env::var("KILN_RAYS").unwrap_or_default();
        if wanted.eq_ignore_ascii_case("native") {
            return None;
        }
        match Api::load() {
            Ok(api) => Some(api),
            Err(why) => {
                if wanted.eq_ignore_ascii_case("embree") {
                    eprintln!("kiln: KILN_RAYS=embree, but {why}; casting rays with kiln's own BVH");
                }
                None
            }
        }
    })
    .as_ref()
}

/// One Embree scene over the flattened triangles, in global id order so its primitive ids are
/// kiln's triangle ids. It owns the vertex and index arrays Embree reads.
pub(crate) struct Scene {
    api: &'static Api,
    handle: SceneHandle,
    _vertices: Vec<[f32; 4]>,
    _indices: Vec<[u32; 3]>,
    /// Per triangle, which side of Embree's geometric normal its back face is on: a hit is
    /// on the back when `facing * dot(dir, Ng) > 0`; ±1 for single-sided triangles (culled
    /// there), ±2 for double-sided ones. One byte a triangle, so the culling test and the
    /// hit's side read a table that stays in cache instead of the triangle's `TriangleInfo`.
    facing: Vec<i8>,
}

// SAFETY: see `Api`: a committed scene answers queries from any thread.
unsafe impl Send for Scene {}
unsafe impl Sync for Scene {}

impl Drop for Scene {
    fn drop(&mut self) {
        // SAFETY: the scene was made by this device and is released once.
        unsafe { (self.api.release_scene)(self.handle) }
    }
}

/// The query's per-hit tests, reached from Embree's filter callback through the context:
/// back-face culling by the `facing` table (empty when off), then `accept`.
#[repr(C)]
struct Context<'a> {
    base: RtcIntersectContext,
    facing: &'a [i8],
    accept: Option<&'a dyn Fn(u32, f32, f32) -> bool>,
}

fn along(dir: &[f32; 3], ng: &[f32; 3]) -> f32 {
    dir[0] * ng[0] + dir[1] * ng[1] + dir[2] * ng[2]
}

unsafe extern "C" fn filter(args: *const FilterArgs) {
    // SAFETY: Embree passes valid arguments for one ray (rtcIntersect1 / rtcOccluded1), and
    // the context is the `Context` the query made.
    unsafe {
        let args = &*args;
        if *args.valid == 0 {
            return;
        }
        let context = &*(args.context as *const Context);
        let (hit, ray) = (&*args.hit, &*args.ray);
        if let Some(&side) = context.facing.get(hit.prim_id as usize) {
            if side.abs() == 1 && side as f32 * along(&ray.dir, &hit.ng) > 0.0 {
                *args.valid = 0;
                return;
            }
        }
        if context.accept.is_some_and(|accept| !accept(hit.prim_id, hit.u, hit.v)) {
            *args.valid = 0;
        }
    }
}

impl Scene {
    /// `None` when Embree is not in use, or when it could not build the scene (kiln's own BVH
    /// then serves).
    pub(crate) fn new(triangles: &[TriangleInfo]) -> Option<Scene> {
        let api = api()?;
        if triangles.is_empty() || triangles.len() >= (u32::MAX / 3) as usize {
            return None;
        }
        // Excluded or non-finite triangles collapse to a point: never hit, ids kept.
        let vertices: Vec<[f32; 4]> = triangles
            .iter()
            .flat_map(|t| {
                let ok = t.included && t.positions.iter().all(|p| p.is_finite());
                t.positions.map(|p| if ok { [p.x, p.y, p.z, 0.0] } else { [0.0; 4] })
            })
            .collect();
        let indices: Vec<[u32; 3]> = (0..triangles.len() as u32).map(|i| [3 * i, 3 * i + 1, 3 * i + 2]).collect();
        // Embree's Ng is (v1 - v0) x (v2 - v0), unnormalised; the front normal is that or,
        // for a mirrored instance, its reverse.
        let facing = triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.positions;
                let side = if (b - a).cross(c - a).dot(t.front_normal) < 0.0 { -1 } else { 1 };
                if t.double_sided {
                    2 * side
                } else {
                    side
                }
            })
            .collect();
        // SAFETY: the buffers outlive the scene (it owns them) and are laid out as declared:
        // FLOAT3 at a 16-byte stride (Embree reads 16 bytes per vertex), UINT3 at 12.
        unsafe {
            let geometry = (api.new_geometry)(api.device, GEOMETRY_TYPE_TRIANGLE);
            if geometry.is_null() {
                return None;
            }
            (api.set_shared_buffer)(geometry, BUFFER_TYPE_VERTEX, 0, FORMAT_FLOAT3, vertices.as_ptr().cast(), 0, 16, vertices.len());
            (api.set_shared_buffer)(geometry, BUFFER_TYPE_INDEX, 0, FORMAT_UINT3, indices.as_ptr().cast(), 0, 12, indices.len());
            (api.commit_geometry)(geometry);
            let handle = (api.new_scene)(api.device);
            if handle.is_null() {
                (api.release_geometry)(geometry);
                return None;
            }
            (api.set_scene_flags)(handle, SCENE_FLAGS);
            (api.set_scene_build_quality)(handle, BUILD_QUALITY_HIGH);
            (api.attach_geometry)(handle, geometry);
            (api.release_geometry)(geometry);
            (api.commit_scene)(handle);
            let scene = Scene { api, handle, _vertices: vertices, _indices: indices, facing };
            if (api.device_error)(api.device) != 0 {
                return None;
            }
            Some(scene)
        }
    }

    /// A context that skips back faces of single-sided triangles when `cull` and runs
    /// `accept` on each candidate hit left; with neither, no callback at all.
    fn context<'a>(&'a self, cull: bool, accept: Option<&'a dyn Fn(u32, f32, f32) -> bool>) -> Context<'a> {
        let facing: &[i8] = if cull { &self.facing } else { &[] };
        let filter = (cull || accept.is_some()).then_some(filter as unsafe extern "C" fn(*const FilterArgs));
        Context { base: RtcIntersectContext { flags: CONTEXT_FLAG_COHERENT, filter, inst_id: [INVALID_ID] }, facing, accept }
    }

    fn ray(origin: Vec3, dir: Vec3, t_min: f32, t_max: f32) -> RtcRay {
        RtcRay { org: origin.to_array(), tnear: t_min, dir: dir.to_array(), time: 0.0, tfar: t_max, mask: u32::MAX, id: 0, flags: 0 }
    }

    /// The nearest hit with `t` in `[t_min, t_max]` that is not the back face of a
    /// single-sided triangle (when `cull`) and that `accept(triangle, u, v)` takes (every hit
    /// when `None`; `u, v` weigh the second and third vertices).
    pub(crate) fn intersect(
        &self,
        origin: Vec3,
        dir: Vec3,
        (t_min, t_max): (f32, f32),
        cull: bool,
        accept: Option<&dyn Fn(u32, f32, f32) -> bool>,
    ) -> Option<NearHit> {
        let mut context = self.context(cull, accept);
        let empty = RtcHit { ng: [0.0; 3], u: 0.0, v: 0.0, prim_id: INVALID_ID, geom_id: INVALID_ID, inst_id: [INVALID_ID] };
        let mut rh = RtcRayHit { ray: Self::ray(origin, dir, t_min, t_max), hit: empty };
        // SAFETY: a committed scene, a context whose first field is Embree's, an aligned ray.
        unsafe { (self.api.intersect1)(self.handle, &mut context.base, &mut rh) };
        let h = &rh.hit;
        if h.geom_id == INVALID_ID {
            return None;
        }
        let side = self.facing[h.prim_id as usize];
        Some(NearHit {
            triangle: h.prim_id,
            t: rh.ray.tfar,
            barycentric: Vec3::new(1.0 - h.u - h.v, h.u, h.v),
            back_face: side as f32 * along(&rh.ray.dir, &h.ng) > 0.0,
        })
    }

    /// Whether a hit `accept` takes lies on the ray with `t` in `[t_min, t_max]`.
    pub(crate) fn occluded(&self, origin: Vec3, dir: Vec3, t_min: f32, t_max: f32, accept: Option<&dyn Fn(u32, f32, f32) -> bool>) -> bool {
        let mut context = self.context(false, accept);
        let mut ray = Self::ray(origin, dir, t_min, t_max);
        // SAFETY: as in `intersect`; Embree sets tfar to -inf when something is in the way.
        unsafe { (self.api.occluded1)(self.handle, &mut context.base, &mut ray) };
        ray.tfar == f32::NEG_INFINITY
    }
}
