//! Every kind of bad scenario input, each a test asserting on the message the user sees (the
//! rendered `ScenarioError`: file, line:column, key and hint), and the generator of
//! `docs/scenario-errors.md`, the table of those inputs and their exact messages.
//!
//! `docs/scenario-errors.md` is checked against what the loader prints now; after changing a
//! message, regenerate it with `WMR_BLESS=1 cargo test -p wmr-scenario --test scenario_errors`.

use wmr_scenario::{load, Severity};

/// One bad input.
struct Case {
    name: &'static str,
    category: &'static str,
    text: String,
    sets: Vec<&'static str>,
    /// Substrings the rendered message must contain.
    want: Vec<&'static str>,
}

/// What the user sees for a case: the rendered error, or the rendered warnings of a scenario
/// that loads.
fn shown(c: &Case) -> (bool, String) {
    let sets: Vec<String> = c.sets.iter().map(|s| s.to_string()).collect();
    match load::from_str(&c.text, "bad.toml", &sets) {
        Ok(l) => {
            let w: Vec<String> = l.warnings.iter().map(|w| load::render(&l.origin, &l.source, w)).collect();
            (true, w.join("\n"))
        }
        Err(e) => {
            assert!(e.diagnostics.iter().any(|d| d.severity == Severity::Error));
            (false, e.to_string())
        }
    }
}

fn check(name: &str) {
    let cases = all();
    let c = cases.iter().find(|c| c.name == name).expect("case exists");
    let (ok, msg) = shown(c);
    let warning_case = c.category == "warning";
    assert_eq!(ok, warning_case, "{name}: loaded = {ok}, message:\n{msg}");
    for w in &c.want {
        assert!(msg.contains(w), "{name}: the message lacks {w:?}:\n{msg}");
    }
}

fn many_obstacles(n: usize) -> String {
    let mut s = String::new();
    for i in 0..n {
        s.push_str(&format!("[[obstacles]]\nkind = \"circle\"\ncenter = [{}, 20.0]\nradius = 0.1\n", i as f64));
    }
    s
}

