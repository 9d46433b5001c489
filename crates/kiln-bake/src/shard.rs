//! The files of a sharded bake (docs/FORMAT.md, "Shard files"): a [`ShardPart`] is what
//! `kiln bake --shard I/N` writes (one round's per-texel results for a range of texels), a
//! [`Ledger`] what `kiln merge` keeps between rounds (every finished round's results for all
//! texels). Both are little-endian binary with a magic, a version, the bake's key (SHA-256 of
//! the input's bytes, the settings and the shard count: [`bake_key`]) and a SHA-256 trailer
//! over everything before it, so that a truncated or altered file is refused, never merged.
//! Both also carry the digest of the texels the machine that wrote them laid out
//! ([`texels_digest`]): the lightmap UV unwrap uses a solver whose SIMD kernels are chosen for
//! the CPU at run time, so machines of different kinds may chart a mesh differently, and
//! their shards must not be summed.
//!
//! Why rounds: the bake's cross-texel steps (the adaptive sampler's pooled variance and dark
//! floor, guiding learnt from neighbours, the denoiser, and every bounce reading the whole
//! previous bounce) need every texel's results of the loop before. So a sharded bake runs as
//! rounds, one per per-texel loop: each shard replays the ledger's rounds (no rays), gathers
//! its share of the next loop, and stops; the merge appends the shards' results in shard order
//! and either finishes the bake or asks for another round. DESIGN.md says more.

use sha2::{Digest, Sha256};

/// The first bytes of a shard file.
pub const PART_MAGIC: &[u8; 8] = b"KILNSHRD";
/// The first bytes of a ledger.
pub const LEDGER_MAGIC: &[u8; 8] = b"KILNLDGR";
/// The format version both files carry.
pub const SHARD_FORMAT: u32 = 2;
/// The most shards a bake may be split into (a file claiming more is refused before anything
/// is allocated for them).
pub const MAX_SHARDS: u32 = 4096;

/// The key of a sharded bake: SHA-256 over the input's bytes, the settings (a canonical text
/// of whatever changes the output) and the shard count, each length-prefixed.
pub fn bake_key(input: &[u8], settings: &str, count: u32) -> [u8; 32] {
    let mut h = Sha256::new();
    h.update(b"kiln shard key 1");
    h.update((input.len() as u64).to_le_bytes());
    h.update(input);
    h.update((settings.len() as u64).to_le_bytes());
    h.update(settings.as_bytes());
    h.update(count.to_le_bytes());
    h.finalize().into()
}

/// A digest of the scene as kiln read it (its `Debug` text, streamed through SHA-256): what a
/// `.gltf`'s buffers and images hold, which the input file's own bytes do not.
pub fn scene_digest(scene: &kiln_scene::Scene) -> [u8; 32] {
    struct Hashing(Sha256);
    impl std::fmt::Write for Hashing {
        fn write_str(&mut self, s: &str) -> std::fmt::Result {
            self.0.update(s.as_bytes());
            Ok(())
        }
    }
    let mut h = Hashing(Sha256::new());
    // Writing to a hash cannot fail.
    let _ = std::fmt::write(&mut h, format_args!("{scene:?}"));
    h.0.finalize().into()
}

/// SHA-256 over what a bake's texel jobs are (each job's page, texel and surface points, bit
/// for bit): two machines that agree on it give every texel the same work.
pub fn texels_digest<'a>(jobs: impl Iterator<Item = (u32, u32, u32, &'a [(glam::Vec3, glam::Vec3, f32)])>) -> [u8; 32] {
    let mut h = Sha256::new();
    h.update(b"kiln texels 1");
    for (page, x, y, points) in jobs {
        for v in [page, x, y, points.len() as u32] {
            h.update(v.to_le_bytes());
        }
        for (p, n, w) in points {
            for c in p.to_array().into_iter().chain(n.to_array()).chain([*w]) {
                h.update(c.to_bits().to_le_bytes());
            }
        }
    }
    h.finalize().into()
}

