//! Runtime choice of the instruction set for the solver's inner loops.
//!
//! The default x86-64 target has only SSE2, so the SIMD lanes of the
//! Jacobian and the QR run two f64 at a time. `avx2_dispatch!` compiles a
//! function twice, once as usual and once with AVX2 enabled, and calls the
//! AVX2 copy when the CPU has it. Both copies do the same operations in the
//! same order (Rust never fuses a multiply and an add by itself), so they
//! give bit-identical results; the solver's tests check that (`portable`).

/// `avx2_dispatch!(pub(crate) fn name(args) -> R = imp;)` defines `name`,
/// which runs `imp` (an `#[inline(always)]` function, so that its body is
/// compiled into each copy) with AVX2 when the CPU has it.
macro_rules! avx2_dispatch {
    ($(#[$meta:meta])* $vis:vis fn $name:ident($($arg:ident: $ty:ty),* $(,)?) -> $ret:ty = $imp:path;) => {
        $(#[$meta])*
        $vis fn $name($($arg: $ty),*) -> $ret {
            #[cfg(target_arch = "x86_64")]
            {
                #[target_feature(enable = "avx2")]
                unsafe fn with_avx2($($arg: $ty),*) -> $ret {
                    $imp($($arg),*)
                }
                if $crate::simd::avx2() {
                    // SAFETY: the CPU has AVX2 (checked at run time just above).
                    return unsafe { with_avx2($($arg),*) };
                }
            }
            $imp($($arg),*)
        }
    };
}
pub(crate) use avx2_dispatch;

#[cfg(target_arch = "x86_64")]
thread_local! {
    /// Set by `portable` (tests): this thread runs the SSE2 copies.
    static PORTABLE: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

/// Whether the AVX2 copies run on this thread.
#[cfg(target_arch = "x86_64")]
pub(crate) fn avx2() -> bool {
    std::arch::is_x86_feature_detected!("avx2") && !PORTABLE.with(|p| p.get())
}

/// Runs `f` with the SSE2 copies on this thread, whatever the CPU has.
#[cfg(all(test, target_arch = "x86_64"))]
pub(crate) fn portable<R>(f: impl FnOnce() -> R) -> R {
    PORTABLE.with(|p| p.set(true));
    let r = f();
    PORTABLE.with(|p| p.set(false));
    r
}
