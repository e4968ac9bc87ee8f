//! Write the playground page: `cargo run -p wmr-playground --example playground -- [DIR]`
//! (default `out/playground`), as `wmr playground --out DIR` does.

fn main() {
    let dir = std::env::args().nth(1).unwrap_or_else(|| "out/playground".into());
    match wmr_playground::write_playground(std::path::Path::new(&dir)) {
        Ok(path) => println!("open {}", path.display()),
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(1);
        }
    }
}
