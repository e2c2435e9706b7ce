//! The footstep graph and anytime A* (ARA*, Likhachev et al. 2003) over it.
//!
//! A state is the pair (support foothold `F`, the other foot `G` that swings next), encoded as
//! `F` on the lattice plus the placement that put `F` down relative to `G`. Successors place the
//! swing foot at `F ⊕ t` for the placements the dynamic calling picks ([`super::model::escalate`]);
//! a successor exists when the step is valid ([`super::validity`]). Pairs make the search exact:
//! the swing check of the next step depends on `G`.
//!
//! Costs are integers: `step + stride + |N − G|` (mm of swing) `+ turn · |Δheading bins| +
//! height · |Δz| (cm) + near-obstacle penalty`. The stride cost charges a swing longer than two
//! T_a placements make ([`TransitionModel::free_swing`], 0.326 m) the step cost per free swing
//! of its excess, so every swing pays at least `step / free swing` per metre in step and stride
//! costs: T_a's straight walk is the cheapest way per metre, and the escalated sets' long
//! strides cost no less. The heuristic bounds each foot's remaining swing length by the goal
//! distance ([`super::heuristic`]); the step and stride costs by the larger of the number of
//! steps (those distances over the longest swing, the heading error over the largest turn) and
//! the two feet's distances at that rate per metre, plus the whole step cost a short swing still
//! pays (the next one, when the placement that put the support down allows only short ones,
//! [`TransitionModel::swings_after`], and the last, into the goal stance); and from ARA*'s second
//! round the step, stride and turn costs also by the facing bound ([`super::facing`]: what
//! turning toward the goal and into its heading costs on an empty floor) and the step and turn
//! costs by the free-space approach table ([`super::approach`]); the height costs, a cost part
//! of their own, by the rises and drops the terrain forces on the support foot
//! ([`super::climb`]). So it never over-estimates.
//!
//! The goal region: the last step is the feet-together placement, with the stance midpoint
//! within `goal_tolerance` of the goal and the heading within `goal_yaw_tolerance`: the plan
//! ends with the feet side by side, and needs no shuffle steps.
//!
//! Ties are broken by `f`, then lower `h`, then creation order: the same input gives the same
//! plan.
//!
//! Swing checks wait for the expansion (lazy evaluation, as in Cohen, Phillips and Likhachev's
//! Lazy Weighted A*): an edge into a state with no value yet is taken unchecked, the state is
//! *pending*, and its swing is checked when the state comes up for expansion; most states the
//! search reaches are never expanded. The search stays exact: an edge into a state that has a
//! checked value, a closed state or a goal is checked at once, and the other edges into a pending
//! state are kept as its *offers* (up to `MAX_OFFERS`; beyond them the pending edge is checked
//! first), so when the pending edge turns out blocked the cheapest offer takes its place. A state
//! is expanded with the same `g` as if every edge were checked at once
//! ([`Graph::check_swings_at_once`]); only ties between equal keys may break another way, since
//! node ids also count states first reached over a blocked swing. On every example and in
//! `planner_optimality`'s comparison the expansions and plans are the same.
//!
//! Memory per generated state: a 16-byte node (in fixed chunks, so growing never copies), 8–16
//! bytes of index (`u32` slots, load ≤ 1/2) and a 12-byte OPEN entry per push; foothold checks the
//! terrain windows could not decide are cached (16 bytes each); 12 bytes per offer. About 3.4
//! states are generated per expansion: ~70–200 B per expansion in all (the bench's 2 s runs peak
//! at 15–50 MB on the 5 m maps).

use super::approach::{ApproachTable, OpenFloorGuide};
use super::heuristic::DistanceToGoal;
use super::model::{FACING_AWAY, TransitionModel, escalate};
use super::open_list::OpenList;
use super::params::{FootstepParams, PlanOptions};
use super::validity::{
    Reject, SoleRect, foothold_height, foothold_height_exact, soles_too_close, surely_on_obstacle,
    swing_clearance_swept,
};
use crate::plan::Foothold;
use crate::world::terrain::Terrain;
use language::ir::{Foot, Pose2};
use std::time::Instant;

/// Placement index of a root state (its `G` is the given start foot, not a lattice placement).
pub const ROOT: u8 = u8::MAX;
pub const NONE: u32 = u32::MAX;
/// `g` of a state not reached yet; `h` of a state with no path to the goal.
pub const UNREACHED: u32 = u32::MAX;

/// A foothold on the lattice, packed into 52 bits: `ix`, `iy` (i16 lattice steps in the family's
/// frame), heading bin `k` (11 bits), family (8 bits), `left` (1 bit). A state key adds the
/// placement that put the foot down (8 bits, [`ROOT`] for roots) above bit 52.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct FootKey(pub u64);

impl FootKey {
    /// `None` when the position leaves the i16 lattice range (±327 m at 1 cm).
    pub fn new(family: u8, ix: i32, iy: i32, k: u16, left: bool) -> Option<FootKey> {
        let (x, y) = (i16::try_from(ix).ok()?, i16::try_from(iy).ok()?);
        Some(FootKey(
            (x as u16 as u64)
                | ((y as u16 as u64) << 16)
                | (((k & 0x7ff) as u64) << 32)
                | ((family as u64) << 43)
                | ((left as u64) << 51),
        ))
    }
    pub fn ix(self) -> i32 {
        self.0 as u16 as i16 as i32
    }
    pub fn iy(self) -> i32 {
        (self.0 >> 16) as u16 as i16 as i32
    }
    pub fn k(self) -> u16 {
        ((self.0 >> 32) & 0x7ff) as u16
    }
    pub fn family(self) -> u8 {
        (self.0 >> 43) as u8
    }
    pub fn left(self) -> bool {
        (self.0 >> 51) & 1 == 1
    }
    fn state(self, prev: u8) -> u64 {
        self.0 | ((prev as u64) << 52)
    }
}

/// One search state, 16 bytes: the support foot `F` as a packed lattice key with the placement
/// that put it down, `g` and the parent. Everything else is a function of the key and is
/// recomputed where needed: the world pose ([`Graph::hold`]), the support height (terrain
/// windows or the foothold cache), `h` (carried in the OPEN entries), the swing's highest
/// terrain (for the states of a returned path). The swing foot `G` is the parent's support (or
/// the root's start foot).
#[derive(Clone, Debug)]
pub struct Node {
    key_lo: u32,
    /// Key bits 32..59 in bits 0..27; flags: goal (31), closed in this round (30), dead end (29),
    /// pending (28).
    key_hi: u32,
    pub g: u32,
    pub parent: u32,
}

const GOAL_BIT: u32 = 1 << 31;
const CLOSED_BIT: u32 = 1 << 30;
const DEAD_BIT: u32 = 1 << 29;
const PENDING_BIT: u32 = 1 << 28;
const KEY_HI_MASK: u32 = (1 << 28) - 1;

impl Node {
    fn new(key: u64, goal: bool, dead: bool) -> Node {
        let flags = if goal { GOAL_BIT } else { 0 } | if dead { DEAD_BIT } else { 0 };
        Node { key_lo: key as u32, key_hi: (key >> 32) as u32 | flags, g: UNREACHED, parent: NONE }
    }
    /// The state key (foot key and placement).
    #[inline]
    pub fn key(&self) -> u64 {
        self.key_lo as u64 | (((self.key_hi & KEY_HI_MASK) as u64) << 32)
    }
    #[inline]
    pub fn foot(&self) -> FootKey {
        FootKey(self.key() & ((1 << 52) - 1))
    }
    /// The placement that put `F` down ([`ROOT`] for a root).
    pub fn prev(&self) -> u8 {
        (self.key() >> 52) as u8
    }
    /// Whether this state is in the goal region (feet side by side there).
    #[inline]
    pub fn goal(&self) -> bool {
        self.key_hi & GOAL_BIT != 0
    }
    /// Valid but with no path to the goal (`h` infinite): never pushed.
    #[inline]
    pub fn dead_end(&self) -> bool {
        self.key_hi & DEAD_BIT != 0
    }
    #[inline]
    fn closed(&self) -> bool {
        self.key_hi & CLOSED_BIT != 0
    }
    #[inline]
    fn set_closed(&mut self, closed: bool) {
        self.set_flag(CLOSED_BIT, closed);
    }
    /// Whether `g` and `parent` come from an edge whose swing is not checked yet (see
    /// [`Edge::unchecked`]); the state has no checked value then.
    #[inline]
    pub fn pending(&self) -> bool {
        self.key_hi & PENDING_BIT != 0
    }
    #[inline]
    fn set_pending(&mut self, pending: bool) {
        self.set_flag(PENDING_BIT, pending);
    }
    #[inline]
    fn set_flag(&mut self, bit: u32, on: bool) {
        if on {
            self.key_hi |= bit;
        } else {
            self.key_hi &= !bit;
        }
    }
}

/// An edge of an expansion: the successor, the step's cost and the successor's `h`.
#[derive(Clone, Copy, Debug)]
pub struct Edge {
    pub to: u32,
    pub cost: u32,
    pub h: u32,
    /// The swing is not checked yet: the successor had no value, so the search only needs the
    /// swing if it ever expands the successor. The search marks the successor pending when it
    /// takes this edge, and checks it then.
    pub unchecked: bool,
}

/// A vector in fixed chunks: growing never copies (no doubling peak), ids stay `u32`.
pub struct Chunked<T> {
    chunks: Vec<Vec<T>>,
    len: usize,
}

pub type Nodes = Chunked<Node>;

const CHUNK_BITS: usize = 14;
const CHUNK: usize = 1 << CHUNK_BITS;

impl<T> Default for Chunked<T> {
    fn default() -> Chunked<T> {
        Chunked { chunks: Vec::new(), len: 0 }
    }
}

impl<T> Chunked<T> {
    pub fn len(&self) -> usize {
        self.len
    }
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
    fn push(&mut self, n: T) {
        if self.len.is_multiple_of(CHUNK) {
            self.chunks.push(Vec::with_capacity(CHUNK));
        }
        self.chunks.last_mut().expect("a chunk").push(n);
        self.len += 1;
    }
    fn bytes(&self) -> usize {
        self.chunks.len() * CHUNK * std::mem::size_of::<T>()
    }
}

impl<T> std::ops::Index<usize> for Chunked<T> {
    type Output = T;
    #[inline]
    fn index(&self, i: usize) -> &T {
        &self.chunks[i >> CHUNK_BITS][i & (CHUNK - 1)]
    }
}

