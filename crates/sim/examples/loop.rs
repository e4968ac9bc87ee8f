//! Run a shipped scenario's closed loop without logging, `REPEATS` times (for profilers:
//! `valgrind --tool=callgrind target/release/examples/loop paper 1`), optionally under a law
//! preset, and with `bare` without the safety layer and the detour planner:
//! `loop paper 1 enhanced bare` (what the safety layer costs per tick, docs/laws.md).
//!
//! `Simulation::run` takes a `&mut dyn Sink`, so this example and `wmr bench` run the same
//! compiled loop: before, this binary's only `run::<NullSink>` had `tick` inlined while `wmr`,
//! with a `run` per sink type, called it out of line, and read about 12 % slower
//! (docs/firmware.md, "On the desktop").

fn main() {
    let mut args = std::env::args().skip(1);
    let name = args.next().unwrap_or_else(|| "paper".into());
    let repeats: usize = args.next().and_then(|r| r.parse().ok()).unwrap_or(1);
    let mut scenario = match wmr_scenario::load::from_shipped(&name) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(2);
        }
    };
    if let Some(law) = args.next() {
        if let Err(e) = wmr_scenario::laws::apply_law(&mut scenario, &law) {
            eprintln!("{e}");
            std::process::exit(2);
        }
    }
    if args.next().as_deref() == Some("bare") {
        scenario.controller.safety = None;
        scenario.controller.detour = None;
    }
    let t = std::time::Instant::now();
    let mut ticks = 0;
    for _ in 0..repeats {
        let s = wmr_sim::Simulation::new(&scenario).run(&mut wmr_sim::NullSink).expect("NullSink cannot fail");
        ticks += s.steps + 1;
    }
    let secs = t.elapsed().as_secs_f64();
    println!("{name}: {ticks} ticks in {secs:.3} s = {:.0} ticks/s", ticks as f64 / secs);
}
