//! Build-time switches for the tests: `WALKER_LAB_SKIP_GPU=1` (a machine with neither Vulkan
//! nor GL) marks the native GPU render tests as ignored, so they report as skipped rather than
//! pass without drawing anything.

fn main() {
    println!("cargo::rustc-check-cfg=cfg(walker_lab_skip_gpu)");
    println!("cargo::rerun-if-env-changed=WALKER_LAB_SKIP_GPU");
    if std::env::var_os("WALKER_LAB_SKIP_GPU").is_some() {
        println!("cargo::rustc-cfg=walker_lab_skip_gpu");
    }
}