impl<T> std::ops::IndexMut<usize> for Chunked<T> {
    #[inline]
    fn index_mut(&mut self, i: usize) -> &mut T {
        &mut self.chunks[i >> CHUNK_BITS][i & (CHUNK - 1)]
    }
}

/// State key → node id: open addressing over `u32` ids (4 bytes a slot, load ≤ 1/2), the keys
/// read from the nodes themselves.
#[derive(Default)]
struct StateIndex {
    slots: Vec<u32>,
    len: usize,
}

impl StateIndex {
    /// Fibonacci hashing: the product's top bits, which every key bit reaches (the placement in
    /// bits 52.. included: the same foothold put down by different placements must not share a
    /// home slot, and every probe past it costs a node load).
    #[inline]
    fn home(key: u64, mask: usize) -> usize {
        (key.wrapping_mul(0x9e37_79b9_7f4a_7c15) >> (mask as u64).leading_zeros()) as usize
    }
    /// `key`'s home slot (none while the index is empty).
    #[inline]
    fn home_slot(&self, key: u64) -> Option<&u32> {
        (!self.slots.is_empty()).then(|| &self.slots[StateIndex::home(key, self.slots.len() - 1)])
    }
    #[inline]
    fn prefetch(&self, key: u64) {
        if let Some(slot) = self.home_slot(key) {
            crate::world::prefetch(slot);
        }
    }
    /// Prefetches the node in `key`'s home slot.
    #[inline]
    fn prefetch_node(&self, key: u64, nodes: &Nodes) {
        if let Some(&s) = self.home_slot(key)
            && s != NONE
        {
            crate::world::prefetch(&nodes[s as usize]);
        }
    }
    #[inline]
    fn get(&self, key: u64, nodes: &Nodes) -> Option<u32> {
        if self.slots.is_empty() {
            return None;
        }
        let mask = self.slots.len() - 1;
        let mut i = StateIndex::home(key, mask);
        loop {
            let s = self.slots[i];
            if s == NONE {
                return None;
            }
            if nodes[s as usize].key() == key {
                return Some(s);
            }
            i = (i + 1) & mask;
        }
    }
    fn insert(&mut self, key: u64, id: u32, nodes: &Nodes) {
        if (self.len + 1) * 2 > self.slots.len() {
            let old = std::mem::take(&mut self.slots);
            self.slots = vec![NONE; (old.len() * 2).max(1024)];
            let mask = self.slots.len() - 1;
            for s in old.into_iter().filter(|&s| s != NONE) {
                let mut i = StateIndex::home(nodes[s as usize].key(), mask);
                while self.slots[i] != NONE {
                    i = (i + 1) & mask;
                }
                self.slots[i] = s;
            }
        }
        let mask = self.slots.len() - 1;
        let mut i = StateIndex::home(key, mask);
        while self.slots[i] != NONE {
            i = (i + 1) & mask;
        }
        self.slots[i] = id;
        self.len += 1;
    }
}

/// Foot key → foothold result (`Ok(z)`, or the kind of rejection, [`reject_kind`]) of the
/// footholds the terrain windows could not decide; every valid support that is not on a flat
/// window is in it ([`Graph::z_at`] reads its height here). Open addressing over 8-byte slots
/// (load ≤ 1/2) holding the 52-bit key and a 12-bit result code: a rejection's kind, or an index
/// into the support heights met so far (a map has few; a height beyond [`MAX_HEIGHTS`] of them,
/// on a finely sloped height map, waits in `overflow`). The slots are plain memory so that
/// [`FootholdCache::prefetch`] can start a lookup's one cache-line load early.
#[derive(Default)]
struct FootholdCache {
    slots: Vec<u64>,
    len: usize,
    heights: Vec<i16>,
    overflow: std::collections::HashMap<u64, i16>,
}

/// A free slot (no key and code make it: codes stop below 0xfff).
const NO_FOOT: u64 = u64::MAX;
const KEY_BITS: u32 = 52;
const KEY_MASK: u64 = (1 << KEY_BITS) - 1;
/// Codes below it are rejection kinds.
const FIRST_HEIGHT_CODE: u64 = 8;
/// The height is in `overflow`.
const OVERFLOW_CODE: u64 = 0xffe;
const MAX_HEIGHTS: usize = (OVERFLOW_CODE - FIRST_HEIGHT_CODE) as usize;

impl FootholdCache {
    #[inline]
    fn prefetch(&self, key: FootKey) {
        if !self.slots.is_empty() {
            crate::world::prefetch(&self.slots[StateIndex::home(key.0, self.slots.len() - 1)]);
        }
    }

    #[inline]
    fn get(&self, key: FootKey) -> Option<Result<i16, usize>> {
        if self.slots.is_empty() {
            return None;
        }
        let mask = self.slots.len() - 1;
        let mut i = StateIndex::home(key.0, mask);
        loop {
            let s = self.slots[i];
            if s == NO_FOOT {
                return None;
            }
            if s & KEY_MASK == key.0 {
                return Some(match s >> KEY_BITS {
                    code if code < FIRST_HEIGHT_CODE => Err(code as usize),
                    OVERFLOW_CODE => Ok(self.overflow[&key.0]),
                    code => Ok(self.heights[(code - FIRST_HEIGHT_CODE) as usize]),
                });
            }
            i = (i + 1) & mask;
        }
    }

    /// Records the result for a key not in the cache.
    fn insert(&mut self, key: FootKey, result: Result<i16, usize>) {
        let code = match result {
            Err(kind) => {
                debug_assert!((kind as u64) < FIRST_HEIGHT_CODE, "rejection kind {kind} has no code");
                kind as u64
            }
            Ok(z) => match self.heights.iter().position(|&h| h == z) {
                Some(i) => FIRST_HEIGHT_CODE + i as u64,
                None if self.heights.len() < MAX_HEIGHTS => {
                    self.heights.push(z);
                    FIRST_HEIGHT_CODE + self.heights.len() as u64 - 1
                }
                None => {
                    self.overflow.insert(key.0, z);
                    OVERFLOW_CODE
                }
            },
        };
        if (self.len + 1) * 2 > self.slots.len() {
            let grown = vec![NO_FOOT; (self.slots.len() * 2).max(1024)];
            let old = std::mem::replace(&mut self.slots, grown);
            for s in old.into_iter().filter(|&s| s != NO_FOOT) {
                self.place(s);
            }
        }
        self.place(key.0 | code << KEY_BITS);
        self.len += 1;
    }

    fn place(&mut self, slot: u64) {
        let mask = self.slots.len() - 1;
        let mut i = StateIndex::home(slot & KEY_MASK, mask);
        while self.slots[i] != NO_FOOT {
            i = (i + 1) & mask;
        }
        self.slots[i] = slot;
    }

    fn bytes(&self) -> usize {
        self.slots.len() * 8 + self.heights.len() * 2 + self.overflow.capacity() * 16
    }
}

/// The lattice frame of one family of states (anchored at a root's support foot).
#[derive(Clone, Copy, Debug)]
struct Frame {
    x: f64,
    y: f64,
    yaw: f64,
    sin: f64,
    cos: f64,
}

/// The goal region.
#[derive(Clone, Copy, Debug)]
pub struct Goal {
    pub pose: Pose2,
    pub tolerance: f64,
    pub yaw_tolerance: f64,
}

/// How many candidate steps were refused, by constraint (for failure diagnostics).
#[derive(Clone, Debug, Default)]
pub struct RejectStats {
    pub counts: [u64; 8],
    /// The first rejection of each kind (deterministic), for naming a location.
    pub first: [Option<Reject>; 8],
}

fn reject_kind(r: &Reject) -> usize {
    match r {
        Reject::OffMap { .. } => 0,
        Reject::OnObstacle { .. } => 1,
        Reject::Uneven { .. } => 2,
        Reject::TooClose { .. } => 3,
        Reject::FeetOverlap => 4,
        Reject::Rise { .. } => 5,
        Reject::SwingBlocked { .. } => 6,
        Reject::NoHeightChange => 7,
    }
}

impl RejectStats {
    fn add(&mut self, r: Reject) {
        let i = reject_kind(&r);
        self.counts[i] += 1;
        if self.first[i].is_none() {
            self.first[i] = Some(r);
        }
    }
    /// How many steps were refused for their rise.
    pub fn rises(&self) -> u64 {
        self.counts[reject_kind(&Reject::Rise { rise: 0.0 })]
    }
    /// Count a rejection of kind `i` seen before (its first instance is already recorded).
    fn add_again(&mut self, i: usize) {
        self.counts[i] += 1;
    }
}

/// What the heuristic and the goal test take from a support foot's heading: a function of the
/// family's frame and the heading bin only, so worked out once per root for every bin.
#[derive(Clone, Copy, Debug)]
struct Heading {
    /// Within the goal's heading tolerance.
    at_goal: bool,
    /// Heading bins still to turn beyond the tolerance, and the steps that takes at least.
    turn_bins: u64,
    by_turn: u64,
}

/// Where a placement puts the foot down ([`Graph::landing`]).
#[derive(Clone, Copy)]
struct Landing {
    key: FootKey,
    /// World pose `(x, y, yaw)`.
    w: (f64, f64, f64),
    cell: Option<usize>,
    /// Heading bins turned.
    dk: i32,
}

/// What every candidate step of one expansion shares.
struct Expansion {
    /// The support foot `F`, its world foothold and height (mm), and its node's `g`.
    f: FootKey,
    support: Foothold,
    support_z: i16,
    support_g: u32,
    /// The support's [`Graph::foot_bound`]: the swing foot's of every successor.
    support_bound: f64,
    /// The swing foot `G` and its height (mm).
    other: Foothold,
    other_z: i16,
    placing_left: bool,
    /// Start of this side's and heading's row in the `[side][heading][placement]` table.
    row: usize,
    improving_only: bool,
    /// The expanded node.
    id: u32,
}

