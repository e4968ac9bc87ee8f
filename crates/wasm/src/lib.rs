//! # wmr-wasm: the simulator in the browser
//!
//! The very same control core and simulation loop as `wmr run` ([`wmr_sim::Simulation`]),
//! compiled to `wasm32-unknown-unknown` for the playground page. The module imports nothing
//! and exports plain `extern "C"` functions ([`ffi`]); a few lines of hand-written JS drive it
//! (no wasm-bindgen). [`session::Session`] holds the logic in safe Rust, tested natively.
//!
//! Build it with `scripts/build-wasm.sh` (or let the `wmr-playground` crate's build script do
//! it): `cargo build --release --target wasm32-unknown-unknown -p wmr-wasm`.

// The workspace denies unsafe code; the exports need `#[no_mangle]`, which the lint counts as
// unsafe (a symbol name could clash). Allowed in `ffi` only, which dereferences no pointer.
#[allow(unsafe_code)]
pub mod ffi;
pub mod session;

pub use session::{Session, Status, ROW_LEN};
