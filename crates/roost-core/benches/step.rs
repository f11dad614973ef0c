//! Criterion benchmarks of one simulator tick: the paper's largest swarm
//! (arena I, N = 100, mid-run so that aggregates have formed) and a large
//! swarm (arena I scaled to N = 100,000, serial and on two threads).
//! `cargo bench -p roost-core --bench step`.

use criterion::{criterion_group, criterion_main, BatchSize, Criterion, Throughput};
use roost_core::{Experiment, Profile, Scenario, World};

fn world(robots: u32, warm_ticks: u64) -> World {
    let scenario = Scenario::preset(Experiment::I, robots, 0.1, Profile::Paper).unwrap();
    let mut world = World::new(&scenario, 1).unwrap();
    for _ in 0..warm_ticks {
        world.step();
    }
    world
}

fn step_n100(c: &mut Criterion) {
    let mut group = c.benchmark_group("step");
    // 20,000 ticks in: some robots aggregated, most still walking.
    let base = world(100, 20_000);
    group.throughput(Throughput::Elements(100 * 1000));
    group.bench_function("arena I N=100 x1000 ticks", |b| {
        b.iter_batched_ref(
            || base.clone(),
            |w| {
                for _ in 0..1000 {
                    w.step();
                }
            },
            BatchSize::LargeInput,
        )
    });
    group.finish();
}

fn step_n1e5(c: &mut Criterion) {
    let mut group = c.benchmark_group("step");
    group.sample_size(10);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    let mut w = world(100_000, 10);
    group.throughput(Throughput::Elements(100_000));
    group.bench_function("arena I N=1e5 serial", |b| b.iter(|| w.step()));
    group.bench_function("arena I N=1e5 2 threads", |b| b.iter(|| w.step_in(&pool)));
    group.finish();
}

criterion_group!(benches, step_n100, step_n1e5);
criterion_main!(benches);
