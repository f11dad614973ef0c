//! Which robots a tick must visit: those awake, and the standing ones whose
//! draw falls due. A standing robot between draws changes nothing, so the
//! control and actuation loops need not even look at it; in an aggregated
//! `paper` swarm that is 19 robots in 20.
//!
//! The calendar is a cache of the wake ticks kept in the world's slots:
//! robots sleeping until tick w sit in bucket w mod the ring's length, and
//! the ring is longer than any sleep, so a bucket emptied at tick w holds
//! only robots that were put to sleep until w (or were since woken, which
//! their slot tells). It can always be rebuilt from the slots, which is what
//! happens after a tick stepped without it: in parallel, or by the loop
//! over all robots, which the world prefers while many robots are due.

/// Shortest P_leave period the calendar serves. With a period of 2
/// (`argos-2018`) a standing robot is due every other tick, most robots are
/// due in every tick, and keeping the calendar costs more than the loops it
/// saves; a world with a calendar also counts its due robots every tick.
/// The measurements behind this bound are in docs/PERFORMANCE.md (the
/// calendar).
pub const MIN_CALENDAR_PERIOD: u32 = 4;

/// Longest P_leave period the calendar serves; beyond it (up to the
/// scenario's 10⁶ ticks) the ring would cost more memory than the loops it
/// saves, and the world visits every robot instead.
pub const MAX_CALENDAR_PERIOD: u32 = 4096;

/// Wake ticks of a swarm's sleeping robots, and the robots awake.
#[derive(Clone, Debug)]
pub struct Calendar {
    /// Whether the lists describe the slots: false until built, and after
    /// any tick stepped without the calendar.
    valid: bool,
    robots: usize,
    /// Bit k: robot k is due at the next tick stepped whatever its wake
    /// tick says (stepped last tick and awake, or woken since). A bit set
    /// rather than a list: the due list comes out in index order, each
    /// robot once, without sorting.
    next: Vec<u64>,
    /// `ring[w & mask]`: robots put to sleep until tick w, and stale entries
    /// of robots since woken.
    ring: Vec<Vec<u32>>,
    mask: u64,
}

impl Calendar {
    /// A calendar for a swarm of `n` robots whose sleeps last at most
    /// `period` ticks, or `None` when the period is too short or too long
    /// for one to pay ([`MIN_CALENDAR_PERIOD`], [`MAX_CALENDAR_PERIOD`]).
    pub fn new(n: usize, period: u32) -> Option<Calendar> {
        (MIN_CALENDAR_PERIOD..=MAX_CALENDAR_PERIOD)
            .contains(&period)
            .then(|| {
                let len = (period as usize + 1).next_power_of_two();
                Calendar {
                    valid: false,
                    robots: n,
                    next: vec![0; n.div_ceil(64)],
                    ring: vec![Vec::new(); len],
                    mask: len as u64 - 1,
                }
            })
    }

    /// Forgets the lists: the next [`Calendar::take_due`] rebuilds them.
    pub fn invalidate(&mut self) {
        self.valid = false;
    }

    /// Notes that robot k, filed to wake at the next tick stepped or later,
    /// was woken (its slot's wake tick set to 0): it is due at that tick.
    /// (One filed for exactly that tick sits in its bucket, which would
    /// now pass it over.)
    pub fn woken(&mut self, k: u32) {
        if self.valid {
            self.mark(k);
        }
    }

    fn mark(&mut self, k: u32) {
        self.next[(k / 64) as usize] |= 1 << (k % 64);
    }

    /// Writes to `due` the robots due at `tick`, in index order, given
    /// every robot's wake tick (`wakes(k)`; a robot is due when its wake
    /// tick is at most `tick`). File each with [`Calendar::file`] once
    /// stepped.
    pub fn take_due(&mut self, tick: u64, wakes: impl Fn(usize) -> u64, due: &mut Vec<u32>) {
        due.clear();
        let slot = (tick & self.mask) as usize;
        if self.valid {
            let mut bucket = std::mem::take(&mut self.ring[slot]);
            for &k in &bucket {
                if wakes(k as usize) == tick {
                    self.mark(k);
                }
            }
            bucket.clear();
            self.ring[slot] = bucket;
        } else {
            for bucket in &mut self.ring {
                bucket.clear();
            }
            self.next.fill(0);
            for k in 0..self.robots {
                let wake = wakes(k);
                if wake <= tick {
                    self.mark(k as u32);
                } else {
                    self.ring[(wake & self.mask) as usize].push(k as u32);
                }
            }
            self.valid = true;
        }
        for (w, word) in self.next.iter_mut().enumerate() {
            let mut bits = std::mem::take(word);
            while bits != 0 {
                due.push(w as u32 * 64 + bits.trailing_zeros());
                bits &= bits - 1;
            }
        }
    }

    /// Files robot k, stepped at `tick`, by its new wake tick: awake for
    /// the next tick, or asleep until `wake` (never more than the period
    /// ahead).
    pub fn file(&mut self, k: u32, tick: u64, wake: u64) {
        if wake <= tick + 1 {
            self.mark(k);
        } else {
            debug_assert!(wake - tick <= self.mask, "a sleep longer than the ring");
            self.ring[(wake & self.mask) as usize].push(k);
        }
    }

    /// Approximate heap bytes held.
    pub fn heap_bytes(&self) -> usize {
        8 * self.next.capacity()
            + self
                .ring
                .iter()
                .map(|b| 24 + 4 * b.capacity())
                .sum::<usize>()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Steps a toy swarm whose robots sleep pseudo-random lengths and are
    /// woken at random, and checks the calendar's due list against the
    /// brute-force one on every tick.
    #[test]
    fn due_lists_equal_a_scan_of_the_wake_ticks() {
        let period = 5u32;
        // Two words of the bit set, the second partly used.
        let n = 100;
        let mut cal = Calendar::new(n, period).unwrap();
        let mut due = Vec::new();
        let mut wakes = vec![0u64; n];
        let mut state = 12345u64;
        let mut next = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 33) as u32
        };
        for tick in 0..2000u64 {
            if tick % 97 == 0 {
                cal.invalidate();
            }
            let expected: Vec<u32> = (0..n as u32)
                .filter(|&k| wakes[k as usize] <= tick)
                .collect();
            cal.take_due(tick, |k| wakes[k], &mut due);
            assert_eq!(due, expected, "tick {tick}");
            for &k in &due {
                // Asleep for 0..=period ticks, or awake.
                let sleep = u64::from(next() % (period + 2));
                wakes[k as usize] = if sleep == 0 {
                    0
                } else {
                    tick + sleep.min(period.into())
                };
                cal.file(k, tick, wakes[k as usize]);
            }
            // Wake a few sleepers between ticks.
            for _ in 0..(next() % 3) {
                let k = (next() as usize) % n;
                // Filed for the next tick or later (the world wakes exactly
                // these).
                if wakes[k] > tick {
                    wakes[k] = 0;
                    cal.woken(k as u32);
                }
            }
        }
    }

    #[test]
    fn periods_outside_the_limits_get_no_calendar() {
        assert!(Calendar::new(10, MIN_CALENDAR_PERIOD - 1).is_none());
        assert!(Calendar::new(10, MIN_CALENDAR_PERIOD).is_some());
        assert!(Calendar::new(10, MAX_CALENDAR_PERIOD).is_some());
        assert!(Calendar::new(10, MAX_CALENDAR_PERIOD + 1).is_none());
    }
}
