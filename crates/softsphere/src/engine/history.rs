//! The contact histories of a neighbour list's touching pairs, kept in one buffer and updated in place.
//!
//! The histories are stored densely, in slot order, for the touching slots only, as one region per force-loop chunk
//! of rows (each with some room to grow). A chunk streams through its region and writes each contact's new record
//! back into the same region ([`InPlace`]): the store is never copied, so a contact costs its record once, not twice
//! (an old and a new buffer side by side), in the force loop and at a rebuild, which moves the carried records to
//! their new order in place ([`HistoryStore::carry`]). The layout (regions, their room) never changes a result: only
//! the order of the records does, which is the slot order.

use serde::{Deserialize, Deserializer, Serialize, Serializer};

use super::contact::{ContactState, PlainContact, Record};
use crate::contact::NormalHistory;

/// One chunk's part of the store: a ring of `cap` records from `start`, holding `len` records in order from `head`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Region {
    start: usize,
    len: usize,
    cap: usize,
    head: usize,
}

/// Room a region of `len` records gets to grow into before the store is laid out again.
fn room(len: usize) -> usize {
    len / 16 + 16
}

/// Marks a record that a rebuild drops, in [`HistoryStore::carry`]'s destinations (no slot of a list is this:
/// its row starts are u32, so it has at most u32::MAX slots).
pub const DROPPED: u32 = u32::MAX;

/// One bit per record: whether a rebuild's new slot sees the pair from the other body.
#[derive(Debug, Clone, Default)]
pub struct Flips(Vec<u64>);

impl Flips {
    pub fn push(&mut self, k: usize, flipped: bool) {
        if k / 64 >= self.0.len() {
            self.0.resize(k / 64 + 1, 0);
        }
        self.0[k / 64] |= (flipped as u64) << (k % 64);
    }

    pub fn get(&self, k: usize) -> bool {
        self.0.get(k / 64).is_some_and(|w| w >> (k % 64) & 1 == 1)
    }
}

/// Records of one kind in runs (one per chunk), each a ring in one buffer; the regions tile the buffer in order.
#[derive(Debug, Clone, Default)]
pub struct HistoryStore<R> {
    records: Vec<R>,
    regions: Vec<Region>,
    /// Contacts expected to begin at the next evaluation (after a rebuild: the list's overlapping pairs without a
    /// history), shared out as extra room by the layouts until then: many new contacts at once (the first
    /// evaluation of a packing) would otherwise overflow, and the overflow beside the store would double it.
    growth: usize,
}

/// A run's records in order: the part up to the ring's end, then the part from its start.
fn run_of<'a, R>(records: &'a [R], r: &Region) -> (&'a [R], &'a [R]) {
    let ring = &records[r.start..r.start + r.cap];
    if r.head + r.len <= r.cap {
        (&ring[r.head..r.head + r.len], &[])
    } else {
        (&ring[r.head..], &ring[..r.head + r.len - r.cap])
    }
}

/// One run, serialised as a sequence.
struct RunRef<'a, R>((&'a [R], &'a [R]));

impl<R: Serialize> Serialize for RunRef<'_, R> {
    fn serialize<S: Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        s.collect_seq(self.0 .0.iter().chain(self.0 .1))
    }
}

impl<R: Record> PartialEq for HistoryStore<R> {
    /// The same runs of records (room and layout aside).
    fn eq(&self, other: &Self) -> bool {
        self.regions.len() == other.regions.len() && self.runs().zip(other.runs()).all(|(a, b)| a.0.iter().chain(a.1).eq(b.0.iter().chain(b.1)))
    }
}

impl<R: Record + Serialize> Serialize for HistoryStore<R> {
    /// As the runs, a sequence of sequences (what checkpoints held when the runs were vectors).
    fn serialize<S: Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        s.collect_seq(self.runs().map(RunRef))
    }
}

impl<'de, R: Record + Deserialize<'de>> Deserialize<'de> for HistoryStore<R> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        Ok(HistoryStore::from_runs(Vec::<Vec<R>>::deserialize(d)?))
    }
}

impl<R: Record> HistoryStore<R> {
    /// The runs given, each with room to grow.
    pub fn from_runs(runs: Vec<Vec<R>>) -> Self {
        let mut records = Vec::with_capacity(runs.iter().map(|r| r.len() + room(r.len())).sum());
        let mut regions = Vec::with_capacity(runs.len());
        for run in runs {
            let (len, cap) = (run.len(), run.len() + room(run.len()));
            regions.push(Region { start: records.len(), len, cap, head: 0 });
            records.extend(run);
            records.resize(records.len() + cap - len, R::default());
        }
        HistoryStore { records, regions, growth: 0 }
    }

