//! The C ABI the page calls: one [`Page`] per module instance, buffers the page fills through
//! `kiln_alloc`, answers read straight out of the module's memory. The page is one thread,
//! so the lock never waits; it keeps the functions safe to call from native tests too.

use crate::Page;
use std::sync::{Mutex, MutexGuard};

static PAGE: Mutex<Page> = Mutex::new(Page::new());

fn page() -> MutexGuard<'static, Page> {
    PAGE.lock().unwrap_or_else(|e| e.into_inner())
}

/// `len` bytes for the page to fill (4-byte aligned), freed with [`kiln_free`].
#[no_mangle]
pub extern "C" fn kiln_alloc(len: usize) -> *mut u8 {
    let mut words = Vec::<u32>::with_capacity(len.div_ceil(4));
    let ptr = words.as_mut_ptr() as *mut u8;
    std::mem::forget(words);
    ptr
}

/// Frees what [`kiln_alloc`] gave for `len` bytes.
///
/// # Safety
/// `ptr` came from `kiln_alloc(len)` and is not used again.
#[no_mangle]
pub unsafe extern "C" fn kiln_free(ptr: *mut u8, len: usize) {
    // SAFETY: the caller passes back kiln_alloc's pointer and length.
    drop(unsafe { Vec::from_raw_parts(ptr as *mut u32, 0, len.div_ceil(4)) });
}

/// # Safety
/// `ptr` points at `len` readable values (or `len` is 0).
unsafe fn slice<'a, T>(ptr: *const T, len: usize) -> &'a [T] {
    if len == 0 {
        return &[];
    }
    // SAFETY: as the caller promises.
    unsafe { std::slice::from_raw_parts(ptr, len) }
}

/// [`Page::add_caster`]; `u32::MAX` where the parts do not fit together.
///
/// # Safety
/// Each pointer points at its count of values.
#[no_mangle]
pub unsafe extern "C" fn caster_new(
    positions: *const f32,
    floats: usize,
    remap: *const u32,
    originals: usize,
    triangles: *const u32,
    indices: usize,
) -> u32 {
    // SAFETY: as the caller promises.
    let (p, r, t) = unsafe { (slice(positions, floats), slice(remap, originals), slice(triangles, indices)) };
    page().add_caster(p, r, t).unwrap_or(u32::MAX)
}

/// [`Page::pose`]: 1 where posed.
///
/// # Safety
/// `original` points at `floats` values.
#[no_mangle]
pub unsafe extern "C" fn caster_pose(caster: u32, original: *const f32, floats: usize) -> u32 {
    // SAFETY: as the caller promises.
    page().pose(caster, unsafe { slice(original, floats) }) as u32
}

/// Where [`Page::vertices`] lie (valid until the next call).
#[no_mangle]
pub extern "C" fn caster_vertices(caster: u32) -> *const f32 {
    page().vertices(caster).as_ptr()
}

/// How many floats [`caster_vertices`] holds.
#[no_mangle]
pub extern "C" fn caster_vertex_floats(caster: u32) -> usize {
    page().vertices(caster).len()
}

/// [`Page::light_volumes`].
///
/// # Safety
/// `frame` points at [`crate::FRAME_FLOATS`] values, `draws` at `count *`
/// [`crate::DRAW_FLOATS`], `casters` at `count`.
#[no_mangle]
pub unsafe extern "C" fn light_volumes(frame: *const f32, draws: *const f32, casters: *const u32, count: usize) -> usize {
    // SAFETY: as the caller promises.
    let (f, d, c) = unsafe { (slice(frame, crate::FRAME_FLOATS), slice(draws, count * crate::DRAW_FLOATS), slice(casters, count)) };
    page().light_volumes(f, d, c)
}

/// Where [`Page::answer`] lies (valid until the next call).
#[no_mangle]
pub extern "C" fn answer() -> *const f32 {
    page().answer().as_ptr()
}

/// Where [`Page::indices`] lie (valid until the next call).
#[no_mangle]
pub extern "C" fn answer_indices() -> *const u32 {
    page().indices().as_ptr()
}

/// kiln-exposure's [`kiln_exposure::ev_from_meter`] over `len` bytes of RGBA meter pixels
/// read back at `metered_ev` (`picture`: 1 for the views with a tone curve); NaN where
/// nothing lit was drawn.
///
/// # Safety
/// `pixels` points at `len` bytes.
#[no_mangle]
pub unsafe extern "C" fn meter_ev(pixels: *const u8, len: usize, metered_ev: f32, picture: u32) -> f32 {
    // SAFETY: as the caller promises.
    kiln_exposure::ev_from_meter(unsafe { slice(pixels, len) }, metered_ev, picture != 0).unwrap_or(f32::NAN)
}

/// kiln-exposure's eye adaptation: `ev` moved towards `target` by `dt` seconds.
#[no_mangle]
pub extern "C" fn adapt_ev(ev: f32, target: f32, dt: f32) -> f32 {
    kiln_exposure::adapt(ev, target, dt)
}

/// [`crate::Probes::load`]: 1 where kiln-probes took the field, 0 where it refused it.
///
/// # Safety
/// Each pointer points at its count of values.
#[no_mangle]
pub unsafe extern "C" fn probes_load(
    positions: *const f32,
    floats: usize,
    sh: *const f32,
    sh_floats: usize,
    tets: *const u32,
    corners: usize,
    neighbors: *const i32,
    cuts: *const f32,
) -> u32 {
    // SAFETY: as the caller promises; neighbours and cuts hold one value per corner.
    let (p, s, t, n, c) =
        unsafe { (slice(positions, floats), slice(sh, sh_floats), slice(tets, corners), slice(neighbors, corners), slice(cuts, corners)) };
    page().probes.load(p, s, t, n, c).is_ok() as u32
}

/// [`crate::Probes::light`] over `count` draws.
///
/// # Safety
/// `bounds` points at `count * 7` values, `nodes` at `count`.
#[no_mangle]
pub unsafe extern "C" fn probe_light(bounds: *const f32, nodes: *const u32, count: usize) -> usize {
    // SAFETY: as the caller promises.
    let (b, n) = unsafe { (slice(bounds, count * 7), slice(nodes, count)) };
    page().probes.light(b, n)
}

/// Where [`crate::Probes::answer`] lies (valid until the next call).
#[no_mangle]
pub extern "C" fn probe_answer() -> *const f32 {
    page().probes.answer().as_ptr()
}
