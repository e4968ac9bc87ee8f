//! # wmr-playground: the browser playground page
//!
//! [`page`] is one self-contained HTML file: the simulator compiled to WebAssembly
//! (`crates/wasm`, built for `wasm32-unknown-unknown` by this crate's build script) inlined as
//! base64, and hand-written JS that runs it live: a canvas with the world and the robot, live
//! plots, controls, sliders, dragging, export of the set-up as scenario TOML. No CDN, no
//! network: it works when opened from disk (`file://`). [`write_playground`] is
//! `wmr playground [--out DIR]`.
//!
//! The URL fragment `#test=NAME:SECONDS` makes the page simulate the shipped scenario NAME
//! for SECONDS without drawing and write `{"t":..,"x":..,"y":..,"theta":..}` (the last tick)
//! into the element `#wmr-test-result`, for scripted checks
//! (`chromium --headless --dump-dom 'file:///.../index.html#test=paper:60'`).

use std::io;
use std::path::{Path, PathBuf};

use base64::Engine as _;

/// The simulator module (`wmr_wasm.wasm`); empty when this build could not make it (the
/// `wasm32-unknown-unknown` target was missing), see [`has_wasm`].
pub const WASM: &[u8] = include_bytes!(concat!(env!("OUT_DIR"), "/wmr_wasm.wasm"));

const TEMPLATE: &str = include_str!("page.html");
const CSS: &str = include_str!("playground.css");
const JS: &str = include_str!("playground.js");

/// File name of the page that [`write_playground`] writes.
pub const PAGE_FILE: &str = "index.html";

/// True if this build embeds the simulator module.
pub fn has_wasm() -> bool {
    WASM.starts_with(b"\0asm")
}

/// Text that may sit inside a `<script>` element: no `</script` in it.
fn script_safe(js: &str) -> String {
    js.replace("</script", "<\\/script")
}

/// The playground page with `wasm` inlined (any bytes: tests use a stand-in).
pub fn page_with(wasm: &[u8]) -> String {
    let b64 = base64::engine::general_purpose::STANDARD.encode(wasm);
    // the largest part goes in last, so that no placeholder is searched for inside it
    TEMPLATE
        .replacen("/*CSS*/", CSS, 1)
        .replacen("/*VERSION*/", env!("CARGO_PKG_VERSION"), 1)
        .replacen("/*VIEW_JS*/", &script_safe(wmr_report::replay::VIEW_JS), 1)
        .replacen("/*PLAYGROUND_JS*/", &script_safe(JS), 1)
        .replacen("/*WASM*/", &b64, 1)
}

/// The self-contained playground page (HTML with the module and the scripts inlined).
pub fn page() -> String {
    page_with(WASM)
}

/// Write the playground page into `dir` (created if needed) as `index.html`; returns its path.
/// Fails if this build has no simulator module (see [`has_wasm`]), saying what to install.
pub fn write_playground(dir: &Path) -> io::Result<PathBuf> {
    if !has_wasm() {
        return Err(io::Error::other(
            "this wmr was built without the WebAssembly simulator: run `rustup target add wasm32-unknown-unknown` and rebuild",
        ));
    }
    std::fs::create_dir_all(dir)?;
    let path = dir.join(PAGE_FILE);
    let tmp = dir.join(format!("{PAGE_FILE}.tmp"));
    std::fs::write(&tmp, page())?;
    std::fs::rename(&tmp, &path)?;
    Ok(path)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_page_is_self_contained() {
        let html = page_with(b"\0asm\x01\0\0\0");
        assert!(html.starts_with("<!DOCTYPE html>"));
        assert!(!html.contains("http://") && !html.contains("https://"), "no network reference");
        assert!(!html.contains("<script src") && !html.contains("<link rel=\"stylesheet\""));
        assert!(html.contains("AGFzbQEAAAA="), "the module is inlined as base64");
        assert!(html.contains("id=\"wmr-test-result\""));
        for id in ["scenario", "law", "play", "step", "reset", "speed", "export", "world", "knobs"] {
            assert!(html.contains(&format!("id=\"{id}\"")), "#{id} missing");
        }
        assert!(!html.contains("/*WASM*/") && !html.contains("/*VIEW_JS*/") && !html.contains("/*CSS*/"));
        // every script is closed where it should be: three scripts, three closing tags
        assert_eq!(html.matches("<script").count(), 3);
        assert_eq!(html.matches("</script>").count(), 3);
    }

    #[test]
    fn this_build_embeds_the_module_or_says_why_not() {
        let dir = std::env::temp_dir().join(format!("wmr-playground-test-{}", std::process::id()));
        match write_playground(&dir) {
            Ok(path) => {
                assert!(has_wasm());
                let html = std::fs::read_to_string(&path).unwrap();
                assert!(html.len() > WASM.len(), "the module is in the page");
                std::fs::remove_dir_all(&dir).unwrap();
            }
            Err(e) => {
                assert!(!has_wasm());
                assert!(e.to_string().contains("rustup target add wasm32-unknown-unknown"));
            }
        }
    }
}
