//! Streaming (tutorial, "Out-of-Core Data Management"; Ljung et al. 2004): a
//! multiresolution volume whose blocks stay on disk is drawn from an atlas of a
//! fixed number of 16³ pages, filled in the background while frames go on.
//!
//! A page is given to one level at a time and holds [`blocks_per_page`] slots of
//! it. Per block the stream keeps the level the TF-based selection wants and the
//! level the index shows:
//!
//! - at the start every block shows its mean, which the index holds (the 1³
//!   level, sampled exactly as a block at level 4): the first frame reads nothing;
//! - wanted levels that are not resident are requested from reader threads,
//!   coarsest first, a bounded number at a time. Frames never wait for them: each
//!   [`BlockStream::update`] takes what has arrived, up to a byte budget, and
//!   returns the texel writes and index changes for the renderer to upload;
//! - an arrived level takes a slot: a free slot of its level, else a free page,
//!   else the slot of the least recently wanted block that is no longer wanted
//!   (an LRU cache over TF changes). If the pages are fragmented, the blocks of the
//!   emptiest page of a level are read again into the holes of its other pages;
//! - a TF change ([`BlockStream::retarget`]) shows at once every wanted level that
//!   is still resident, and requests the rest while the old levels stay shown.
//!
//! When the volume's blocks carry precomputed gradients, every level read brings
//! them too and the writes fill the gradient atlas (same layout) with the values.
//!
//! The renderer owns the GPU side (`lumivox_render::VolumeStream`); this module
//! holds the bookkeeping, so it is tested without a GPU.

use std::cmp::Reverse;
use std::collections::{BTreeMap, BinaryHeap, HashMap, HashSet, VecDeque};
use std::sync::Arc;

use crossbeam_channel::{Receiver, Sender};

use crate::atlas::{IndexEntry, PAGE_TEXELS, blocks_per_page};
use crate::blocks::{BLOCK_EDGE, LEVELS, MultiresVolume, level_edge, level_voxels};
use crate::lod::Selection;
use crate::plan::{INDEX_BYTES_PER_BLOCK, SKIPPING_BYTES_PER_BLOCK};
use crate::{BlockSource, LevelSamples, MultiresError};

/// The coarsest level: its one value is the block's mean, which the index holds,
/// so it never takes a slot.
const MEAN_LEVEL: u8 = LEVELS as u8 - 1;

/// How a stream reads and hands out blocks.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StreamConfig {
    /// Reader threads.
    pub readers: usize,
    /// Texel bytes requested from the readers and not yet taken by an update,
    /// at most (what waits in host memory).
    pub max_in_flight_bytes: u64,
    /// Texel bytes one update hands out, at most (what a frame uploads).
    pub upload_bytes_per_update: u64,
}

impl Default for StreamConfig {
    fn default() -> Self {
        Self {
            readers: 2,
            max_in_flight_bytes: 64 << 20,
            upload_bytes_per_update: 32 << 20,
        }
    }
}

/// A box of atlas texels to write: `extent` texels per axis at `offset`, values
/// normalised × 65535, x fastest; and the same box of the gradient atlas
/// (`crate::Atlas::gradients`), empty when the stream carries no gradients.
#[derive(Debug, Clone, PartialEq)]
pub struct AtlasWrite {
    pub offset: [u32; 3],
    pub extent: [u32; 3],
    pub values: Vec<u16>,
    pub gradients: Vec<[u16; 4]>,
}

/// What one update hands the renderer.
#[derive(Debug, Default)]
pub struct StreamUpdate {
    /// The arrived blocks' texels. Pages whose every block arrived in this update
    /// are written whole, and runs of them along x as one box, so that a large
    /// update is a few large writes rather than one per block.
    pub writes: Vec<AtlasWrite>,
    /// Blocks placed.
    pub blocks: usize,
    /// The z-slices of the block index whose texels changed, ascending.
    pub index_slices: Vec<u32>,
}

/// A block placed in this update.
struct Placed {
    block: u32,
    page: u32,
    slot: u32,
    level: u8,
    samples: LevelSamples,
}

/// Counters since the stream began.
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
pub struct StreamStats {
    /// Levels read by the readers and taken by updates.
    pub blocks_loaded: u64,
    /// Their texel bytes (after decompression).
    pub bytes_loaded: u64,
    /// Levels written into the atlas.
    pub blocks_uploaded: u64,
    /// Resident levels dropped for room (LRU), and those dropped to defragment.
    pub evictions: u64,
    pub compaction_reloads: u64,
    /// Arrivals no longer wanted when they came (the TF changed meanwhile).
    pub discarded: u64,
}

#[derive(Debug, Clone)]
struct Page {
    level: Option<u8>,
    /// Free slots, and the block in each slot.
    free: Vec<u32>,
    occupants: Vec<Option<u32>>,
    /// Listed in `BlockStream::open` (has a free slot).
    open: bool,
}

#[derive(Debug, Clone, Copy)]
struct Slot {
    page: u32,
    slot: u32,
    /// The last selection (generation) that wanted this level of this block.
    last_wanted: u64,
}

struct Arrival {
    block: u32,
    level: u8,
    samples: Result<LevelSamples, MultiresError>,
}