    /// The records of each run, in order, as the two parts of its ring.
    fn runs(&self) -> impl Iterator<Item = (&[R], &[R])> + '_ {
        self.regions.iter().map(|r| run_of(&self.records, r))
    }

    pub fn to_runs(&self) -> Vec<Vec<R>> {
        self.runs().map(|(a, b)| a.iter().chain(b).copied().collect()).collect()
    }

    /// Every record, in slot order.
    pub fn iter(&self) -> impl Iterator<Item = &R> + '_ {
        self.runs().flat_map(|(a, b)| a.iter().chain(b))
    }

    pub fn run_lengths(&self) -> Vec<usize> {
        self.regions.iter().map(|r| r.len).collect()
    }

    pub fn run_count(&self) -> usize {
        self.regions.len()
    }

    pub fn total(&self) -> usize {
        self.regions.iter().map(|r| r.len).sum()
    }

    /// The same records converted one by one, in the same runs.
    pub fn map<S: Record>(&self, f: impl Fn(&R) -> S) -> HistoryStore<S> {
        let mut out = HistoryStore::from_runs(self.runs().map(|(a, b)| a.iter().chain(b).map(&f).collect()).collect());
        out.growth = self.growth;
        if out.growth > 0 {
            // The room expected, made now: a split into as many runs would not lay the store out again.
            let lengths = out.run_lengths();
            out.relayout(&lengths, Vec::new());
        }
        out
    }

    /// Lays the records out as runs of `lengths` (summing to the total), each with room to grow, where the records
    /// in order are each region's followed by its `extras` (none, or one vector per region). In place: each ring is
    /// turned to start at its head and the records packed to the front, then each new run moved to its place from
    /// the last one back, every record moving towards the end (the buffer grows by the room only).
    fn relayout(&mut self, lengths: &[usize], extras: Vec<Vec<R>>) {
        debug_assert!(extras.is_empty() || extras.len() == self.regions.len());
        // Pack: each region's records to the front, in order; `packed` holds where each region's records now are.
        let mut packed = Vec::with_capacity(self.regions.len());
        let mut front = 0usize;
        for r in &self.regions {
            self.records[r.start..r.start + r.cap].rotate_left(r.head);
            if r.start != front {
                self.records.copy_within(r.start..r.start + r.len, front);
            }
            packed.push(front);
            front += r.len;
        }
        let total = front + extras.iter().map(Vec::len).sum::<usize>();
        assert_eq!(lengths.iter().sum::<usize>(), total, "a layout for every record");
        let mut regions = Vec::with_capacity(lengths.len());
        let mut start = 0usize;
        let extra = self.growth.div_ceil(lengths.len().max(1));
        for &len in lengths {
            let cap = len + room(len) + extra;
            regions.push(Region { start, len, cap, head: 0 });
            start += cap;
        }
        // Exactly: a doubled buffer's pages, once touched, would stay resident.
        let size = start.max(front);
        self.records.reserve_exact(size.saturating_sub(self.records.len()));
        self.records.resize(size, R::default());
        // Segments in logical order: (logical first index, source: Ok(packed position) or Err(region of the
        // extras), length). Moved from the last back: each lands at or after where it is, and the segments not yet
        // moved lie wholly before it.
        let mut segments: Vec<(usize, Result<usize, usize>, usize)> = Vec::with_capacity(2 * self.regions.len());
        let mut logical = 0usize;
        for (k, (r, &at)) in self.regions.iter().zip(&packed).enumerate() {
            segments.push((logical, Ok(at), r.len));
            logical += r.len;
            if let Some(e) = extras.get(k) {
                segments.push((logical, Err(k), e.len()));
                logical += e.len();
            }
        }
        // The first logical index of each new region.
        let mut first_logical = Vec::with_capacity(regions.len());
        let mut acc = 0usize;
        for r in &regions {
            first_logical.push(acc);
            acc += r.len;
        }
        for &(first, source, len) in segments.iter().rev() {
            // The segment may straddle new regions: split it at their boundaries, last piece first.
            let mut end = first + len;
            while end > first {
                let g = first_logical.partition_point(|&f| f < end) - 1;
                let piece_first = first.max(first_logical[g]);
                let dest = regions[g].start + (piece_first - first_logical[g]);
                let (offset, count) = (piece_first - first, end - piece_first);
                match source {
                    Ok(at) if at + offset == dest => {}
                    Ok(at) => self.records.copy_within(at + offset..at + offset + count, dest),
                    Err(k) => self.records[dest..dest + count].copy_from_slice(&extras[k][offset..offset + count]),
                }
                end = piece_first;
            }
        }
        self.records.truncate(start);
        if self.records.capacity() > 2 * start + 1024 {
            // Far fewer contacts than the buffer was made for (a packing that loosened): give the pages back.
            self.records.shrink_to(start);
        }
        self.regions = regions;
    }

    /// Lays the store out as runs of `lengths` if it is not so already.
    pub fn split(&mut self, lengths: &[usize]) {
        if self.run_lengths() != lengths {
            self.relayout(lengths, Vec::new());
        }
    }

    /// A writer for each run, for the chunks to update their runs in place.
    pub fn writers(&mut self) -> Vec<InPlace<'_, R>> {
        let mut rest: &mut [R] = &mut self.records;
        let mut out = Vec::with_capacity(self.regions.len());
        for r in &self.regions {
            let (ring, tail) = std::mem::take(&mut rest).split_at_mut(r.cap);
            out.push(InPlace::new(ring, r.len, r.head));
            rest = tail;
        }
        out
    }

    /// Takes what each chunk's writer left (in run order). Only a run that outgrew its room moves the store.
    pub fn finish(&mut self, results: Vec<Rewritten<R>>) {
        assert_eq!(results.len(), self.regions.len(), "one result per run");
        for (r, w) in self.regions.iter_mut().zip(&results) {
            debug_assert!(w.len <= r.cap && (w.head < r.cap || r.cap == 0));
            (r.len, r.head) = (w.len, w.head);
        }
        // The expected room lasts until this evaluation's end: a layout for an overflow gives the usual room.
        self.growth = 0;
        if results.iter().any(|w| !w.overflow.is_empty()) {
            let lengths: Vec<usize> = results.iter().map(|w| w.len + w.overflow.len()).collect();
            self.relayout(&lengths, results.into_iter().map(|w| w.overflow).collect());
        }
    }

    /// Moves each record to its place after a rebuild: `dest[k]`, for the k-th record in slot order, is its rank
    /// among the new list's touching slots, or [`DROPPED`]; `flips` marks the records whose new slot sees the pair
    /// from the other body. `kept` ranks are given, each once. In place, by following the permutation's cycles;
    /// the store is then one run, with room for `growth` new contacts besides (until the next evaluation's end).
    /// `dest` is used up.
    pub fn carry(&mut self, mut dest: Vec<u32>, flips: &Flips, kept: usize, growth: usize) {
        assert_eq!(dest.len(), self.total(), "a destination for every record");
        let total = self.total();
        self.growth = 0;
        self.relayout(&[total], Vec::new());
        let records = &mut self.records[..total];
        // The dropped records take the places after the kept ones, in order, so that dest is a permutation.
        let mut next = kept as u32;
        for (k, (d, rec)) in dest.iter_mut().zip(records.iter_mut()).enumerate() {
            if *d == DROPPED {
                *d = next;
                next += 1;
            } else if flips.get(k) {
                *rec = rec.reversed();
            }
        }
        assert_eq!(next as usize, total, "each kept rank given once");
        for i in 0..total {
            // Each swap puts the record now at i where it belongs.
            while dest[i] as usize != i {
                let d = dest[i] as usize;
                assert!(dest[d] as usize != d, "two records for the new rank {d}");
                records.swap(i, d);
                dest.swap(i, d);
            }
        }
        drop(dest);
        self.regions = vec![Region { start: 0, len: kept, cap: self.records.len(), head: 0 }];
        self.growth = growth;
        self.relayout(&[kept], Vec::new());
    }
}

