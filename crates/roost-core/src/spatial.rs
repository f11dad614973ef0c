//! A uniform grid over the arena's bounding square for neighbour queries.
//!
//! Rebuilt once per tick by a counting sort, so that robots of one cell lie
//! contiguously (cache-friendly scans) and, within a cell, in index order
//! (deterministic iteration). The cell side is at least the obstacle and
//! contact reach, so those queries touch 3 × 3 cells; for very large arenas
//! the side grows so that the grid never has more than a few cells per robot
//! (memory stays linear in N).

/// Robots binned by cell; see the module documentation.
#[derive(Clone, Debug)]
pub struct Grid {
    origin: f64,
    inv_cell: f64,
    cell: f64,
    side: usize,
    /// `starts[c]..starts[c + 1]` indexes `items` for cell c.
    starts: Vec<u32>,
    items: Vec<u32>,
    cell_of: Vec<u32>,
}

/// Smallest cell side, m: at least the obstacle reach between two centres
/// (2 body radii + 2 cm) so that those queries need only 3 × 3 cells.
pub const MIN_CELL: f64 = 0.2;

impl Grid {
    /// A grid for an arena of wall radius `radius` holding `robots` robots.
    pub fn new(radius: f64, robots: usize) -> Grid {
        let extent = 2.0 * radius;
        // At most max(8 N, 4096) cells: a fine grid for the paper's arenas,
        // a bounded one (≈ 32 bytes per robot) for a million robots.
        let max_cells = (8 * robots).max(4096) as f64;
        let cell = MIN_CELL.max(extent / max_cells.sqrt());
        let side = ((extent / cell).ceil() as usize).max(1);
        Grid {
            origin: -radius,
            inv_cell: 1.0 / cell,
            cell,
            side,
            starts: vec![0; side * side + 1],
            items: vec![0; robots],
            cell_of: vec![0; robots],
        }
    }

    /// Cell side, m.
    pub fn cell_size(&self) -> f64 {
        self.cell
    }

    #[inline]
    fn coord(&self, v: f64) -> usize {
        let c = ((v - self.origin) * self.inv_cell) as isize;
        c.clamp(0, self.side as isize - 1) as usize
    }

    /// Re-bins every robot from its position.
    pub fn rebuild(&mut self, x: &[f64], y: &[f64]) {
        debug_assert_eq!(x.len(), self.cell_of.len());
        self.starts.fill(0);
        let (origin, inv, side) = (self.origin, self.inv_cell, self.side);
        let coord = |v: f64| (((v - origin) * inv) as isize).clamp(0, side as isize - 1) as usize;
        for ((cell, &xi), &yi) in self.cell_of.iter_mut().zip(x).zip(y) {
            let c = coord(yi) * side + coord(xi);
            *cell = c as u32;
            self.starts[c + 1] += 1;
        }
        for c in 0..self.side * self.side {
            self.starts[c + 1] += self.starts[c];
        }
        // Scatter in index order; `starts[c]` is used as the cursor of cell c
        // and ends at the start of cell c + 1, so shift back afterwards.
        for (i, &c) in self.cell_of.iter().enumerate() {
            let slot = &mut self.starts[c as usize];
            self.items[*slot as usize] = i as u32;
            *slot += 1;
        }
        for c in (1..=self.side * self.side).rev() {
            self.starts[c] = self.starts[c - 1];
        }
        self.starts[0] = 0;
    }

    /// Calls `visit(j)` for every robot binned in a cell that overlaps the
    /// square of half side `reach` around (px, py). Callers filter by exact
    /// distance. Stops early when `visit` returns false.
    #[inline]
    pub fn for_each_near(&self, px: f64, py: f64, reach: f64, mut visit: impl FnMut(u32) -> bool) {
        let x0 = self.coord(px - reach);
        let x1 = self.coord(px + reach);
        let y0 = self.coord(py - reach);
        let y1 = self.coord(py + reach);
        for cy in y0..=y1 {
            let row = cy * self.side;
            // Cells of one row are contiguous in `items`.
            let lo = self.starts[row + x0] as usize;
            let hi = self.starts[row + x1 + 1] as usize;
            for &j in &self.items[lo..hi] {
                if !visit(j) {
                    return;
                }
            }
        }
    }

    /// Bytes held by the grid (for memory reports).
    pub fn heap_bytes(&self) -> usize {
        4 * (self.starts.len() + self.items.len() + self.cell_of.len())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Pcg32;

    #[test]
    fn finds_exactly_the_robots_within_reach() {
        let mut rng = Pcg32::new(5, 5);
        let n = 500;
        let x: Vec<f64> = (0..n).map(|_| 8.0 * rng.uniform() - 4.0).collect();
        let y: Vec<f64> = (0..n).map(|_| 8.0 * rng.uniform() - 4.0).collect();
        let mut grid = Grid::new(4.0, n);
        grid.rebuild(&x, &y);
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
            }
        }
    }

    #[test]
    fn large_arenas_bound_the_cell_count() {
        let g = Grid::new(894.0, 1_000_000);
        assert!(g.starts.len() <= 8_000_001 + 4 * 2000);
        assert!(g.cell_size() >= MIN_CELL);
    }
}