/// The largest near-cubic grid of at most `pages` pages inside a texture of
/// `max_dim` texels per axis; `None` for no page.
pub fn page_grid_within(pages: u64, max_dim: u32) -> Option<[u32; 3]> {
    let per_axis = u64::from((max_dim / BLOCK_EDGE).max(1));
    let pages = pages.min(per_axis.pow(3));
    let mut side = (pages as f64).cbrt().floor() as u64;
    // cbrt rounding: the largest side with side³ ≤ pages.
    while (side + 1).pow(3) <= pages {
        side += 1;
    }
    while side > 0 && side.pow(3) > pages {
        side -= 1;
    }
    if side == 0 {
        return None;
    }
    let z = (pages / (side * side)).min(per_axis);
    Some([side as u32, side as u32, z as u32])
}

/// The atlas pages a GPU budget of `budget_bytes` leaves for a volume of
/// `blocks` blocks once its index and skipping grid are paid for, at
/// `texel_bytes` per atlas texel (`MultiresVolume::atlas_texel_bytes`).
pub fn pages_for_budget(budget_bytes: u64, blocks: u64, texel_bytes: u64) -> u64 {
    let per_block = blocks * (INDEX_BYTES_PER_BLOCK + SKIPPING_BYTES_PER_BLOCK);
    budget_bytes.saturating_sub(per_block) / (PAGE_TEXELS * texel_bytes)
}

/// The streaming state of one multiresolution volume.
pub struct BlockStream {
    grid: [u32; 3],
    page_grid: [u32; 3],
    pages: Vec<Page>,
    free_pages: Vec<u32>,
    /// Per level, the pages of that level with a free slot.
    open: [Vec<u32>; LEVELS],
    slots: HashMap<(u32, u8), Slot>,
    /// What the GPU index shows, per block.
    index: Vec<IndexEntry>,
    wanted: Vec<Option<u8>>,
    /// Blocks whose wanted level is not shown.
    unmet: usize,
    generation: u64,
    /// Resident levels no longer wanted, least recently wanted first (checked
    /// when popped: an entry may have been wanted again or dropped since).
    unwanted: BinaryHeap<Reverse<(u64, u32, u8)>>,
    queue: VecDeque<(u32, u8)>,
    in_flight: HashSet<(u32, u8)>,
    in_flight_bytes: u64,
    requests: Sender<(u32, u8)>,
    arrivals: Receiver<Arrival>,
    dirty_slices: Vec<bool>,
    /// A read that failed, reported by the next update.
    failed: Option<MultiresError>,
    config: StreamConfig,
    stats: StreamStats,
    /// Levels come with their gradients.
    gradients: bool,
}

impl std::fmt::Debug for BlockStream {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("BlockStream")
            .field("page_grid", &self.page_grid)
            .field("resident", &self.slots.len())
            .field("unmet", &self.unmet)
            .field("in_flight", &self.in_flight.len())
            .field("stats", &self.stats)
            .finish_non_exhaustive()
    }
}

