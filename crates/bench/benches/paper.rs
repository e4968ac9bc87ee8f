//! Ticks per second of the closed loop on the `paper` scenario, without logging and with
//! every tick logged to CSV (into `io::sink`, so the disk is not measured).
//! Run: `cargo bench -p wmr-bench --bench paper`; `scripts/bench.sh` prints the figures.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use wmr_scenario::load;
use wmr_sim::{CsvSink, NullSink, Simulation};

fn paper(c: &mut Criterion) {
    let s = load::from_shipped("paper").unwrap();
    let ticks = s.ticks() + 1;
    let mut g = c.benchmark_group("paper");
    g.throughput(Throughput::Elements(ticks));
    g.sample_size(20);
    g.bench_function("no_logging", |b| b.iter(|| Simulation::new(&s).run(&mut NullSink).unwrap()));
    g.bench_function("csv_logging", |b| {
        b.iter(|| {
            let mut sink = CsvSink::new(std::io::sink()).unwrap();
            Simulation::new(&s).run(&mut sink).unwrap()
        })
    });
    g.finish();
}

criterion_group!(benches, paper);
criterion_main!(benches);
