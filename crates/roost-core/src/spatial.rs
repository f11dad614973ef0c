//! A uniform grid over the arena's bounding square for neighbour queries.
//!
//! Each cell holds an intrusive doubly-linked list of the robots whose
//! centre lies in it. A robot that crosses a cell border is moved in O(1),
//! so a tick costs time in proportion to the robots that moved, not to the
//! number of cells: rebuilding a dense grid every tick cost 80 % of a
//! 100-robot run. The order of robots within a cell depends on history, so
//! every query made through the grid must be order-independent (counts,
//! minima, any-of); contact resolution sorts what it finds.
//!
//! The cell side is at least the obstacle and contact reach, so those
//! queries touch at most 3 × 3 cells; for very large arenas the side grows
//! so that the grid never holds more than a few cells per robot (memory
//! stays linear in N).

const NONE: u32 = u32::MAX;

/// The arithmetic that bins a position into a cell of a [`Grid`], apart
/// from the grid, so that actuation (on any thread) can bin the robots it
/// moves while the grid itself is updated on one.
#[derive(Clone, Copy, Debug)]
pub struct Bins {
    origin: f64,
    inv_cell: f64,
    side: usize,
    stride: usize,
}

impl Bins {
    #[inline(always)]
    fn coord(&self, v: f64) -> usize {
        let c = ((v - self.origin) * self.inv_cell) as isize;
        c.clamp(0, self.side as isize - 1) as usize
    }

    /// The column and row of the cell holding (x, y) (positions beyond
    /// the grid in its edge cells).
    #[inline(always)]
    pub fn coords(&self, x: f64, y: f64) -> (usize, usize) {
        (self.coord(x), self.coord(y))
    }

    /// The padded index of the cell at column and row `(cx, cy)`.
    #[inline(always)]
    pub fn index(&self, (cx, cy): (usize, usize)) -> u32 {
        ((cy + 1) * self.stride + cx + 1) as u32
    }
}

/// Robots binned by cell; see the module documentation.
#[derive(Clone, Debug)]
pub struct Grid {
    /// The origin, cell count per row and row length of the padded cell
    /// array (side + 2: a border of empty cells lets
    /// [`Grid::for_each_around`] read a robot's 3 × 3 cells without
    /// clamping).
    bins: Bins,
    cell: f64,
    head: Vec<u32>,
    next: Vec<u32>,
    prev: Vec<u32>,
    cell_of: Vec<u32>,
    /// Per cell: no disc of [`Grid::mark_far_from`] comes near it, so a
    /// robot binned there is over no site. Empty until marked.
    far: Vec<bool>,
}

/// Smallest cell side, m: at least the obstacle reach between two centres
/// (2 body radii + 2 cm) so that those queries need only 3 × 3 cells.
pub const MIN_CELL: f64 = 0.5;

impl Grid {
    /// A grid for an arena of wall radius `radius` holding `robots` robots.
    pub fn new(radius: f64, robots: usize) -> Grid {
        Grid::with_cell(radius, robots, Grid::smallest_cell(radius, robots))
    }

    /// The finest cell side for such a grid, m: at least [`MIN_CELL`], and
    /// at most max(8 N, 4096) cells, fine for the paper's arenas, bounded
    /// (≈ 32 bytes per robot) for a million robots.
    fn smallest_cell(radius: f64, robots: usize) -> f64 {
        let max_cells = (8 * robots).max(4096) as f64;
        MIN_CELL.max(2.0 * radius / max_cells.sqrt())
    }

