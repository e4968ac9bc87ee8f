//! The cost of writing `run.mcap` against writing `trajectory.csv` for the same rows: the
//! `paper` run (60 001 rows) simulated once, then written by `CsvSink` and by `McapSink` (every
//! row, and every 10th) into memory, so the disk is not measured. The sizes are printed first.
//! Run: `cargo bench -p wmr-record --bench write`.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use wmr_record::{write_rows, McapOptions};
use wmr_sim::{load, CsvSink, Row, Simulation, Sink};

fn rows() -> (wmr_sim::Scenario, Vec<Row>) {
    struct Keep(Vec<Row>);
    impl Sink for Keep {
        fn row(&mut self, row: &Row) -> std::io::Result<()> {
            self.0.push(*row);
            Ok(())
        }
    }
    let s = load::from_shipped("paper").unwrap();
    let mut sim = Simulation::new(&s);
    let mut keep = Keep(Vec::new());
    sim.run(&mut keep).unwrap();
    (sim.scenario, keep.0)
}

fn csv(rows: &[Row]) -> Vec<u8> {
    let mut sink = CsvSink::new(Vec::with_capacity(32 << 20)).unwrap();
    for r in rows {
        sink.row(r).unwrap();
    }
    sink.finish().unwrap();
    sink.into_inner().unwrap()
}

fn mcap(s: &wmr_sim::Scenario, rows: &[Row], every: u64) -> Vec<u8> {
    write_rows(
        Vec::with_capacity(if every == 1 { 170 << 20 } else { 20 << 20 }),
        s,
        rows.iter().copied(),
        &McapOptions { every },
    )
    .unwrap()
}

fn write(c: &mut Criterion) {
    let (s, rows) = rows();
    eprintln!(
        "paper, {} rows: trajectory.csv {} bytes, run.mcap {} bytes (every row), {} bytes (every 10th)",
        rows.len(),
        csv(&rows).len(),
        mcap(&s, &rows, 1).len(),
        mcap(&s, &rows, 10).len()
    );
    let mut g = c.benchmark_group("write_paper");
    g.throughput(Throughput::Elements(rows.len() as u64));
    g.sample_size(10);
    g.bench_function("trajectory_csv", |b| b.iter(|| csv(&rows)));
    g.bench_function("run_mcap", |b| b.iter(|| mcap(&s, &rows, 1)));
    g.bench_function("run_mcap_every_10", |b| b.iter(|| mcap(&s, &rows, 10)));
    g.finish();
}

criterion_group!(benches, write);
criterion_main!(benches);
