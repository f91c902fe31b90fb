//! Link the cdylib with `--no-undefined` so that a missing `export_fmu!` registration fails the
//! build instead of the user's `dlopen`.
fn main() {
    println!("cargo:rustc-cdylib-link-arg=-Wl,--no-undefined");
}