/// The footstep graph: nodes generated so far, their index, and what expanding them needs.
pub struct Graph<'a> {
    pub terrain: &'a Terrain<'a>,
    pub params: &'a FootstepParams,
    pub model: &'a TransitionModel,
    pub options: &'a PlanOptions,
    pub heuristic: &'a DistanceToGoal,
    pub goal: Goal,
    frames: Vec<Frame>,
    pub nodes: Nodes,
    index: StateIndex,
    /// Foothold validity by foot key, for the footholds the terrain windows could not decide.
    feet: FootholdCache,
    /// Scratch of [`Graph::expand`]: one level's landings.
    landings: Vec<Option<Landing>>,
    /// `[side][heading][placement]`: the two soles keep their gap.
    apart: Vec<bool>,
    /// The start foot `G` of each root family, and the root support's height (mm).
    root_other: Vec<Foothold>,
    root_z: Vec<i16>,
    /// `[family][heading bin]`: what `h` and the goal test need of a lattice heading.
    headings: Vec<Heading>,
    /// The heading bin's angle (rad), [`TransitionModel::max_reach`] and
    /// [`FootstepParams::sole_radius`] (m).
    bin: f64,
    reach: f64,
    sole_radius: f64,
    pub rejects: RejectStats,
    max_swing: f64,
    /// The model's largest heading change per step (rad), for the heading guide.
    turn_per_step: f64,
    /// Switch the guided round to the open-floor guide after this many expansions without
    /// progress while its best state stands in a clear area ([`ara_star_with_hand_over`]).
    pub open_floor_after: Option<u64>,
    open_floor_on: bool,
    /// The free-space approach bound, when it holds for this goal region, and whether the
    /// heuristic uses it now (from ARA*'s second round on, see [`ara_star_with_hand_over`]).
    approach: Option<&'a ApproachTable>,
    /// Orders by the open-floor guide toward the goal's centre in any heading (see
    /// [`Graph::with_aim_guide`]).
    aim_guide: Option<&'a OpenFloorGuide>,
    approach_on: bool,
    /// Goal pose with its heading's sine and cosine (for the approach table).
    goal_frame: (f64, f64, f64, f64, f64),
    pub expansions: u64,
    /// Add a guide to `h` in ARA*'s first round: the turns that would face the sole down the
    /// geodesic's descent (`heading_guide`). Not a lower bound: the round it orders
    /// claims no ε, and the bound is computed without it.
    pub guide_heading: bool,
    /// Expand the turning sets where the support faces away from the goal ([`escalate`]); the
    /// RRT's extensions, toward aims of any heading, keep T_a's forward steps there.
    pub turn_toward_goal: bool,
    /// Check a swing only when the search expands the state it reached, not when it reaches it
    /// (the RRT's extensions: most states a greedy local search reaches are never expanded).
    /// The path to a state is then only known clear up to [`Graph::valid_prefix`].
    pub lazy_swings: bool,
    /// Check every swing when its edge is generated, as the reference the deferred checks are
    /// tested against (the same plans, more checks).
    pub check_swings_at_once: bool,
    /// Pending edges found blocked when their states came up for expansion.
    pub deferred_blocked: u64,
    /// The other edges into pending states, unchecked and no cheaper than the pending one: the
    /// state's value if the pending edge turns out blocked.
    offers: Offers,
    /// Pending states that took an offer as their value during an expansion: the search puts
    /// them back on OPEN with it.
    repush: Vec<u32>,
}

/// Offers kept per pending state; a further one first checks the pending edge. Most pending
/// edges stand (on `strips` 83 of the ~300 k pending states expanded in 2 s were blocked, on
/// `platforms` 2 %), so the offers are mostly dropped unused, and a bound keeps their memory
/// small (with none, the bench's 2 s runs on the 5 m maps peaked at 73–75 MB; with 4, 45–50 MB)
/// for a few more checks (`combined.walk`'s build: 4.49 G instructions with no bound, 4.60 G
/// with 4, 4.74 G with 2).
const MAX_OFFERS: usize = 4;

/// An unchecked edge into a pending state, in its state's list.
#[derive(Clone, Copy, Debug)]
struct Offer {
    parent: u32,
    g: u32,
    next: u32,
}

/// Lists of offers by pending state, in one buffer whose freed entries are reused; each state's
/// list head by node id (4 bytes a node: cheaper than a map of the ~30 % of nodes with offers),
/// and its list's length (1 byte: counting never walks the list's scattered entries).
#[derive(Default)]
struct Offers {
    entries: Chunked<Offer>,
    heads: Chunked<u32>,
    counts: Chunked<u8>,
    free: Option<u32>,
}

impl Offers {
    fn head(&self, id: u32) -> u32 {
        if (id as usize) < self.heads.len() { self.heads[id as usize] } else { NONE }
    }

    fn push(&mut self, id: u32, parent: u32, g: u32) {
        while self.heads.len() <= id as usize {
            self.heads.push(NONE);
            self.counts.push(0);
        }
        let o = Offer { parent, g, next: self.heads[id as usize] };
        let at = match self.free {
            Some(f) => {
                let next = self.entries[f as usize].next;
                self.free = (next != NONE).then_some(next);
                self.entries[f as usize] = o;
                f
            }
            None => {
                self.entries.push(o);
                (self.entries.len() - 1) as u32
            }
        };
        self.heads[id as usize] = at;
        self.counts[id as usize] += 1;
    }

    fn count(&self, id: u32) -> usize {
        if (id as usize) < self.counts.len() { self.counts[id as usize] as usize } else { 0 }
    }

    fn release(&mut self, at: u32) {
        self.entries[at as usize].next = self.free.unwrap_or(NONE);
        self.free = Some(at);
    }

    /// Drops state `id`'s offers.
    fn clear(&mut self, id: u32) {
        let mut cur = self.head(id);
        if cur != NONE {
            self.heads[id as usize] = NONE;
            self.counts[id as usize] = 0;
        }
        while cur != NONE {
            let next = self.entries[cur as usize].next;
            self.release(cur);
            cur = next;
        }
    }

    /// Removes the cheapest offer into state `id` from its list (the newest of equal ones).
    fn take_cheapest(&mut self, id: u32) -> Option<Offer> {
        let head = self.head(id);
        if head == NONE {
            return None;
        }
        let (mut best, mut best_prev) = (head, NONE);
        let (mut prev, mut cur) = (head, self.entries[head as usize].next);
        while cur != NONE {
            if self.entries[cur as usize].g < self.entries[best as usize].g {
                (best, best_prev) = (cur, prev);
            }
            (prev, cur) = (cur, self.entries[cur as usize].next);
        }
        let o = self.entries[best as usize];
        match best_prev {
            NONE => self.heads[id as usize] = o.next,
            p => self.entries[p as usize].next = o.next,
        }
        self.counts[id as usize] -= 1;
        self.release(best);
        Some(o)
    }

    fn bytes(&self) -> usize {
        self.entries.bytes() + self.heads.bytes() + self.counts.bytes()
    }
}

