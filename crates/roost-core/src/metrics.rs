//! Metrics of docs/MODEL.md §6: per-site aggregate counts sampled every K
//! ticks; per kind the largest aggregate and Φ, with Phi_b and Phi_w for
//! the paper's black and white; the winning kind; and the first tick at
//! which the largest aggregate holds more than 90 % of the swarm.

use serde::{Deserialize, Serialize};

use crate::scenario::{Colour, Kind, KindId};

/// A largest aggregate above this fraction of the swarm counts as "over 90 %".
pub const CONSENSUS_FRACTION: f64 = 0.9;

/// The largest count over the sites of each of `kinds` kinds (0 for a
/// kind without sites).
pub fn largest_per_kind(counts: &[u32], site_kinds: &[KindId], kinds: usize) -> Vec<u32> {
    let mut best = vec![0u32; kinds];
    for (&c, &k) in counts.iter().zip(site_kinds) {
        let b = &mut best[usize::from(k)];
        *b = (*b).max(c);
    }
    best
}

/// Where the paper's two colours are among an arena's kinds (by name).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct PaperKinds {
    /// The kind named "black".
    pub black: Option<KindId>,
    /// The kind named "white".
    pub white: Option<KindId>,
}

impl PaperKinds {
    /// Finds black and white among `kinds`.
    pub fn of(kinds: &[Kind]) -> PaperKinds {
        let find = |c: Colour| {
            kinds
                .iter()
                .position(|k| k.name == c.name())
                .map(|k| k as KindId)
        };
        PaperKinds {
            black: find(Colour::Black),
            white: find(Colour::White),
        }
    }

    /// (Phi_b, Phi_w) from the largest count per kind: 0 for a colour the
    /// arena lacks.
    pub fn phis(&self, largest: &[u32], robots: u32) -> (f64, f64) {
        let n = f64::from(robots);
        let phi = |k: Option<KindId>| {
            k.and_then(|k| largest.get(usize::from(k)))
                .map_or(0.0, |&c| f64::from(c) / n)
        };
        (phi(self.black), phi(self.white))
    }

    /// (Phi_b, Phi_w) picked from Φ per kind: 0 for a colour the arena
    /// lacks.
    pub fn phis_of(&self, phi: &[f64]) -> (f64, f64) {
        let pick = |k: Option<KindId>| k.and_then(|k| phi.get(usize::from(k)).copied());
        (
            pick(self.black).unwrap_or(0.0),
            pick(self.white).unwrap_or(0.0),
        )
    }
}

/// Phi_b and Phi_w from per-site counts: the largest count over black
/// sites and over white sites, divided by N.
pub fn phis(counts: &[u32], site_kinds: &[KindId], kinds: &[Kind], robots: u32) -> (f64, f64) {
    PaperKinds::of(kinds).phis(&largest_per_kind(counts, site_kinds, kinds.len()), robots)
}

/// Φ of every kind, in kind order: the largest count over its sites
/// divided by N (0 for a kind without sites).
pub fn phi_per_kind(counts: &[u32], site_kinds: &[KindId], kinds: usize, robots: u32) -> Vec<f64> {
    let n = f64::from(robots);
    largest_per_kind(counts, site_kinds, kinds)
        .into_iter()
        .map(|c| f64::from(c) / n)
        .collect()
}

/// Whether the largest aggregate holds more than 90 % of the swarm.
pub fn over_90(counts: &[u32], robots: u32) -> bool {
    let largest = counts.iter().copied().max().unwrap_or(0);
    f64::from(largest) > CONSENSUS_FRACTION * f64::from(robots)
}

/// The winning kind: that of the largest aggregate when it holds more than
/// 90 % of the swarm (it is then the only one), else `None`: no consensus.
pub fn winner(counts: &[u32], site_kinds: &[KindId], robots: u32) -> Option<KindId> {
    let (k, &largest) = counts.iter().enumerate().max_by_key(|&(_, c)| *c)?;
    (f64::from(largest) > CONSENSUS_FRACTION * f64::from(robots)).then(|| site_kinds[k])
}

/// The sampled time course of one run: per-site counts every K ticks.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Series {
    /// Number of sites (the stride of `counts`).
    pub sites: usize,
    /// Sampled ticks, increasing.
    pub ticks: Vec<u64>,
    /// `counts[s * sites + k]`: robots aggregated on site k at sample s.
    pub counts: Vec<u32>,
}

impl Series {
    /// An empty series for `sites` sites.
    pub fn new(sites: usize) -> Series {
        Series {
            sites,
            ticks: Vec::new(),
            counts: Vec::new(),
        }
    }

    /// Appends one sample.
    pub fn push(&mut self, tick: u64, counts: &[u32]) {
        debug_assert_eq!(counts.len(), self.sites);
        self.ticks.push(tick);
        self.counts.extend_from_slice(counts);
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.ticks.len()
    }

    /// Whether there are no samples.
    pub fn is_empty(&self) -> bool {
        self.ticks.is_empty()
    }

    /// Per-site counts of sample s.
    pub fn sample(&self, s: usize) -> &[u32] {
        &self.counts[s * self.sites..(s + 1) * self.sites]
    }

    /// (Phi_b, Phi_w) of every sample.
    pub fn phis(&self, site_kinds: &[KindId], kinds: &[Kind], robots: u32) -> Vec<(f64, f64)> {
        (0..self.len())
            .map(|s| phis(self.sample(s), site_kinds, kinds, robots))
            .collect()
    }

    /// Φ of each of `kinds` kinds at every sample: `[sample][kind]`.
    pub fn kind_phis(&self, site_kinds: &[KindId], kinds: usize, robots: u32) -> Vec<Vec<f64>> {
        let n = f64::from(robots);
        (0..self.len())
            .map(|s| {
                largest_per_kind(self.sample(s), site_kinds, kinds)
                    .into_iter()
                    .map(|c| f64::from(c) / n)
                    .collect()
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn phis_take_the_largest_site_of_each_colour() {
        let kinds = Kind::defaults();
        let sites = [0, 0, 1, 1];
        let (b, w) = phis(&[3, 7, 5, 1], &sites, &kinds, 20);
        assert_eq!((b, w), (0.35, 0.25));
        assert!(!over_90(&[18, 0], 20));
        assert!(over_90(&[19, 0], 20));
    }

    #[test]
    fn kinds_have_their_largest_aggregate_and_a_winner() {
        let sites = [0, 2, 1, 2];
        assert_eq!(largest_per_kind(&[3, 7, 5, 1], &sites, 4), [3, 5, 7, 0]);
        assert_eq!(
            phi_per_kind(&[3, 7, 5, 1], &sites, 4, 20),
            [0.15, 0.25, 0.35, 0.0]
        );
        assert_eq!(winner(&[0, 19, 1, 0], &sites, 20), Some(2));
        assert_eq!(winner(&[0, 18, 2, 0], &sites, 20), None);
        assert_eq!(winner(&[], &[], 20), None);
        // An arena without white: Phi_w is 0.
        let kinds = vec![
            Colour::Black.kind(),
            Kind {
                name: "red".into(),
                reading: 0.3,
            },
        ];
        assert_eq!(phis(&[4, 6], &[0, 1], &kinds, 10), (0.4, 0.0));
    }
}