    /// A grid as [`Grid::new`] whose cells tile, k × k each, the square
    /// cells of a coarser grid of side at least `coarse` (m) and at most
    /// 2 N + 1024 cells: the cells of the change stamps, whose cell a
    /// moving robot then gets from its grid cell ([`Grid::update`])
    /// instead of from its position again. Returns the grid and k.
    pub fn tiling(radius: f64, robots: usize, coarse: f64) -> (Grid, usize) {
        let extent = 2.0 * radius;
        let coarse = coarse
            .max(extent / ((2 * robots + 1024) as f64).sqrt())
            .max(1e-3);
        let fine = Grid::smallest_cell(radius, robots);
        let k = ((coarse / fine).round() as usize).max(1);
        let mut cell = coarse / k as f64;
        // k cells must span the coarse side, rounding included.
        while cell * (k as f64) < coarse {
            cell = f64::from_bits(cell.to_bits() + 1);
        }
        (Grid::with_cell(radius, robots, cell.max(fine)), k)
    }

    fn with_cell(radius: f64, robots: usize, cell: f64) -> Grid {
        let extent = 2.0 * radius;
        let side = ((extent / cell).ceil() as usize).max(1);
        let stride = side + 2;
        Grid {
            bins: Bins {
                origin: -radius,
                inv_cell: 1.0 / cell,
                side,
                stride,
            },
            cell,
            head: vec![NONE; stride * stride],
            next: vec![NONE; robots],
            prev: vec![NONE; robots],
            cell_of: vec![NONE; robots],
            far: Vec::new(),
        }
    }

    /// Marks the cells that no disc (centre x, centre y, radius) reaches,
    /// with a margin far above rounding, so that [`Grid::far_from_discs`]
    /// can answer "is robot i outside every disc" from its cell alone.
    /// The outer rows and columns count as reaching to infinity (positions
    /// beyond the grid are binned there).
    pub fn mark_far_from(&mut self, discs: &[(f64, f64, f64)]) {
        const MARGIN: f64 = 1e-6;
        let (side, stride) = (self.bins.side, self.bins.stride);
        let edge = |k: usize| self.bins.origin + k as f64 * self.cell;
        let low = |k: usize| if k == 0 { f64::NEG_INFINITY } else { edge(k) };
        let high = |k: usize| {
            if k + 1 == side {
                f64::INFINITY
            } else {
                edge(k + 1)
            }
        };
        self.far = (0..stride * stride)
            .map(|c| {
                let (px, py) = (c % stride, c / stride);
                // The border holds no robot.
                if px == 0 || py == 0 || px > side || py > side {
                    return false;
                }
                let (gx, gy) = (px - 1, py - 1);
                discs.iter().all(|&(x, y, r)| {
                    let dx = (low(gx) - x).max(x - high(gx)).max(0.0);
                    let dy = (low(gy) - y).max(y - high(gy)).max(0.0);
                    dx.hypot(dy) > r + MARGIN
                })
            })
            .collect();
    }

    /// Whether robot i's cell is clear of every disc given to
    /// [`Grid::mark_far_from`] (false when none were).
    #[inline]
    pub fn far_from_discs(&self, i: usize) -> bool {
        !self.far.is_empty() && self.far[self.cell_of[i] as usize]
    }

    /// Cell side, m.
    pub fn cell_size(&self) -> f64 {
        self.cell
    }

    /// Cells per row (and per column), border excluded.
    pub fn side(&self) -> usize {
        self.bins.side
    }

    /// The grid's binning arithmetic.
    pub fn bins(&self) -> Bins {
        self.bins
    }

    #[inline]
    fn coord(&self, v: f64) -> usize {
        self.bins.coord(v)
    }

    /// The column and row of the cell holding (x, y) (positions beyond
    /// the grid in its edge cells).
    #[inline]
    pub fn coords(&self, x: f64, y: f64) -> (usize, usize) {
        self.bins.coords(x, y)
    }

    /// Index of the cell holding (x, y), row-major (in the array with its
    /// border of empty cells).
    pub fn cell_index(&self, x: f64, y: f64) -> u32 {
        self.cell_at(x, y)
    }

    /// The padded index of the cell holding (x, y).
    #[inline]
    fn cell_at(&self, x: f64, y: f64) -> u32 {
        self.bins.index(self.coords(x, y))
    }

    #[inline]
    fn link(&mut self, i: usize, c: u32) {
        let h = self.head[c as usize];
        self.next[i] = h;
        self.prev[i] = NONE;
        if h != NONE {
            self.prev[h as usize] = i as u32;
        }
        self.head[c as usize] = i as u32;
        self.cell_of[i] = c;
    }

