//! `docs/scenario.md` documents every key: those of the resolved `paper` scenario, and those of
//! every variant of every `kind` (obstacle shapes, references, disturbance terms), which the
//! loader discovers from the `Scenario` type itself. Adding a key without documenting it fails
//! here, with the list of what is missing.

use std::collections::BTreeSet;

use wmr_scenario::load;

fn docs() -> String {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../docs/scenario.md");
    std::fs::read_to_string(path).expect("docs/scenario.md exists")
}

/// Dotted paths of a TOML value's leaves, array indices written `[]`.
fn leaves(v: &toml::Value, path: &str, out: &mut BTreeSet<String>) {
    match v {
        toml::Value::Table(t) => {
            for (k, e) in t {
                let p = if path.is_empty() { k.clone() } else { format!("{path}.{k}") };
                leaves(e, &p, out);
            }
        }
        toml::Value::Array(a) if a.iter().any(|e| e.is_table()) => {
            for e in a {
                leaves(e, &format!("{path}[]"), out);
            }
        }
        _ => {
            out.insert(path.to_string());
        }
    }
}

fn missing(keys: impl IntoIterator<Item = String>) -> Vec<String> {
    let docs = docs();
    keys.into_iter().filter(|k| !docs.contains(&format!("`{k}`"))).collect()
}

#[test]
fn every_key_of_the_resolved_paper_scenario_is_documented() {
    let s = load::from_shipped("paper").unwrap();
    let v: toml::Value = toml::from_str(&s.to_toml()).unwrap();
    let mut keys = BTreeSet::new();
    leaves(&v, "", &mut keys);
    assert!(keys.len() > 50, "{keys:?}");
    let m = missing(keys);
    assert!(
        m.is_empty(),
        "docs/scenario.md does not document these keys (write each as `path` in its table's section, \
         with unit, default, valid range and meaning):\n{}",
        m.join("\n")
    );
}

#[test]
fn every_key_of_every_kind_is_documented() {
    let keys: Vec<String> = load::known_keys().iter().map(|k| k.path.clone()).collect();
    assert!(keys.iter().any(|k| k == "obstacles[].radius"), "{keys:?}");
    assert!(keys.iter().any(|k| k == "disturbance.v[].amplitude"), "{keys:?}");
    let m = missing(keys);
    assert!(
        m.is_empty(),
        "docs/scenario.md does not document these keys (write each as `path` in its table's section, \
         with unit, default, valid range and meaning):\n{}",
        m.join("\n")
    );
}

#[test]
fn every_kind_and_value_is_documented() {
    let docs = docs();
    let mut m = Vec::new();
    for k in load::known_keys() {
        for v in &k.values {
            if !docs.contains(&format!("`{v}`")) && !docs.contains(&format!("\"{v}\"")) {
                m.push(format!("{} = \"{v}\"", k.path));
            }
        }
    }
    assert!(m.is_empty(), "docs/scenario.md does not mention these values:\n{}", m.join("\n"));
}

#[test]
fn the_worked_example_in_the_docs_loads() {
    let docs = docs();
    let start = docs.find("```toml\n").expect("a worked example") + 8;
    let end = start + docs[start..].find("```").expect("closed");
    let example = &docs[start..end];
    let l = load::from_str(example, "docs/scenario.md", &[]).unwrap_or_else(|e| panic!("{e}"));
    assert!(l.warnings.is_empty(), "{:?}", l.warnings);
}

/// The rows of every parameter table in `docs/scenario.md` are what the table's declaration
/// says (`wmr_scenario::docs`): key, unit, default, valid range, meaning. After adding or
/// changing a key, regenerate them with `WMR_BLESS=1 cargo test -p wmr-scenario --test
/// scenario_docs`.
#[test]
fn parameter_tables_in_docs_are_current() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../docs/scenario.md");
    let mut text = docs();
    let mut stale = Vec::new();
    for (table, rows) in wmr_scenario::docs::tables() {
        let start = format!(
            "<!-- generated from the table `{table}`: WMR_BLESS=1 cargo test -p wmr-scenario --test scenario_docs -->\n"
        );
        let end = format!("<!-- end of `{table}` -->");
        let Some(a) = text.find(&start).map(|i| i + start.len()) else {
            panic!("docs/scenario.md has no block for `{table}`: add the lines\n{start}{end}\nin its section");
        };
        let b = a + text[a..].find(&end).unwrap_or_else(|| panic!("docs/scenario.md: `{end}` is missing"));
        if text[a..b] != rows {
            stale.push(table);
            text.replace_range(a..b, &rows);
        }
    }
    if std::env::var_os("WMR_BLESS").is_some() {
        std::fs::write(path, &text).expect("docs/scenario.md is writable");
        return;
    }
    assert!(
        stale.is_empty(),
        "docs/scenario.md: the rows of {stale:?} differ from the tables' declarations; regenerate them with \
         `WMR_BLESS=1 cargo test -p wmr-scenario --test scenario_docs`"
    );
}