/// What a chunk's writer leaves: its run's new length and head in its ring, and the records that did not fit.
pub struct Rewritten<R> {
    len: usize,
    head: usize,
    overflow: Vec<R>,
}

/// Reads a chunk's old records in order and writes its new ones into the same ring, starting where the old ones end,
/// in the free part of the ring (its room), which the reads keep freeing ahead: nothing moves. Only when new contacts
/// outnumber the ended ones by more than the room would a write reach an unread record: from there on the new
/// records go to an overflow (after the ring's, in order), which [`HistoryStore::finish`] places.
pub struct InPlace<'a, R> {
    ring: &'a mut [R],
    /// Old records still to read, and the position of the next one.
    unread: usize,
    read_at: usize,
    /// New records written into the ring, the position of the next one, and where the first went.
    written: usize,
    write_at: usize,
    first: usize,
    overflow: Vec<R>,
}

impl<'a, R: Copy> InPlace<'a, R> {
    /// The ring holds `old` records from `head`.
    pub fn new(ring: &'a mut [R], old: usize, head: usize) -> Self {
        let cap = ring.len();
        debug_assert!(old <= cap && (head < cap || cap == 0));
        let first = if cap == 0 { 0 } else { (head + old) % cap };
        InPlace { ring, unread: old, read_at: head, written: 0, write_at: first, first, overflow: Vec::new() }
    }