    #[inline]
    fn unlink(&mut self, i: usize) {
        let (p, n) = (self.prev[i], self.next[i]);
        if p != NONE {
            self.next[p as usize] = n;
        } else {
            self.head[self.cell_of[i] as usize] = n;
        }
        if n != NONE {
            self.prev[n as usize] = p;
        }
    }

    /// Re-bins every robot from its position.
    pub fn rebuild(&mut self, x: &[f64], y: &[f64]) {
        debug_assert_eq!(x.len(), self.cell_of.len());
        self.head.fill(NONE);
        // Linked in reverse so that each cell lists its robots in index order.
        for i in (0..x.len()).rev() {
            let c = self.cell_at(x[i], y[i]);
            self.link(i, c);
        }
    }

    /// Re-bins robot i after it moved to (x, y); returns its cell's
    /// column and row.
    #[inline(always)]
    pub fn update(&mut self, i: usize, x: f64, y: f64) -> (usize, usize) {
        let cell = self.coords(x, y);
        self.settle(i, self.bins.index(cell));
        cell
    }

    /// Re-bins robot i into cell c (its position's [`Bins::index`]).
    #[inline(always)]
    pub fn settle(&mut self, i: usize, c: u32) {
        if c != self.cell_of[i] {
            self.relink(i, c);
        }
    }

    /// Moves robot i to cell c: out of line, since a move crosses a cell
    /// border only once in tens of ticks.
    #[inline(never)]
    fn relink(&mut self, i: usize, c: u32) {
        self.unlink(i);
        self.link(i, c);
    }

    /// Calls `visit(j)` for every robot binned in a cell that overlaps the
    /// square of half side `reach` around (px, py), in no particular order.
    /// Callers filter by exact distance. Stops early when `visit` returns
    /// false.
    #[inline]
    pub fn for_each_near(&self, px: f64, py: f64, reach: f64, mut visit: impl FnMut(u32) -> bool) {
        let x0 = self.coord(px - reach);
        let x1 = self.coord(px + reach);
        let y0 = self.coord(py - reach);
        let y1 = self.coord(py + reach);
        // Half-open ranges: an inclusive range's iterator carries an
        // exhaustion flag that cost a third of the query (callgrind).
        for cy in y0 + 1..y1 + 2 {
            let row = cy * self.bins.stride;
            for cx in x0 + 1..x1 + 2 {
                let mut j = self.head[row + cx];
                while j != NONE {
                    if !visit(j) {
                        return;
                    }
                    j = self.next[j as usize];
                }
            }
        }
    }

    /// Calls `visit(j)` for every robot binned in the 3 × 3 cells around
    /// robot i's own (i included), in no particular order: every robot
    /// within one cell side of it, and more. Nine cells whatever the
    /// position, so the loop has no data-dependent bounds to mispredict
    /// (two thirds of a walking robot's mispredicted branches were those of
    /// [`Grid::for_each_near`]'s ranges, cachegrind).
    #[inline]
    pub fn for_each_around(&self, i: usize, mut visit: impl FnMut(u32)) {
        let c = self.cell_of[i] as usize;
        let s = self.bins.stride;
        for row in [c - s - 1, c - 1, c + s - 1] {
            for cell in &self.head[row..row + 3] {
                let mut j = *cell;
                while j != NONE {
                    visit(j);
                    j = self.next[j as usize];
                }
            }
        }
    }

