//! The paper's arenas give today's results bit for bit: fingerprints of
//! whole runs (final counts, every sampled count, Phi_b, Phi_w, the first
//! tick over 90 % and the final poses) recorded from the build before
//! sites had kinds (main at 721265f), for both profiles, informed robots
//! and a noisy ground sensor. A change in any bit of any of them fails.

use roost_core::params::Walk;
use roost_core::{Experiment, Profile, Scenario, World};

/// FNV-1a over 64-bit words.
struct Fnv(u64);

impl Fnv {
    fn new() -> Fnv {
        Fnv(0xcbf2_9ce4_8422_2325)
    }
    fn word(&mut self, w: u64) {
        for b in w.to_le_bytes() {
            self.0 ^= u64::from(b);
            self.0 = self.0.wrapping_mul(0x0100_0000_01b3);
        }
    }
}

fn scenario(exp: Experiment, n: u32, rho: f64, profile: Profile, ticks: u64) -> Scenario {
    let mut s = Scenario::preset(exp, n, rho, profile).unwrap();
    s.ticks = ticks;
    s
}

/// The fingerprint of one run and of the world stepped as far.
fn fingerprint(s: &Scenario, seed: u64) -> u64 {
    let r = roost_core::run(s, seed).unwrap();
    let mut h = Fnv::new();
    for &c in &r.final_counts {
        h.word(u64::from(c));
    }
    h.word(r.phi_b.to_bits());
    h.word(r.phi_w.to_bits());
    h.word(r.first_tick_over_90.map_or(u64::MAX, |t| t));
    for k in 0..r.series.len() {
        h.word(r.series.ticks[k]);
        for &c in r.series.sample(k) {
            h.word(u64::from(c));
        }
    }
    let mut w = World::new(s, seed).unwrap();
    for _ in 0..s.ticks {
        w.step();
    }
    for i in 0..w.len() {
        h.word(w.xs()[i].to_bits());
        h.word(w.ys()[i].to_bits());
        h.word(w.states()[i] as u64);
    }
    h.0
}

fn cases() -> Vec<(&'static str, Scenario, u64)> {
    let mut noisy = scenario(Experiment::I, 20, 0.2, Profile::Argos2018, 20_000);
    noisy.params.controller.ground_noise = 0.05;
    vec![
        (
            "I N=20 rho=0 paper",
            scenario(Experiment::I, 20, 0.0, Profile::Paper, 30_000),
            1,
        ),
        (
            "I N=20 rho=0.3 paper",
            scenario(Experiment::I, 20, 0.3, Profile::Paper, 30_000),
            2,
        ),
        (
            "II N=20 rho=0.5 paper",
            scenario(Experiment::II, 20, 0.5, Profile::Paper, 30_000),
            3,
        ),
        (
            "III N=50 rho=0.7 paper",
            scenario(Experiment::III, 50, 0.7, Profile::Paper, 20_000),
            4,
        ),
        (
            "I N=20 rho=0.2 argos",
            scenario(Experiment::I, 20, 0.2, Profile::Argos2018, 30_000),
            5,
        ),
        (
            "III N=20 rho=0.9 argos",
            scenario(Experiment::III, 20, 0.9, Profile::Argos2018, 30_000),
            6,
        ),
        ("I N=20 rho=0.2 argos noisy ground", noisy, 7),
    ]
}

/// Recorded from main before kinds (print them with
/// `cargo test --test paper_results -- --nocapture`).
const EXPECTED: [u64; 7] = [
    0x65842c09fe3cc373,
    0xe51e259a95945f4c,
    0x85baeef4b089d206,
    0x5fb910ffccee54ea,
    0x772dc5993b87eb5e,
    0xf7b1046bc514cc91,
    0xe5f64408ca7f7091,
];

#[test]
fn the_paper_arenas_give_todays_results_bit_for_bit() {
    let got: Vec<u64> = cases()
        .iter()
        .map(|(_, s, seed)| fingerprint(s, *seed))
        .collect();
    for ((name, _, _), g) in cases().iter().zip(&got) {
        println!("{name}: {g:#018x}");
    }
    assert_eq!(got, EXPECTED, "a paper arena's run changed");
}

#[test]
fn a_group_accepting_black_is_the_informed_shorthand_bit_for_bit() {
    for profile in [Profile::Paper, Profile::Argos2018] {
        let short = scenario(Experiment::II, 20, 0.3, profile, 20_000);
        let mut group = short.clone();
        group.informed = 0.0;
        group.groups = vec![roost_core::Group {
            name: "B".into(),
            proportion: 0.3,
            accepts: vec!["black".into()],
        }];
        group.validate().unwrap();
        assert_eq!(
            fingerprint(&short, 11),
            fingerprint(&group, 11),
            "{profile:?}"
        );
    }
}

#[test]
fn best_of_two_is_arena_one_bit_for_bit() {
    let one = scenario(Experiment::I, 20, 0.2, Profile::Paper, 20_000);
    let mut two = Scenario::best_of(2, 20, 0.2, Profile::Paper).unwrap();
    two.ticks = one.ticks;
    assert_eq!(two.arena, one.arena);
    assert_eq!(fingerprint(&one, 5), fingerprint(&two, 5));
}

/// The walks other than the paper's, pinned as they are since the Lévy
/// walk draws a step's length with the turn before it (92ca6d0; the
/// exploration study of docs/STUDIES.md (d) was run with it). A change to
/// either walk's draws is a model change: note it in CHANGELOG.md.
#[test]
fn the_other_walks_give_todays_results_bit_for_bit() {
    let walk = |walk, profile| {
        let mut s = scenario(Experiment::I, 20, 0.2, profile, 30_000);
        s.params.controller.walk = walk;
        s
    };
    let got = [
        fingerprint(&walk(Walk::Correlated, Profile::Paper), 8),
        fingerprint(&walk(Walk::Levy, Profile::Paper), 9),
        fingerprint(&walk(Walk::Levy, Profile::Argos2018), 10),
    ];
    println!("other walks: {got:#018x?}");
    assert_eq!(
        got,
        [0x702ed417826cda0f, 0xcafedbd846a309a3, 0x976d5e0a974fb646],
        "a walk's run changed"
    );
}
