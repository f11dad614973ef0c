//! Change stamps, so that a robot's count of Stay messages can be reused
//! while nothing that could change it has happened.
//!
//! The arena is cut into coarse cells whose side is at least the reach of
//! a count (the RAB range plus a body radius: senders within the range,
//! blockers within a body radius more). Each cell holds the first tick
//! whose control sees a change in it: a robot that moved in, out or within
//! it, or that started or stopped broadcasting Stay. A count made at tick
//! t0 is still exact at tick t when no cell in the 3 × 3 block around the
//! receiver carries a stamp newer than t0: every sender and every blocker
//! it could involve lies in that block, unchanged. (Message noise and
//! drops depend on the tick, so with them nothing is reused.) The cells
//! are k × k cells of the neighbour grid, so a moving robot's stamp cell
//! comes from its grid cell, not from its position a second time.

use crate::spatial::Grid;

/// A count of Stay messages kept by a robot for reuse.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CountCache {
    /// The control tick the count was made at; [`NEVER`] for none.
    pub at: u64,
    /// min(n, the limit it was made with).
    pub n: u32,
    /// Whether `n` is n itself (the count stopped below its limit).
    pub exact: bool,
    /// The senders that made up `n` when the count reached its limit
    /// among senders nearer than the unblockable distance (none
    /// otherwise): while neither they nor the receiver change, the
    /// receiver still hears at least `n` ([`FastPath::CountAnchors`]).
    ///
    /// [`FastPath::CountAnchors`]: crate::fastpath::FastPath::CountAnchors
    pub anchors: Anchors,
}

/// The most senders a kept count names as its anchors.
pub const ANCHORS: usize = 2;

/// Up to [`ANCHORS`] robots (by slot) that a count relied on.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct Anchors {
    len: u8,
    robots: [u32; ANCHORS],
}

impl Anchors {
    /// None.
    pub const NONE: Anchors = Anchors {
        len: 0,
        robots: [0; ANCHORS],
    };

    /// Adds robot j, if there is room; returns whether there was.
    #[inline(always)]
    pub fn push(&mut self, j: u32) -> bool {
        let k = usize::from(self.len);
        if k < ANCHORS {
            self.robots[k] = j;
            self.len += 1;
            true
        } else {
            false
        }
    }

    /// The robots, in the order they were added.
    #[inline(always)]
    pub fn robots(&self) -> &[u32] {
        &self.robots[..usize::from(self.len)]
    }
}

/// No count kept.
pub const NEVER: u64 = u64::MAX;

/// Entries of an [`AroundMemo`].
const MEMO_SLOTS: usize = 64;

/// The newest stamps around the cells read during one control tick, so
/// that the robots of an aggregate, who share a few cells, read each 3 × 3
/// block once per tick rather than once each (under `argos-2018`, whose
/// standing robots draw every other tick, the reads had been a quarter of
/// an aggregated run). Direct-mapped by cell; each entry carries the
/// control tick it was read at, and stamps change only between control
/// ticks, so entries lapse by themselves.
///
/// Empty until first read: the world moves its scratch out and back every
/// tick, which must cost nothing.
#[derive(Clone, Debug, Default)]
pub struct AroundMemo {
    /// (cell, control tick, newest stamp around the cell).
    entries: Vec<(u32, u64, u64)>,
    /// Reads answered from the memo since last taken.
    pub hits: u64,
}

impl Default for CountCache {
    fn default() -> CountCache {
        CountCache {
            at: NEVER,
            n: 0,
            exact: false,
            anchors: Anchors::NONE,
        }
    }
}

/// Change stamps per coarse cell; see the module documentation.
///
/// Cells are stored with a border of one empty cell on each side, so that
/// every real cell has eight neighbours in the array: the check before a
/// count is reused reads three runs of three stamps, without clamping.
/// (Keeping the newest stamp of each 3 × 3 block instead, written with
/// every stamp, makes that check one load but costs nine writes per moving
/// robot, and large swarms move far more often than they count: measured
/// slower in docs/PERFORMANCE.md.)
#[derive(Clone, Debug)]
pub struct Stamps {
    /// Row length of the padded arrays: side + 2.
    stride: usize,
    /// The stamp column (and row) of each grid column (and row): the
    /// stamp cells are k × k cells of the neighbour grid
    /// ([`Grid::tiling`]).
    of_grid: Vec<u32>,
    tick: Vec<u64>,
    cell_of: Vec<u32>,
    /// Per robot, the first control tick that sees its last change (a
    /// move, or a start or stop of broadcasting Stay).
    changed: Vec<u64>,
}

