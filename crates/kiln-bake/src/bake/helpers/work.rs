//! How the bake runs its per-texel loops: all texels here ([`Work::whole`], a plain bake), or
//! as one round of a sharded bake ([`Work::sharded`], `crate::shard` has the files).
//!
//! Every loop that casts rays per texel goes through [`Work::map`]: a function of the job's
//! index alone (its random numbers are keyed by texel and sample), whose result is a
//! [`Record`]. A sharded run replays the loops the ledger holds (their records decoded, bit
//! for bit, no rays cast); at the first loop it does not hold, a shard gathers its share of the
//! jobs and the merge stops, each with [`BakeError::RoundDone`]. Everything between loops (pooled
//! variances, floors, denoising, the next bounce's source) is computed again from the same
//! bits, so every run of the bake sees the same values a plain bake does.

use crate::error::BakeError;
use crate::shard::{share, Ledger, ShardPart};
use glam::Vec3;
use rayon::prelude::*;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Mutex, OnceLock};

/// What a sharded run is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Role {
    /// Shard `index` (from 0) of the ledger's count: gathers its share of the next round.
    Shard {
        /// From 0.
        index: u32,
    },
    /// The merge: replays every round, then finishes the bake or asks for another round.
    Merge,
}

/// How the per-texel loops run (see the module's text).
pub(crate) struct Work<'a> {
    plan: Option<(&'a Ledger, Role)>,
    /// Loops begun so far.
    loops: AtomicUsize,
    /// A shard's results, once it has gathered them.
    part: Mutex<Option<ShardPart>>,
    /// The digest of the texels this machine laid out ([`Work::check_texels`]).
    texels: OnceLock<[u8; 32]>,
}

impl<'a> Work<'a> {
    /// Every loop over every texel, here.
    pub const fn whole() -> Self {
        Work { plan: None, loops: AtomicUsize::new(0), part: Mutex::new(None), texels: OnceLock::new() }
    }

    /// A round of a sharded bake that continues `ledger`.
    pub fn sharded(ledger: &'a Ledger, role: Role) -> Self {
        Work { plan: Some((ledger, role)), loops: AtomicUsize::new(0), part: Mutex::new(None), texels: OnceLock::new() }
    }

    /// Before the first loop of a sharded run: the digest of the texels laid out here
    /// (`digest` is only called then), which must be the ledger's when it has rounds.
    pub fn check_texels(&self, digest: impl FnOnce() -> [u8; 32]) -> Result<(), BakeError> {
        let Some((ledger, _)) = self.plan else { return Ok(()) };
        let here = *self.texels.get_or_init(digest);
        if !ledger.rounds.is_empty() && ledger.texels != here {
            return Err(BakeError::Shard(format!(
                "this machine laid the lightmap texels out differently from the machines that baked the ledger's shards ({})",
                crate::shard::MACHINES
            )));
        }
        Ok(())
    }

    /// The loops begun.
    pub fn loops(&self) -> usize {
        self.loops.load(Ordering::Relaxed)
    }

    /// A shard's results, once [`Work::map`] has stopped it.
    pub fn take_part(&self) -> Option<ShardPart> {
        self.part.lock().map(|mut p| p.take()).unwrap_or(None)
    }

    /// `f` over jobs `0..n`, in job order (in parallel); `name` names the loop (the same on
    /// every run of the bake), `cost` is a job's estimated cost, by which shards divide it.
    pub fn map<T, C, F>(&self, name: &str, n: usize, cost: C, f: F) -> Result<Vec<T>, BakeError>
    where
        T: Record,
        C: Fn(usize) -> u64,
        F: Fn(usize) -> T + Sync + Send,
    {
        let Some((ledger, role)) = self.plan else { return Ok((0..n).into_par_iter().map(f).collect()) };
        let k = self.loops.fetch_add(1, Ordering::Relaxed);
        if let Some(round) = ledger.rounds.get(k) {
            let fits = round.name == name && round.jobs as usize == n;
            let decoded = fits.then(|| decode_all(&round.records, n)).flatten();
            return decoded.ok_or_else(|| {
                BakeError::Shard(format!("round {} of the ledger is {:?}, but this bake's is {name:?} (another kiln?)", k + 1, round.name))
            });
        }
        let Role::Shard { index } = role else { return Err(BakeError::RoundDone) };
        let costs: Vec<u64> = (0..n).map(cost).collect();
        let (start, end) = share(&costs, ledger.count, index);
        let records: Vec<T> = (start..end).into_par_iter().map(f).collect();
        let mut bytes = Vec::new();
        for r in &records {
            r.put(&mut bytes);
        }
        let part = ShardPart {
            key: ledger.key,
            texels: self.texels.get().copied().unwrap_or_default(),
            ledger: ledger.id(),
            count: ledger.count,
            index,
            round: k as u32,
            name: name.to_string(),
            jobs: n as u32,
            start: start as u32,
            end: end as u32,
            records: bytes,
            meta: ledger.meta.clone(),
        };
        if let Ok(mut p) = self.part.lock() {
            *p = Some(part);
        }
        Err(BakeError::RoundDone)
    }
}