impl<'a> Graph<'a> {
    pub fn new(
        terrain: &'a Terrain<'a>,
        params: &'a FootstepParams,
        model: &'a TransitionModel,
        options: &'a PlanOptions,
        heuristic: &'a DistanceToGoal,
        goal: Goal,
    ) -> Graph<'a> {
        let n = model.placements.len();
        let bins = model.heading_bins as usize;
        let mut apart = vec![true; 2 * bins * n];
        for side in 0..2 {
            let placing_left = side == 0;
            let (support, swing) = if placing_left { (Foot::Right, Foot::Left) } else { (Foot::Left, Foot::Right) };
            for k in 0..bins {
                for i in 0..n {
                    let (dx, dy) = model.offset(placing_left, k as u32, i);
                    let yaw = k as f64 * model.bin_angle();
                    let a = SoleRect::new(params, support, 0.0, 0.0, yaw);
                    let nyaw = yaw + model.yaw_bins(placing_left, i) as f64 * model.bin_angle();
                    let b = SoleRect::new(params, swing, dx as f64 * model.position, dy as f64 * model.position, nyaw);
                    apart[(side * bins + k) * n + i] = !soles_too_close(&a, &b, params.foot_gap);
                }
            }
        }
        Graph {
            terrain,
            params,
            model,
            options,
            heuristic,
            goal,
            frames: Vec::new(),
            nodes: Nodes::default(),
            index: StateIndex::default(),
            feet: FootholdCache::default(),
            landings: Vec::new(),
            apart,
            root_other: Vec::new(),
            root_z: Vec::new(),
            headings: Vec::new(),
            bin: model.bin_angle(),
            reach: model.max_reach(),
            sole_radius: params.sole_radius(),
            rejects: RejectStats::default(),
            max_swing: model.max_swing(),
            turn_per_step: model.max_turn_bins().max(1) as f64 * model.bin_angle(),
            open_floor_after: None,
            open_floor_on: false,
            approach: None,
            aim_guide: None,
            approach_on: false,
            goal_frame: goal_frame(goal),
            expansions: 0,
            guide_heading: false,
            turn_toward_goal: true,
            lazy_swings: false,
            check_swings_at_once: false,
            deferred_blocked: 0,
            offers: Offers::default(),
            repush: Vec::new(),
        }
    }

    /// Also bound the cost by `table` (see [`super::approach`]), if it holds for the goal region.
    pub fn with_approach(mut self, table: &'a ApproachTable) -> Graph<'a> {
        self.approach = table.fits(self.goal.tolerance, self.goal.yaw_tolerance).then_some(table);
        self
    }

    /// An empty graph over the same map, robot and model with another goal, heuristic and
    /// options (the RRT's local searches).
    pub fn with_goal<'b>(&self, options: &'b PlanOptions, heuristic: &'b DistanceToGoal, goal: Goal) -> Graph<'b>
    where
        'a: 'b,
    {
        Graph {
            terrain: self.terrain,
            params: self.params,
            model: self.model,
            options,
            heuristic,
            goal,
            frames: Vec::new(),
            nodes: Nodes::default(),
            index: StateIndex::default(),
            feet: FootholdCache::default(),
            landings: Vec::new(),
            apart: self.apart.clone(),
            root_other: Vec::new(),
            root_z: Vec::new(),
            headings: Vec::new(),
            bin: self.bin,
            reach: self.reach,
            sole_radius: self.sole_radius,
            rejects: RejectStats::default(),
            max_swing: self.max_swing,
            turn_per_step: self.turn_per_step,
            open_floor_after: None,
            open_floor_on: false,
            approach: self.approach.filter(|t| t.fits(goal.tolerance, goal.yaw_tolerance)),
            aim_guide: None,
            approach_on: false,
            goal_frame: goal_frame(goal),
            expansions: 0,
            guide_heading: false,
            turn_toward_goal: self.turn_toward_goal,
            lazy_swings: false,
            check_swings_at_once: false,
            deferred_blocked: 0,
            offers: Offers::default(),
            repush: Vec::new(),
        }
    }

    /// Add a root state: support `support` (its lattice is anchored here), `other` swings next.
    /// Returns the node, or why the support foothold itself is invalid.
    pub fn add_root(&mut self, support: Foothold, other: Foothold) -> Result<u32, Reject> {
        if self.frames.len() >= u8::MAX as usize {
            return Err(Reject::OffMap { x: support.x, y: support.y });
        }
        let family = self.frames.len() as u8;
        let (sin, cos) = support.yaw.sin_cos();
        self.frames.push(Frame { x: support.x, y: support.y, yaw: support.yaw, sin, cos });
        self.root_other.push(other);
        let z = match foothold_height(self.terrain, self.params, support.foot, support.x, support.y, support.yaw) {
            Ok(z) => z,
            Err(r) => {
                self.frames.pop();
                self.root_other.pop();
                return Err(r);
            }
        };
        self.root_z.push(z);
        let max_turn = self.model.max_turn_bins().max(1) as f64;
        for k in 0..self.model.heading_bins {
            // The yaw exactly as `world` gives it.
            let yaw = support.yaw + k as f64 * self.bin;
            let err = wrap(yaw - self.goal.pose.yaw).abs();
            let turn_bins = ((err - self.goal.yaw_tolerance).max(0.0) / self.bin - 1e-9).ceil().max(0.0) as u64;
            let by_turn = (turn_bins as f64 / max_turn).ceil() as u64;
            self.headings.push(Heading { at_goal: err <= self.goal.yaw_tolerance, turn_bins, by_turn });
        }
        let foot = FootKey::new(family, 0, 0, 0, support.foot == Foot::Left).expect("origin fits");
        let key = foot.state(ROOT);
        let id = self.nodes.len() as u32;
        let dg = self.foot_bound(&other);
        let dead = self.h(foot, &self.world_hold(foot, z), &other, dg, ROOT) == UNREACHED;
        self.nodes.push(Node::new(key, false, dead));
        self.index.insert(key, id, &self.nodes);
        Ok(id)
    }

    /// `h` of node `id`, recomputed from its state ([`UNREACHED`] for a dead end).
    pub fn h_of(&self, id: u32) -> u32 {
        let n = &self.nodes[id as usize];
        if n.dead_end() {
            return UNREACHED;
        }
        let other = self.other_foot(id);
        self.h(n.foot(), &self.hold(id), &other, self.foot_bound(&other), n.prev())
    }

    #[inline]
    fn world(&self, f: FootKey) -> (f64, f64, f64) {
        let fr = self.frames[f.family() as usize];
        let (lx, ly) = (f.ix() as f64 * self.model.position, f.iy() as f64 * self.model.position);
        (fr.x + fr.cos * lx - fr.sin * ly, fr.y + fr.sin * lx + fr.cos * ly, fr.yaw + f.k() as f64 * self.bin)
    }

    #[inline]
    fn world_hold(&self, f: FootKey, z_mm: i16) -> Foothold {
        hold_at(f, self.world(f), z_mm)
    }

    /// The support foothold `F` of node `id` (world).
    #[inline]
    pub fn hold(&self, id: u32) -> Foothold {
        let n = &self.nodes[id as usize];
        let f = n.foot();
        let w = self.world(f);
        hold_at(f, w, self.z_at(n, w.0, w.1))
    }

    /// The support height (mm) of node `n`: the root's, else what the terrain windows or the
    /// foothold cache said when the state was made (a node exists only on a valid foothold).
    #[inline]
    fn z_of(&self, n: &Node) -> i16 {
        let (x, y, _) = self.world(n.foot());
        self.z_at(n, x, y)
    }

    /// [`Graph::z_of`] with the support's world position `(x, y)` given.
    #[inline]
    fn z_at(&self, n: &Node, x: f64, y: f64) -> i16 {
        let f = n.foot();
        if n.prev() == ROOT {
            return self.root_z[f.family() as usize];
        }
        if let Some(z) = self.terrain.flat_window(x, y) {
            return z;
        }
        self.feet.get(f).and_then(Result::ok).unwrap_or(0)
    }

    /// The heuristic's remaining-swing bound of one foot (see [`DistanceToGoal`]).
    #[inline]
    fn foot_bound(&self, f: &Foothold) -> f64 {
        self.heuristic.foot_lower_bound(f.x, f.y, f.foot == Foot::Left)
    }

    #[inline]
    fn heading(&self, f: FootKey) -> Heading {
        self.headings[f.family() as usize * self.model.heading_bins as usize + f.k() as usize]
    }

    /// The swing check of the step that put node `id`'s support down, with the top of its two
    /// footholds (mm); `None` for a root.
    fn incoming_swing(&self, id: u32) -> Option<(Result<i16, Reject>, i16)> {
        let n = &self.nodes[id as usize];
        if n.parent == NONE {
            return None;
        }
        let (hold, from) = (self.hold(id), self.other_foot_of_parent(id));
        let top = self.z_of(n).max(crate::world::mm(from.z));
        let (a, b) = ((from.x, from.y, from.yaw), (hold.x, hold.y, hold.yaw));
        Some((swing_clearance_swept(self.terrain, self.params, hold.foot, a, b, top), top))
    }

    /// Highest terrain under the swing that put node `id`'s support down (world z, m): the
    /// support's own height for a root.
    pub fn swing_high(&self, id: u32) -> f64 {
        let high = match self.incoming_swing(id) {
            Some((swing, top)) => swing.unwrap_or(top),
            None => self.z_of(&self.nodes[id as usize]),
        };
        high as f64 / 1000.0
    }

    /// Whether the swing that put node `id`'s support down clears the map (a root's does).
    pub fn swing_clears(&self, id: u32) -> bool {
        self.incoming_swing(id).is_none_or(|(swing, _)| swing.is_ok())
    }

    /// The last state on the path from the root to `id` up to which every swing clears the map:
    /// `id` itself unless [`Graph::lazy_swings`] let a blocked one through (a state whose parent
    /// changed after it was expanded, or a goal reached but not expanded).
    pub fn valid_prefix(&self, id: u32) -> u32 {
        let mut chain = Vec::new();
        let mut cur = id;
        while self.nodes[cur as usize].parent != NONE {
            chain.push(cur);
            cur = self.nodes[cur as usize].parent;
        }
        match chain.iter().rev().find(|&&node| !self.swing_clears(node)) {
            Some(&blocked) => self.nodes[blocked as usize].parent,
            None => id,
        }
    }

    /// Where the foot that landed at node `id` swung from: its parent's other foot.
    fn other_foot_of_parent(&self, id: u32) -> Foothold {
        self.other_foot(self.nodes[id as usize].parent)
    }

    /// The other foot `G` of a node (its parent's support, or the root's start foot).
    pub fn other_foot(&self, id: u32) -> Foothold {
        let n = &self.nodes[id as usize];
        if n.parent == NONE { self.root_other[n.foot().family() as usize] } else { self.hold(n.parent) }
    }

    /// Heuristic of the state with support `f` (lattice key `fk`) and swing foot `g`, whose
    /// [`Graph::foot_bound`] is `dg` (the same for every successor of an expansion; see the
    /// module docs); [`UNREACHED`] when no path to the goal exists.
    fn h(&self, fk: FootKey, f: &Foothold, g: &Foothold, dg: f64, prev: u8) -> u32 {
        let heading = self.heading(fk);
        if self.is_goal(heading, f, g, prev) {
            return 0;
        }
        let c = &self.options.costs;
        let df = self.foot_bound(f);
        if !df.is_finite() || !dg.is_finite() {
            return UNREACHED;
        }
        // g moves first: it needs n_g swings on steps 1, 3, …; f needs n_f on steps 2, 4, ….
        let swings = |d: f64| (d / self.max_swing - 1e-9).ceil().max(0.0) as u64;
        let (ng, nf) = (swings(dg), swings(df));
        let by_g = if ng > 0 { 2 * ng - 1 } else { 0 };
        let by_f = 2 * nf;
        let Heading { turn_bins, by_turn, .. } = heading;
        let steps = by_g.max(by_f).max(by_turn).max(1);
        let dist_mm = ((df + dg) * 1000.0).floor().max(0.0) as u64;
        // Steps and turns, and swing length, are separate parts of the cost: each has its bound.
        // In step and stride costs every metre either foot still swings pays `rate` (see
        // `StepCosts::stride`), and a swing shorter than the free swing still pays a whole
        // step: g's next one, if the placement that put f down allows only short ones, and the
        // last one, into the goal stance (two swings if at least two steps remain, else one).
        let rate = self.stride_rate();
        let short = |longest: f64| rate * (self.model.free_swing() - longest).max(0.0);
        let next = if prev == ROOT { 0.0 } else { short(self.model.swings_after()[prev as usize]) };
        let last = short(self.model.final_swing());
        let gain = if steps >= 2 { next + last } else { next.max(last) };
        let by_stride = (rate * (df + dg) + gain - 1e-3).floor().max(0.0) as u64;
        let mut steps_turns = (steps * c.step as u64).max(by_stride) + turn_bins * c.turn as u64;
        if let Some(t) = self.approach.filter(|_| self.approach_on) {
            steps_turns =
                steps_turns.max(t.lower_bound(f.x, f.y, f.yaw, f.foot == Foot::Right, self.goal_frame) as u64);
            if prev != ROOT {
                let mid = [(f.x + g.x) / 2.0, (f.y + g.y) / 2.0];
                let facing = t.facing().lower_bound(f.foot == Foot::Left, f.yaw, prev as usize, mid, &self.goal);
                steps_turns = steps_turns.max(facing as u64);
            }
        }
        if let Some(guide) = self.aim_guide
            && let Some(e) = guide.toward(f.x, f.y, f.yaw, f.foot == Foot::Right, [self.goal.pose.x, self.goal.pose.y])
        {
            steps_turns = steps_turns.max(e as u64);
        }
        if self.guide_heading {
            steps_turns += self.heading_guide(f, dg.min(df));
            if self.open_floor_on
                && let Some(t) = self.approach
                && let Some(e) = t.open_floor().estimate(f.x, f.y, f.yaw, f.foot == Foot::Right, self.goal_frame)
            {
                steps_turns = steps_turns.max(e as u64);
            }
        }
        // Heights are a cost of their own: every millimetre the support still climbs or drops.
        let climb =
            self.heuristic.climb_mm(f.x, f.y, crate::world::mm(f.z) as i32) as u64 * c.height_per_cm as u64 / 10;
        (steps_turns + dist_mm + climb).min(UNREACHED as u64 - 1) as u32
    }

    /// The steps a sole at `f` needs to turn down the descent of the geodesic distance, at the
    /// model's largest turn per step, charged at the step cost; faded out over the last
    /// `GUIDE_FADE` m before the goal (`remaining` m away), where the goal's heading matters.
    fn heading_guide(&self, f: &Foothold, remaining: f64) -> u64 {
        let fade = ((remaining - GUIDE_NEAR) / GUIDE_FADE).clamp(0.0, 1.0);
        if fade == 0.0 {
            return 0;
        }
        let Some(down) = self.heuristic.descent(f.x, f.y) else { return 0 };
        let steps = wrap(down - f.yaw).abs() / self.turn_per_step;
        (fade * steps * self.options.costs.step as f64).round() as u64
    }

    fn is_goal(&self, heading: Heading, f: &Foothold, g: &Foothold, prev: u8) -> bool {
        if prev as usize != self.model.together {
            return false;
        }
        let (mx, my) = ((f.x + g.x) / 2.0, (f.y + g.y) / 2.0);
        dist(mx - self.goal.pose.x, my - self.goal.pose.y) <= self.goal.tolerance && heading.at_goal
    }

    /// The support height (mm) at `key` (world pose `(x, y, yaw)`, terrain cell `cell`), or the
    /// kind of rejection (the cell-by-cell checks are cached per foot key).
    fn foothold(&mut self, key: FootKey, (x, y, yaw): (f64, f64, f64), cell: Option<usize>) -> Result<i16, usize> {
        if let Some(z) = self.terrain.flat_window_at(cell) {
            return Ok(z);
        }
        if let Some(r) = self.feet.get(key) {
            return r;
        }
        let foot = if key.left() { Foot::Left } else { Foot::Right };
        let sole = SoleRect::new(self.params, foot, x, y, yaw);
        // Once an obstacle rejection is on record only the kind of the next ones counts.
        let on_obstacle = reject_kind(&Reject::OnObstacle { x, y });
        if self.rejects.first[on_obstacle].is_some() && surely_on_obstacle(self.terrain, self.params, &sole) {
            self.feet.insert(key, Err(on_obstacle));
            return Err(on_obstacle);
        }
        let r = foothold_height_exact(self.terrain, self.params, &sole);
        self.feet.insert(key, r.as_ref().copied().map_err(reject_kind));
        match r {
            Ok(z) => Ok(z),
            Err(e) => {
                self.rejects.add(e);
                Err(usize::MAX) // recorded with its details already
            }
        }
    }

    /// Expand node `id`: push an [`Edge`] into `out` (cleared first) for every edge that
    /// improves its successor's `g` from node `id`'s current `g` (the only edges a search reads).
    /// The caller takes every one (`g`, parent, pending if [`Edge::unchecked`]) and checks a
    /// pending state's swing before expanding it (as [`ara_star`] does).
    pub fn successors(&mut self, id: u32, out: &mut Vec<Edge>) {
        self.expand(id, out, true);
    }

    /// [`Graph::successors`] with every valid edge, all of them checked; `h` is exact where the
    /// edge improves the successor, [`UNREACHED`] otherwise.
    pub fn all_successors(&mut self, id: u32, out: &mut Vec<Edge>) {
        self.expand(id, out, false);
    }

    /// Whether a guided search from `roots` orders by the open-floor guide from its first
    /// expansion: every root stands in a clear area inside the guide's table and the guide asks
    /// at least [`FACING_AWAY_STEPS`] more than the descent guide (a start facing away from a
    /// goal it must turn round for: of 40 such navigates on open floor, under auto and A*, 27
    /// plans came out cheaper after the budget than when the round waited to stall first, by
    /// up to 15 %, and one dearer, by 0.1 %). Beyond the table the guide is a straight way at
    /// T_a's stride, which asks more than the distance bound in any heading and sees no
    /// obstacles (a 25 m hall of pillars took 26.8 k expansions to its first plan by it instead
    /// of 242).
    fn start_faces_away(&mut self, roots: &[u32]) -> bool {
        let Some(table) = self.approach else { return false };
        let near = |g: &Graph, r: &u32| {
            let f = g.hold(*r);
            g.in_clear_area(&f) && table.open_floor().covers(f.x, f.y, g.goal_frame)
        };
        if self.open_floor_after.is_none() || !self.guide_heading || !roots.iter().all(|r| near(self, r)) {
            return false;
        }
        let least_h = |g: &Graph| roots.iter().map(|&r| g.h_of(r)).min().unwrap_or(0);
        let before = least_h(self);
        self.open_floor_on = true;
        let after = least_h(self);
        self.open_floor_on = false;
        after >= before.saturating_add(FACING_AWAY_STEPS * self.options.costs.step)
    }

    /// Whether the support `f`'s reachable area is clear: no hazard within reach plus a sole
    /// (the dynamic calling then expands T_a alone unless the support faces away from the goal:
    /// see [`escalate`]).
    fn in_clear_area(&self, f: &Foothold) -> bool {
        self.terrain.clearance(f.x, f.y) >= self.reach + self.sole_radius + self.params.clearance
    }

    fn expand(&mut self, id: u32, out: &mut Vec<Edge>, improving_only: bool) {
        out.clear();
        self.expansions += 1;
        let (foot, z_mm, hold, g_id) = {
            let n = &self.nodes[id as usize];
            let f = n.foot();
            let w = self.world(f);
            let z = self.z_at(n, w.0, w.1);
            (f, z, hold_at(f, w, z), n.g)
        };
        let other = self.other_foot(id);
        let reach = self.reach;
        let near_goal = dist(hold.x - self.goal.pose.x, hold.y - self.goal.pose.y) <= 2.0 * reach + self.goal.tolerance;
        let bearing = || (self.goal.pose.y - hold.y).atan2(self.goal.pose.x - hold.x);
        let facing_away = self.turn_toward_goal
            && wrap(bearing() - hold.yaw).abs() > FACING_AWAY
            && self.heuristic.in_sight(hold.x, hold.y);
        let clear_area = self.in_clear_area(&hold);
        let placing_left = !foot.left();
        let side = if placing_left { 0 } else { 1 };
        let e = Expansion {
            f: foot,
            support: hold,
            support_z: z_mm,
            support_g: g_id,
            support_bound: self.foot_bound(&hold),
            other,
            other_z: crate::world::mm(other.z),
            placing_left,
            row: (side * self.model.heading_bins as usize + foot.k() as usize) * self.model.placements.len(),
            improving_only,
            id,
        };
        let (mut tried, mut valid) = (0usize, 0usize);
        let mut start = 0usize;
        let mut landings = std::mem::take(&mut self.landings);
        for level in 0..4 {
            let end = self.model.set_end[level];
            // The level's landings first, starting the loads their tries will wait on (terrain
            // window, foothold-cache slot, state-index slot), then the nodes those slots name:
            // started together, the loads overlap instead of arriving one after another.
            landings.clear();
            landings.extend((start..end).map(|i| self.landing(&e, i)));
            for (i, l) in (start..end).zip(&landings) {
                if let Some(l) = l {
                    if let Some(c) = l.cell {
                        self.terrain.prefetch_window(c);
                    }
                    self.feet.prefetch(l.key);
                    self.index.prefetch(l.key.state(i as u8));
                }
            }
            for (i, l) in (start..end).zip(&landings) {
                if let Some(l) = l {
                    self.index.prefetch_node(l.key.state(i as u8), &self.nodes);
                }
            }
            for (i, &l) in (start..end).zip(&landings) {
                tried += 1;
                if self.try_step(&e, i, l, false, out) {
                    valid += 1;
                }
            }
            start = end;
            if !escalate(level, valid, tried, clear_area, near_goal, facing_away) {
                break;
            }
        }
        self.landings = landings;
        if !clear_area {
            for i in self.model.set_end[3]..self.model.placements.len() {
                let l = self.landing(&e, i);
                self.try_step(&e, i, l, true, out);
            }
        }
    }

    /// Where placement `i` of expansion `e` puts the foot down: `None` if the feet would overlap
    /// there (checked first by [`Graph::try_step`]) or it leaves the lattice's range.
    #[inline]
    fn landing(&self, e: &Expansion, i: usize) -> Option<Landing> {
        if !self.apart[e.row + i] {
            return None;
        }
        let f = e.f;
        let (dx, dy) = self.model.offset(e.placing_left, f.k() as u32, i);
        let dk = self.model.yaw_bins(e.placing_left, i);
        let k = (f.k() as i32 + dk).rem_euclid(self.model.heading_bins as i32) as u16;
        let key = FootKey::new(f.family(), f.ix() + dx, f.iy() + dy, k, e.placing_left)?;
        let w = self.world(key);
        Some(Landing { key, w, cell: self.terrain.cell(w.0, w.1), dk })
    }

    /// Tries placement `i` of expansion `e`, landing at `landing` ([`Graph::landing`]).
    fn try_step(
        &mut self,
        e: &Expansion,
        i: usize,
        landing: Option<Landing>,
        step_change: bool,
        out: &mut Vec<Edge>,
    ) -> bool {
        if !self.apart[e.row + i] {
            self.rejects.add(Reject::FeetOverlap);
            return false;
        }
        let Some(Landing { key: nk, w, cell, dk }) = landing else {
            self.rejects.add(Reject::OffMap { x: e.support.x, y: e.support.y });
            return false;
        };
        let z = match self.foothold(nk, w, cell) {
            Ok(z) => z,
            Err(kind) => {
                if kind != usize::MAX {
                    self.rejects.add_again(kind);
                }
                return false;
            }
        };
        let tol = self.terrain.tol_mm as i32;
        let rise = z as i32 - e.support_z as i32;
        if step_change && rise.abs() <= tol {
            return false; // not a rejection: the placement simply does not apply here
        }
        if rise.abs() as f64 / 1000.0 > self.params.step_height + 1e-9 {
            self.rejects.add(Reject::Rise { rise: rise as f64 / 1000.0 });
            return false;
        }
        let hold = hold_at(nk, w, z);
        if !self.options.avoid.is_empty() && self.options.avoid.iter().any(|a| a.covers(&e.other, &e.support, &hold)) {
            return false; // the gait could not walk this swing in an earlier plan
        }
        let key = nk.state(i as u8);
        let other = &e.other;
        let cost = self.edge_cost(other, &hold, dk, rise, cell);
        let ng = e.support_g.saturating_add(cost);
        let known = self.index.get(key, &self.nodes);
        if let Some(s) = known {
            loop {
                let n = &self.nodes[s as usize];
                if n.dead_end() {
                    return true;
                }
                // An edge that cannot improve its successor is ignored by the search: skip the
                // swing check, the dearest test of all (the landing was valid, which is what the
                // dynamic calling counts). Unless the successor's value is pending: then this
                // edge is its value if the pending one is blocked, and kept as an offer.
                if !(e.improving_only && ng >= n.g) {
                    break;
                }
                if !n.pending() {
                    return true;
                }
                if self.offers.count(s) < MAX_OFFERS {
                    self.offers.push(s, e.id, ng);
                    return true;
                }
                // Enough offers kept: whether the pending edge stands decides instead.
                if !self.confirm(s) && self.nodes[s as usize].g != UNREACHED {
                    self.repush.push(s);
                }
            }
        }
        // The swing is only needed once the search expands the successor, if the successor
        // has no value to lose and is no goal (a goal's cost must be a plan's at once): the
        // search marks it pending and checks it then (most successors are never expanded).
        let (h, goal) = match known {
            Some(s) => (UNREACHED, self.nodes[s as usize].goal()),
            None => {
                let h = self.h(nk, &hold, &e.support, e.support_bound, i as u8);
                (h, h != UNREACHED && self.is_goal(self.heading(nk), &hold, &e.support, i as u8))
            }
        };
        // Into a pending state, the pending edge becomes an offer (see `ara_star`).
        let valueless = known.is_none_or(|s| {
            let n = &self.nodes[s as usize];
            n.pending() || (n.g == UNREACHED && !n.closed())
        });
        let deferred = !self.lazy_swings && !self.check_swings_at_once && e.improving_only && valueless && !goal;
        if !self.lazy_swings && !deferred {
            let (a, b) = ((other.x, other.y, other.yaw), (hold.x, hold.y, hold.yaw));
            if let Err(r) = swing_clearance_swept(self.terrain, self.params, hold.foot, a, b, z.max(e.other_z)) {
                self.rejects.add(r);
                return true;
            }
        }
        let Some(succ) = known else {
            let s = self.nodes.len() as u32;
            self.nodes.push(Node::new(key, goal, h == UNREACHED));
            self.index.insert(key, s, &self.nodes);
            if h != UNREACHED {
                out.push(Edge { to: s, cost, h, unchecked: deferred });
            } // else valid but a dead end: no path to the goal from here
            return true;
        };
        // `h` is a function of the state (F and G follow from the key), recomputed, not stored,
        // and only needed when this edge improves the state (else the search ignores it).
        let h = if ng < self.nodes[succ as usize].g {
            self.h(nk, &hold, &e.support, e.support_bound, i as u8)
        } else {
            UNREACHED
        };
        out.push(Edge { to: succ, cost, h, unchecked: deferred });
        true
    }

    /// Checks the swing of pending state `id`'s edge. Clear: the state keeps its value, no longer
    /// pending (its offers are all dearer). Blocked: the rejection is recorded and the cheapest
    /// offer becomes the pending value (no value if there is none). Returns whether it cleared.
    fn confirm(&mut self, id: u32) -> bool {
        let clear = match self.incoming_swing(id) {
            Some((Err(r), _)) => {
                self.rejects.add(r);
                false
            }
            _ => true,
        };
        if clear {
            self.nodes[id as usize].set_pending(false);
            self.offers.clear(id);
            return true;
        }
        self.deferred_blocked += 1;
        let n = &mut self.nodes[id as usize];
        match self.offers.take_cheapest(id) {
            Some(o) => (n.g, n.parent) = (o.g, o.parent),
            None => {
                n.g = UNREACHED;
                n.set_pending(false);
            }
        }
        false
    }

    /// Checks pending state `id` until its value is a checked one: `g` then (or [`UNREACHED`]).
    fn settle(&mut self, id: u32) -> u32 {
        while self.nodes[id as usize].pending() && !self.confirm(id) {}
        self.nodes[id as usize].g
    }

    /// Before a cheaper unchecked edge replaces pending state `id`'s: its edge becomes an offer.
    fn displace(&mut self, id: u32) {
        let n = &self.nodes[id as usize];
        if n.pending() {
            let (parent, g) = (n.parent, n.g);
            self.offers.push(id, parent, g);
        }
    }

    /// The cost of swinging the foot at `from` to `to`, `dk` heading bins from the support foot,
    /// `rise_mm` above it, landing on terrain cell `cell`.
    fn edge_cost(&self, from: &Foothold, to: &Foothold, dk: i32, rise_mm: i32, cell: Option<usize>) -> u32 {
        let c = &self.options.costs;
        let swing = dist(to.x - from.x, to.y - from.y);
        let swing_mm = (swing * 1000.0).round() as u32;
        let clearance = self.terrain.clearance_at(cell) - self.sole_radius;
        let near = if clearance < c.near_distance {
            ((1.0 - clearance.max(0.0) / c.near_distance) * c.near_obstacle as f64).round() as u32
        } else {
            0
        };
        let stride = self.stride_cost(swing);
        c.step
            + stride
            + swing_mm
            + c.turn * dk.unsigned_abs()
            + c.height_per_cm * rise_mm.unsigned_abs().div_ceil(10)
            + near
    }

    #[inline]
    fn stride_cost(&self, swing: f64) -> u32 {
        self.options.costs.stride(swing, self.model.free_swing())
    }

    #[inline]
    fn stride_rate(&self) -> f64 {
        self.options.costs.stride_rate(self.model.free_swing())
    }

    /// What the search charges for the step of a plan that swings `from` to `to` next to
    /// `support` (the same sum as for an edge of the graph, from world footholds).
    pub fn step_cost(&self, support: &Foothold, from: &Foothold, to: &Foothold) -> u32 {
        let dk = (wrap(to.yaw - support.yaw) / self.bin).round() as i32;
        let rise = crate::world::mm(to.z) as i32 - crate::world::mm(support.z) as i32;
        self.edge_cost(from, to, dk, rise, self.terrain.cell(to.x, to.y))
    }

    /// Order by `guide` toward the goal's centre in any heading (an RRT extension toward a
    /// point: on open floor a stance facing away walks an arc round to get there, which its
    /// straight-line bound does not know). An estimate: no bound depends on it.
    pub fn with_aim_guide(mut self, guide: Option<&'a OpenFloorGuide>) -> Graph<'a> {
        self.aim_guide = guide;
        self
    }

    /// The approach table the search bounds its cost by, if any.
    pub fn approach_table(&self) -> Option<&'a ApproachTable> {
        self.approach
    }

    /// Use the approach table from the first round on (a search that starts near the goal and
    /// is weighted little, where its bound helps from the start).
    pub fn with_approach_on(mut self) -> Graph<'a> {
        self.approach_on = self.approach.is_some();
        self
    }

    /// Whether a goal shot from `id` is worth trying: its stance midpoint within
    /// [`SHOT_RADIUS`] of the goal.
    pub fn near_goal_for_shot(&self, id: u32) -> bool {
        let (f, g) = (self.hold(id), self.other_foot(id));
        let (mx, my) = ((f.x + g.x) / 2.0, (f.y + g.y) / 2.0);
        (mx - self.goal.pose.x).hypot(my - self.goal.pose.y) <= SHOT_RADIUS
    }

    /// The footholds from the root to `id` (roots excluded), each with its swing height.
    pub fn path(&self, id: u32) -> Vec<(Foothold, f64)> {
        let mut out = Vec::new();
        let mut cur = id;
        while cur != NONE {
            let n = &self.nodes[cur as usize];
            if n.parent == NONE {
                break;
            }
            out.push((self.hold(cur), self.swing_high(cur)));
            cur = n.parent;
        }
        out.reverse();
        out
    }

    /// Bytes held by the graph's nodes and indexes (approximate: capacities times entry sizes).
    pub fn memory_bytes(&self) -> usize {
        self.nodes.bytes() + self.index.slots.len() * 4 + self.feet.bytes() + self.offers.bytes()
    }
}

