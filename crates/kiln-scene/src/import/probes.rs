//! `KILN_light_probes` (docs/FORMAT.md): a baked file's light probes, read back into a
//! checked [`ProbeField`] (kiln_probes checks indices, volumes, coefficients and adjacency;
//! this file checks the arrays' shapes).

use glam::{Vec3, Vec4};
use kiln_probes::{ProbeField, Sh9};
use serde_json::Value;

/// The extension's name, in `extensionsUsed` and at the root.
pub(crate) const EXTENSION: &str = "KILN_light_probes";

/// The most probes a file may hold (a 256^3 grid would be far past what a bake places).
const MAX_PROBES: usize = 1 << 20;

/// The root object, as a probe field; `None` when the file has none.
pub(super) fn read(json: &Value) -> Result<Option<ProbeField>, String> {
    let Some(root) = json.get("extensions").and_then(|e| e.get(EXTENSION)) else { return Ok(None) };
    let what = |f: &str| format!("{EXTENSION}.{f}");
    if root.get("version").and_then(Value::as_u64) != Some(1) {
        return Err(format!("{EXTENSION}.version must be 1 (kiln reads version 1 only)"));
    }
    let floats = |f: &str, per: usize| -> Result<Vec<f32>, String> {
        let a = root.get(f).and_then(Value::as_array).ok_or_else(|| format!("{} is missing or not an array", what(f)))?;
        if a.len() % per != 0 {
            return Err(format!("{} holds {} numbers, not a multiple of {per}", what(f), a.len()));
        }
        a.iter().enumerate().map(|(i, v)| v.as_f64().map(|x| x as f32).ok_or_else(|| format!("{}[{i}] is not a number", what(f)))).collect()
    };
    let ints = |f: &str, lo: i64| -> Result<Vec<i64>, String> {
        let a = root.get(f).and_then(Value::as_array).ok_or_else(|| format!("{} is missing or not an array", what(f)))?;
        if a.len() % 4 != 0 {
            return Err(format!("{} holds {} numbers, not a multiple of 4", what(f), a.len()));
        }
        a.iter()
            .enumerate()
            .map(|(i, v)| {
                v.as_i64()
                    .filter(|&x| x >= lo && x <= u32::MAX as i64)
                    .ok_or_else(|| format!("{}[{i}] is not an integer of at least {lo}", what(f)))
            })
            .collect()
    };
    let p = floats("positions", 3)?;
    if p.len() / 3 > MAX_PROBES {
        return Err(format!("{} holds {} probes, more than kiln reads ({MAX_PROBES})", what("positions"), p.len() / 3));
    }
    let positions: Vec<Vec3> = p.chunks_exact(3).map(Vec3::from_slice).collect();
    let s = floats("sh", 27)?;
    let sh: Vec<Sh9> = s.chunks_exact(27).map(|c| Sh9(std::array::from_fn(|k| Vec3::from_slice(&c[3 * k..3 * k + 3])))).collect();
    let tets: Vec<[u32; 4]> = ints("tetrahedra", 0)?.chunks_exact(4).map(|c| [c[0], c[1], c[2], c[3]].map(|x| x as u32)).collect();
    let neighbors: Vec<[i32; 4]> =
        ints("neighbors", -1)?.chunks_exact(4).map(|c| [c[0], c[1], c[2], c[3]].map(|x| i32::try_from(x).unwrap_or(i32::MAX))).collect();
    let mut cuts = vec![None; tets.len()];
    for (i, c) in
        root.get("cuts").and_then(Value::as_array).ok_or_else(|| format!("{} is missing or not an array", what("cuts")))?.iter().enumerate()
    {
        let bad = || format!("{}[{i}] must be [tetrahedron, nx, ny, nz, w] with an existing tetrahedron", what("cuts"));
        let c = c.as_array().filter(|c| c.len() == 5).ok_or_else(bad)?;
        let t = c[0].as_u64().map(|t| t as usize).filter(|&t| t < tets.len()).ok_or_else(bad)?;
        let n: Vec<f32> = c[1..].iter().map(|v| v.as_f64().map(|x| x as f32)).collect::<Option<_>>().ok_or_else(bad)?;
        cuts[t] = Some(Vec4::new(n[0], n[1], n[2], n[3]));
    }
    ProbeField::new(positions, sh, tets, neighbors, cuts).map(Some).map_err(|e| format!("{EXTENSION}: {e}"))
}
