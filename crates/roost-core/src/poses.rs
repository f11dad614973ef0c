//! Robot poses as columns: centre x, y and heading unit vector (hx, hy),
//! one entry per robot slot. Columns keep the per-tick passes (sensing
//! reads x and y of many robots, actuation writes one robot's four values)
//! cache-friendly; this type keeps them together and in step.

/// The poses of a swarm, one entry per robot slot.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Poses {
    /// Centre x, m.
    pub x: Vec<f64>,
    /// Centre y, m.
    pub y: Vec<f64>,
    /// Heading unit vector, x component (turning rotates the vector, so no
    /// trigonometry is needed per tick).
    pub hx: Vec<f64>,
    /// Heading unit vector, y component.
    pub hy: Vec<f64>,
}

/// The poses of a run of consecutive slots, writable.
pub struct PosesMut<'a> {
    /// Centre x, m.
    pub x: &'a mut [f64],
    /// Centre y, m.
    pub y: &'a mut [f64],
    /// Heading x component.
    pub hx: &'a mut [f64],
    /// Heading y component.
    pub hy: &'a mut [f64],
}

/// One robot's pose, writable.
pub struct PoseMut<'a> {
    /// Centre x, m.
    pub x: &'a mut f64,
    /// Centre y, m.
    pub y: &'a mut f64,
    /// Heading x component.
    pub hx: &'a mut f64,
    /// Heading y component.
    pub hy: &'a mut f64,
}

impl Poses {
    /// Number of robots.
    pub fn len(&self) -> usize {
        self.x.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    /// Reorders the slots: slot i gets the pose of slot `order[i]`.
    pub fn permute(&mut self, order: &[u32]) {
        for column in [&mut self.x, &mut self.y, &mut self.hx, &mut self.hy] {
            *column = order.iter().map(|&k| column[k as usize]).collect();
        }
    }

    /// All poses, writable.
    pub fn as_mut(&mut self) -> PosesMut<'_> {
        PosesMut {
            x: &mut self.x,
            y: &mut self.y,
            hx: &mut self.hx,
            hy: &mut self.hy,
        }
    }

    /// Consecutive runs of `size` slots, writable, for parallel passes.
    #[cfg(feature = "parallel")]
    pub fn par_chunks_mut(
        &mut self,
        size: usize,
    ) -> impl rayon::iter::IndexedParallelIterator<Item = PosesMut<'_>> {
        use rayon::prelude::*;
        self.x
            .par_chunks_mut(size)
            .zip(self.y.par_chunks_mut(size))
            .zip(
                self.hx
                    .par_chunks_mut(size)
                    .zip(self.hy.par_chunks_mut(size)),
            )
            .map(|((x, y), (hx, hy))| PosesMut { x, y, hx, hy })
    }
}

impl PosesMut<'_> {
    /// Each robot's pose in turn.
    pub fn iter_mut(&mut self) -> impl Iterator<Item = PoseMut<'_>> {
        self.x
            .iter_mut()
            .zip(self.y.iter_mut())
            .zip(self.hx.iter_mut().zip(self.hy.iter_mut()))
            .map(|((x, y), (hx, hy))| PoseMut { x, y, hx, hy })
    }
}