macro_rules! cases {
    ($( $name:ident : $cat:literal, $text:expr, [$($set:literal),*], [$($want:literal),+ $(,)?] ;)+) => {
        fn all() -> Vec<Case> {
            vec![$( Case {
                name: stringify!($name),
                category: $cat,
                text: ($text).to_string(),
                sets: vec![$($set),*],
                want: vec![$($want),+],
            } ),+]
        }
        $( #[test] fn $name() { check(stringify!($name)) } )+
    };
}

cases! {
    // ---- TOML syntax
    syntax_unclosed_table_header: "syntax", "[robot\nmass = 10.0\n", [],
        ["bad.toml:1:7:", "unclosed table", "| [robot", "close the header with `]`"];
    syntax_missing_value: "syntax", "[robot]\nmass =\n", [],
        ["bad.toml:2:7:", "a value is missing after `=`", "| mass ="];
    syntax_unquoted_string: "syntax", "[controller]\nlaw = pd\n", [],
        ["bad.toml:2:7:", "string values must be quoted", "write strings in double quotes: \"pd\""];
    syntax_unterminated_string: "syntax", "name = \"my robot\n", [],
        ["bad.toml:1:", "the string is not closed"];
    syntax_duplicate_key: "syntax", "[robot]\nmass = 10.0\nmass = 12.0\n", [],
        ["bad.toml:3:1:", "duplicate key", "remove one of the two"];
    syntax_duplicate_table: "syntax", "[robot]\nmass = 10.0\n\n[robot]\ninertia = 0.8\n", [],
        ["bad.toml:4:", "duplicate key", "the table `[robot]` appears twice"];
    syntax_bad_number: "syntax", "[robot]\nmass = 1.2.3\n", [],
        ["bad.toml:2:", "invalid float", "numbers are written like"];
    syntax_key_without_equals: "syntax", "[robot]\nmass 10\n", [],
        ["bad.toml:2:6:", "key with no value", "each line is `key = value`"];

    // ---- wrong types
    type_string_for_number: "wrong type", "[robot]\nmass = \"heavy\"\n", [],
        ["bad.toml:2:8:", "`robot.mass`", "expected a number, found the string \"heavy\"", "^^^^^^^"];
    type_quoted_number: "wrong type", "[robot]\nmass = \"12.5\"\n", [],
        ["bad.toml:2:8:", "`robot.mass`", "write numbers without quotes: 12.5"];
    type_in_array_of_tables: "wrong type",
        "[[obstacles]]\nkind = \"circle\"\ncenter = [3.0, 1.8]\nradius = \"big\"\n", [],
        ["bad.toml:4:10:", "`obstacles[0].radius`", "expected a number, found the string \"big\"", "| radius = \"big\""];
    type_float_for_integer: "wrong type", "[simulation]\nlog_every = 1.5\n", [],
        ["bad.toml:2:13:", "`simulation.log_every`", "expected a whole number (0 or more), found the number 1.5", "without a decimal point"];
    type_negative_integer: "wrong type", "[simulation]\nseed = -1\n", [],
        ["bad.toml:2:8:", "`simulation.seed`", "expected a whole number (0 or more), found the integer -1"];
    type_array_length: "wrong type",
        "[[obstacles]]\nkind = \"circle\"\ncenter = [3.0, 1.8, 0.0]\nradius = 0.2\n", [],
        ["bad.toml:3:10:", "`obstacles[0].center`", "expected an array of 2 numbers, found an array of 3 elements"];
    type_value_for_table: "wrong type", "[robot]\ninitial = 5\n", [],
        ["bad.toml:2:11:", "`robot.initial`", "expected a table, found the integer 5"];
    type_string_for_bool: "wrong type", "[simulation]\nfail_on_avoidance_violation = \"yes\"\n", [],
        ["bad.toml:2:31:", "`simulation.fail_on_avoidance_violation`", "expected `true` or `false`"];
    type_in_disturbance_term: "wrong type",
        "[[disturbance.omega]]\nkind = \"step\"\ntime = \"soon\"\nvalue = 1.0\n", [],
        ["bad.toml:3:8:", "`disturbance.omega[0].time`", "expected a number, found the string \"soon\""];

    // ---- unknown keys
    unknown_key: "unknown key", "[robot]\nmas = 10.0\n", [],
        ["bad.toml:2:1:", "`robot.mas`", "unknown key `mas` in `[robot]`; did you mean `mass`?", "the keys of `[robot]` are: `mass`"];
    unknown_key_in_obstacle: "unknown key",
        "[[obstacles]]\nkind = \"circle\"\ncenter = [3.0, 1.8]\nradius = 0.2\nradiu = 0.3\n", [],
        ["bad.toml:5:1:", "`obstacles[0].radiu`", "did you mean `radius`?", "the keys of a `circle` are: `kind`"];
    unknown_key_in_disturbance: "unknown key",
        "[[disturbance.v]]\nkind = \"sine\"\namplitud = 1.0\namplitude = 1.0\nangular_frequency = 0.5\n", [],
        ["bad.toml:3:1:", "`disturbance.v[0].amplitud`", "did you mean `amplitude`?", "the keys of a `sine` are"];
    unknown_key_other_table: "unknown key", "[simulation]\nmass = 10.0\n", [],
        ["bad.toml:2:1:", "`simulation.mass`", "`mass` belongs in `[robot]`"];
    top_level_key_in_a_table: "unknown key", "[robot]\nmass = 10.0\nobstacles = []\n", [],
        ["bad.toml:3:1:", "`robot.obstacles`", "`obstacles` belongs in the top level (top-level keys go before the first `[table]` header)"];
    type_in_nested_array: "wrong type", "[reference]\nkind = \"waypoints\"\npoints = [[0.0, 1.0, 1.0], [5.0, 2.0]]\n", [],
        ["bad.toml:3:28:", "`reference.points[1]`", "expected an array of 3 numbers, found an array of 2 elements"];
    unknown_table: "unknown key", "[robto]\nmass = 10.0\n", [],
        ["bad.toml:1:2:", "`robto`", "unknown key `robto` in the top level; did you mean `robot`?"];
    unknown_keys_all_at_once: "unknown key",
        "[simulation]\nstepp = 0.001\n\n[robot]\nmas = 10.0\n\n[observer]\nbeta1 = 50.0\n", [],
        ["bad.toml:2:1:", "did you mean `step`?", "bad.toml:5:1:", "did you mean `mass`?", "bad.toml:8:1:",
         "did you mean `beta01`?", "3 errors"];

    // ---- unknown kinds and values
    unknown_kind: "unknown kind", "[[obstacles]]\nkind = \"circel\"\ncenter = [3.0, 1.8]\nradius = 0.2\n", [],
        ["bad.toml:2:8:", "`obstacles[0].kind`", "unknown kind `circel`; did you mean `circle`?", "the kinds of `obstacles[]` are"];
    unknown_disturbance_kind: "unknown kind", "[[disturbance.v]]\nkind = \"sin\"\namplitude = 1.0\n", [],
        ["bad.toml:2:8:", "`disturbance.v[0].kind`", "did you mean `sine`?"];
    missing_kind: "unknown kind", "[[obstacles]]\ncenter = [3.0, 1.8]\nradius = 0.2\n", [],
        ["bad.toml:1:", "`obstacles[0]`", "missing key `kind`", "the kinds are: `circle`"];
    unknown_law: "unknown kind", "[controller]\nlaw = \"ppd\"\n", [],
        ["bad.toml:2:7:", "`controller.law`", "unknown value `ppd`; did you mean `pd`?", "the values are: `eso`, `pd`"];

    // ---- non-finite numbers
    nan_mass: "non-finite", "[robot]\nmass = nan\n", [],
        ["bad.toml:2:8:", "`robot.mass`", "must be a finite number, got nan"];
    inf_in_array: "non-finite", "[[obstacles]]\nkind = \"circle\"\ncenter = [inf, 1.8]\nradius = 0.2\n", [],
        ["bad.toml:3:11:", "`obstacles[0].center[0]`", "must be a finite number, got inf"];
    neg_inf_disturbance: "non-finite", "[[disturbance.omega]]\nkind = \"constant\"\nvalue = -inf\n", [],
        ["bad.toml:3:9:", "`disturbance.omega[0].value`", "got -inf"];

    // ---- non-positive
    negative_mass: "non-positive", "[robot]\nmass = -10.0\n", [],
        ["bad.toml:2:8:", "`robot.mass`", "the mass (kg) must be positive, got -10"];
    zero_step: "non-positive", "[simulation]\nstep = 0.0\n", [],
        ["bad.toml:2:8:", "`simulation.step`", "must be positive, got 0"];
    negative_duration: "non-positive", "[simulation]\nduration = -5.0\n", [],
        ["bad.toml:2:12:", "`simulation.duration`", "must be positive, got -5"];
    zero_wheel_radius: "non-positive", "[robot]\nwheel_radius = 0.0\n", [],
        ["bad.toml:2:16:", "`robot.wheel_radius`", "must be positive"];
    negative_obstacle_radius: "non-positive", "[[obstacles]]\nkind = \"circle\"\ncenter = [3.0, 1.8]\nradius = -0.2\n", [],
        ["bad.toml:4:10:", "`obstacles[0].radius`", "must not be negative, got -0.2"];

    // ---- physics and gains
    inertia_below_md2: "inertia < m d^2", "[robot]\ninertia = 0.2\n", [],
        ["bad.toml:2:11:", "`robot.inertia`", "less than m d^2 = 0.289", "parallel-axis"];
    ds_not_below_dd: "d_s >= d_d", "[avoidance]\nsafe_distance = 0.6\ndetection_distance = 0.5\n", [],
        ["bad.toml:2:17:", "`avoidance.safe_distance`", "must be smaller than d_d = 0.5"];
    obstacle_ds_not_below_dd: "d_s >= d_d",
        "[[obstacles]]\nkind = \"circle\"\ncenter = [3.0, 1.8]\nradius = 0.2\nsafe_distance = 0.5\ndetection_distance = 0.4\n", [],
        ["bad.toml:5:17:", "`obstacles[0].safe_distance`", "of `obstacle 1` must be smaller than its d_d = 0.4"];
    gain_k1_zero: "gain sign", "[controller.kinematic]\nk1 = 0.0\n", [],
        ["bad.toml:2:6:", "`controller.kinematic.k1`", "must be positive, got 0"];
    gain_beta02_negative: "gain sign", "[observer]\nbeta02 = -135.0\n", [],
        ["bad.toml:2:10:", "`observer.beta02`", "must be positive, got -135"];
    gain_kd_negative: "gain sign", "[controller.pd]\nkd = -0.05\n", [],
        ["bad.toml:2:6:", "`controller.pd.kd`", "must not be negative, got -0.05"];
    gain_alpha_above_one: "gain sign", "[observer]\nalpha = 1.5\n", [],
        ["bad.toml:2:9:", "`observer.alpha`", "must be in (0, 1], got 1.5"];
    step_does_not_divide: "step / duration", "[simulation]\nstep = 0.007\n", [],
        ["bad.toml:2:8:", "`simulation.step`", "does not divide the duration 60 s", "59.997 s and 60.004 s"];
    too_many_ticks: "limit", "[simulation]\nduration = 100000.0\n", [],
        ["bad.toml:2:12:", "`simulation.duration`", "100000000 ticks", "max_ticks = 20000000",
         "--set simulation.max_ticks=100000000"];
    too_many_obstacles: "limit", many_obstacles(10_001), [],
        ["`obstacles`", "10001 obstacles exceed the limit simulation.max_obstacles = 10000",
         "--set simulation.max_obstacles=10001"];
    start_inside_obstacle: "geometry", "[[obstacles]]\nkind = \"circle\"\nname = \"pillar\"\ncenter = [1.1, 1.5]\nradius = 0.2\n", [],
        ["bad.toml:1:1:", "`robot.initial`", "the robot starts inside obstacle `pillar` (obstacles[0])", "is inside it",
         "move robot.initial.x"];
    start_inside_avoidance_region: "geometry",
        "[robot.initial]\nx = 1.0\ny = 1.5\n\n[[obstacles]]\nkind = \"circle\"\ncenter = [1.0, 1.98]\nradius = 0.2\n", [],
        ["bad.toml:1:", "`robot.initial`", "inside the avoidance region of obstacle `obstacle 1` (obstacles[0])",
         "0.280 m from its surface", "d_s = 0.3"];
    command_rate_not_whole_steps: "drive", "[robot]\ndrive = \"velocity\"\ncommand_rate = 30.0\n", [],
        ["`robot.command_rate`", "is not a whole number of simulation steps", "the nearest rates that are: 29.41 Hz (34 steps) and 30.3 Hz (33 steps)"];
    command_rate_above_step_rate: "drive", "[robot]\ndrive = \"velocity\"\ncommand_rate = 2000.0\n", [],
        ["`robot.command_rate`", "is faster than the simulation (1000 Hz", "use at most 1000"];
    command_rate_zero: "drive", "[robot]\ndrive = \"velocity\"\ncommand_rate = 0.0\n", [],
        ["`robot.command_rate`", "must be positive, got 0"];
    unknown_drive: "unknown kind", "[robot]\ndrive = \"velocty\"\n", [],
        ["`robot.drive`", "did you mean `velocity`?"];
    wheel_loop_unstable: "drive", "[robot]\ndrive = \"velocity\"\n\n[robot.wheel_loop]\nkp = 30.0\n", [],
        ["`robot.wheel_loop.kp`", "the wheel loop is unstable at this step", "use kp below 12.5 N m s/rad"];
    wheel_loop_negative_ki: "gain sign", "[robot]\ndrive = \"velocity\"\n\n[robot.wheel_loop]\nki = -1.0\n", [],
        ["`robot.wheel_loop.ki`", "must not be negative, got -1"];
    velocity_time_constant_zero: "gain sign", "[robot]\ndrive = \"velocity\"\n\n[controller.velocity]\ntime_constant = 0.0\n", [],
        ["`controller.velocity.time_constant`", "must be positive, got 0"];
    torque_law_under_velocity_drive: "drive", "[robot]\ndrive = \"velocity\"\n\n[controller]\nlaw = \"pd\"\n", [],
        ["`controller.law`", "controller.law = \"pd\" is a torque law, and this robot takes velocity commands",
         "set robot.drive = \"torque\""];
    command_rate_under_torque_drive: "warning", "[robot]\ncommand_rate = 50.0\n", [],
        ["warning: bad.toml:", "`robot.command_rate`", "is used only by a velocity-driven robot"];
    footprint_larger_than_ds: "warning", "[robot]\nfootprint_radius = 0.35\n", [],
        ["warning: bad.toml:", "`avoidance.safe_distance`", "avoidance cannot prevent contact"];

    // ---- overrides
    set_unknown_key: "--set", "", ["robot.mas=12"],
        ["in `--set robot.mas=12`", "`robot.mas`", "did you mean `mass`?", "|             ^^^"];
    set_unknown_table: "--set", "", ["robt.mass=12"],
        ["in `--set robt.mass=12`", "did you mean `robot`?"];
    set_bad_value: "--set", "", ["robot.mass=heavy"],
        ["in `--set robot.mass=heavy`", "`robot.mass`", "expected a number, found the string \"heavy\""];
    set_invalid_value: "--set", "[robot]\nmass = 10.0\n", ["robot.mass=-1"],
        ["in `--set robot.mass=-1`", "`robot.mass`", "must be positive, got -1"];
    set_nan: "--set", "", ["controller.eso.k3=nan"],
        ["in `--set controller.eso.k3=nan`", "must be a finite number, got nan"];
    set_no_equals: "--set", "", ["simulation.duration"],
        ["in `--set simulation.duration`", "expected `--set key.path=value`"];
    set_index_out_of_range: "--set", "[[obstacles]]\nkind = \"circle\"\ncenter = [3.0, 1.8]\nradius = 0.2\n",
        ["obstacles[3].radius=0.5"],
        ["in `--set obstacles[3].radius=0.5`", "`obstacles` has 1 element, so index 3 is out of range"];
    set_into_value: "--set", "", ["robot.mass.value=1"],
        ["in `--set robot.mass.value=1`", "is a value, not a table"];
    set_unknown_law: "--set", "", ["controller.law=pdd"],
        ["in `--set controller.law=pdd`", "did you mean `pd`?"];
    set_bad_index: "--set", "", ["obstacles[x].radius=1"],
        ["in `--set obstacles[x].radius=1`", "bad index in `obstacles[x]`"];
    set_path_too_deep: "--set", "", ["a.b.c.d.e.f.g.h.i.j.k.l.m.n.o.p.q.r.s.t.u.v.w.x.y.z.a.b.c.d.e.f.g=1"],
        ["in `--set a.b.c.d", "the key path has more than 32 parts"];
}

#[test]
fn at_least_25_bad_inputs() {
    let n = all().iter().filter(|c| c.category != "warning").count();
    assert!(n >= 25, "{n}");
}

#[test]
fn all_errors_are_reported_at_once_across_categories() {
    let text = "[simulation]\nstepp = 0.001\n\n[robot]\nmass = \"heavy\"\n\n[[obstacles]]\nkind = \"circel\"\n\n\
                [[obstacles]]\nkind = \"circle\"\ncenter = [1.0, 2.0]\nradius = \"big\"\n\n[controller]\nlaw = \"ppd\"\n";
    let e = load::from_str(text, "bad.toml", &["robot.inertia=nan".into()]).unwrap_err();
    let msg = e.to_string();
    for want in [
        "bad.toml:2:1:",
        "did you mean `step`?",
        "bad.toml:5:8:",
        "bad.toml:8:8:",
        "did you mean `circle`?",
        "bad.toml:13:10:",
        "bad.toml:16:7:",
        "did you mean `pd`?",
        "in `--set robot.inertia=nan`",
        "6 errors",
    ] {
        assert!(msg.contains(want), "lacks {want:?}:\n{msg}");
    }
}

#[test]
fn validation_reports_every_physical_error_at_once() {
    let text = "[robot]\nmass = -1.0\nwheel_radius = 0.0\n\n[observer]\nbeta01 = -1.0\n\n[simulation]\nstep = 0.007\n";
    let e = load::from_str(text, "bad.toml", &[]).unwrap_err();
    let keys: Vec<&str> = e.diagnostics.iter().map(|d| d.key.as_str()).collect();
    for k in ["robot.mass", "robot.wheel_radius", "observer.beta01", "simulation.step"] {
        assert!(keys.contains(&k), "{k} not in {keys:?}");
    }
}

#[test]
fn overrides_are_checked_like_the_file() {
    // The same mistake, in the file and in a --set, gives the same message (but another place).
    let file = load::from_str("[robot]\nmas = 12.0\n", "bad.toml", &[]).unwrap_err();
    let set = load::from_str("", "bad.toml", &["robot.mas=12.0".into()]).unwrap_err();
    assert_eq!(file.diagnostics[0].message, set.diagnostics[0].message);
    assert_eq!(file.diagnostics[0].key, set.diagnostics[0].key);
    // A good override is applied, and does not move the file's line numbers.
    let l =
        load::from_str("[robot]\nmass = 12.0\n", "ok.toml", &["robot.inertia=1.5".into(), "controller.law=pd".into()])
            .unwrap();
    assert_eq!(l.scenario.robot.inertia, 1.5);
    assert_eq!(l.scenario.robot.mass, 12.0);
    let e = load::from_str("[robot]\nmass = 12.0\n\n[observer]\nbeta01 = -1.0\n", "bad.toml", &["robot.x=1".into()])
        .unwrap_err()
        .to_string();
    assert!(e.contains("bad.toml:5:10:"), "{e}");
}

#[test]
fn overrides_reach_into_lists_and_inline_values() {
    let l = load::from_str(
        "",
        "ok",
        &[
            "obstacles=[{kind = \"circle\", center = [5.0, 5.0], radius = 0.3}]".into(),
            "obstacles[0].radius=0.4".into(),
            "reference.start[0]=1.5".into(),
            "name=bare words".into(),
        ],
    )
    .unwrap();
    assert_eq!(l.scenario.obstacles.len(), 1);
    assert_eq!(l.scenario.obstacles[0].name(), "obstacle 1");
    assert!(l.scenario.to_toml().contains("radius = 0.4"));
    assert!(l.scenario.to_toml().contains("start = [1.5, 0.0]"));
    assert_eq!(l.scenario.name, "bare words");
}

#[test]
fn unknown_shipped_name_suggests_the_nearest() {
    let e = load::load("papr", &[], None).unwrap_err().to_string();
    assert!(e.contains("did you mean `paper`?"), "{e}");
}

/// The markdown of `docs/scenario-errors.md`.
fn error_table() -> String {
    let mut s = String::from(
        "# Scenario errors: the inputs tried and the messages users see\n\n\
         Generated by `crates/scenario/tests/scenario_errors.rs` (each row is also a test of its own);\n\
         regenerate with `WMR_BLESS=1 cargo test -p wmr-scenario --test scenario_errors`. The file is\n\
         called `bad.toml`; `--set` rows apply the override to the file shown (empty: the `paper`\n\
         defaults). The messages are exactly what `wmr check` prints.\n\n\
         | # | category | input | `--set` | first line of the message |\n\
         |---|---|---|---|---|\n",
    );
    let cases = all();
    let cell = |t: &str| t.replace('|', "\\|");
    for (i, c) in cases.iter().enumerate() {
        let input = if c.name == "too_many_obstacles" {
            "10001 × `[[obstacles]]` (circles)".to_string()
        } else if c.text.is_empty() {
            "(empty)".to_string()
        } else {
            let lines: Vec<String> =
                c.text.lines().filter(|l| !l.trim().is_empty()).map(|l| format!("`` {} ``", cell(l))).collect();
            lines.join(" ⏎ ")
        };
        let sets = c.sets.iter().map(|s| format!("`` {} ``", cell(s))).collect::<Vec<_>>().join(" ");
        let (_, msg) = shown(c);
        let first = msg.lines().next().unwrap_or("");
        s.push_str(&format!("| {} | {} | {} | {} | `` {} `` |\n", i + 1, c.category, input, sets, cell(first)));
    }
    s.push_str("\n## The full messages\n");
    for (i, c) in cases.iter().enumerate() {
        let (_, msg) = shown(c);
        s.push_str(&format!("\n### {}. {} (`{}`)\n\n", i + 1, c.category, c.name));
        if c.name == "too_many_obstacles" {
            s.push_str("Input: 10001 `[[obstacles]]` tables.\n\n");
        } else if !c.text.is_empty() {
            s.push_str(&format!("```toml\n{}```\n\n", c.text));
        }
        for set in &c.sets {
            s.push_str(&format!("`--set {set}`\n\n"));
        }
        s.push_str(&format!("```text\n{msg}\n```\n"));
    }
    s
}

#[test]
fn error_table_in_docs_is_current() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../docs/scenario-errors.md");
    let want = error_table();
    if std::env::var_os("WMR_BLESS").is_some() {
        std::fs::write(path, &want).expect("write docs/scenario-errors.md");
        return;
    }
    let have = std::fs::read_to_string(path).unwrap_or_default();
    assert!(
        have == want,
        "docs/scenario-errors.md is out of date; regenerate it with \
         `WMR_BLESS=1 cargo test -p wmr-scenario --test scenario_errors`"
    );
}

/// Every table of the format rejects unknown keys (a struct without `deny_unknown_fields`
/// would silently ignore a typo, and its keys would be missing from `known_keys`).
#[test]
fn every_table_rejects_unknown_keys() {
    let mut parents: Vec<String> = load::known_keys()
        .iter()
        .map(|k| k.path.rsplit_once('.').map_or(String::new(), |(p, _)| p.replace("[]", "[0]")))
        .collect();
    parents.dedup();
    assert!(parents.len() > 10, "{parents:?}");
    for p in parents {
        let key = if p.is_empty() { "zzz_unknown".to_string() } else { format!("{p}.zzz_unknown") };
        let e = load::from_str("", "x.toml", &[format!("{key}=1")]).expect_err(&key).to_string();
        assert!(e.contains("unknown key `zzz_unknown`"), "{key}:\n{e}");
    }
}