/// `n` records from `bytes`, which they must fill exactly.
fn decode_all<T: Record>(mut bytes: &[u8], n: usize) -> Option<Vec<T>> {
    let v: Option<Vec<T>> = (0..n).map(|_| T::get(&mut bytes)).collect();
    v.filter(|_| bytes.is_empty())
}

/// A per-texel result as bytes (little-endian, floats by their bits, so that a value read
/// back is the value written).
pub(crate) trait Record: Sized + Send {
    /// Appends the value.
    fn put(&self, out: &mut Vec<u8>);
    /// Reads one value off the front of `bytes`; `None` when they end first.
    fn get(bytes: &mut &[u8]) -> Option<Self>;
}

/// Takes `N` bytes off the front.
fn take<const N: usize>(bytes: &mut &[u8]) -> Option<[u8; N]> {
    let (a, b) = bytes.split_first_chunk::<N>()?;
    *bytes = b;
    Some(*a)
}

macro_rules! number_record {
    ($($t:ty),*) => {$(
        impl Record for $t {
            fn put(&self, out: &mut Vec<u8>) {
                out.extend_from_slice(&self.to_le_bytes());
            }
            fn get(bytes: &mut &[u8]) -> Option<Self> {
                take(bytes).map(<$t>::from_le_bytes)
            }
        }
    )*};
}
number_record!(u8, u32, f32, f64);

impl Record for Vec3 {
    fn put(&self, out: &mut Vec<u8>) {
        self.to_array().put(out);
    }
    fn get(bytes: &mut &[u8]) -> Option<Self> {
        <[f32; 3]>::get(bytes).map(Vec3::from_array)
    }
}

impl<T: Record + Copy + Default, const N: usize> Record for [T; N] {
    fn put(&self, out: &mut Vec<u8>) {
        self.iter().for_each(|v| v.put(out));
    }
    fn get(bytes: &mut &[u8]) -> Option<Self> {
        let mut a = [T::default(); N];
        for v in &mut a {
            *v = T::get(bytes)?;
        }
        Some(a)
    }
}

impl<T: Record> Record for Vec<T> {
    fn put(&self, out: &mut Vec<u8>) {
        (self.len() as u32).put(out);
        self.iter().for_each(|v| v.put(out));
    }
    fn get(bytes: &mut &[u8]) -> Option<Self> {
        let n = u32::get(bytes)? as usize;
        // Never more than the bytes left could hold (a damaged count must not allocate).
        (n <= bytes.len()).then(|| (0..n).map(|_| T::get(bytes)).collect()).flatten()
    }
}

impl<T: Record> Record for Option<T> {
    fn put(&self, out: &mut Vec<u8>) {
        match self {
            Some(v) => {
                out.push(1);
                v.put(out);
            }
            None => out.push(0),
        }
    }
    fn get(bytes: &mut &[u8]) -> Option<Self> {
        match u8::get(bytes)? {
            0 => Some(None),
            1 => T::get(bytes).map(Some),
            _ => None,
        }
    }
}

impl<A: Record, B: Record> Record for (A, B) {
    fn put(&self, out: &mut Vec<u8>) {
        self.0.put(out);
        self.1.put(out);
    }
    fn get(bytes: &mut &[u8]) -> Option<Self> {
        Some((A::get(bytes)?, B::get(bytes)?))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn records_read_back_bit_for_bit() {
        let v: Vec<(Vec3, Option<[f32; 2]>)> =
            vec![(Vec3::new(1.5, -0.0, f32::NAN), Some([f32::INFINITY, 3.0])), (Vec3::new(f32::MIN_POSITIVE, 2.0, 1e-40), None)];
        let mut bytes = Vec::new();
        v.iter().for_each(|r| r.put(&mut bytes));
        let back: Vec<(Vec3, Option<[f32; 2]>)> = decode_all(&bytes, 2).unwrap();
        let bits = |r: &[(Vec3, Option<[f32; 2]>)]| -> Vec<u32> {
            r.iter().flat_map(|(a, b)| a.to_array().into_iter().chain(b.unwrap_or([0.0; 2])).map(f32::to_bits)).collect()
        };
        assert_eq!(bits(&back), bits(&v));
        assert!(decode_all::<(Vec3, Option<[f32; 2]>)>(&bytes, 3).is_none(), "too few bytes");
        assert!(decode_all::<(Vec3, Option<[f32; 2]>)>(&bytes[..bytes.len() - 1], 2).is_none());
        bytes.push(0);
        assert!(decode_all::<(Vec3, Option<[f32; 2]>)>(&bytes, 2).is_none(), "bytes left over");
    }
}
