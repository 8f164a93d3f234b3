//! The `msml` command-line interface (thin: parsing arguments and rendering diagnostics; all logic lives in crates).
mod run;
fn main() {
    println!("msml (under construction)");
}
