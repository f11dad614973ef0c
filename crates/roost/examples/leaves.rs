//! Leave (or join) events by what the robot heard, in the format of roost's
//! ARGoS loop functions `aggregation_leave_events`
//! (scripts/argos/leaves/leave_events.cpp); scripts/argos/leaves.py
//! compares the two.
//!
//! Leaves: every tick, every robot that stood (in Stay, its walk-in done)
//! at the end of the previous tick is one robot-tick of exposure at (pre,
//! k, n, ground), and a leave if it is no longer in Stay: k is the count of
//! robots in Stay on its site at the end of the previous tick, n the Stay
//! messages it hears in this tick (the n of its draw), ground how many of
//! its four ground sensors are over a site in this tick, pre 1 while no
//! site has held half the swarm. Prints `seed pre k n ground ticks leaves`.
//!
//! Joins (`--joins`): every robot that was walking (RW) at the end of the
//! previous tick and has a ground sensor over a site in this tick (where
//! it draws P_join) is one robot-tick at (pre, k, n, ground), k being the
//! count on the site nearest to it, and a join if it is in Stay after the
//! tick. Prints `seed pre k n ground ticks joins`.
//!
//! cargo run --release -p roost --example leaves -- [--joins] EXP N PROFILE RHO FIRST LAST TICKS [KEY=VALUE...]
//!
//! KEY=VALUE sets a model parameter as `roost run --set` does
//! (e.g. `controller.b=2.1`).
use roost_core::{Experiment, Profile, Scenario, State, World};
use std::collections::BTreeMap;

fn main() {
    let mut a: Vec<String> = std::env::args().collect();
    let joins = a.get(1).is_some_and(|x| x == "--joins");
    if joins {
        a.remove(1);
    }
    if a.len() < 8 {
        eprintln!(
            "usage: leaves [--joins] EXP N PROFILE RHO FIRST_SEED LAST_SEED TICKS [KEY=VALUE...]"
        );
        std::process::exit(2);
    }
    let exp = Experiment::from_number(a[1].parse().unwrap()).unwrap();
    let robots: u32 = a[2].parse().unwrap();
    let profile = Profile::from_name(&a[3]).unwrap();
    let rho: f64 = a[4].parse().unwrap();
    let (first, last): (u64, u64) = (a[5].parse().unwrap(), a[6].parse().unwrap());
    let ticks: u64 = a[7].parse().unwrap();
    let mut s = Scenario::preset(exp, robots, rho, profile).unwrap();
    for kv in &a[8..] {
        let (path, value) = kv.split_once('=').expect("KEY=VALUE");
        let value = toml::from_str::<toml::Table>(&format!("v = {value}")).unwrap()["v"].clone();
        roost_input::set_parameter(&mut s, path, value).unwrap();
    }
    let sites = &s.arena.sites;
    println!(
        "seed pre k n ground ticks {}",
        if joins { "joins" } else { "leaves" }
    );
    for seed in first..=last {
        let mut w = World::new(&s, seed).unwrap();
        let mut cells: BTreeMap<(bool, u32, u32, usize), (u64, u64)> = BTreeMap::new();
        let mut half_seen = false;
        for _ in 0..ticks {
            let distance =
                |i: usize, k: usize| (w.xs()[i] - sites[k].x).hypot(w.ys()[i] - sites[k].y);
            // Each robot's site (if it is in Stay on one) and the sites' counts.
            let site: Vec<Option<usize>> = (0..w.len())
                .map(|i| {
                    (w.states()[i] == State::Stay)
                        .then(|| (0..sites.len()).find(|&k| distance(i, k) <= sites[k].radius))
                        .flatten()
                })
                .collect();
            let mut count = vec![0u32; sites.len()];
            for k in site.iter().flatten() {
                count[*k] += 1;
            }
            half_seen |= count.iter().any(|&c| 2 * c >= robots);
            let pre = !half_seen;
            let exposed: Vec<Option<(u32, u32, usize)>> = (0..w.len())
                .map(|i| {
                    let ground = || w.ground_under(i).iter().filter(|s| s.is_some()).count();
                    let (k, ground) = if joins {
                        if w.states()[i] != State::RandomWalk {
                            return None;
                        }
                        let ground = ground();
                        let nearest = (0..sites.len())
                            .min_by(|&p, &q| distance(i, p).total_cmp(&distance(i, q)));
                        (nearest.filter(|_| ground > 0).map(|k| count[k])?, ground)
                    } else {
                        if w.states()[i] != State::Stay || !w.brains()[i].standing() {
                            return None;
                        }
                        (site[i].map_or(0, |k| count[k]), ground())
                    };
                    Some((k, w.stay_messages_heard(i), ground))
                })
                .collect();
            w.step();
            for (i, cell) in exposed.iter().enumerate() {
                if let Some((k, n, ground)) = *cell {
                    let cell = cells.entry((pre, k, n, ground)).or_default();
                    cell.0 += 1;
                    cell.1 += u64::from((w.states()[i] == State::Stay) == joins);
                }
            }
        }
        for ((pre, k, n, ground), (t, l)) in cells {
            println!("{seed} {} {k} {n} {ground} {t} {l}", u8::from(pre));
        }
    }
}
