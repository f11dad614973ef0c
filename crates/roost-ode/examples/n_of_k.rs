//! The FSM model's n(k) relation (docs/ODE.md §11.5) against aggregates
//! measured in the simulator: runs arena I (ρ_I = 0) and, every 1,000
//! ticks, for each site with k resting robots, counts the Stay messages
//! each of them receives (roost-core's reference count, with the cap) and
//! the leaving rate 1/(T_w + T_L/P_leave(n)) of the calibration.
//! Prints, per k bin, the measured mean n and mean leaving rate beside the
//! calibration's.
//!
//!     cargo run --profile ci -p roost-ode --example n_of_k -- paper 50 2

use roost_core::{Experiment, Profile, Scenario, State, World};
use roost_ode::fsm::{derive, Options};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let profile = match args.get(1).map(String::as_str) {
        Some("argos-2018") => Profile::Argos2018,
        _ => Profile::Paper,
    };
    let n: u32 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(50);
    let seeds: u64 = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(2);
    let sc = Scenario::preset(Experiment::I, n, 0.0, profile).unwrap();
    let m = derive(&sc, &Options::default()).unwrap();
    let d = &m.derivation;
    let c = &sc.params.controller;
    let rate = |n: u32| 1.0 / (d.walk_in + d.leave_period / c.p_leave(c.capped(n)));
    // Bins of k: [1, 2], [3, 5], [6, 10], [11, 20], [21, 40], [41, N].
    let edges = [1u32, 3, 6, 11, 21, 41, u32::MAX];
    let mut acc = vec![(0.0f64, 0.0f64, 0u64, 0u64); edges.len() - 1];
    for seed in 1..=seeds {
        let mut w = World::new(&sc, seed).unwrap();
        for t in 0..sc.ticks {
            w.step();
            if t % 1000 != 999 {
                continue;
            }
            for site in &sc.arena.sites {
                let members: Vec<usize> = (0..w.len())
                    .filter(|&i| {
                        w.states()[i] == State::Stay && site.contains(w.xs()[i], w.ys()[i])
                    })
                    .collect();
                let k = members.len() as u32;
                if k == 0 {
                    continue;
                }
                let b = edges
                    .windows(2)
                    .position(|e| k >= e[0] && k < e[1])
                    .unwrap();
                for &i in &members {
                    let ni = c.capped(w.stay_messages_heard(i));
                    acc[b].0 += f64::from(ni);
                    acc[b].1 += rate(ni);
                    acc[b].2 += 1;
                }
                acc[b].3 += 1;
            }
        }
    }
    println!(
        "{} N = {n}, {seeds} runs of {} ticks",
        profile.name(),
        sc.ticks
    );
    println!(
        "{:>9} {:>9} {:>10} {:>10} {:>12} {:>12}",
        "k", "snapshots", "n sim", "n calib", "l sim (1/s)", "l calib"
    );
    for (b, e) in edges.windows(2).enumerate() {
        let (sn, sl, cnt, snaps) = acc[b];
        if cnt == 0 {
            continue;
        }
        // The calibration over the same k range, weighted by robots.
        let (mut cn, mut cl, mut cw) = (0.0, 0.0, 0.0);
        for (i, &k) in d.ks.iter().enumerate() {
            if k >= e[0] && k < e[1] {
                cn += d.n_mean[i] * f64::from(k);
                cl += d.leave_model[i] * f64::from(k);
                cw += f64::from(k);
            }
        }
        let hi = if e[1] == u32::MAX { n } else { e[1] - 1 };
        println!(
            "{:>9} {:>9} {:>10.2} {:>10.2} {:>12.3e} {:>12.3e}",
            format!("{}-{hi}", e[0]),
            snaps,
            sn / cnt as f64,
            if cw > 0.0 { cn / cw } else { f64::NAN },
            sl / cnt as f64,
            if cw > 0.0 { cl / cw } else { f64::NAN },
        );
    }
}
