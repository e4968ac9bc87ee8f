//! Random mutations of the shipped scenario files never make the loader panic; whatever loads
//! survives `wmr show`'s round trip and a short simulation without panicking.

use proptest::prelude::*;
use wmr_scenario::load;
use wmr_scenario::shipped::SHIPPED;
use wmr_sim::{NullSink, Simulation};

/// One edit of a text; positions are fractions of its length, so any value applies.
#[derive(Clone, Debug)]
enum Op {
    Delete(f64, usize),
    Duplicate(f64, usize),
    ReplaceChar(f64, char),
    SwapLines(f64, f64),
    ReplaceNumber(f64, &'static str),
    Insert(f64, &'static str),
}

const VALUES: &[&str] = &[
    "nan",
    "-nan",
    "inf",
    "-inf",
    "-1",
    "0",
    "-0.0",
    "1e308",
    "-1e308",
    "1e-308",
    "\"big\"",
    "true",
    "[1, 2]",
    "[]",
    "{}",
    "9223372036854775807",
    "1979-05-27",
    "0.1e",
    "\"\"",
];
const TOKENS: &[&str] = &[
    "[",
    "]",
    "[[",
    "]]",
    "=",
    "\"",
    "\n",
    "#",
    ",",
    "{",
    "}",
    ".",
    "kind = \"circel\"\n",
    "[[obstacles]]\n",
    "mass = 5\n",
    "[robot]\n",
    "radius = \"big\"\n",
    "\nmax_ticks = 1\n",
    "\u{0}",
    "é",
    "\t",
];

fn op() -> impl Strategy<Value = Op> {
    let f = 0.0..1.0f64;
    prop_oneof![
        (f.clone(), 1..20usize).prop_map(|(p, n)| Op::Delete(p, n)),
        (f.clone(), 1..40usize).prop_map(|(p, n)| Op::Duplicate(p, n)),
        (f.clone(), any::<char>()).prop_map(|(p, c)| Op::ReplaceChar(p, c)),
        (f.clone(), f.clone()).prop_map(|(a, b)| Op::SwapLines(a, b)),
        (f.clone(), prop::sample::select(VALUES)).prop_map(|(p, v)| Op::ReplaceNumber(p, v)),
        (f, prop::sample::select(TOKENS)).prop_map(|(p, t)| Op::Insert(p, t)),
    ]
}

fn at(s: &str, frac: f64) -> usize {
    let mut i = ((s.len() as f64) * frac) as usize;
    i = i.min(s.len());
    while !s.is_char_boundary(i) {
        i -= 1;
    }
    i
}

fn apply(text: &str, op: &Op) -> String {
    let mut s = text.to_string();
    match *op {
        Op::Delete(p, n) => {
            let a = at(&s, p);
            let mut b = (a + n).min(s.len());
            while !s.is_char_boundary(b) {
                b -= 1;
            }
            s.replace_range(a..b, "");
        }
        Op::Duplicate(p, n) => {
            let a = at(&s, p);
            let mut b = (a + n).min(s.len());
            while !s.is_char_boundary(b) {
                b -= 1;
            }
            let piece = s[a..b].to_string();
            s.insert_str(b, &piece);
        }
        Op::ReplaceChar(p, c) => {
            let a = at(&s, p);
            if let Some(old) = s[a..].chars().next() {
                s.replace_range(a..a + old.len_utf8(), &c.to_string());
            }
        }
        Op::SwapLines(a, b) => {
            let mut lines: Vec<&str> = s.lines().collect();
            if !lines.is_empty() {
                let i = ((lines.len() as f64) * a) as usize % lines.len();
                let j = ((lines.len() as f64) * b) as usize % lines.len();
                lines.swap(i, j);
            }
            s = lines.join("\n");
        }
        Op::ReplaceNumber(p, v) => {
            // The number tokens of the text (after `=`, `[` or `,`).
            let bytes = s.as_bytes();
            let mut nums = Vec::new();
            let mut i = 0;
            while i < bytes.len() {
                let starts = (bytes[i].is_ascii_digit() || bytes[i] == b'-')
                    && (i == 0 || matches!(bytes[i - 1], b' ' | b'=' | b'[' | b','));
                if starts {
                    let j = i + bytes[i..]
                        .iter()
                        .position(|c| !(c.is_ascii_digit() || matches!(c, b'.' | b'-' | b'e' | b'E' | b'+' | b'_')))
                        .unwrap_or(bytes.len() - i);
                    nums.push(i..j);
                    i = j;
                } else {
                    i += 1;
                }
            }
            if !nums.is_empty() {
                let r = nums[((nums.len() as f64) * p) as usize % nums.len()].clone();
                s.replace_range(r, v);
            }
        }
        Op::Insert(p, t) => {
            let a = at(&s, p);
            s.insert_str(a, t);
        }
    }
    s
}

/// Load, and if it loads, show, reload and run a few ticks: none of it may panic.
fn exercise(text: &str, sets: &[String]) {
    match load::from_str(text, "mutated.toml", sets) {
        Err(e) => {
            let shown = e.to_string();
            assert!(shown.contains("mutated.toml"), "{shown}");
        }
        Ok(l) => {
            for w in &l.warnings {
                let _ = load::render(&l.origin, &l.source, w);
            }
            let printed = l.scenario.to_toml();
            let again = load::from_str(&printed, "shown.toml", &[]).unwrap_or_else(|e| panic!("{e}\n{printed}"));
            assert_eq!(again.scenario, l.scenario);
            let mut s = l.scenario.clone();
            let ticks = s.ticks().min(50);
            s.simulation.duration = s.simulation.step * ticks as f64;
            if s.ticks() == ticks {
                let _ = Simulation::new(&s).run(&mut NullSink);
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 1000, ..ProptestConfig::default() })]

    #[test]
    fn mutated_shipped_files_never_panic(which in 0..SHIPPED.len(), ops in prop::collection::vec(op(), 1..6)) {
        let mut text = SHIPPED[which].text.to_string();
        for o in &ops {
            text = apply(&text, o);
        }
        exercise(&text, &[]);
    }

    #[test]
    fn random_overrides_never_panic(
        which in 0..SHIPPED.len(),
        keys in prop::collection::vec((0..1000usize, prop::sample::select(VALUES), 0..4usize), 1..4),
    ) {
        let known = load::known_keys();
        let sets: Vec<String> = keys
            .iter()
            .map(|(k, v, form)| {
                let key = known[k % known.len()].path.replace("[]", "[0]");
                match form {
                    0 => format!("{key}={v}"),
                    1 => key.clone(),
                    2 => format!("{key}x={v}"),
                    _ => format!("{key}[1]={v}"),
                }
            })
            .collect();
        exercise(SHIPPED[which].text, &sets);
    }
}

#[test]
fn mutations_do_change_the_text() {
    let t = SHIPPED[0].text;
    assert_ne!(apply(t, &Op::ReplaceNumber(0.5, "nan")), t);
    assert_ne!(apply(t, &Op::Delete(0.3, 5)), t);
    assert_ne!(apply(t, &Op::SwapLines(0.1, 0.9)), t);
}