/// The foothold of foot key `f` at world pose `(x, y, yaw)` and height `z_mm`.
#[inline]
fn hold_at(f: FootKey, (x, y, yaw): (f64, f64, f64), z_mm: i16) -> Foothold {
    Foothold { foot: if f.left() { Foot::Left } else { Foot::Right }, x, y, z: z_mm as f64 / 1000.0, yaw }
}

fn goal_frame(goal: Goal) -> (f64, f64, f64, f64, f64) {
    let (s, c) = goal.pose.yaw.sin_cos();
    (goal.pose.x, goal.pose.y, goal.pose.yaw, s, c)
}

/// `√(dx² + dy²)` (no overflow care needed at map scales; cheaper than `hypot`).
#[inline]
pub fn dist(dx: f64, dy: f64) -> f64 {
    (dx * dx + dy * dy).sqrt()
}

/// Wrap an angle to (−π, π].
pub fn wrap(a: f64) -> f64 {
    let mut a = a % std::f64::consts::TAU;
    if a > std::f64::consts::PI {
        a -= std::f64::consts::TAU;
    } else if a <= -std::f64::consts::PI {
        a += std::f64::consts::TAU;
    }
    a
}

/// Goal shots start from states this close to the goal (m).
pub const SHOT_RADIUS: f64 = 1.0;

