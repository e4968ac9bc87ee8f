//! Builds the `wmr-wasm` crate for `wasm32-unknown-unknown` and leaves the module in
//! `OUT_DIR/wmr_wasm.wasm`, which `src/lib.rs` embeds with `include_bytes!`.
//!
//! How: a nested `cargo build --release --target wasm32-unknown-unknown -p wmr-wasm` on this
//! workspace (not in the README's test build, profile `tests`: no test needs the module), with a
//! target directory of its own (`<target>/wmr-playground-wasm`, shared by every profile of the
//! outer build), so it never waits on the lock of the build that runs
//! this script. The environment cargo gives build scripts is cleaned first (host RUSTFLAGS,
//! clippy's wrapper, the outer target settings must not leak into the wasm build); the
//! jobserver is inherited, so the nested build shares the outer one's job slots.
//!
//! Instead of building, `WMR_PLAYGROUND_WASM=/path/to/wmr_wasm.wasm` takes a module built
//! elsewhere (`scripts/build-wasm.sh`). When the wasm target is not installed the build does
//! not fail (so `cargo build` works on any machine): it warns, embeds nothing, and
//! `wmr playground` then explains what to install. `WMR_PLAYGROUND_STRICT=1` (CI) makes that
//! case an error instead.

use std::env;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::Command;

const TARGET: &str = "wasm32-unknown-unknown";

/// Environment variables of the outer build that must not reach the nested one.
fn leaks(key: &str) -> bool {
    const KEEP: &[&str] = &["CARGO_HOME", "CARGO_MAKEFLAGS", "CARGO_TERM_COLOR"];
    const DROP: &[&str] = &[
        "RUSTFLAGS",
        "RUSTDOCFLAGS",
        "RUSTC_WORKSPACE_WRAPPER",
        "TARGET",
        "HOST",
        "OUT_DIR",
        "OPT_LEVEL",
        "PROFILE",
        "DEBUG",
        "NUM_JOBS",
        "RUSTC_LINKER",
    ];
    if KEEP.contains(&key) || key.starts_with("CARGO_NET_") || key.starts_with("CARGO_HTTP_") {
        return false;
    }
    if key.starts_with("CARGO_REGISTRIES_") || key.starts_with("CARGO_REGISTRY_") {
        return false;
    }
    DROP.contains(&key) || key.starts_with("CARGO_") || key.starts_with("DEP_") || key.starts_with("__CARGO")
}

fn strict() -> bool {
    env::var("WMR_PLAYGROUND_STRICT").is_ok_and(|v| !v.is_empty() && v != "0")
}

/// Give up building: an error in strict mode, else a warning and an empty module.
fn without_wasm(dest: &Path, why: &str) {
    if strict() {
        panic!("wmr-playground: {why}");
    }
    println!("cargo:warning=wmr-playground: {why}");
    println!(
        "cargo:warning=wmr-playground: `wmr playground` is unavailable in this build; run `rustup target add {TARGET}` and rebuild"
    );
    fs::write(dest, b"").expect("OUT_DIR is writable");
}

