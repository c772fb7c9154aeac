//! Deterministic single-precision maths for the physics, on every platform.
//!
//! rapier2d 0.36.1's joint-limit code calls `f32::sin`, `sin_cos` and `asin` directly (not
//! through simba, which `enhanced-determinism` routes to libm). Natively those are glibc's, in
//! wasm they are Rust's libm port, and the two differ in the last bit for some inputs, so the
//! native and wasm trajectories parted the first time a knee reached its limit. Defining the C
//! symbols here makes every build use the same implementation (the `libm` crate): in wasm this
//! is what the toolchain already links; natively it takes precedence over glibc's. Tested by
//! the golden trajectory checksum that the native tests and `wasm-pack test --node` share.

#[no_mangle]
pub extern "C" fn sinf(x: f32) -> f32 {
    libm::sinf(x)
}

#[no_mangle]
pub extern "C" fn cosf(x: f32) -> f32 {
    libm::cosf(x)
}

#[no_mangle]
pub extern "C" fn asinf(x: f32) -> f32 {
    libm::asinf(x)
}

/// # Safety
/// `s` and `c` must be valid for writes, as for C's `sincosf`.
#[no_mangle]
pub unsafe extern "C" fn sincosf(x: f32, s: *mut f32, c: *mut f32) {
    let (sin, cos) = libm::sincosf(x);
    // SAFETY: the caller (compiler-generated code for `f32::sin_cos`) passes valid pointers.
    unsafe {
        *s = sin;
        *c = cos;
    }
}