    /// Where the next old record is, in order (read it with [`InPlace::old`] before the next push).
    #[inline(always)]
    pub fn next_old(&mut self) -> Option<usize> {
        if self.unread == 0 {
            return None;
        }
        let at = self.read_at;
        self.unread -= 1;
        self.read_at += 1;
        if self.read_at == self.ring.len() {
            self.read_at = 0;
        }
        Some(at)
    }

    /// The old record `next_old` placed at `at` (a reference into the ring: no copy on the way to the force).
    #[inline(always)]
    pub fn old(&self, at: usize) -> &R {
        &self.ring[at]
    }

    /// Where the next new record goes, or None once the new records have used up the room (they go to the
    /// overflow from then on). The next position is free while the new records and the unread old ones fill less
    /// than the ring, and nothing has overflowed yet (what overflowed comes after it).
    #[inline(always)]
    fn next_slot(&mut self) -> Option<usize> {
        if self.written + self.unread < self.ring.len() && self.overflow.is_empty() {
            let at = self.write_at;
            self.written += 1;
            self.write_at += 1;
            if self.write_at == self.ring.len() {
                self.write_at = 0;
            }
            Some(at)
        } else {
            None
        }
    }

    /// Appends a new record.
    #[inline(always)]
    pub fn push(&mut self, record: R) {
        match self.next_slot() {
            Some(at) => self.ring[at] = record,
            None => self.push_past_room(record),
        }
    }

    #[cold]
    #[inline(never)]
    fn push_past_room(&mut self, record: R) {
        self.overflow.push(record);
    }

    /// The run's new length and head, and the overflow. Every old record must have been read.
    pub fn finish(self) -> Rewritten<R> {
        debug_assert!(self.unread == 0, "an old record was not read");
        Rewritten { len: self.written, head: self.first, overflow: self.overflow }
    }
}

impl<R: Record> InPlace<'_, R> {
    /// Appends the record of the state `c`, written field by field into its place (see `Record::assign`).
    #[inline(always)]
    pub fn push_state(&mut self, c: &ContactState) {
        match self.next_slot() {
            Some(at) => self.ring[at].assign(c),
            None => self.push_past_room(R::from_state(c)),
        }
    }
}

/// The histories of the touching pairs of a neighbour list, in the record their law needs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", from = "StoredHistories")]
pub enum PairHistories {
    /// With the normal model's history (hysteretic laws).
    Full(HistoryStore<ContactState>),
    Plain(HistoryStore<PlainContact>),
}

/// What a checkpoint holds: the tagged runs, or (checkpoints written before the plain records) bare runs of whole
/// states, which the first evaluation converts for a law without history.
#[derive(Deserialize)]
#[serde(untagged)]
enum StoredHistories {
    Tagged(TaggedHistories),
    Bare(Vec<Vec<ContactState>>),
}

#[derive(Deserialize)]
#[serde(rename_all = "snake_case")]
enum TaggedHistories {
    Full(Vec<Vec<ContactState>>),
    Plain(Vec<Vec<PlainContact>>),
}

impl From<StoredHistories> for PairHistories {
    fn from(s: StoredHistories) -> Self {
        match s {
            StoredHistories::Tagged(TaggedHistories::Full(runs)) | StoredHistories::Bare(runs) => PairHistories::Full(HistoryStore::from_runs(runs)),
            StoredHistories::Tagged(TaggedHistories::Plain(runs)) => PairHistories::Plain(HistoryStore::from_runs(runs)),
        }
    }
}