fn main() {
    let out = PathBuf::from(env::var_os("OUT_DIR").expect("cargo sets OUT_DIR"));
    let dest = out.join("wmr_wasm.wasm");
    println!("cargo:rerun-if-env-changed=WMR_PLAYGROUND_WASM");
    println!("cargo:rerun-if-env-changed=WMR_PLAYGROUND_STRICT");
    println!("cargo:rerun-if-changed=build.rs");

    if let Some(prebuilt) = env::var_os("WMR_PLAYGROUND_WASM").filter(|p| !p.is_empty()) {
        let prebuilt = PathBuf::from(prebuilt);
        println!("cargo:rerun-if-changed={}", prebuilt.display());
        match fs::read(&prebuilt) {
            Ok(bytes) if bytes.starts_with(b"\0asm") => fs::write(&dest, bytes).expect("OUT_DIR is writable"),
            Ok(_) => without_wasm(&dest, &format!("{} is not a WebAssembly module", prebuilt.display())),
            Err(e) => without_wasm(&dest, &format!("cannot read WMR_PLAYGROUND_WASM={}: {e}", prebuilt.display())),
        }
        return;
    }

    let manifest = PathBuf::from(env::var_os("CARGO_MANIFEST_DIR").expect("cargo sets CARGO_MANIFEST_DIR"));
    let root = manifest.join("../..");
    // what the module is built from: a change in any of these rebuilds it (the nested cargo
    // is incremental, so a rerun without a change costs a second)
    for p in [
        "crates/wasm",
        "crates/sim",
        "crates/scenario",
        "crates/nav",
        "crates/core",
        "scenarios",
        "Cargo.lock",
        "Cargo.toml",
    ] {
        println!("cargo:rerun-if-changed={}", root.join(p).display());
    }
    let cargo = env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let rustc = env::var_os("RUSTC").unwrap_or_else(|| "rustc".into());
    // installing the target changes its folder in the sysroot: rebuild then
    if let Ok(o) = Command::new(&rustc).args(["--print", "sysroot"]).output() {
        let sysroot = String::from_utf8_lossy(&o.stdout).trim().to_string();
        println!("cargo:rerun-if-changed={sysroot}/lib/rustlib/{TARGET}");
    }

    // OUT_DIR is <target>[/<triple>]/<profile>/build/<pkg>-<hash>/out
    let target_dir = out
        .ancestors()
        .nth(4)
        .filter(|_| out.ancestors().nth(2).and_then(Path::file_name).is_some_and(|n| n == "build"))
        .map(|t| t.join("wmr-playground-wasm"))
        .unwrap_or_else(|| out.join("wasm-target"));

    // the README's test build (profile `tests`, `<target>/tests/build/...`) embeds no module: no
    // test needs one (the simulator's wasm session is tested natively, the page with its module
    // by the browser tests on the release build), and building it costs a third of that build
    if out.ancestors().nth(3).and_then(Path::file_name).is_some_and(|n| n == "tests") {
        fs::write(&dest, b"").expect("OUT_DIR is writable");
        return;
    }

    let mut cmd = Command::new(&cargo);
    for (key, _) in env::vars_os() {
        if let Some(k) = key.to_str() {
            if leaks(k) {
                cmd.env_remove(k);
            }
        }
    }
    cmd.current_dir(&root)
        .args(["build", "--release", "--locked", "--target", TARGET, "-p", "wmr-wasm", "--target-dir"])
        .arg(&target_dir)
        .arg("--manifest-path")
        .arg(root.join("Cargo.toml"))
        .env("RUSTC", &rustc)
        // a lean module: no debug info, no symbol names (the exports keep theirs)
        .env("CARGO_PROFILE_RELEASE_DEBUG", "false")
        .env("CARGO_PROFILE_RELEASE_STRIP", "true");
    let output = match cmd.output() {
        Ok(o) => o,
        Err(e) => return without_wasm(&dest, &format!("cannot run cargo ({}): {e}", Path::new(&cargo).display())),
    };
    if !output.status.success() {
        let stderr = String::from_utf8_lossy(&output.stderr);
        let tail: Vec<&str> = stderr.lines().rev().take(12).collect::<Vec<_>>().into_iter().rev().collect();
        eprintln!("{stderr}");
        return without_wasm(
            &dest,
            &format!("building wmr-wasm for {TARGET} failed: {}", tail.join(" | ").replace('\n', " ")),
        );
    }
    let built = target_dir.join(TARGET).join("release").join("wmr_wasm.wasm");
    match fs::read(&built) {
        Ok(bytes) => fs::write(&dest, bytes).expect("OUT_DIR is writable"),
        Err(e) => without_wasm(&dest, &format!("the build left no {}: {e}", built.display())),
    }
}
