//! The `wmr` command-line tool.
fn main() {}
