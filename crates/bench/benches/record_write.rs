//! The cost of writing `run.mcap` against writing `trajectory.csv` for the same rows: the
//! `paper` run (60 001 rows) simulated once, then written by `CsvSink` and by `McapSink` (every
//! row, and every 10th). The sizes are printed first. Run:
//! `cargo bench -p wmr-bench --bench record_write`.
//!
//! Two groups:
//! - `write_paper`: into `io::sink()`, which drops the bytes: what the writers themselves cost
//!   (printing, framing, their own buffers), as for a file, where the kernel takes the bytes.
//! - `write_paper_into_memory`: into a new `Vec` each time, sized beforehand: the same plus the
//!   first touch of every page of the output, which the kernel has to supply and clear. That
//!   cost grows with the size of the output (the recording is about four times the CSV) and
//!   dominates on a loaded machine; `docs/recordings.md` gives both.
//!
//! Instruction counts, which unlike times do not depend on the load of a shared machine:
//! `examples/write_once.rs`.

use std::io;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use wmr_record::{write_rows, McapOptions};
use wmr_scenario::load;
use wmr_sim::{CsvSink, Row, Simulation, Sink};

fn rows() -> (wmr_scenario::Scenario, Vec<Row>) {
    struct Keep(Vec<Row>);
    impl Sink for Keep {
        fn row(&mut self, row: &Row) -> io::Result<()> {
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

fn csv<W: io::Write>(out: W, rows: &[Row]) -> W {
    let mut sink = CsvSink::new(out).unwrap();
    for r in rows {
        sink.row(r).unwrap();
    }
    sink.finish().unwrap();
    sink.into_inner().unwrap()
}

fn mcap<W: io::Write>(out: W, s: &wmr_scenario::Scenario, rows: &[Row], every: u64) -> W {
    write_rows(out, s, rows.iter().copied(), &McapOptions { every }).unwrap()
}

fn write(c: &mut Criterion) {
    let (s, rows) = rows();
    let sizes =
        [csv(Vec::new(), &rows).len(), mcap(Vec::new(), &s, &rows, 1).len(), mcap(Vec::new(), &s, &rows, 10).len()];
    eprintln!(
        "paper, {} rows: trajectory.csv {} bytes, run.mcap {} bytes (every row), {} bytes (every 10th)",
        rows.len(),
        sizes[0],
        sizes[1],
        sizes[2]
    );
    let mut g = c.benchmark_group("write_paper");
    g.throughput(Throughput::Elements(rows.len() as u64));
    g.sample_size(10);
    g.bench_function("trajectory_csv", |b| b.iter(|| csv(io::sink(), &rows)));
    g.bench_function("run_mcap", |b| b.iter(|| mcap(io::sink(), &s, &rows, 1)));
    g.bench_function("run_mcap_every_10", |b| b.iter(|| mcap(io::sink(), &s, &rows, 10)));
    g.finish();
    let mut g = c.benchmark_group("write_paper_into_memory");
    g.throughput(Throughput::Elements(rows.len() as u64));
    g.sample_size(10);
    g.bench_function("trajectory_csv", |b| b.iter(|| csv(Vec::with_capacity(sizes[0]), &rows)));
    g.bench_function("run_mcap", |b| b.iter(|| mcap(Vec::with_capacity(sizes[1]), &s, &rows, 1)));
    g.bench_function("run_mcap_every_10", |b| b.iter(|| mcap(Vec::with_capacity(sizes[2]), &s, &rows, 10)));
    g.finish();
}

criterion_group!(benches, write);
criterion_main!(benches);
