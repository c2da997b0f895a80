fn main() {
    // A no_main binary still needs the C runtime's entry point and memcpy.
    println!("cargo:rustc-link-arg-bins=-lc");
}
