//! The number type the model is written over.
//!
//! The step function is generic over [`Real`] so that one source serves the f64
//! oracle, an f32 build (to tell f32 rounding apart from shader bugs in the GPU
//! agreement test) and, later, SIMD lanes. The methods are the ones WGSL has, so
//! the Rust reads like the shader.

use core::fmt::Debug;
use core::ops::{Add, AddAssign, Div, Mul, MulAssign, Neg, Sub, SubAssign};

/// Arithmetic and the transcendental functions the model needs.
pub trait Real:
    Copy
    + Debug
    + Default
    + PartialOrd
    + Send
    + Sync
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + AddAssign
    + SubAssign
    + MulAssign
    + 'static
{
    fn from_f64(x: f64) -> Self;
    fn to_f64(self) -> f64;
    fn sin(self) -> Self;
    fn cos(self) -> Self;
    fn tan(self) -> Self;
    fn atan(self) -> Self;
    fn atan2(self, x: Self) -> Self;
    fn exp(self) -> Self;
    fn sqrt(self) -> Self;
    fn abs(self) -> Self;
    fn powf(self, e: Self) -> Self;
    fn is_finite(self) -> bool;
    /// Sign as in WGSL `sign`: -1, 0 or 1.
    fn sign(self) -> Self;
    /// `*sum += x`, compensated where the type needs it (the metric sums of
    /// `crate::accumulate`). The default, f32's, keeps a Kahan term in `comp` (the true sum
    /// is `sum − comp`), exactly as the shaders' `kahan_add`
    /// (shaders/shared/real.wgsl): its unit roundoff (6e-8) times 10⁴–10⁶
    /// steps would otherwise reach the agreement tolerances. f64 adds
    /// plainly and leaves `comp` at 0: its roundoff (1.1e-16) grows to at most
    /// ~1e-10 relative over 10⁶ steps (typically √n·u ≈ 1e-13), far inside
    /// every tolerance, and the oracle's figures stay bit for bit what they
    /// were.
    #[inline(always)]
    fn compensated_add(sum: &mut Self, comp: &mut Self, x: Self) {
        let y = x - *comp;
        let t = *sum + y;
        *comp = (t - *sum) - y;
        *sum = t;
    }

    #[inline(always)]
    fn zero() -> Self {
        Self::from_f64(0.0)
    }
    #[inline(always)]
    fn one() -> Self {
        Self::from_f64(1.0)
    }
    #[inline(always)]
    fn max(self, o: Self) -> Self {
        if self > o {
            self
        } else {
            o
        }
    }
    #[inline(always)]
    fn min(self, o: Self) -> Self {
        if self < o {
            self
        } else {
            o
        }
    }
    #[inline(always)]
    fn clamp(self, lo: Self, hi: Self) -> Self {
        self.max(lo).min(hi)
    }
    /// WGSL `select(f, t, cond)`, argument order as in Rust's `if`.
    #[inline(always)]
    fn select(cond: bool, t: Self, f: Self) -> Self {
        if cond {
            t
        } else {
            f
        }
    }
}

/// `Real` methods `f(self, args: Self) -> Self` that are the type's own
/// method of that name.
macro_rules! forward_to_inherent {
    ($t:ty; $($f:ident($($arg:ident),*)),* $(,)?) => {
        $(
            #[inline(always)]
            fn $f(self, $($arg: Self),*) -> Self {
                <$t>::$f(self, $($arg),*)
            }
        )*
    };
}

macro_rules! impl_real {
    ($t:ty { $($own:tt)* }) => {
        impl Real for $t {
            #[inline(always)]
            fn from_f64(x: f64) -> Self {
                x as $t
            }
            #[inline(always)]
            fn to_f64(self) -> f64 {
                self as f64
            }
            forward_to_inherent!($t;
                sin(), cos(), tan(), atan(), atan2(x), exp(), sqrt(), abs(), powf(e)
            );
            #[inline(always)]
            fn is_finite(self) -> bool {
                <$t>::is_finite(self)
            }
            $($own)*
            #[inline(always)]
            fn sign(self) -> Self {
                if self > 0.0 {
                    1.0
                } else if self < 0.0 {
                    -1.0
                } else {
                    0.0
                }
            }
        }
    };
}

impl_real!(f64 {
    /// Plain addition (see the trait method).
    #[inline(always)]
    fn compensated_add(sum: &mut Self, _comp: &mut Self, x: Self) {
        *sum += x;
    }
});
impl_real!(f32 {});