/// The heading guide is off this close to the goal (m) and fades in over the next `GUIDE_FADE`.
const GUIDE_NEAR: f64 = 0.3;
const GUIDE_FADE: f64 = 0.5;
/// How many steps' cost more than the descent guide the open-floor guide must ask at the
/// start for the guided round to order by it from the first expansion.
const FACING_AWAY_STEPS: u32 = 8;

/// How many greedy steps one goal shot may take.
const SHOT_STEPS: usize = 24;

/// A goal shot (cf. the analytic expansion of hybrid A*): from `id`, repeatedly take the model
/// successor that brings the placed foot closest to its own goal foothold (position, then
/// heading at 0.1 m per rad), preferring a goal state, for up to [`SHOT_STEPS`] steps. Every
/// edge on the way is relaxed exactly as an expansion would (g, parent, OPEN or INCONS), so the
/// shot only adds real paths of the graph: the ε bound and the costs stay those of ARA*. The
/// weighted search alone finds the final side-by-side step slowly, because its admissible
/// per-foot bound cannot see the few turning and sideways steps the last metres need.
/// Returns the goal state reached and its g.
#[allow(clippy::too_many_arguments)]
fn goal_shot(
    graph: &mut Graph,
    id: u32,
    eps: f64,
    open: &mut OpenList,
    incons: &mut Vec<(u32, u32)>,
    succ: &mut Vec<Edge>,
) -> Option<(u32, u32)> {
    let targets = goal_targets(graph.model.nominal_width, graph.goal.pose);
    let mut visited: Vec<u32> = vec![id];
    let mut cur = id;
    for _ in 0..SHOT_STEPS {
        graph.all_successors(cur, succ);
        let g_cur = graph.nodes[cur as usize].g;
        let mut best: Option<(f64, u32, u32, u32)> = None;
        for &Edge { to: s, cost: c, h, .. } in succ.iter() {
            if visited.contains(&s) {
                continue;
            }
            let metric = if graph.nodes[s as usize].goal() {
                -1.0
            } else {
                let hold = graph.hold(s);
                let t = targets[if hold.foot == Foot::Left { 0 } else { 1 }];
                (hold.x - t[0]).hypot(hold.y - t[1]) + 0.1 * wrap(hold.yaw - graph.goal.pose.yaw).abs()
            };
            if best.is_none_or(|(m, _, _, _)| metric < m) {
                best = Some((metric, s, c, h));
            }
        }
        let (_, s, c, mut h) = best?;
        let ng = g_cur.saturating_add(c);
        if graph.nodes[s as usize].pending() {
            if ng < graph.nodes[s as usize].g {
                graph.offers.clear(s); // all dearer than this checked edge
            } else {
                // The shot goes on from `s`: its value must be a plan's.
                let g = graph.settle(s);
                h = graph.h_of(s);
                if g != UNREACHED {
                    open.push((f_key(g, h, eps), h, s));
                }
            }
        }
        let sn = &mut graph.nodes[s as usize];
        if ng < sn.g {
            sn.g = ng;
            sn.parent = cur;
            sn.set_pending(false);
            if sn.closed() {
                incons.push((s, h));
            } else {
                open.push((f_key(ng, h, eps), h, s));
            }
        }
        if graph.nodes[s as usize].goal() {
            return Some((s, graph.nodes[s as usize].g));
        }
        visited.push(s);
        cur = s;
    }
    None
}

