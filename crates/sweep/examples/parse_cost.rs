//! How long loading a scenario takes (the per-episode overhead of a sweep):
//! `cargo run --release -p wmr-sweep --example parse_cost`.
fn main() {
    let text = wmr_scenario::shipped::find("paper").map(|s| s.text).unwrap_or_default();
    let n = 2000;
    let t = std::time::Instant::now();
    for i in 0..n {
        let o = vec![format!("robot.mass={}", 8.0 + i as f64 * 1e-3)];
        let l = wmr_scenario::load::from_str(text, "paper", &o).expect("the paper scenario loads");
        std::hint::black_box(l.scenario.to_toml());
    }
    println!("load + to_toml: {:.1} us per scenario", t.elapsed().as_secs_f64() / n as f64 * 1e6);
}