/// One shard's results of one round: records for texel jobs `start..end` of `jobs`.
#[derive(Clone, Debug, PartialEq)]
pub struct ShardPart {
    /// The bake's key ([`bake_key`]).
    pub key: [u8; 32],
    /// The texels its machine laid out ([`texels_digest`]).
    pub texels: [u8; 32],
    /// The id of the ledger this round continued ([`Ledger::id`]; zeros for the first round).
    pub ledger: [u8; 32],
    /// Shards in all (N).
    pub count: u32,
    /// This shard, from 0 (the command line shows it from 1).
    pub index: u32,
    /// The round (0: the first), which is the number of rounds the ledger held.
    pub round: u32,
    /// The loop the round gathered (e.g. "bounce 2, pass 1"), as the bake names it.
    pub name: String,
    /// Texel jobs in the whole bake.
    pub jobs: u32,
    /// The first job of this shard's range.
    pub start: u32,
    /// One past its last.
    pub end: u32,
    /// The records of jobs `start..end`, in job order (their bits exactly).
    pub records: Vec<u8>,
    /// The caller's own data (the command line keeps the input path and the bake's flags).
    pub meta: Vec<u8>,
}

/// One finished round: every job's record.
#[derive(Clone, Debug, PartialEq)]
pub struct Round {
    /// The loop it gathered.
    pub name: String,
    /// Texel jobs.
    pub jobs: u32,
    /// Every job's record, in job order.
    pub records: Vec<u8>,
}

/// What the merge keeps between rounds: the key, the shard count, the caller's data and every
/// finished round.
#[derive(Clone, Debug, PartialEq)]
pub struct Ledger {
    /// The bake's key.
    pub key: [u8; 32],
    /// The texels the shards of its rounds laid out ([`texels_digest`]; zeros before the
    /// first round).
    pub texels: [u8; 32],
    /// Shards in all.
    pub count: u32,
    /// The finished rounds, in order.
    pub rounds: Vec<Round>,
    /// The caller's own data, as the first round's first shard gave it.
    pub meta: Vec<u8>,
}

impl Ledger {
    /// A ledger with no rounds yet.
    pub fn new(key: [u8; 32], count: u32, meta: Vec<u8>) -> Ledger {
        Ledger { key, texels: [0; 32], count, rounds: Vec::new(), meta }
    }

    /// What shards of the next round name it by: zeros with no rounds, else the SHA-256 of
    /// its file.
    pub fn id(&self) -> [u8; 32] {
        if self.rounds.is_empty() {
            return [0; 32];
        }
        Sha256::digest(self.encode()).into()
    }

    /// The ledger with the next round appended: `parts` (each with a label, the file it came
    /// from, for messages) must be every shard of that round exactly once, of this bake.
    /// The error is one line that names the file (or the shard) at fault.
    pub fn append(&self, parts: &[(String, ShardPart)]) -> Result<Ledger, String> {
        let round = self.rounds.len() as u32;
        let n = self.count;
        let mut by_index: Vec<Option<&(String, ShardPart)>> = vec![None; n as usize];
        for labelled @ (label, p) in parts {
            if p.count != n {
                return Err(format!("{label}: shard {}/{} of a bake in {} shards, but this bake has {n}", p.index + 1, p.count, p.count));
            }
            if p.key != self.key {
                return Err(format!("{label}: a shard of another bake (its input, settings or shard count differ)"));
            }
            if p.round != round || p.ledger != self.id() {
                return Err(format!(
                    "{label}: a shard of round {} but the ledger is at round {} (bake the shards again from the current ledger)",
                    p.round + 1,
                    round + 1
                ));
            }
            let texels = if self.rounds.is_empty() { parts[0].1.texels } else { self.texels };
            if p.texels != texels {
                return Err(format!(
                    "{label}: its machine laid the lightmap texels out differently from {} ({MACHINES})",
                    if self.rounds.is_empty() { format!("{}'s", parts[0].0) } else { "the ledger's shards'".to_string() }
                ));
            }
            let slot = &mut by_index[p.index as usize];
            if let Some((other, _)) = slot {
                return Err(format!("{other} and {label} are both shard {}/{n}", p.index + 1));
            }
            *slot = Some(labelled);
        }
        let mut records = Vec::new();
        let (mut next, mut first): (u32, Option<&ShardPart>) = (0, None);
        for (i, slot) in by_index.iter().enumerate() {
            let Some((label, p)) = slot else {
                return Err(format!("shard {}/{n} of round {} is missing (give every shard, 1/{n} to {n}/{n})", i + 1, round + 1));
            };
            let same = first.is_none_or(|f| f.name == p.name && f.jobs == p.jobs);
            if !same || p.start != next || p.end < p.start || p.end > p.jobs {
                return Err(format!("{label}: its texels do not follow those of the shard before it (a damaged shard)"));
            }
            first.get_or_insert(p);
            next = p.end;
            records.extend_from_slice(&p.records);
        }
        let first = first.ok_or("no shards to merge")?;
        if next != first.jobs {
            return Err(format!("the shards of round {} end at texel {next} of {} (a damaged shard)", round + 1, first.jobs));
        }
        let mut ledger = self.clone();
        ledger.texels = first.texels;
        ledger.rounds.push(Round { name: first.name.clone(), jobs: first.jobs, records });
        Ok(ledger)
    }