impl Default for PairHistories {
    fn default() -> Self {
        PairHistories::Plain(HistoryStore::default())
    }
}

impl PairHistories {
    pub fn is_full(&self) -> bool {
        matches!(self, PairHistories::Full(_))
    }

    /// Length of each run.
    pub fn run_lengths(&self) -> Vec<usize> {
        match self {
            PairHistories::Full(s) => s.run_lengths(),
            PairHistories::Plain(s) => s.run_lengths(),
        }
    }

    pub fn total(&self) -> usize {
        match self {
            PairHistories::Full(s) => s.total(),
            PairHistories::Plain(s) => s.total(),
        }
    }

    /// See [`HistoryStore::carry`].
    pub fn carry(&mut self, dest: Vec<u32>, flips: &Flips, kept: usize, growth: usize) {
        match self {
            PairHistories::Full(s) => s.carry(dest, flips, kept, growth),
            PairHistories::Plain(s) => s.carry(dest, flips, kept, growth),
        }
    }

    /// The same histories in the record a law with (or without) a normal history needs; a contact that gains a
    /// normal history this way starts with `fresh` (the new law's `new_history`: on its loading line).
    pub fn converted(self, has_history: bool, fresh: NormalHistory) -> Self {
        match (self, has_history) {
            (PairHistories::Plain(s), true) => PairHistories::Full(s.map(|c| ContactState { normal: fresh, ..c.state() })),
            (PairHistories::Full(s), false) => PairHistories::Plain(s.map(PlainContact::from_state)),
            (same, _) => same,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A record that is its own label: the tests follow where each one goes.
    fn rec(label: u32) -> PlainContact {
        PlainContact { shear: [label as f64, 0.0, 0.0], overlap: 0.0, normal_force: 0.0 }
    }

    fn label(r: &PlainContact) -> u32 {
        r.shear[0] as u32
    }

    fn labels(s: &HistoryStore<PlainContact>) -> Vec<Vec<u32>> {
        s.to_runs().iter().map(|run| run.iter().map(label).collect()).collect()
    }

    /// Deterministic pseudo-random numbers (xorshift), no dependency.
    struct Rng(u64);
    impl Rng {
        fn below(&mut self, n: u64) -> u64 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            self.0 % n
        }
    }

    #[test]
    fn relayout_keeps_the_order_across_any_split() {
        let mut s = HistoryStore::from_runs(vec![(0..10).map(rec).collect(), vec![], (10..13).map(rec).collect()]);
        s.split(&[4, 9]);
        assert_eq!(labels(&s), vec![(0..4).collect::<Vec<_>>(), (4..13).collect()]);
        s.split(&[13]);
        assert_eq!(labels(&s), vec![(0..13).collect::<Vec<_>>()]);
        s.split(&[0, 13, 0]);
        assert_eq!(labels(&s), vec![vec![], (0..13).collect(), vec![]]);
    }

    #[test]
    fn in_place_updates_equal_a_copy_into_a_new_buffer() {
        // Each chunk reads its old records in order and, contact by contact, keeps one (rewritten), drops one or
        // starts a new one: the in-place store must hold what writing into fresh vectors gives, through runs that
        // grow past their room and shrink.
        let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
        let mut store = HistoryStore::from_runs(vec![(0..50).map(rec).collect(), (50..60).map(rec).collect()]);
        let mut reference = store.to_runs();
        let mut fresh = 1000u32;
        for round in 0..200 {
            // Growth (new contacts, none ending: past the room) in some rounds and shrinkage in others.
            let (p_new, p_drop) = if round % 40 < 20 { (1, 0) } else { (1, 3) };
            let mut results = Vec::new();
            let mut expected = Vec::new();
            for (mut w, old_run) in store.writers().into_iter().zip(&reference) {
                let mut out = Vec::new();
                let mut k = 0;
                while k < old_run.len() || rng.below(4) == 0 {
                    let r = rng.below(10);
                    if r < p_new || k == old_run.len() {
                        w.push(rec(fresh));
                        out.push(rec(fresh));
                        fresh += 1;
                        continue;
                    }
                    let at = w.next_old().expect("an old record");
                    let prev = *w.old(at);
                    assert_eq!(label(&prev), label(&old_run[k]), "round {round}: old records read in order");
                    k += 1;
                    if r >= 10 - p_drop {
                        continue;
                    }
                    // Rewritten: a record left stale in the buffer would show.
                    let kept = rec(fresh);
                    fresh += 1;
                    w.push(kept);
                    out.push(kept);
                }
                results.push(w.finish());
                expected.push(out);
            }
            store.finish(results);
            assert_eq!(store.to_runs(), expected, "round {round}");
            reference = expected;
            if round % 50 == 49 {
                // Another thread count: the runs re-cut.
                let total = store.total();
                store.split(&[total / 3, total - total / 3]);
                let flat: Vec<PlainContact> = reference.concat();
                reference = vec![flat[..total / 3].to_vec(), flat[total / 3..].to_vec()];
                assert_eq!(store.to_runs(), reference);
            }
        }
    }

    #[test]
    fn carry_moves_each_record_to_its_rank_and_drops_the_rest() {
        let mut rng = Rng(12345);
        for total in [0usize, 1, 7, 300] {
            let mut store = HistoryStore::from_runs(vec![(0..total as u32 / 2).map(rec).collect(), (total as u32 / 2..total as u32).map(rec).collect()]);
            // A random injection of the kept records into 0..kept.
            let mut ranks: Vec<u32> = (0..total as u32).collect();
            for k in (1..total).rev() {
                ranks.swap(k, rng.below(k as u64 + 1) as usize);
            }
            let kept = total * 2 / 3;
            let mut dest = vec![DROPPED; total];
            let mut flips = Flips::default();
            let mut expected = vec![rec(0); kept];
            for (place, &rank) in ranks.iter().enumerate() {
                if (rank as usize) < kept {
                    let flip = rng.below(2) == 1;
                    dest[place] = rank;
                    flips.push(place, flip);
                    let r = rec(place as u32);
                    expected[rank as usize] = if flip { r.reversed() } else { r };
                }
            }
            store.carry(dest, &flips, kept, 0);
            assert_eq!(store.to_runs(), vec![expected], "{total} records");
        }
    }

    #[test]
    fn the_contacts_a_rebuild_expects_fit_without_overflow() {
        // The first evaluation of a pressed packing: every contact is new. The room made at the rebuild (and kept
        // through the split into chunks) holds them, so no overflow doubles the store.
        let mut store: HistoryStore<PlainContact> = HistoryStore::default();
        store.carry(Vec::new(), &Flips::default(), 0, 10_000);
        store.split(&[0, 0]);
        let results: Vec<Rewritten<PlainContact>> = store
            .writers()
            .into_iter()
            .map(|mut w| {
                (0..5_000).for_each(|k| w.push(rec(k)));
                w.finish()
            })
            .collect();
        assert!(results.iter().all(|r| r.overflow.is_empty() && r.len == 5_000));
        store.finish(results);
        assert_eq!(store.run_lengths(), vec![5_000, 5_000]);
        // The extra room lasts one evaluation: a later layout gives the usual room.
        store.split(&[10_000]);
        assert_eq!(store.records.len(), 10_000 + room(10_000));
        // A change of record (another law) keeps the room expected, in one run as in several.
        let mut fresh: HistoryStore<PlainContact> = HistoryStore::default();
        fresh.carry(Vec::new(), &Flips::default(), 0, 10_000);
        let mut full = fresh.map(|c| ContactState { shear: c.shear, ..ContactState::default() });
        let mut w = full.writers().pop().unwrap();
        (0..10_000).for_each(|_| w.push(ContactState::default()));
        assert!(w.finish().overflow.is_empty());
    }

    #[test]
    #[should_panic(expected = "two records for the new rank")]
    fn carry_refuses_two_records_for_one_slot() {
        // A corrupt list (one pair listed twice) must stop, not loop for ever.
        let mut store = HistoryStore::from_runs(vec![vec![rec(0), rec(1), rec(2)]]);
        store.carry(vec![1, 1, DROPPED], &Flips::default(), 2, 0);
    }

    #[test]
    fn checkpoints_hold_the_runs_without_their_room() {
        let mut s = HistoryStore::from_runs(vec![(0..20).map(rec).collect(), (20..25).map(rec).collect()]);
        s.split(&[10, 15]);
        let text = serde_json::to_string(&s).unwrap();
        let runs: Vec<Vec<PlainContact>> = serde_json::from_str(&text).unwrap();
        assert_eq!(runs, s.to_runs());
        assert_eq!(serde_json::from_str::<HistoryStore<PlainContact>>(&text).unwrap(), s);
    }
}