/// The priority `g + ⌊ε·h⌋` of ARA*.
#[inline]
fn f_key(g: u32, h: u32, eps: f64) -> u32 {
    (g as u64 + (h as f64 * eps).floor() as u64).min(u32::MAX as u64) as u32
}

/// The goal ankle positions (left, right) of the goal pose, feet `width` apart.
fn goal_targets(width: f64, pose: Pose2) -> [[f64; 2]; 2] {
    let (s, c) = pose.yaw.sin_cos();
    let h = width / 2.0;
    [[pose.x - s * h, pose.y + c * h], [pose.x + s * h, pose.y - c * h]]
}

/// When the search must stop.
#[derive(Clone, Copy, Debug)]
pub struct Limits {
    pub max_expansions: u64,
    /// Wall-clock stop (None: none).
    pub wall: Option<(Instant, f64)>,
    /// Stop (to hand over to RRT) after this many expansions without a better best-h node, or
    /// twice as many in all, while no goal has been found.
    pub stagnation: Option<u64>,
    /// Stop at the first plan found (the RRT's local searches), whatever its bound.
    pub first_plan: bool,
}

impl Limits {
    fn out_of_budget(&self, expansions: u64) -> bool {
        if expansions >= self.max_expansions {
            return true;
        }
        if let Some((t0, secs)) = self.wall
            && expansions.is_multiple_of(64)
        {
            return t0.elapsed().as_secs_f64() > secs;
        }
        false
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Stop {
    /// ε reached 1: the plan is optimal under the model.
    Optimal,
    /// The budget ran out (the best plan so far, if any, is returned).
    Budget,
    /// The search's memory reached [`PlanOptions::max_search_bytes`] (as [`Stop::Budget`]).
    Memory,
    /// No state is left to expand: no plan exists under the model.
    Exhausted,
    /// No progress for the stagnation window (auto hands over to RRT).
    Stagnated,
}

#[derive(Clone, Debug)]
pub struct SearchResult {
    /// The goal node reached, if any (of lower cost than a hand-over's plan).
    pub goal: Option<u32>,
    /// Cost of the best plan known (this search's or a hand-over's), [`UNREACHED`] if none.
    pub goal_cost: u32,
    /// Suboptimality bound of the best plan known (∞ when none).
    pub epsilon: f64,
    /// Expansions and planning time (s) when the first plan was found.
    pub first_solution: Option<(u64, f64)>,
    /// When ε = 1 was proven (expansions, s).
    pub optimal_at: Option<(u64, f64)>,
    pub stop: Stop,
    /// The expanded node closest to the goal (lowest h), for partial plans.
    pub closest: u32,
}

/// ARA*: weighted A* with ε = `initial_epsilon`, then lower ε and repair (reusing the search)
/// until ε = 1 or the limits stop it. `roots` are the start states. On stagnation it stops with
/// [`Stop::Stagnated`].
pub fn ara_star(graph: &mut Graph, roots: &[u32], limits: Limits, t0: Instant) -> SearchResult {
    ara_star_with_hand_over(graph, roots, limits, t0, None)
}

/// What a hand-over did: the expansions it spent (taken from the search's budget) and the cost
/// of the plan it found, if any.
#[derive(Clone, Copy, Debug)]
pub struct HandOver {
    pub spent: u64,
    pub plan_cost: Option<u64>,
}

/// Pushes the states `entries` (node, h) into OPEN keyed for `eps`, each once, with h recomputed
/// when `fresh_h` (the heuristic changed); closed states (stale entries) and states whose
/// pending edge was blocked are left out.
fn refill_open(graph: &Graph, open: &mut OpenList, mut entries: Vec<(u32, u32)>, eps: f64, fresh_h: bool) {
    entries.sort_unstable();
    entries.dedup_by_key(|e| e.0);
    for (id, h) in entries {
        let n = &graph.nodes[id as usize];
        if n.closed() || n.g == UNREACHED {
            continue;
        }
        let h = if fresh_h { graph.h_of(id) } else { h };
        if h != UNREACHED {
            open.push((f_key(n.g, h, eps), h, id));
        }
    }
}

/// Whether a search without a plan has stalled: no progress for `window` expansions, or no plan
/// after two windows since `stall_start`.
fn stalled(expansions: u64, last_progress: u64, stall_start: u64, window: u64) -> bool {
    expansions - last_progress > window || expansions - stall_start > 2 * window
}

/// The hand-over's plan becomes the incumbent: A*'s own goal stays only if it is cheaper.
fn take_incumbent(handed: &mut Option<u32>, goal_g: &mut u32, best_goal: &mut Option<u32>) {
    if let Some(c) = handed.take()
        && c < *goal_g
    {
        *goal_g = c;
        *best_goal = None;
    }
}

/// [`ara_star`], but on stagnation (once) it calls `hand_over` with the expansions left and then
/// resumes: the expansions the hand-over spent leave the budget, the round it happened in runs
/// on until A* has a plan of its own, and from then on the hand-over plan's cost is the
/// incumbent the search must beat. The search then only returns a goal of lower cost
/// (`SearchResult::goal` stays `None` if it finds none) and its ε bound (`goal_cost`, `epsilon`)
/// holds for the incumbent too, since every state's g + h is a lower bound on any plan.
/// A guided round that stalls with its best state on open floor first takes up the open-floor
/// guide ([`Graph::open_floor_after`]) and waits another window before it hands over.
pub fn ara_star_with_hand_over(
    graph: &mut Graph,
    roots: &[u32],
    mut limits: Limits,
    t0: Instant,
    mut hand_over: Option<&mut dyn FnMut(u64) -> HandOver>,
) -> SearchResult {
    let opts = graph.options;
    let mut eps = opts.initial_epsilon.max(1.0);
    let mut best_goal: Option<u32> = None;
    let mut goal_g = UNREACHED;
    let mut first_solution = None;
    let mut optimal_at = None;
    let mut closest = roots.first().copied().unwrap_or(0);
    let mut closest_h = UNREACHED;
    let mut last_progress = graph.expansions;
    // Where the window for "no plan yet" starts (moved on by the open-floor switch).
    let mut stall_start = graph.expansions;
    let mut progress_h = UNREACHED;
    // Progress for the stagnation window: a state closer by a fifth of a step's cost. Creeping
    // along a wall a few millimetres at a time is not (any closer state counted before: auto
    // handed `minimum` over after 6 k expansions instead of 3 k; over 30 seeds the first plans
    // under auto came after a median of 20.7 k → 17.9 k expansions there, narrow 15.8 k → 13.8 k).
    let min_progress = opts.costs.step / 5;
    let mut open = OpenList::default();
    // INCONS: (node, h) of states improved after they were closed in this round.
    let mut incons: Vec<(u32, u32)> = Vec::new();
    let mut succ = Vec::with_capacity(32);
    let mut rounds = 1u32;
    let mut completed_eps = f64::INFINITY;
    let key = f_key;
    for i in 0..graph.nodes.len() {
        graph.nodes[i].set_closed(false);
    }
    graph.open_floor_on = graph.start_faces_away(roots);
    for &r in roots {
        graph.nodes[r as usize].g = 0;
        let h = graph.h_of(r);
        if h != UNREACHED {
            open.push((key(0, h, eps), h, r));
        }
    }
    // The hand-over's plan cost, held back until the round it happened in has a plan of A*'s
    // own: as the incumbent at once, it would end that round before A* reached the goal (a
    // wall end: the RRT's 52 steps against A*'s own 43).
    let mut handed: Option<u32> = None;
    let stop;
    'outer: loop {
        // improve_path with the current ε
        loop {
            let Some(&(fk, h, id)) = open.peek() else {
                take_incumbent(&mut handed, &mut goal_g, &mut best_goal);
                stop = if goal_g != UNREACHED { Stop::Optimal } else { Stop::Exhausted };
                break 'outer;
            };
            if goal_g != UNREACHED && (goal_g <= fk || limits.first_plan) {
                break;
            }
            open.pop();
            let n = &graph.nodes[id as usize];
            if n.closed() || key(n.g, h, eps) != fk {
                continue; // stale entry
            }
            if limits.out_of_budget(graph.expansions) {
                stop = Stop::Budget;
                break 'outer;
            }
            if graph.expansions.is_multiple_of(64) && graph.memory_bytes() + open.bytes() > opts.max_search_bytes {
                stop = Stop::Memory;
                break 'outer;
            }
            // Reached over an edge whose swing was left for now: check it. Blocked, the state
            // goes back to OPEN with its next offer, if it has one, instead of being expanded.
            if graph.nodes[id as usize].pending() && !graph.confirm(id) {
                let g = graph.nodes[id as usize].g;
                if g != UNREACHED {
                    open.push((key(g, h, eps), h, id)); // the next offer, pending
                }
                continue;
            }
            graph.nodes[id as usize].set_closed(true);
            if graph.lazy_swings && !graph.swing_clears(id) {
                continue; // reached over a swing taken on trust, which is blocked: not expanded
            }
            let g = graph.nodes[id as usize].g;
            let new_best = h < closest_h;
            if new_best || (h == closest_h && g < graph.nodes[closest as usize].g) {
                closest_h = h;
                closest = id;
            }
            if h.saturating_add(min_progress) <= progress_h {
                progress_h = h;
                last_progress = graph.expansions;
            }
            // Stalled in the guided round with the best state on open floor: the stance has to
            // turn round, which only forward T_a steps do there, and neither the distance
            // bound nor the descent guide knows it (a goal 1 m behind the start took A* more
            // than 100 k expansions). From here the round orders by the open-floor guide too.
            if let Some(window) = graph.open_floor_after
                && graph.guide_heading
                && !graph.open_floor_on
                && graph.approach.is_some()
                && best_goal.is_none()
                && stalled(graph.expansions, last_progress, stall_start, window)
                && graph.in_clear_area(&graph.hold(closest))
            {
                graph.open_floor_on = true;
                let entries = open.drain().map(|(_, h, id)| (id, h)).collect();
                refill_open(graph, &mut open, entries, eps, true);
                closest_h = graph.h_of(closest);
                progress_h = UNREACHED;
                last_progress = graph.expansions;
                stall_start = graph.expansions;
            }
            // Stagnation: no better state for a window, or no plan after two windows' worth of
            // slow progress (a narrow passage draws A* along the wall for a long time).
            if let Some(window) = limits.stagnation
                && best_goal.is_none()
                && stalled(graph.expansions, last_progress, stall_start, window)
            {
                let Some(hand) = hand_over.as_mut() else {
                    stop = Stop::Stagnated;
                    break 'outer;
                };
                limits.stagnation = None;
                let r = hand(limits.max_expansions.saturating_sub(graph.expansions));
                limits.max_expansions = limits.max_expansions.saturating_sub(r.spent);
                handed = r.plan_cost.map(|c| c.min(UNREACHED as u64 - 1) as u32);
            }
            if best_goal.is_none() && new_best && graph.near_goal_for_shot(id) {
                // A new best state near the goal: try to finish greedily (see `goal_shot`).
                if let Some((s, g)) = goal_shot(graph, id, eps, &mut open, &mut incons, &mut succ)
                    && g < goal_g
                {
                    goal_g = g;
                    best_goal = Some(s);
                    if first_solution.is_none() {
                        first_solution = Some((graph.expansions, t0.elapsed().as_secs_f64()));
                    }
                }
            }
            graph.successors(id, &mut succ);
            while let Some(s) = graph.repush.pop() {
                let (g, h) = (graph.nodes[s as usize].g, graph.h_of(s));
                open.push((key(g, h, eps), h, s));
            }
            for &Edge { to: s, cost: c, h: sh, unchecked } in &succ {
                let ng = g.saturating_add(c);
                if ng < graph.nodes[s as usize].g && unchecked {
                    graph.displace(s);
                }
                let sn = &mut graph.nodes[s as usize];
                if ng < sn.g {
                    sn.g = ng;
                    sn.parent = id;
                    sn.set_pending(unchecked);
                    if sn.goal() && ng < goal_g {
                        goal_g = ng;
                        best_goal = Some(s);
                        if first_solution.is_none() {
                            first_solution = Some((graph.expansions, t0.elapsed().as_secs_f64()));
                        }
                    }
                    if sn.closed() {
                        incons.push((s, sh));
                    } else {
                        open.push((key(ng, sh, eps), sh, s));
                    }
                }
            }
        }
        take_incumbent(&mut handed, &mut goal_g, &mut best_goal);
        if !graph.guide_heading {
            completed_eps = eps; // a guided round claims no ε
        }
        if eps <= 1.0 {
            optimal_at = Some((graph.expansions, t0.elapsed().as_secs_f64()));
            stop = Stop::Optimal;
            break;
        }
        if opts.epsilon_step <= 0.0 {
            stop = Stop::Budget; // a single weighted search was asked for
            break;
        }
        // Next round: lower ε, merge INCONS into OPEN, re-key, reopen every node.
        eps = (eps - opts.epsilon_step).max(1.0);
        if eps < 1.05 || rounds >= 10_000 {
            eps = 1.0;
        }
        rounds += 1;
        for i in 0..graph.nodes.len() {
            graph.nodes[i].set_closed(false);
        }
        let mut entries: Vec<(u32, u32)> = open.drain().map(|(_, h, id)| (id, h)).collect();
        entries.append(&mut incons);
        // The approach table joins the heuristic once there is a plan to improve: its sharp
        // rise at the table's edge draws a strongly weighted first search along that edge
        // (a local minimum of its own), while the later, less weighted rounds gain from it.
        // Every round of ARA* is a weighted A* of its own, so the heuristic may change between
        // rounds; the states' h are recomputed with it.
        let switch = (graph.approach.is_some() && !graph.approach_on) || graph.guide_heading;
        if switch {
            graph.approach_on = graph.approach.is_some();
            graph.guide_heading = false;
            graph.open_floor_on = false;
        }
        refill_open(graph, &mut open, entries, eps, switch);
    }
    take_incumbent(&mut handed, &mut goal_g, &mut best_goal);
    // The bound: goal cost over the smallest g + h still open or inconsistent (h without the
    // guide, if the search ended in its guided round).
    let guided = std::mem::replace(&mut graph.guide_heading, false);
    graph.open_floor_on = false;
    let epsilon = match (goal_g != UNREACHED, stop) {
        (false, _) => f64::INFINITY,
        (true, Stop::Optimal) if optimal_at.is_some() || open.is_empty() => 1.0,
        (true, _) => {
            let lower = open
                .iter()
                .map(|&(_, h, id)| (id, h))
                .chain(incons.iter().copied())
                .map(|(id, h)| (id, if guided { graph.h_of(id) } else { h }))
                .map(|(id, h)| graph.nodes[id as usize].g as u64 + h as u64)
                .min()
                .unwrap_or(goal_g as u64);
            (goal_g as f64 / lower.max(1) as f64).max(1.0).min(completed_eps)
        }
    };
    if stop == Stop::Optimal && optimal_at.is_none() {
        optimal_at = Some((graph.expansions, t0.elapsed().as_secs_f64()));
    }
    SearchResult { goal: best_goal, goal_cost: goal_g, epsilon, first_solution, optimal_at, stop, closest }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// What the heuristic's stride bound assumes of every edge, over the first 3,000 states of a
    /// breadth-first walk across the strips scenario (escalated sets, long and short swings): a
    /// swing pays the stride rate per metre besides its length, stays within the longest swing
    /// its support's placement allows (and, into the goal stance, the final swing), and a swing
    /// of two T_a placements pays no stride cost.
    #[test]
    fn every_swing_pays_the_stride_rate_within_its_placements_bounds() {
        use crate::footstep::{navigate::goal_heuristic, scenarios, validity::check_radius};
        let params = FootstepParams::default();
        let model = TransitionModel::stdlib("thbip2").unwrap();
        let options = PlanOptions::default();
        let decl = scenarios::scenario("strips").unwrap();
        let map = crate::world::GridMap::from_decl(&decl, &|p| std::fs::read(p)).unwrap();
        let res = map.resolution;
        let terrain = Terrain::new(&map, check_radius(&params, res), params.sole_outer + res, params.flatness);
        let goal = Pose2 { x: 1.9, y: 2.5, yaw: 0.0 };
        let h = goal_heuristic(&terrain, &params, &model, &options, goal);
        let region = Goal { pose: goal, tolerance: options.goal_tolerance, yaw_tolerance: options.goal_yaw_tolerance };
        let mut graph = Graph::new(&terrain, &params, &model, &options, &h, region);
        let at = |y: f64, foot| Foothold { foot, x: 1.0, y, z: 0.0, yaw: 0.0 };
        let root = graph.add_root(at(2.45, Foot::Right), at(2.55, Foot::Left)).unwrap();
        let rate = graph.stride_rate();
        let (mut queue, mut out) = (std::collections::VecDeque::from([root]), Vec::new());
        let (mut strided, mut short, mut finals, mut free) = (0, 0, 0, 0);
        for _ in 0..3_000 {
            let Some(id) = queue.pop_front() else { break };
            let (from, prev) = (graph.other_foot(id), graph.nodes[id as usize].prev());
            graph.all_successors(id, &mut out);
            for e in &out {
                if graph.nodes[e.to as usize].parent == NONE {
                    graph.nodes[e.to as usize].parent = id;
                    queue.push_back(e.to);
                }
                let (to, next) = (graph.hold(e.to), graph.nodes[e.to as usize].prev() as usize);
                let swing = dist(to.x - from.x, to.y - from.y);
                let paid = e.cost as f64 - (swing * 1000.0).round();
                assert!(paid >= rate * swing - 1e-6, "{swing} m paid {paid}");
                strided += usize::from(graph.stride_cost(swing) > 0);
                if prev != ROOT {
                    assert!(swing <= model.swings_after()[prev as usize] + 1e-9, "after {prev}: {swing} m");
                    short += usize::from(model.swings_after()[prev as usize] < model.free_swing());
                    if (prev as usize) < model.set_end[0] && next < model.set_end[0] {
                        assert!(swing <= model.free_swing() + 1e-9, "T_a {prev} → {next}: {swing} m");
                        free += 1;
                    }
                }
                if next == model.together {
                    assert!(swing <= model.final_swing() + 1e-9, "into the goal stance: {swing} m");
                    finals += 1;
                }
            }
        }
        assert!(strided > 100 && short > 100 && finals > 100 && free > 100, "{strided} {short} {finals} {free}");
    }

    /// Every result reads back, through the table's growth and past the heights with a code.
    #[test]
    fn the_foothold_cache_returns_what_it_was_given() {
        let mut cache = FootholdCache::default();
        let key = |i: i32| FootKey::new((i % 3) as u8, i % 700 - 350, i / 700, (i % 32) as u16, i % 2 == 0).unwrap();
        let result = |i: i32| if i % 5 == 0 { Err((i % 8) as usize) } else { Ok((i % 9_000 - 4_500) as i16) };
        for i in 0..20_000 {
            assert_eq!(cache.get(key(i)), None);
            cache.insert(key(i), result(i));
        }
        assert!(cache.heights.len() == MAX_HEIGHTS && !cache.overflow.is_empty());
        for i in 0..20_000 {
            assert_eq!(cache.get(key(i)), Some(result(i)), "entry {i}");
        }
        assert!(cache.bytes() >= 40_000 * 8);
    }
}