/// Which stamp cell holds a grid cell, apart from the stamps, so that
/// actuation on any thread can find a moved robot's stamp cell.
#[derive(Clone, Copy, Debug)]
pub struct StampBins<'a> {
    of_grid: &'a [u32],
    stride: usize,
}

impl StampBins<'_> {
    /// The padded index of the stamp cell holding grid cell (gx, gy).
    #[inline(always)]
    pub fn index(&self, (gx, gy): (usize, usize)) -> u32 {
        ((self.of_grid[gy] as usize + 1) * self.stride + self.of_grid[gx] as usize + 1) as u32
    }
}

impl Stamps {
    /// Stamps whose cells are k × k cells of `grid`, from
    /// [`Grid::tiling`] with the reach of a count, robots at `x`, `y`;
    /// everything as of tick 0.
    pub fn on_grid(grid: &Grid, k: usize, x: &[f64], y: &[f64]) -> Stamps {
        let side = grid.side().div_ceil(k);
        let stride = side + 2;
        let mut s = Stamps {
            stride,
            of_grid: (0..grid.side()).map(|g| (g / k) as u32).collect(),
            tick: vec![0; stride * stride],
            cell_of: Vec::with_capacity(x.len()),
            changed: vec![0; x.len()],
        };
        for (&px, &py) in x.iter().zip(y) {
            let (gx, gy) = grid.coords(px, py);
            let c = s.cell_at(gx, gy);
            s.cell_of.push(c);
        }
        s
    }