    /// Bytes held by the grid (for memory reports).
    pub fn heap_bytes(&self) -> usize {
        4 * (self.head.len() + self.next.len() + self.prev.len() + self.cell_of.len())
            + self.far.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Pcg32;

    /// n robots uniform in the square of half side `half` (all x, then all
    /// y), binned in the grid of an arena of radius 4 m.
    fn scattered(rng: &mut Pcg32, n: usize, half: f64) -> (Vec<f64>, Vec<f64>, Grid) {
        let mut coords =
            || -> Vec<f64> { (0..n).map(|_| 2.0 * half * rng.uniform() - half).collect() };
        let (x, y) = (coords(), coords());
        let mut grid = Grid::new(4.0, n);
        grid.rebuild(&x, &y);
        (x, y, grid)
    }

    #[test]
    fn finds_exactly_the_robots_within_reach() {
        let mut rng = Pcg32::new(5, 5);
        let n = 500;
        let (x, y, grid) = scattered(&mut rng, n, 4.0);
        for i in 0..n {
            for reach in [0.2, 0.5, 1.1] {
                let mut found = Vec::new();
                grid.for_each_near(x[i], y[i], reach, |j| {
                    let j = j as usize;
                    if (x[j] - x[i]).hypot(y[j] - y[i]) <= reach {
                        found.push(j);
                    }
                    true
                });
                found.sort_unstable();
                let expected: Vec<usize> = (0..n)
                    .filter(|&j| (x[j] - x[i]).hypot(y[j] - y[i]) <= reach)
                    .collect();
                assert_eq!(found, expected);
                // The 3 × 3 cells around robot i's hold every robot within
                // one cell side of it, edges and corners of the grid included.
                if reach <= grid.cell_size() {
                    let mut around = Vec::new();
                    grid.for_each_around(i, |j| {
                        let j = j as usize;
                        if (x[j] - x[i]).hypot(y[j] - y[i]) <= reach {
                            around.push(j);
                        }
                    });
                    around.sort_unstable();
                    assert_eq!(around, expected, "robot {i}, reach {reach}");
                }
            }
        }
    }

    #[test]
    fn a_cell_marked_far_holds_no_point_of_any_disc() {
        let mut rng = Pcg32::new(7, 7);
        let n = 4000;
        // Points well beyond the grid too (they are binned at its edges).
        let (x, y, mut grid) = scattered(&mut rng, n, 6.0);
        assert!(!grid.far_from_discs(0), "nothing is far before marking");
        let discs = [(1.0, 0.5, 0.8), (-2.5, -1.0, 0.31), (3.9, 3.9, 0.5)];
        grid.mark_far_from(&discs);
        let mut far = 0;
        for i in 0..n {
            if grid.far_from_discs(i) {
                far += 1;
                for &(cx, cy, r) in &discs {
                    assert!((x[i] - cx).hypot(y[i] - cy) > r, "point {i} in a disc");
                }
            }
        }
        // The shortcut answers for most of the floor.
        assert!(far > n / 2, "only {far} of {n} points far");
    }

    #[test]
    fn incremental_updates_match_a_rebuild() {
        let mut rng = Pcg32::new(6, 6);
        let n = 300;
        let (mut x, mut y, mut grid) = scattered(&mut rng, n, 4.0);
        for _ in 0..50 {
            for i in 0..n {
                if rng.coin() {
                    x[i] = (x[i] + 0.3 * (rng.uniform() - 0.5)).clamp(-4.0, 4.0);
                    y[i] = (y[i] + 0.3 * (rng.uniform() - 0.5)).clamp(-4.0, 4.0);
                    grid.update(i, x[i], y[i]);
                }
            }
        }
        let mut fresh = Grid::new(4.0, n);
        fresh.rebuild(&x, &y);
        for i in (0..n).step_by(7) {
            let collect = |g: &Grid| {
                let mut v = Vec::new();
                g.for_each_near(x[i], y[i], 0.7, |j| {
                    v.push(j);
                    true
                });
                v.sort_unstable();
                v
            };
            assert_eq!(collect(&grid), collect(&fresh));
        }
    }

    #[test]
    fn large_arenas_bound_the_cell_count() {
        let g = Grid::new(894.0, 1_000_000);
        // 8 N cells, rounded up to whole rows, and the border of empty ones.
        assert!(g.head.len() <= 8_000_000 + 8 * 3000 + 4);
        assert!(g.cell_size() >= MIN_CELL);
    }
}
