//! `cargo run --release -p roost-core --example large -- N THREADS TICKS`
use roost_core::{Experiment, Profile, Scenario, World};
fn main() {
    let a: Vec<String> = std::env::args().collect();
    let n: u32 = a[1].parse().unwrap();
    let threads: usize = a[2].parse().unwrap();
    let ticks: u64 = a[3].parse().unwrap();
    let s = Scenario::preset(Experiment::I, n, 0.1, Profile::Paper).unwrap();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    let t = std::time::Instant::now();
    let mut w = World::new(&s, 1).unwrap();
    println!(
        "setup {:.2} s, heap {:.0} B/robot",
        t.elapsed().as_secs_f64(),
        w.heap_bytes() as f64 / n as f64
    );
    let t = std::time::Instant::now();
    for _ in 0..ticks {
        w.step_in(&pool);
    }
    let e = t.elapsed().as_secs_f64();
    println!(
        "{:.1} ticks/s, {:.3e} robot-ticks/s",
        ticks as f64 / e,
        n as f64 * ticks as f64 / e
    );
}
