//! Tells the tidy test which platform the workspace is being built for.
fn main() {
    println!("cargo:rustc-env=TARGET_TRIPLE={}", std::env::var("TARGET").unwrap());
}
