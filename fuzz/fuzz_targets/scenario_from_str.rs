//! Any bytes as a scenario text (and, after NUL bytes, up to four `--set` arguments) must load
//! or give an error, never panic; a scenario that loads must survive `wmr show`'s round trip
//! (to_toml, load again, identical) and a short simulation.
#![no_main]

use libfuzzer_sys::fuzz_target;
use wmr_scenario::load;
use wmr_sim::{NullSink, Simulation};

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    let mut parts = text.split('\0');
    let body = parts.next().unwrap_or("");
    let sets: Vec<String> = parts.take(4).map(str::to_string).collect();
    let loaded = match load::from_str(body, "fuzz.toml", &sets) {
        Ok(l) => l,
        Err(e) => {
            // Every message renders.
            let _ = e.to_string();
            return;
        }
    };
    // Every message renders.
    for w in &loaded.warnings {
        let _ = load::render(&loaded.origin, &loaded.source, w);
    }
    // `wmr show` contract.
    let shown = loaded.scenario.to_toml();
    let again = load::from_str(&shown, "shown.toml", &[]).expect("a shown scenario loads");
    assert_eq!(again.scenario, loaded.scenario, "show round trip");
    // A short run (at most 200 ticks).
    let mut s = loaded.scenario.clone();
    let ticks = s.ticks().min(200);
    s.simulation.duration = s.simulation.step * ticks as f64;
    if s.ticks() == ticks {
        let _ = Simulation::new(&s).run(&mut NullSink);
    }
});