    /// The ledger's file.
    pub fn encode(&self) -> Vec<u8> {
        let mut w = Writer::new(LEDGER_MAGIC);
        w.bytes(&self.key);
        w.bytes(&self.texels);
        w.u32(self.count);
        w.u32(self.rounds.len() as u32);
        for r in &self.rounds {
            w.text(&r.name);
            w.u32(r.jobs);
            w.blob(&r.records);
        }
        w.blob(&self.meta);
        w.finish()
    }

    /// Reads a ledger's file; the error says what is wrong with it.
    pub fn decode(bytes: &[u8]) -> Result<Ledger, String> {
        let mut r = Reader::open(bytes, LEDGER_MAGIC, "ledger")?;
        let (key, texels) = (r.array()?, r.array()?);
        let count = r.u32()?;
        let n = r.u32()?;
        let mut rounds = Vec::new();
        for _ in 0..n {
            rounds.push(Round { name: r.text()?, jobs: r.u32()?, records: r.blob()? });
        }
        let meta = r.blob()?;
        r.end()?;
        if count == 0 || count > MAX_SHARDS {
            return Err(format!("a ledger of {count} shards (1 to {MAX_SHARDS})"));
        }
        Ok(Ledger { key, texels, count, rounds, meta })
    }
}

impl ShardPart {
    /// The shard's file.
    pub fn encode(&self) -> Vec<u8> {
        let mut w = Writer::new(PART_MAGIC);
        w.bytes(&self.key);
        w.bytes(&self.texels);
        w.bytes(&self.ledger);
        for v in [self.count, self.index, self.round] {
            w.u32(v);
        }
        w.text(&self.name);
        for v in [self.jobs, self.start, self.end] {
            w.u32(v);
        }
        w.blob(&self.records);
        w.blob(&self.meta);
        w.finish()
    }

    /// Reads a shard's file; the error says what is wrong with it.
    pub fn decode(bytes: &[u8]) -> Result<ShardPart, String> {
        let mut r = Reader::open(bytes, PART_MAGIC, "shard")?;
        let (key, texels, ledger) = (r.array()?, r.array()?, r.array()?);
        let (count, index, round) = (r.u32()?, r.u32()?, r.u32()?);
        let name = r.text()?;
        let (jobs, start, end) = (r.u32()?, r.u32()?, r.u32()?);
        let (records, meta) = (r.blob()?, r.blob()?);
        r.end()?;
        if count == 0 || count > MAX_SHARDS || index >= count {
            return Err(format!("shard {} of {count}: not a shard of its bake (a damaged file)", index + 1));
        }
        Ok(ShardPart { key, texels, ledger, count, index, round, name, jobs, start, end, records, meta })
    }
}

/// Job `index`'s share of `count` shards when job `j` costs `cost[j]`: the contiguous range
/// whose costs' prefix sums reach from `total * index / count` to `total * (index + 1) /
/// count` (by job count where nothing costs anything). The same on every machine.
pub fn share(cost: &[u64], count: u32, index: u32) -> (usize, usize) {
    let total: u128 = cost.iter().map(|&c| c as u128).sum();
    if total == 0 {
        let n = cost.len() as u128;
        let at = |i: u32| (n * i as u128 / count as u128) as usize;
        return (at(index), at(index + 1));
    }
    // The first job whose prefix (costs before it) reaches the i-th boundary.
    let boundary = |i: u32| -> usize {
        if i >= count {
            return cost.len();
        }
        let target = total * i as u128;
        let mut prefix = 0u128;
        for (j, &c) in cost.iter().enumerate() {
            if prefix * count as u128 >= target {
                return j;
            }
            prefix += c as u128;
        }
        cost.len()
    };
    (boundary(index), boundary(index + 1))
}