    /// Which stamp cell holds each grid cell, for binning on any thread.
    pub fn bins(&self) -> StampBins<'_> {
        StampBins {
            of_grid: &self.of_grid,
            stride: self.stride,
        }
    }

    /// The padded index of the stamp cell holding grid cell (gx, gy).
    #[inline(always)]
    fn cell_at(&self, gx: usize, gy: usize) -> u32 {
        self.bins().index((gx, gy))
    }

    /// Cell c changed as of control tick `tick`.
    #[inline]
    fn stamp(&mut self, c: u32, tick: u64) {
        let t = &mut self.tick[c as usize];
        *t = (*t).max(tick);
    }

    /// Robot i is now in grid cell (gx, gy) (what [`Grid::update`]
    /// returned): its cell, and the one it left, changed as of control
    /// tick `tick`.
    #[inline(always)]
    pub fn moved(&mut self, i: usize, (gx, gy): (usize, usize), tick: u64) {
        self.moved_to(i, self.cell_at(gx, gy), tick);
    }

    /// [`Stamps::moved`] with the stamp cell already found
    /// ([`StampBins::index`]).
    #[inline(always)]
    pub fn moved_to(&mut self, i: usize, c: u32, tick: u64) {
        let old = self.cell_of[i];
        self.stamp(c, tick);
        self.changed[i] = tick;
        if old != c {
            self.stamp(old, tick);
            self.cell_of[i] = c;
        }
    }

    /// Robot i started or stopped broadcasting Stay, as of control tick `tick`.
    #[inline]
    pub fn flipped(&mut self, i: usize, tick: u64) {
        self.stamp(self.cell_of[i], tick);
        self.changed[i] = tick;
    }

    /// Whether robot i and every robot of `anchors` are unchanged as seen
    /// by control after tick `at` (nothing stamped for them since).
    #[inline(always)]
    pub fn unchanged_since(&self, i: usize, anchors: &Anchors, at: u64) -> bool {
        self.changed[i] <= at
            && anchors
                .robots()
                .iter()
                .all(|&j| self.changed[j as usize] <= at)
    }

    /// `Stamps::newest_around` through `memo`, during control tick `tick`.
    #[inline(always)]
    pub fn newest_around_memo(&self, i: usize, tick: u64, memo: &mut AroundMemo) -> u64 {
        let c = self.cell_of[i];
        match memo.entries.get(c as usize % MEMO_SLOTS) {
            Some(&(cell, at, newest)) if cell == c && at == tick => {
                if crate::fastpath::COUNTING {
                    memo.hits += 1;
                }
                newest
            }
            _ => self.read_into(c, tick, memo),
        }
    }

    /// The miss of [`Stamps::newest_around_memo`]: read, and keep.
    #[inline(never)]
    fn read_into(&self, c: u32, tick: u64, memo: &mut AroundMemo) -> u64 {
        if memo.entries.is_empty() {
            memo.entries = vec![(u32::MAX, NEVER, 0); MEMO_SLOTS];
        }
        let newest = self.newest_around_cell(c as usize);
        memo.entries[c as usize % MEMO_SLOTS] = (c, tick, newest);
        newest
    }

    /// The newest stamp in the 3 × 3 cells around robot i, read directly.
    #[inline]
    pub fn newest_around(&self, i: usize) -> u64 {
        self.newest_around_cell(self.cell_of[i] as usize)
    }

    /// The newest stamp in the 3 × 3 cells around (padded) cell c.
    #[inline]
    fn newest_around_cell(&self, c: usize) -> u64 {
        let s = self.stride;
        // Three rows of three, written out: the iterator form cost about
        // twice the instructions (callgrind), and this is read on most
        // draws.
        let row = |r: usize| {
            let t = &self.tick[r..r + 3];
            t[0].max(t[1]).max(t[2])
        };
        row(c - s - 1).max(row(c - 1)).max(row(c + s - 1))
    }

    /// Bytes held.
    pub fn heap_bytes(&self) -> usize {
        8 * (self.tick.len() + self.changed.len()) + 4 * (self.cell_of.len() + self.of_grid.len())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_change_is_seen_around_it_and_not_beyond() {
        let x = [0.0, 0.5, 3.0];
        let y = [0.0, 0.0, 0.0];
        let (grid, k) = Grid::tiling(4.0, x.len(), 1.1);
        let mut s = Stamps::on_grid(&grid, k, &x, &y);
        assert_eq!(s.newest_around(0), 0);
        s.moved(1, grid.coords(0.51, 0.0), 7);
        assert_eq!(s.newest_around(0), 7);
        assert_eq!(s.newest_around(2), 0, "3 m away");
        s.flipped(2, 9);
        assert_eq!(s.newest_around(2), 9);
        assert_eq!(s.newest_around(0), 7);
        // Leaving a cell stamps it too.
        s.moved(1, grid.coords(2.9, 0.0), 12);
        assert_eq!(s.newest_around(0), 12);
    }

    #[test]
    fn the_newest_stamp_around_a_robot_is_that_of_its_three_by_three_cells() {
        use crate::rng::Pcg32;
        // Against the definition, over random moves and flips, corners and
        // edges included (robots at and beyond the arena's extent).
        let mut rng = Pcg32::new(4, 4);
        let n = 40;
        let mut x: Vec<f64> = (0..n).map(|_| 10.0 * rng.uniform() - 5.0).collect();
        let mut y: Vec<f64> = (0..n).map(|_| 10.0 * rng.uniform() - 5.0).collect();
        let (grid, k) = Grid::tiling(4.0, n, 1.0);
        let mut s = Stamps::on_grid(&grid, k, &x, &y);
        // The stamp cells span at least the reach.
        assert!(k as f64 * grid.cell_size() >= 1.0);
        let mut own = vec![0u64; n];
        let mut memo = AroundMemo::default();
        for tick in 1..300u64 {
            for _ in 0..3 {
                let i = (rng.uniform() * n as f64) as usize;
                if rng.uniform() < 0.5 {
                    x[i] = 10.0 * rng.uniform() - 5.0;
                    y[i] = 10.0 * rng.uniform() - 5.0;
                    s.moved(i, grid.coords(x[i], y[i]), tick);
                } else {
                    s.flipped(i, tick);
                }
                own[i] = tick;
            }
            let cell = |j: usize| {
                let (gx, gy) = grid.coords(x[j], y[j]);
                (s.of_grid[gx] as i64, s.of_grid[gy] as i64)
            };
            for i in 0..n {
                let (cx, cy) = cell(i);
                // Every stamp is made where a robot is or was; the newest
                // around i is at least that of any robot within one cell now.
                let near_newest = (0..n)
                    .filter(|&k| {
                        let (kx, ky) = cell(k);
                        (kx - cx).abs() <= 1 && (ky - cy).abs() <= 1
                    })
                    .map(|k| own[k])
                    .max()
                    .unwrap();
                assert!(s.newest_around(i) >= near_newest, "tick {tick}, robot {i}");
                let (px, py) = (cx as usize + 1, cy as usize + 1);
                let brute = (py - 1..=py + 1)
                    .flat_map(|gy| (px - 1..=px + 1).map(move |gx| (gx, gy)))
                    .map(|(gx, gy)| s.tick[gy * s.stride + gx])
                    .max()
                    .unwrap();
                assert_eq!(s.newest_around(i), brute, "tick {tick}, robot {i}");
                // Read through the memo (as control does, after the tick's
                // stamps), twice: the second read is the memo's.
                for _ in 0..2 {
                    let memoised = s.newest_around_memo(i, tick, &mut memo);
                    assert_eq!(memoised, brute, "tick {tick}, robot {i}, memo");
                }
            }
        }
    }
}
