//! Robot samples every `every` ticks in the format of the ARGoS diagnostic
//! loop functions (scripts/argos/aggregates.py reads both):
//! `tick id x y 0 state standing 0 n informed`, one line per robot, where
//! n is the count of resting neighbours heard (the ARGoS loop functions
//! print the walk-in counters in columns 7 and 8 instead).
//!
//! cargo run --release --example trace -- EXP N PROFILE RHO SEED TICKS EVERY
use roost_core::{Experiment, Profile, Scenario, World};

fn main() {
    let a: Vec<String> = std::env::args().collect();
    if a.len() != 8 {
        eprintln!("usage: trace EXP N PROFILE RHO SEED TICKS EVERY");
        std::process::exit(2);
    }
    let exp = Experiment::from_number(a[1].parse().unwrap()).unwrap();
    let n: u32 = a[2].parse().unwrap();
    let profile = Profile::from_name(&a[3]).unwrap();
    let rho: f64 = a[4].parse().unwrap();
    let seed: u64 = a[5].parse().unwrap();
    let ticks: u64 = a[6].parse().unwrap();
    let every: u64 = a[7].parse().unwrap();
    let s = Scenario::preset(exp, n, rho, profile).unwrap();
    let mut w = World::new(&s, seed).unwrap();
    for t in 1..=ticks {
        w.step();
        if t % every == 0 {
            for i in 0..w.len() {
                println!(
                    "{t} {i} {:.4} {:.4} 0 {} {} 0 {} {}",
                    w.xs()[i],
                    w.ys()[i],
                    w.states()[i] as u8,
                    u8::from(w.brains()[i].standing()),
                    w.stay_messages_heard(i),
                    u8::from(w.informed()[i])
                );
            }
        }
    }
}