/// Why two machines' texels may differ, and what to do, for messages.
pub const MACHINES: &str =
    "the lightmap UV unwrap's solver picks SIMD kernels for the CPU: bake every shard and the merge on machines of one CPU kind";

/// Little-endian fields with a magic and version at the front and a SHA-256 at the end.
struct Writer(Vec<u8>);

impl Writer {
    fn new(magic: &[u8; 8]) -> Writer {
        let mut v = magic.to_vec();
        v.extend_from_slice(&SHARD_FORMAT.to_le_bytes());
        Writer(v)
    }
    fn bytes(&mut self, b: &[u8]) {
        self.0.extend_from_slice(b);
    }
    fn u32(&mut self, v: u32) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn blob(&mut self, b: &[u8]) {
        self.0.extend_from_slice(&(b.len() as u64).to_le_bytes());
        self.0.extend_from_slice(b);
    }
    fn text(&mut self, s: &str) {
        self.blob(s.as_bytes());
    }
    fn finish(mut self) -> Vec<u8> {
        let sum: [u8; 32] = Sha256::digest(&self.0).into();
        self.0.extend_from_slice(&sum);
        self.0
    }
}

/// Reads what [`Writer`] wrote; every error is a short phrase for a one-line message.
struct Reader<'a>(&'a [u8]);

