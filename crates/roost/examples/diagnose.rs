//! Leave events of a run: where the leaving robot stood and what it saw.
use roost_core::{Experiment, Profile, Scenario, State, World};

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let exp = Experiment::from_number(a[1].parse().unwrap()).unwrap();
    let n: u32 = a[2].parse().unwrap();
    let profile = Profile::from_name(&a[3]).unwrap();
    let seeds: u64 = a[4].parse().unwrap();
    let ticks: u64 = a[5].parse().unwrap();
    let mut s = Scenario::preset(exp, n, 0.0, profile).unwrap();
    for kv in &a[6..] {
        let (path, value) = kv.split_once('=').unwrap();
        let value: toml::Value =
            toml::from_str::<toml::Table>(&format!("v = {value}")).unwrap()["v"].clone();
        roost_input::set_parameter(&mut s, path, value).unwrap();
    }
    let mut hist_dist = [0u32; 12];
    let mut hist_n = [0u32; 12];
    let mut hist_sensors = [0u32; 5];
    let mut walkin_leaves = 0;
    let mut standing_leaves = 0;
    let mut joins = 0;
    let mut join_dist = [0u32; 12];
    for seed in 1..=seeds {
        let mut w = World::new(&s, seed).unwrap();
        let mut prev: Vec<State> = w.states().to_vec();
        let mut prev_standing: Vec<bool> = w.brains().iter().map(|b| b.standing()).collect();
        let mut prev_n: Vec<u32> = vec![0; n as usize];
        for _ in 0..ticks {
            let nn: Vec<u32> = (0..w.len())
                .map(|i| {
                    if prev[i] == State::Stay {
                        w.stay_messages_heard(i)
                    } else {
                        0
                    }
                })
                .collect();
            let sites: Vec<[Option<u16>; 4]> = (0..w.len()).map(|i| w.ground_under(i)).collect();
            w.step();
            for i in 0..w.len() {
                let st = w.states()[i];
                let site = &s.arena.sites;
                let d = site
                    .iter()
                    .map(|k| (w.xs()[i] - k.x).hypot(w.ys()[i] - k.y) / k.radius)
                    .fold(f64::MAX, f64::min);
                if prev[i] == State::Stay && st == State::Leave {
                    hist_dist[((d * 10.0) as usize).min(11)] += 1;
                    hist_n[(prev_n[i].max(nn[i]) as usize).min(11)] += 1;
                    hist_sensors[sites[i].iter().filter(|x| x.is_some()).count()] += 1;
                    if prev_standing[i] {
                        standing_leaves += 1
                    } else {
                        walkin_leaves += 1
                    }
                }
                if prev[i] != State::Stay && st == State::Stay {
                    joins += 1;
                }
                if !prev_standing[i] && w.brains()[i].standing() && st == State::Stay {
                    join_dist[((d * 10.0) as usize).min(11)] += 1;
                }
            }
            prev = w.states().to_vec();
            prev_standing = w.brains().iter().map(|b| b.standing()).collect();
            prev_n = nn;
        }
        if std::env::var("DUMP").is_ok() {
            for i in 0..w.len() {
                println!(
                    "{seed} {i} {:.3} {:.3} {:?} n={} {:?}",
                    w.xs()[i],
                    w.ys()[i],
                    w.states()[i],
                    w.stay_messages_heard(i),
                    w.brains()[i]
                );
            }
        }
    }
    println!("joins {joins}; leaves: from walk-in {walkin_leaves}, standing {standing_leaves}");
    println!("leave: distance/r deciles {hist_dist:?}");
    println!("leave: n {hist_n:?}");
    println!("leave: sensors on site {hist_sensors:?}");
    println!("walk-in end: distance/r deciles {join_dist:?}");
}
