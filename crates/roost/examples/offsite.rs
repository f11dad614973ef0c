//! Robots in Stay away from every site (walk-ins that ran away from their
//! site), sampled every 1,000 ticks as the ARGoS diagnostic loop functions
//! do: `cargo run --release -p roost --example offsite -- ARENA N RHO PROFILE SEEDS`.
//! Prints per seed the Stay samples, those more than 1 m from every site
//! centre, and whether the run ever held a > 90 % aggregate.
use roost_core::{Experiment, Profile, Scenario, State, World};

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let exp = Experiment::from_number(a[1].parse().unwrap()).unwrap();
    let n: u32 = a[2].parse().unwrap();
    let rho: f64 = a[3].parse().unwrap();
    let profile = Profile::from_name(&a[4]).unwrap();
    let seeds: u64 = a[5].parse().unwrap();
    let s = Scenario::preset(exp, n, rho, profile).unwrap();
    let (mut stay_all, mut off_all) = (0u64, 0u64);
    for seed in 1..=seeds {
        let mut w = World::new(&s, seed).unwrap();
        let (mut stay, mut off) = (0u64, 0u64);
        let mut counts = vec![0; s.arena.sites.len()];
        let mut over = false;
        while w.tick() < s.ticks {
            w.step();
            if w.tick() % 100 == 0 {
                w.site_counts(&mut counts);
                over |= roost_core::metrics::over_90(&counts, n);
            }
            if w.tick() % 1000 != 0 {
                continue;
            }
            for i in 0..w.len() {
                if w.states()[i] != State::Stay {
                    continue;
                }
                stay += 1;
                let d = s
                    .arena
                    .sites
                    .iter()
                    .map(|k| (w.xs()[i] - k.x).hypot(w.ys()[i] - k.y))
                    .fold(f64::MAX, f64::min);
                if d > 1.0 {
                    off += 1;
                }
            }
        }
        println!("seed {seed}: stay samples {stay}, off site {off}, over 90 % {over}");
        stay_all += stay;
        off_all += off;
    }
    println!(
        "all: stay samples {stay_all}, off site {off_all} ({:.1} %)",
        100.0 * off_all as f64 / stay_all as f64
    );
}