impl<'a> Reader<'a> {
    fn open(bytes: &'a [u8], magic: &[u8; 8], what: &str) -> Result<Reader<'a>, String> {
        if bytes.len() < 12 + 32 || &bytes[..8] != magic {
            return Err(format!("not a kiln {what} file"));
        }
        let version = u32::from_le_bytes(bytes[8..12].try_into().unwrap_or_default());
        if version != SHARD_FORMAT {
            return Err(format!("a {what} file of format {version}; this kiln reads format {SHARD_FORMAT}"));
        }
        let (body, sum) = bytes.split_at(bytes.len() - 32);
        if Sha256::digest(body).as_slice() != sum {
            return Err(format!("a damaged {what} file (truncated or altered: its checksum does not match)"));
        }
        Ok(Reader(&body[12..]))
    }
    fn take(&mut self, n: usize) -> Result<&'a [u8], String> {
        if self.0.len() < n {
            return Err("a damaged file (it ends inside a field)".into());
        }
        let (a, b) = self.0.split_at(n);
        self.0 = b;
        Ok(a)
    }
    fn array(&mut self) -> Result<[u8; 32], String> {
        Ok(self.take(32)?.try_into().unwrap_or_default())
    }
    fn u32(&mut self) -> Result<u32, String> {
        Ok(u32::from_le_bytes(self.take(4)?.try_into().unwrap_or_default()))
    }
    fn blob(&mut self) -> Result<Vec<u8>, String> {
        let n = u64::from_le_bytes(self.take(8)?.try_into().unwrap_or_default());
        let n = usize::try_from(n).map_err(|_| "a damaged file (a field longer than memory)".to_string())?;
        Ok(self.take(n)?.to_vec())
    }
    fn text(&mut self) -> Result<String, String> {
        String::from_utf8(self.blob()?).map_err(|_| "a damaged file (a name that is not UTF-8)".into())
    }
    fn end(&self) -> Result<(), String> {
        if self.0.is_empty() {
            Ok(())
        } else {
            Err("a damaged file (bytes after its last field)".into())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn part(index: u32, count: u32, range: (u32, u32)) -> ShardPart {
        ShardPart {
            key: bake_key(b"in", "settings", count),
            texels: [7; 32],
            ledger: [0; 32],
            count,
            index,
            round: 0,
            name: "direct light".into(),
            jobs: 10,
            start: range.0,
            end: range.1,
            records: (range.0..range.1).map(|i| i as u8).collect(),
            meta: b"meta".to_vec(),
        }
    }

    #[test]
    fn files_round_trip_and_damage_is_refused() {
        let p = part(1, 2, (4, 10));
        let bytes = p.encode();
        assert_eq!(ShardPart::decode(&bytes).unwrap(), p);
        for cut in [0, 11, bytes.len() - 1] {
            assert!(ShardPart::decode(&bytes[..cut]).is_err(), "cut at {cut}");
        }
        let mut flipped = bytes.clone();
        flipped[60] ^= 1;
        assert!(ShardPart::decode(&flipped).unwrap_err().contains("checksum"));
        assert!(Ledger::decode(&bytes).unwrap_err().contains("not a kiln ledger"));
        let l = Ledger::new(p.key, 2, b"m".to_vec()).append(&[("a".into(), part(0, 2, (0, 4))), ("b".into(), p)]).unwrap();
        assert_eq!(Ledger::decode(&l.encode()).unwrap(), l);
        assert_eq!(l.rounds[0].records, (0..10).collect::<Vec<u8>>());
        assert_ne!(l.id(), [0; 32]);
    }

    #[test]
    fn a_round_needs_every_shard_of_its_bake_once() {
        let l = Ledger::new(bake_key(b"in", "settings", 2), 2, Vec::new());
        let (a, b) = (("a.part".to_string(), part(0, 2, (0, 4))), ("b.part".to_string(), part(1, 2, (4, 10))));
        assert!(l.append(&[b.clone(), a.clone()]).is_ok(), "any order");
        assert!(l.append(std::slice::from_ref(&a)).unwrap_err().contains("shard 2/2 of round 1 is missing"));
        assert!(l.append(&[a.clone(), a.clone(), b.clone()]).unwrap_err().contains("a.part and a.part are both shard 1/2"));
        let mut foreign = b.clone();
        foreign.1.key = bake_key(b"other", "settings", 2);
        assert!(l.append(&[a.clone(), foreign]).unwrap_err().starts_with("b.part: a shard of another bake"));
        let three = ("c.part".to_string(), part(1, 3, (4, 10)));
        assert!(l.append(&[a.clone(), three]).unwrap_err().contains("c.part: shard 2/3 of a bake in 3 shards"));
        let mut late = b.clone();
        late.1.round = 1;
        assert!(l.append(&[a.clone(), late]).unwrap_err().contains("round 2 but the ledger is at round 1"));
        let mut elsewhere = b.clone();
        elsewhere.1.texels[0] ^= 1;
        let refused = l.append(&[a.clone(), elsewhere.clone()]).unwrap_err();
        assert!(refused.starts_with("b.part: its machine laid the lightmap texels out differently from a.part's"), "{refused}");
        // A later round's shards must agree with the ledger's too.
        let l = l.append(&[a.clone(), b.clone()]).unwrap();
        assert_eq!(l.texels, [7; 32]);
        let next = |mut p: (String, ShardPart)| {
            p.1.round = 1;
            p.1.ledger = l.id();
            p
        };
        let (mut a2, b2) = (next(a), next(elsewhere));
        a2.1.texels = b2.1.texels;
        assert!(l.append(&[a2, b2]).unwrap_err().contains("differently from the ledger's shards'"));
    }

    #[test]
    fn shares_tile_the_jobs_and_balance_their_cost() {
        let cost: Vec<u64> = (0..100).map(|i| if i < 50 { 1 } else { 3 }).collect();
        for n in 1..=7u32 {
            let ranges: Vec<_> = (0..n).map(|i| share(&cost, n, i)).collect();
            assert_eq!(ranges[0].0, 0);
            assert_eq!(ranges[n as usize - 1].1, 100);
            for w in ranges.windows(2) {
                assert_eq!(w[0].1, w[1].0);
            }
            let total: u64 = cost.iter().sum();
            for &(s, e) in &ranges {
                let c: u64 = cost[s..e].iter().sum();
                assert!(c.abs_diff(total / n as u64) <= 3, "{n} shards: {s}..{e} costs {c} of {total}");
            }
        }
        assert_eq!(share(&[0; 9], 3, 1), (3, 6), "no cost: by count");
    }
}
