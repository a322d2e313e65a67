//! Runtime choice of the instruction set for the solver's inner loops.
//!
//! The default x86-64 target has only SSE2, so the SIMD lanes of the forward
//! pass and the QR run two f64 at a time. Those two loops are written over
//! `Lanes` and compiled twice: with `wide::f64x4` for any CPU (and wasm), and
//! with `Avx`, one 256-bit register, in a copy compiled for AVX2 that runs
//! when the CPU has it (`avx2`). Both copies do the same operations in the
//! same order (Rust never fuses a multiply and an add by itself), so they
//! give bit-identical results; the solver's tests check that (`portable`).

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

/// The body of a function that runs `imp::<Avx>` in a copy compiled for
/// AVX2 when the CPU has it, else `imp::<wide::f64x4>`:
/// `with_lanes!(imp(a: A, b: B) -> R)`, with the function's own arguments.
/// `imp` is `#[inline(always)]`, so that its body is compiled into each copy.
macro_rules! with_lanes {
    ($imp:ident($($arg:ident: $ty:ty),* $(,)?) -> $ret:ty) => {{
        #[cfg(target_arch = "x86_64")]
        {
            #[target_feature(enable = "avx2")]
            unsafe fn with_avx2($($arg: $ty),*) -> $ret {
                $imp::<$crate::simd::Avx>($($arg),*)
            }
            if $crate::simd::avx2() {
                // SAFETY: the CPU has AVX2 (checked at run time just above).
                return unsafe { with_avx2($($arg),*) };
            }
        }
        $imp::<wide::f64x4>($($arg),*)
    }};
}
pub(crate) use with_lanes;

/// What the forward pass and the QR need of a SIMD vector of four f64 (one
/// lane per pose of a batch, or four rows of a column): `wide::f64x4` everywhere, and `Avx` in the AVX2
/// copy (wide picks its representation when compiled, so inside a function
/// compiled for AVX2 it still runs two SSE2 halves).
pub(crate) trait Lanes:
    Copy + std::ops::Add<Output = Self> + std::ops::Sub<Output = Self> + std::ops::Mul<Output = Self>
{
    fn splat(x: f64) -> Self;
    fn from_array(a: [f64; 4]) -> Self;
    fn to_wide(self) -> wide::f64x4;
    /// -x by the sign bit (0 - x would lose the sign of a zero).
    fn neg(self) -> Self;
}

impl Lanes for wide::f64x4 {
    #[inline(always)]
    fn splat(x: f64) -> Self {
        wide::f64x4::splat(x)
    }
    #[inline(always)]
    fn from_array(a: [f64; 4]) -> Self {
        wide::f64x4::new(a)
    }
    #[inline(always)]
    fn to_wide(self) -> wide::f64x4 {
        self
    }
    #[inline(always)]
    fn neg(self) -> Self {
        self ^ wide::f64x4::splat(-0.0)
    }
}

/// Four f64 in one AVX register. Only ever made inside a function compiled
/// for AVX2 that runs after `avx2()` said yes, which is what makes the
/// intrinsics below sound.
#[cfg(target_arch = "x86_64")]
#[derive(Clone, Copy)]
pub(crate) struct Avx(std::arch::x86_64::__m256d);

#[cfg(target_arch = "x86_64")]
mod avx {
    use super::{Avx, Lanes};
    use std::arch::x86_64::*;

    macro_rules! binary {
        ($tr:ident, $f:ident, $op:ident) => {
            impl std::ops::$tr for Avx {
                type Output = Avx;
                #[inline(always)]
                fn $f(self, o: Avx) -> Avx {
                    // SAFETY: see `Avx`.
                    Avx(unsafe { $op(self.0, o.0) })
                }
            }
        };
    }
    binary!(Add, add, _mm256_add_pd);
    binary!(Sub, sub, _mm256_sub_pd);
    binary!(Mul, mul, _mm256_mul_pd);

    impl Lanes for Avx {
        #[inline(always)]
        fn splat(x: f64) -> Self {
            // SAFETY: see `Avx`.
            Avx(unsafe { _mm256_set1_pd(x) })
        }
        #[inline(always)]
        fn from_array(a: [f64; 4]) -> Self {
            // SAFETY: see `Avx`; the load reads the four f64 of `a`.
            Avx(unsafe { _mm256_loadu_pd(a.as_ptr()) })
        }
        #[inline(always)]
        fn to_wide(self) -> wide::f64x4 {
            let mut a = [0.0; 4];
            // SAFETY: see `Avx`; the store writes the four f64 of `a`.
            unsafe { _mm256_storeu_pd(a.as_mut_ptr(), self.0) };
            wide::f64x4::new(a)
        }
        #[inline(always)]
        fn neg(self) -> Self {
            // SAFETY: see `Avx`.
            Avx(unsafe { _mm256_xor_pd(self.0, _mm256_set1_pd(-0.0)) })
        }
    }
}
