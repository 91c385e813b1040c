//! The same floating-point functions natively as in the browser.
//!
//! The Python interpreter (monty) computes `math.sin`, `math.exp`, `x ** y` and
//! friends with Rust's `f64` methods. In WebAssembly those call the `libm`
//! crate; natively they call the C library (glibc), whose results differ in the
//! last bit for a few percent of inputs — enough to change a robot's path, so a
//! student's program would score differently in the browser than in the
//! grader. This crate defines the C symbols (`sin`, `cos`, `exp`, `pow`, …) in
//! native binaries as the `libm` crate's functions, which the linker prefers to
//! the C library's. Every native binary that runs student programs calls
//! [`install`] (the CLI, the test runners); `tests` prove the effect.
//!
//! This is the one crate that needs `unsafe`: exporting an unmangled symbol is
//! an unsafe attribute because it can clash with another definition. The
//! definitions here compute exactly what the C functions are specified to
//! compute, so every caller gets a correct result either way.

#![deny(unsafe_code)]

/// Defines `extern "C" fn NAME(args) -> f64` as `libm::NAME` on native targets.
macro_rules! same_as_wasm {
    ($($name:ident($($arg:ident),+);)*) => {
        $(
            #[cfg(not(target_arch = "wasm32"))]
            #[allow(unsafe_code, reason = "replaces the C library's function of the same name and meaning")]
            #[unsafe(no_mangle)]
            #[doc = concat!("`", stringify!($name), "` from the `libm` crate, as in the WebAssembly build.")]
            pub extern "C" fn $name($($arg: f64),+) -> f64 {
                libm::$name($($arg),+)
            }
        )*

        /// The functions this crate replaces, for tests: `(name, function)`.
        #[cfg(not(target_arch = "wasm32"))]
        pub const REPLACED: &[&str] = &[$(stringify!($name)),*];
    };
}

same_as_wasm! {
    sin(x); cos(x); tan(x); asin(x); acos(x); atan(x); atan2(y, x);
    sinh(x); cosh(x); tanh(x);
    exp(x); exp2(x); expm1(x); log(x); log2(x); log10(x); log1p(x);
    pow(x, y); hypot(x, y); cbrt(x);
}

/// Makes sure the linker keeps these definitions: call it once at the start of every native
/// binary (and test) that runs robot programs. Returns whether the replacement is active, i.e.
/// `f64::sin` now gives the `libm` crate's result.
#[inline(never)]
pub fn install() -> bool {
    // A value where glibc's and libm's sin differ in the last bit.
    let x = core::hint::black_box(-19.41165923625647_f64);
    x.sin() == libm::sin(x)
}