impl BlockStream {
    /// A stream of `volume`'s blocks read from `source` into an atlas of
    /// `page_grid` pages (see [`page_grid_within`]). Every block shows its mean
    /// until [`BlockStream::retarget`] says which levels to bring in.
    pub fn new(
        volume: &MultiresVolume,
        source: Arc<dyn BlockSource + Send + Sync>,
        page_grid: [u32; 3],
        config: StreamConfig,
    ) -> Result<Self, MultiresError> {
        let page_count = page_grid.iter().map(|&p| p as usize).product::<usize>();
        let (requests, request_rx) = crossbeam_channel::unbounded::<(u32, u8)>();
        let (arrival_tx, arrivals) = crossbeam_channel::unbounded();
        let gradients = volume.gradients.is_some();
        for _ in 0..config.readers.max(1) {
            let (rx, tx, source) = (request_rx.clone(), arrival_tx.clone(), source.clone());
            std::thread::Builder::new()
                .name("lumivox block reader".into())
                .spawn(move || {
                    // Ends when the stream (the requests' sender) is dropped.
                    for (block, level) in rx.iter() {
                        // A reader that panics reports it as a failed read.
                        let samples =
                            std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                                source.level_samples(block as usize, level as usize, gradients)
                            }))
                            .unwrap_or(Err(MultiresError::ReadersStopped));
                        if tx
                            .send(Arrival {
                                block,
                                level,
                                samples,
                            })
                            .is_err()
                        {
                            break;
                        }
                    }
                })
                .map_err(MultiresError::Reader)?;
        }
        let index = volume
            .blocks
            .iter()
            .map(|b| IndexEntry {
                offset: [0; 3],
                level: None,
                mean: b.mean,
            })
            .collect();
        Ok(Self {
            grid: volume.grid,
            page_grid,
            pages: vec![
                Page {
                    level: None,
                    free: Vec::new(),
                    occupants: Vec::new(),
                    open: false,
                };
                page_count
            ],
            free_pages: (0..page_count as u32).rev().collect(),
            open: Default::default(),
            slots: HashMap::new(),
            index,
            wanted: vec![None; volume.blocks.len()],
            unmet: 0,
            generation: 0,
            unwanted: BinaryHeap::new(),
            queue: VecDeque::new(),
            in_flight: HashSet::new(),
            in_flight_bytes: 0,
            requests,
            arrivals,
            dirty_slices: vec![false; volume.grid[2] as usize],
            failed: None,
            config,
            stats: StreamStats::default(),
            gradients,
        })
    }

    /// Host bytes of one block's level: its values, and gradients if carried (the
    /// texel bytes it takes in the atlases).
    fn level_bytes(&self, level: u8) -> u64 {
        level_voxels(level as usize) as u64 * crate::plan::texel_bytes(self.gradients)
    }

    /// Atlas texels per axis.
    pub fn atlas_dims(&self) -> [u32; 3] {
        self.page_grid.map(|p| p * BLOCK_EDGE)
    }

    /// Pages of the atlas.
    pub fn capacity_pages(&self) -> u64 {
        self.pages.len() as u64
    }

    /// What the index shows, per block.
    pub fn index(&self) -> &[IndexEntry] {
        &self.index
    }

    /// The index texels of z-slice `z` (`Rgba16Uint`, x fastest).
    pub fn index_slice(&self, z: u32) -> Vec<[u16; 4]> {
        let n = (self.grid[0] * self.grid[1]) as usize;
        self.index[z as usize * n..(z as usize + 1) * n]
            .iter()
            .map(IndexEntry::gpu_texel)
            .collect()
    }

    /// Blocks whose wanted level is not shown yet; 0 when the stream is done.
    pub fn unmet(&self) -> usize {
        self.unmet
    }

    /// Requests sent and not yet taken.
    pub fn in_flight(&self) -> usize {
        self.in_flight.len()
    }

    pub fn stats(&self) -> StreamStats {
        self.stats
    }

    /// Blocks with a level resident in the atlas (wanted or cached).
    pub fn resident_levels(&self) -> usize {
        self.slots.len()
    }

    fn is_met(&self, b: usize) -> bool {
        match self.wanted[b] {
            None | Some(MEAN_LEVEL) => self.index[b].level.is_none(),
            Some(l) => self.index[b].level == Some(l),
        }
    }

    fn offset_of(&self, slot: Slot, level: u8) -> [u32; 3] {
        let g = self.page_grid;
        let p = slot.page;
        let page = [p % g[0], (p / g[0]) % g[1], p / (g[0] * g[1])];
        let e = level_edge(level as usize);
        let per_axis = BLOCK_EDGE / e;
        let s = slot.slot;
        let cell = [
            s % per_axis,
            (s / per_axis) % per_axis,
            s / (per_axis * per_axis),
        ];
        [0, 1, 2].map(|a| page[a] * BLOCK_EDGE + cell[a] * e)
    }

    /// Shows `level` of block b (resident), or its mean for `None`.
    fn show(&mut self, b: usize, level: Option<u8>) {
        let was_met = self.is_met(b);
        let entry = IndexEntry {
            offset: match level {
                Some(l) => self.offset_of(self.slots[&(b as u32, l)], l),
                None => [0; 3],
            },
            level,
            mean: self.index[b].mean,
        };
        if entry != self.index[b] {
            self.index[b] = entry;
            self.dirty_slices[b / (self.grid[0] * self.grid[1]) as usize] = true;
        }
        self.adjust_unmet(was_met, self.is_met(b));
    }

    fn adjust_unmet(&mut self, was_met: bool, met: bool) {
        match (was_met, met) {
            (true, false) => self.unmet += 1,
            (false, true) => self.unmet -= 1,
            _ => {}
        }
    }

    /// Wants `selection`'s levels from now on: those resident are shown at once,
    /// the others requested (coarsest first) while what is shown stays.
    pub fn retarget(&mut self, selection: &Selection) {
        assert_eq!(
            selection.levels.len(),
            self.wanted.len(),
            "a selection of another volume"
        );
        self.generation += 1;
        let generation = self.generation;
        self.queue.clear();
        let mut requests = Vec::new();
        for (b, &new) in selection.levels.iter().enumerate() {
            let key = b as u32;
            let was_met = self.is_met(b);
            let old = std::mem::replace(&mut self.wanted[b], new);
            if old != new
                && let Some(slot) = old.and_then(|l| self.slots.get(&(key, l)))
            {
                let level = old.expect("resident");
                self.unwanted.push(Reverse((slot.last_wanted, key, level)));
            }
            self.adjust_unmet(was_met, self.is_met(b));
            match new {
                None | Some(MEAN_LEVEL) => self.show(b, None),
                Some(l) => match self.slots.get_mut(&(key, l)) {
                    Some(slot) => {
                        slot.last_wanted = generation;
                        self.show(b, Some(l));
                    }
                    None => requests.push((key, l)),
                },
            }
        }
        // Coarsest first: the whole volume sharpens level by level.
        requests.sort_by_key(|&(b, l)| (Reverse(l), b));
        self.queue.extend(requests);
    }

    /// Takes what the readers have brought, up to the configured bytes, places it
    /// in the atlas and sends more requests. Never waits for a reader.
    pub fn update(&mut self) -> Result<StreamUpdate, MultiresError> {
        let mut update = StreamUpdate::default();
        let mut placed = Vec::new();
        if let Some(e) = self.failed.take() {
            return Err(e);
        }
        let mut bytes = 0u64;
        while bytes < self.config.upload_bytes_per_update {
            let arrival = match self.arrivals.try_recv() {
                Ok(a) => a,
                Err(crossbeam_channel::TryRecvError::Empty) => break,
                Err(crossbeam_channel::TryRecvError::Disconnected) => {
                    self.failed.get_or_insert(MultiresError::ReadersStopped);
                    break;
                }
            };
            let key = (arrival.block, arrival.level);
            if self.in_flight.remove(&key) {
                self.in_flight_bytes -= self.level_bytes(key.1);
            }
            let voxels = level_voxels(key.1 as usize);
            let samples = match arrival.samples {
                Ok(v)
                    if v.values.len() == voxels
                        && v.gradients.len() == if self.gradients { voxels } else { 0 } =>
                {
                    v
                }
                other => {
                    // Reported by the next update; this one delivers what it has.
                    // The block shows its mean from now on, so the stream ends.
                    self.give_up(key.0 as usize);
                    self.failed.get_or_insert(match other {
                        Err(e) => e,
                        Ok(_) => MultiresError::NotInMemory,
                    });
                    continue;
                }
            };
            self.stats.blocks_loaded += 1;
            self.stats.bytes_loaded += self.level_bytes(key.1);
            let (b, level) = (arrival.block as usize, arrival.level);
            if self.wanted[b] != Some(level) || self.slots.contains_key(&key) {
                self.stats.discarded += 1;
                continue;
            }
            let Some((page, slot)) = self.allocate(level) else {
                // No room even after eviction: the selection outgrew the atlas.
                self.queue.push_back(key);
                break;
            };
            self.pages[page as usize].occupants[slot as usize] = Some(arrival.block);
            let slot = Slot {
                page,
                slot,
                last_wanted: self.generation,
            };
            self.slots.insert(key, slot);
            self.show(b, Some(level));
            bytes += self.level_bytes(level);
            self.stats.blocks_uploaded += 1;
            placed.push(Placed {
                block: arrival.block,
                page: slot.page,
                slot: slot.slot,
                level,
                samples,
            });
        }
        update.blocks = placed.len();
        update.writes = self.coalesce(placed);
        self.send_requests();
        update.index_slices = self
            .dirty_slices
            .iter_mut()
            .enumerate()
            .filter_map(|(z, dirty)| std::mem::take(dirty).then_some(z as u32))
            .collect();
        if self.unwanted.len() > 4 * self.slots.len() + 1024 {
            self.prune_unwanted();
        }
        Ok(update)
    }

    /// Whether every wanted level is shown, the index has no change to upload and
    /// no error waits to be reported.
    pub fn is_complete(&self) -> bool {
        self.unmet == 0 && self.failed.is_none() && !self.dirty_slices.contains(&true)
    }

    /// A block whose level could not be read: it shows its mean, wanted at 1³.
    fn give_up(&mut self, b: usize) {
        let was_met = self.is_met(b);
        if self.wanted[b].is_some() {
            self.wanted[b] = Some(MEAN_LEVEL);
        }
        self.adjust_unmet(was_met, self.is_met(b));
        self.show(b, None);
    }

    /// Drops the LRU entries that no longer name a resident, unwanted level.
    fn prune_unwanted(&mut self) {
        let entries = std::mem::take(&mut self.unwanted).into_vec();
        self.unwanted = entries
            .into_iter()
            .filter(|Reverse((last_wanted, block, level))| {
                self.wanted[*block as usize] != Some(*level)
                    && self
                        .slots
                        .get(&(*block, *level))
                        .is_some_and(|s| s.last_wanted == *last_wanted)
            })
            .collect();
    }

    /// The writes for this update's placed blocks: whole pages where every
    /// occupant is among them (runs of such pages along x as one box), single
    /// blocks elsewhere. A slot placed twice keeps its last block.
    fn coalesce(&self, placed: Vec<Placed>) -> Vec<AtlasWrite> {
        // Only blocks still where they were placed: defragmenting within this
        // update may have dropped one and given its page to another level.
        let mut last: HashMap<(u32, u32), usize> = HashMap::new();
        for (i, p) in placed.iter().enumerate() {
            let resident = self
                .slots
                .get(&(p.block, p.level))
                .is_some_and(|s| s.page == p.page && s.slot == p.slot);
            if resident {
                last.insert((p.page, p.slot), i);
            }
        }
        let mut by_page: BTreeMap<u32, Vec<usize>> = BTreeMap::new();
        for (&(page, _), &i) in &last {
            by_page.entry(page).or_default().push(i);
        }
        let occupied = |page: u32| {
            let p = &self.pages[page as usize];
            p.occupants.len() - p.free.len()
        };
        let g = self.page_grid;
        let edge = BLOCK_EDGE as usize;
        let mut writes = Vec::new();
        let mut run: Vec<u32> = Vec::new();
        let flush = |run: &mut Vec<u32>, writes: &mut Vec<AtlasWrite>| {
            let Some(&first) = run.first() else {
                return;
            };
            let width = run.len() * edge;
            let mut values = vec![0u16; width * edge * edge];
            let mut gradients = vec![[0u16; 4]; if self.gradients { values.len() } else { 0 }];
            for (k, page) in run.iter().enumerate() {
                for &i in &by_page[page] {
                    let p = &placed[i];
                    let e = level_edge(p.level as usize) as usize;
                    let o = self.offset_of(
                        Slot {
                            page: p.page,
                            slot: p.slot,
                            last_wanted: 0,
                        },
                        p.level,
                    );
                    let local = [
                        k * edge + o[0] as usize % edge,
                        o[1] as usize % edge,
                        o[2] as usize % edge,
                    ];
                    for z in 0..e {
                        for y in 0..e {
                            let at = local[0] + width * (local[1] + y + edge * (local[2] + z));
                            let from = e * (y + e * z);
                            values[at..at + e].copy_from_slice(&p.samples.values[from..][..e]);
                            if self.gradients {
                                gradients[at..at + e]
                                    .copy_from_slice(&p.samples.gradients[from..][..e]);
                            }
                        }
                    }
                }
            }
            let origin = [first % g[0], (first / g[0]) % g[1], first / (g[0] * g[1])];
            writes.push(AtlasWrite {
                offset: origin.map(|c| c * BLOCK_EDGE),
                extent: [width as u32, BLOCK_EDGE, BLOCK_EDGE],
                values,
                gradients,
            });
            run.clear();
        };
        for (&page, written) in &by_page {
            if written.len() == occupied(page) {
                let continues = run
                    .last()
                    .is_some_and(|&q| q + 1 == page && q / g[0] == page / g[0]);
                if !continues {
                    flush(&mut run, &mut writes);
                }
                run.push(page);
                continue;
            }
            for &i in written {
                let p = &placed[i];
                let e = level_edge(p.level as usize);
                let slot = Slot {
                    page: p.page,
                    slot: p.slot,
                    last_wanted: 0,
                };
                writes.push(AtlasWrite {
                    offset: self.offset_of(slot, p.level),
                    extent: [e; 3],
                    values: p.samples.values.clone(),
                    gradients: p.samples.gradients.clone(),
                });
            }
        }
        flush(&mut run, &mut writes);
        writes
    }

    fn send_requests(&mut self) {
        while self.in_flight_bytes < self.config.max_in_flight_bytes {
            let Some(key) = self.queue.pop_front() else {
                break;
            };
            let stale = self.wanted[key.0 as usize] != Some(key.1)
                || self.slots.contains_key(&key)
                || self.in_flight.contains(&key);
            if stale {
                continue;
            }
            if self.requests.send(key).is_err() {
                // Every reader is gone (they end only with the stream).
                self.queue.push_front(key);
                break;
            }
            self.in_flight.insert(key);
            self.in_flight_bytes += self.level_bytes(key.1);
        }
    }

    /// A free slot of `level`: from an open page of the level, a free page, the
    /// least recently wanted unwanted level, or by defragmenting.
    fn allocate(&mut self, level: u8) -> Option<(u32, u32)> {
        let l = level as usize;
        loop {
            while let Some(&p) = self.open[l].last() {
                let page = &mut self.pages[p as usize];
                match page.free.pop() {
                    Some(slot) => {
                        if page.free.is_empty() {
                            page.open = false;
                            self.open[l].pop();
                        }
                        return Some((p, slot));
                    }
                    None => {
                        page.open = false;
                        self.open[l].pop();
                    }
                }
            }
            if let Some(p) = self.free_pages.pop() {
                let n = blocks_per_page(l) as u32;
                self.pages[p as usize] = Page {
                    level: Some(level),
                    free: (0..n).rev().collect(),
                    occupants: vec![None; n as usize],
                    open: true,
                };
                self.open[l].push(p);
                continue;
            }
            if self.evict_least_recently_wanted() || self.defragment() {
                continue;
            }
            return None;
        }
    }

    /// Drops a resident level from the atlas; the block shows its mean if it was
    /// showing it.
    fn drop_level(&mut self, block: u32, level: u8) {
        let Some(slot) = self.slots.remove(&(block, level)) else {
            return;
        };
        let l = level as usize;
        let page = &mut self.pages[slot.page as usize];
        page.occupants[slot.slot as usize] = None;
        page.free.push(slot.slot);
        if page.free.len() as u64 == blocks_per_page(l) {
            if page.open
                && let Some(i) = self.open[l].iter().position(|&p| p == slot.page)
            {
                self.open[l].swap_remove(i);
            }
            *page = Page {
                level: None,
                free: Vec::new(),
                occupants: Vec::new(),
                open: false,
            };
            self.free_pages.push(slot.page);
        } else if !page.open {
            page.open = true;
            self.open[l].push(slot.page);
        }
        if self.index[block as usize].level == Some(level) {
            self.show(block as usize, None);
        }
    }

    fn evict_least_recently_wanted(&mut self) -> bool {
        while let Some(Reverse((last_wanted, block, level))) = self.unwanted.pop() {
            let valid = self.wanted[block as usize] != Some(level)
                && self
                    .slots
                    .get(&(block, level))
                    .is_some_and(|s| s.last_wanted == last_wanted);
            if valid {
                self.drop_level(block, level);
                self.stats.evictions += 1;
                return true;
            }
        }
        false
    }

    /// Frees the emptiest page of a level whose other pages have holes enough for
    /// its blocks; its wanted blocks are requested again, first.
    fn defragment(&mut self) -> bool {
        let mut holes = [0u64; LEVELS];
        for page in &self.pages {
            if let Some(l) = page.level {
                holes[l as usize] += page.free.len() as u64;
            }
        }
        let candidate = self
            .pages
            .iter()
            .enumerate()
            .filter_map(|(p, page)| {
                let l = page.level? as usize;
                let used = blocks_per_page(l) - page.free.len() as u64;
                (holes[l] - page.free.len() as u64 >= used).then_some((used, p))
            })
            .min();
        let Some((_, p)) = candidate else {
            return false;
        };
        let level = self.pages[p].level.expect("a page in use");
        let occupants: Vec<u32> = self.pages[p].occupants.iter().flatten().copied().collect();
        for block in occupants {
            self.drop_level(block, level);
            if self.wanted[block as usize] == Some(level) {
                self.queue.push_front((block, level));
                self.stats.compaction_reloads += 1;
            }
        }
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::atlas::Atlas;
    use crate::lod::Selection;
    use lumivox_scene::multires::BlockInterpolation;
    use lumivox_volume::{ValueRange, Volume, VoxelData};
    use std::borrow::Cow;
    use std::sync::{Condvar, Mutex};

    fn volume(dims: [u32; 3]) -> MultiresVolume {
        volume_with(dims, None)
    }

    fn volume_with(
        dims: [u32; 3],
        gradients: Option<lumivox_scene::GradientFilter>,
    ) -> MultiresVolume {
        let data = (0..dims[2])
            .flat_map(|z| {
                (0..dims[1]).flat_map(move |y| {
                    (0..dims[0]).map(move |x| ((x * 7 + y * 13 + z * 29) % 97) as f32 + x as f32)
                })
            })
            .collect();
        let v = Volume::new(dims, VoxelData::F32(data)).unwrap();
        MultiresVolume::build_with_gradients(&v, ValueRange::Data, gradients, &|_, _| {}).unwrap()
    }

    fn selection(levels: Vec<Option<u8>>) -> Selection {
        Selection {
            levels,
            bytes: 0,
            total_error: 0.0,
            mean_error: 0.0,
            full_bytes: 0,
        }
    }

    /// The atlas textures the GPU would hold: values and gradients.
    #[derive(Default)]
    struct Host {
        texels: Vec<u16>,
        gradients: Vec<[u16; 4]>,
    }

    /// Runs updates until the stream is done, applying the writes to host texels:
    /// the atlas the GPU would hold.
    fn converge(stream: &mut BlockStream, host: &mut Host) -> usize {
        let dims = stream.atlas_dims().map(|d| d as usize);
        host.texels.resize(dims.iter().product(), 0);
        if stream.gradients {
            host.gradients.resize(dims.iter().product(), [0; 4]);
        }
        let mut updates = 0;
        while stream.unmet() > 0 {
            let update = stream.update().unwrap();
            assert!(update.writes.len() <= update.blocks);
            for w in update.writes {
                let [ex, ey, ez] = w.extent.map(|e| e as usize);
                assert_eq!(w.values.len(), ex * ey * ez);
                let gradients = if stream.gradients { w.values.len() } else { 0 };
                assert_eq!(w.gradients.len(), gradients);
                for z in 0..ez {
                    for y in 0..ey {
                        for x in 0..ex {
                            let t = [
                                w.offset[0] as usize + x,
                                w.offset[1] as usize + y,
                                w.offset[2] as usize + z,
                            ];
                            let (at, from) = (
                                t[0] + dims[0] * (t[1] + dims[1] * t[2]),
                                x + ex * (y + ey * z),
                            );
                            host.texels[at] = w.values[from];
                            if stream.gradients {
                                host.gradients[at] = w.gradients[from];
                            }
                        }
                    }
                }
            }
            updates += 1;
            assert!(
                updates < 100_000,
                "the stream does not converge: {stream:?}"
            );
            std::thread::yield_now();
        }
        updates
    }

    fn streamed_atlas(m: &MultiresVolume, stream: &BlockStream, host: &Host) -> Atlas {
        Atlas {
            dims: stream.atlas_dims(),
            texels: host.texels.clone(),
            gradients: stream.gradients.then(|| host.gradients.clone()),
            index: stream.index().to_vec(),
            grid: m.grid,
            volume_dims: m.dims,
            replicated: false,
        }
    }

    /// The streamed atlas samples as the packed one everywhere.
    fn assert_samples_equal(streamed: &Atlas, packed: &Atlas) {
        for i in 0..500 {
            let t = i as f32 / 500.0;
            let p = [t, (t * 7.3).fract(), (t * 3.1).fract()];
            for mode in BlockInterpolation::ALL {
                let (a, b) = (streamed.sample(p, mode), packed.sample(p, mode));
                assert!((a - b).abs() < 1e-6, "{mode:?} at {p:?}: {a} vs {b}");
                assert_eq!(streamed.gradients.is_some(), packed.gradients.is_some());
                if packed.gradients.is_some() {
                    let (a, b) = (
                        streamed.sample_gradient(p, mode),
                        packed.sample_gradient(p, mode),
                    );
                    assert!(
                        (0..4).all(|c| (a[c] - b[c]).abs() < 1e-6),
                        "{mode:?} at {p:?}: {a:?} vs {b:?}"
                    );
                }
            }
        }
    }

    fn mixed_levels(m: &MultiresVolume, seed: usize) -> Selection {
        selection(
            (0..m.blocks.len())
                .map(|i| match (i * 7 + seed * 13) % 6 {
                    5 => None,
                    l => Some(l.min(4) as u8),
                })
                .collect(),
        )
    }

    #[test]
    fn the_first_frame_shows_means_and_the_stream_converges_to_the_packed_atlas() {
        let m = volume([70, 40, 36]);
        let source: Arc<dyn BlockSource + Send + Sync> = Arc::new(m.clone());
        let mut stream = BlockStream::new(&m, source, [4, 4, 4], StreamConfig::default()).unwrap();
        let s = mixed_levels(&m, 0);
        stream.retarget(&s);
        // Before any read: every block shows its mean, as an all-level-4 atlas does.
        let coarse = Atlas::pack(&m, &selection(vec![Some(4); m.blocks.len()]), 2048).unwrap();
        assert_samples_equal(
            &streamed_atlas(
                &m,
                &stream,
                &Host {
                    texels: vec![0; 64 * 64 * 64],
                    gradients: Vec::new(),
                },
            ),
            &coarse,
        );
        assert!(stream.unmet() > 0);
        let mut texels = Host::default();
        converge(&mut stream, &mut texels);
        assert_samples_equal(
            &streamed_atlas(&m, &stream, &texels),
            &Atlas::pack(&m, &s, 2048).unwrap(),
        );
        // Level 4 is never read: the index holds it.
        let reads = s.levels.iter().flatten().filter(|&&l| l < 4).count() as u64;
        assert_eq!(stream.stats().blocks_loaded, reads);
        // Whole pages (runs of them) are written as one box: fewer writes than blocks.
        let mut stream =
            BlockStream::new(&m, Arc::new(m.clone()), [4, 4, 4], StreamConfig::default()).unwrap();
        stream.retarget(&selection(vec![Some(1); m.blocks.len()]));
        // Send the requests, then let every read arrive before the next update.
        assert!(stream.update().unwrap().writes.is_empty());
        let started = std::time::Instant::now();
        while stream.arrivals.len() < stream.in_flight() {
            assert!(started.elapsed().as_secs() < 30, "the reads do not arrive");
            std::thread::sleep(std::time::Duration::from_millis(1));
        }
        let u = stream.update().unwrap();
        assert_eq!(u.blocks, m.blocks.len());
        // 45 blocks at 8³ fill 6 pages: rows of pages along x, 2 boxes.
        assert_eq!(
            u.writes.len(),
            2,
            "{:?}",
            u.writes.iter().map(|w| w.extent).collect::<Vec<_>>()
        );
        assert!(stream.is_complete());
    }

    #[test]
    fn a_return_to_an_earlier_tf_reads_nothing_while_the_cache_holds_it() {
        let m = volume([64, 48, 32]);
        let source: Arc<dyn BlockSource + Send + Sync> = Arc::new(m.clone());
        let mut stream = BlockStream::new(&m, source, [6, 6, 6], StreamConfig::default()).unwrap();
        let (a, b) = (mixed_levels(&m, 0), mixed_levels(&m, 1));
        let mut texels = Host::default();
        stream.retarget(&a);
        converge(&mut stream, &mut texels);
        stream.retarget(&b);
        converge(&mut stream, &mut texels);
        let loaded = stream.stats().blocks_loaded;
        stream.retarget(&a);
        assert_eq!(stream.unmet(), 0, "A is still cached");
        assert_eq!(stream.stats().blocks_loaded, loaded);
        assert_eq!(stream.stats().evictions, 0);
        assert_samples_equal(
            &streamed_atlas(&m, &stream, &texels),
            &Atlas::pack(&m, &a, 2048).unwrap(),
        );
    }

    #[test]
    fn a_tight_atlas_evicts_and_defragments_and_still_converges_after_every_tf_change() {
        tight_atlas_converges(volume([80, 64, 48]));
    }

    #[test]
    fn gradients_stream_with_their_values() {
        let m = volume_with([80, 64, 48], Some(lumivox_scene::GradientFilter::Central));
        // Their bytes count: fewer pages for the same budget.
        assert_eq!(m.atlas_texel_bytes(), 10);
        tight_atlas_converges(m);
    }

    fn tight_atlas_converges(m: MultiresVolume) {
        let source: Arc<dyn BlockSource + Send + Sync> = Arc::new(m.clone());
        let selections: Vec<Selection> = (0..8).map(|k| mixed_levels(&m, k)).collect();
        let pages = selections.iter().map(Atlas::pages_for).max().unwrap();
        let grid = page_grid_within(pages + 2, 2048).unwrap();
        assert!(grid.iter().map(|&g| u64::from(g)).product::<u64>() >= pages);
        let mut stream = BlockStream::new(&m, source, grid, StreamConfig::default()).unwrap();
        let mut texels = Host::default();
        for s in selections.iter().chain(selections.iter().rev()) {
            stream.retarget(s);
            converge(&mut stream, &mut texels);
            assert_samples_equal(
                &streamed_atlas(&m, &stream, &texels),
                &Atlas::pack(&m, s, 2048).unwrap(),
            );
        }
        assert!(stream.stats().evictions > 0, "{:?}", stream.stats());
    }

    #[test]
    fn an_atlas_exactly_the_selection_s_size_defragments_to_fit() {
        // 128 blocks. A: all at level 1 (16 pages of 8). B: the even blocks at level
        // 1 (8 pages), the odd ones at level 0 (64 pages): 72 pages, the atlas.
        let m = volume([128, 64, 64]);
        let n = m.blocks.len();
        assert_eq!(n, 128);
        let a = selection(vec![Some(1); n]);
        let b = selection(
            (0..n)
                .map(|i| Some(if i % 2 == 0 { 1 } else { 0 }))
                .collect(),
        );
        assert_eq!(Atlas::pages_for(&b), 72);
        let source: Arc<dyn BlockSource + Send + Sync> = Arc::new(m.clone());
        let mut stream = BlockStream::new(&m, source, [72, 1, 1], StreamConfig::default()).unwrap();
        let mut texels = Host::default();
        stream.retarget(&a);
        converge(&mut stream, &mut texels);
        // Dropping the odd level-1 blocks leaves every level-1 page half full: only
        // moving the even ones together makes room.
        stream.retarget(&b);
        converge(&mut stream, &mut texels);
        let stats = stream.stats();
        assert!(
            stats.compaction_reloads > 0 && stats.evictions > 0,
            "{stats:?}"
        );
        assert_samples_equal(
            &streamed_atlas(&m, &stream, &texels),
            &Atlas::pack(&m, &b, 2048).unwrap(),
        );
    }

    /// A source whose reads wait until it is opened.
    struct Gated {
        inner: MultiresVolume,
        open: Mutex<bool>,
        opened: Condvar,
    }

    impl BlockSource for Gated {
        fn level_values(
            &self,
            block: usize,
            level: usize,
        ) -> Result<Cow<'_, [u16]>, MultiresError> {
            let mut open = self.open.lock().unwrap();
            while !*open {
                open = self.opened.wait(open).unwrap();
            }
            self.inner.level_values(block, level)
        }
    }

    #[test]
    fn updates_never_wait_for_the_disk() {
        let m = volume([48, 32, 32]);
        let gated = Arc::new(Gated {
            inner: m.clone(),
            open: Mutex::new(false),
            opened: Condvar::new(),
        });
        let mut stream =
            BlockStream::new(&m, gated.clone(), [4, 4, 4], StreamConfig::default()).unwrap();
        stream.retarget(&selection(vec![Some(0); m.blocks.len()]));
        // Every read is blocked: updates return at once, with nothing.
        for _ in 0..10 {
            let update = stream.update().unwrap();
            assert!(update.writes.is_empty());
        }
        assert_eq!(stream.unmet(), m.blocks.len());
        assert!(stream.in_flight() > 0);
        *gated.open.lock().unwrap() = true;
        gated.opened.notify_all();
        converge(&mut stream, &mut Host::default());
    }

    struct Failing;
    impl BlockSource for Failing {
        fn level_values(&self, _: usize, _: usize) -> Result<Cow<'_, [u16]>, MultiresError> {
            Err(MultiresError::NotInMemory)
        }
    }

    #[test]
    fn a_read_error_reaches_the_caller() {
        let m = volume([32, 32, 16]);
        let mut stream =
            BlockStream::new(&m, Arc::new(Failing), [2, 2, 2], StreamConfig::default()).unwrap();
        stream.retarget(&selection(vec![Some(1); m.blocks.len()]));
        let error = first_error(&mut stream);
        assert!(
            matches!(error, Some(MultiresError::NotInMemory)),
            "{error:?}"
        );
        // Blocks that cannot be read show their means, and the stream still ends.
        finish_despite_errors(&mut stream);
        assert!(stream.index().iter().all(|e| e.level.is_none()));
    }

    /// The first error updates report, within a minute.
    fn first_error(stream: &mut BlockStream) -> Option<MultiresError> {
        let started = std::time::Instant::now();
        while started.elapsed().as_secs() < 60 {
            if let Err(e) = stream.update() {
                return Some(e);
            }
            std::thread::sleep(std::time::Duration::from_millis(1));
        }
        None
    }

    fn finish_despite_errors(stream: &mut BlockStream) {
        let started = std::time::Instant::now();
        while started.elapsed().as_secs() < 60 {
            let _ = stream.update();
            if stream.is_complete() {
                return;
            }
            std::thread::sleep(std::time::Duration::from_millis(1));
        }
        panic!("the stream never ends: {stream:?}");
    }

    struct Panicking;
    impl BlockSource for Panicking {
        fn level_values(&self, _: usize, _: usize) -> Result<Cow<'_, [u16]>, MultiresError> {
            panic!("a reader bug");
        }
    }

    #[test]
    fn a_panicking_reader_is_an_error_not_a_hang() {
        let m = volume([32, 32, 16]);
        let mut stream =
            BlockStream::new(&m, Arc::new(Panicking), [2, 2, 2], StreamConfig::default()).unwrap();
        stream.retarget(&selection(vec![Some(2); m.blocks.len()]));
        // (A panic's backtrace may take a while to print.)
        let error = first_error(&mut stream);
        assert!(
            matches!(error, Some(MultiresError::ReadersStopped)),
            "{error:?}"
        );
        finish_despite_errors(&mut stream);
    }

    #[test]
    fn page_grids_stay_within_the_pages_and_the_texture_limit() {
        for pages in [1, 7, 8, 9, 125, 1000, 32768, 100_000] {
            let g = page_grid_within(pages, 2048).unwrap();
            let n: u64 = g.iter().map(|&x| u64::from(x)).product();
            assert!(
                n <= pages && n * 2 > pages.min(128u64.pow(3)),
                "{pages}: {g:?}"
            );
            assert!(g.iter().all(|&x| x <= 128));
        }
        assert!(page_grid_within(0, 2048).is_none());
        assert_eq!(pages_for_budget(1 << 20, 0, 2), 128);
        assert_eq!(pages_for_budget(10 << 20, 0, 10), 256);
    }
}
