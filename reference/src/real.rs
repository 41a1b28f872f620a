//! The number type the model is written over.
//!
//! The step function is generic over [`Real`] so that one source serves the f64
//! oracle, an f32 build (to tell f32 rounding apart from shader bugs in the GPU
//! agreement test) and SIMD lanes ([`crate::lanes`]). The methods are the ones
//! WGSL has, so the Rust reads like the shader.
//!
//! Two traits, so that the model can move onto lanes one function at a time:
//! - [`Num`]: arithmetic, the transcendental functions, comparisons that give a
//!   [`Num::Mask`] and `select` over it, lane-wise min/max/abs/sign/clamp. Scalars
//!   (`f64`, `f32`, whose mask is `bool`) and lane types (`lanes::F64s<N>`, whose
//!   mask holds one flag per lane) implement it. Code written over `Num` runs on
//!   both; it must not branch on values except through [`Mask::any`]/[`Mask::all`].
//! - [`Real`]: a scalar `Num` (mask `bool`) that is also `PartialOrd`, so code
//!   written over it may branch on values with `if` and `<`. The step is
//!   written over `Num`; what stays on `Real` runs once per variant (deriving
//!   the model, finishing the metrics) or is a table look-up inside one lane.
//!
//! For the scalars every `Num` method is the operation the model used before the
//! split (the same IEEE operations in the same order), so the f64 oracle's figures
//! are bit for bit what they were (tests/model_identity.rs).

use core::fmt::Debug;
use core::ops::{Add, AddAssign, BitAnd, BitOr, Div, Mul, MulAssign, Neg, Not, Sub, SubAssign};

/// One truth value per lane: the result of a comparison of [`Num`]s.
/// `&`, `|` and `!` act lane by lane.
pub trait Mask:
    Copy
    + Debug
    + Default
    + Send
    + Sync
    + BitAnd<Output = Self>
    + BitOr<Output = Self>
    + Not<Output = Self>
{
    /// The mask with every lane `b`.
    fn splat(b: bool) -> Self;
    /// Whether any lane is set.
    fn any(self) -> bool;
    /// Whether every lane is set.
    fn all(self) -> bool;
}

/// A per-variant flag of the model's structs in number type `T`: `bool` for
/// scalars, one flag per lane for lanes (so a state flag such as a coupling's
/// stick set may differ between the lanes of a group).
pub type Flag<T> = <T as Num>::Mask;

impl Mask for bool {
    #[inline(always)]
    fn splat(b: bool) -> Self {
        b
    }
    #[inline(always)]
    fn any(self) -> bool {
        self
    }
    #[inline(always)]
    fn all(self) -> bool {
        self
    }
}

/// Arithmetic, comparisons into a [`Mask`], `select` and the transcendental
/// functions the model needs, for scalars and lanes alike.
pub trait Num:
    Copy
    + Debug
    + Default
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
    /// The comparison result: `bool` for scalars, one flag per lane for lanes.
    type Mask: Mask;

    /// The value `x` (in every lane).
    fn from_f64(x: f64) -> Self;
    fn sin(self) -> Self;
    fn cos(self) -> Self;
    /// `(sin x, cos x)`; lanes reduce the argument once for both.
    #[inline(always)]
    fn sin_cos(self) -> (Self, Self) {
        (self.sin(), self.cos())
    }
    fn tan(self) -> Self;
    fn atan(self) -> Self;
    fn atan2(self, x: Self) -> Self;
    fn exp(self) -> Self;
    fn sqrt(self) -> Self;
    fn abs(self) -> Self;
    fn powf(self, e: Self) -> Self;
    /// Neither infinite nor NaN (per lane).
    fn is_finite(self) -> Self::Mask;
    /// Sign as in WGSL `sign`: -1, 0 or 1 (NaN gives 0).
    fn sign(self) -> Self;
    /// `self < o` (false where either is NaN).
    fn lt(self, o: Self) -> Self::Mask;
    /// `self <= o`.
    fn le(self, o: Self) -> Self::Mask;
    /// `self > o`.
    fn gt(self, o: Self) -> Self::Mask;
    /// `self >= o`.
    fn ge(self, o: Self) -> Self::Mask;
    /// `self == o` (IEEE: −0 equals +0, NaN equals nothing).
    fn eq(self, o: Self) -> Self::Mask;
    /// WGSL `select(f, t, cond)`, argument order as in Rust's `if`: `t` where
    /// `cond` holds, else `f`.
    fn select(cond: Self::Mask, t: Self, f: Self) -> Self;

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
    /// `if self > o { self } else { o }` (so a NaN `o` wins, a NaN `self` loses).
    #[inline(always)]
    fn max(self, o: Self) -> Self {
        Self::select(self.gt(o), self, o)
    }
    /// `if self < o { self } else { o }`.
    #[inline(always)]
    fn min(self, o: Self) -> Self {
        Self::select(self.lt(o), self, o)
    }
    #[inline(always)]
    fn clamp(self, lo: Self, hi: Self) -> Self {
        self.max(lo).min(hi)
    }

    /// The scalar type of one lane (`Self` for scalars, `f64` for f64 lanes):
    /// what table look-ups written over [`Real`] run in, lane by lane.
    type Scalar: Real;
    /// `f` of each lane, lane by lane in lane order (a per-lane table look-up
    /// or search); for scalars exactly `f(self)`.
    fn map_lanes(self, f: impl FnMut(Self::Scalar) -> Self::Scalar) -> Self;
    /// `f` of each lane's pair (`self`, `o`), lane by lane in lane order; for
    /// scalars exactly `f(self, o)`.
    fn zip_lanes(self, o: Self, f: impl FnMut(Self::Scalar, Self::Scalar) -> Self::Scalar) -> Self;
    /// `f` of each lane giving two values, lane by lane in lane order; for
    /// scalars exactly `f(self)`.
    fn map_lanes2(
        self,
        f: impl FnMut(Self::Scalar) -> (Self::Scalar, Self::Scalar),
    ) -> (Self, Self);
    /// Lane `l`'s value (scalars: `self`, whatever `l`).
    fn lane(self, l: usize) -> Self::Scalar;
    /// Lane `l` is `f(l)`, for each lane in order (scalars: `f(0)`).
    fn from_lanes(f: impl FnMut(usize) -> Self::Scalar) -> Self;

    /// A small per-variant count of the state (the engaged gear): `u32` for
    /// scalars, one per lane for lanes (see [`Count`]).
    type Count: Copy + core::fmt::Debug + Default + Send + Sync;
    /// The count as a number (exact below 2²⁴ in f32, 2⁵³ in f64).
    fn from_count(c: Self::Count) -> Self;
    /// The number (a non-negative integer) as a count, as `as u32` does.
    fn to_count(self) -> Self::Count;
}

/// A per-variant count of the model's state in number type `T`: `u32` for
/// scalars (so the device layout keeps its u32), one per lane for lanes.
pub type Count<T> = <T as Num>::Count;

/// A scalar [`Num`]: its mask is `bool` and it is ordered, so code written
/// over `Real` may branch on values (the model's stages not yet on lanes).
pub trait Real: Num<Mask = bool, Count = u32> + PartialOrd {
    fn to_f64(self) -> f64;
}

/// `Num` methods `f(self, args: Self) -> Self` that are the type's own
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
        impl Num for $t {
            type Mask = bool;
            #[inline(always)]
            fn from_f64(x: f64) -> Self {
                x as $t
            }
            forward_to_inherent!($t;
                sin(), cos(), tan(), atan(), atan2(x), exp(), sqrt(), abs(), powf(e)
            );
            #[inline(always)]
            fn is_finite(self) -> bool {
                <$t>::is_finite(self)
            }
            #[inline(always)]
            fn lt(self, o: Self) -> bool {
                self < o
            }
            #[inline(always)]
            fn le(self, o: Self) -> bool {
                self <= o
            }
            #[inline(always)]
            fn gt(self, o: Self) -> bool {
                self > o
            }
            #[inline(always)]
            fn ge(self, o: Self) -> bool {
                self >= o
            }
            #[inline(always)]
            fn eq(self, o: Self) -> bool {
                self == o
            }
            #[inline(always)]
            fn select(cond: bool, t: Self, f: Self) -> Self {
                if cond {
                    t
                } else {
                    f
                }
            }
            $($own)*
            crate::scalar_lane_items!($t);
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

        impl Real for $t {
            #[inline(always)]
            fn to_f64(self) -> f64 {
                self as f64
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

/// The [`Num`] items of the lanes (`Scalar`, `map_lanes`, `zip_lanes`,
/// `map_lanes2`, `lane`, `from_lanes`, `Count`, `from_count`, `to_count`) for
/// a scalar [`Real`] type `$t`: one lane, itself. Invoke it inside the type's
/// `impl Num` (f64, f32 here; other scalar `Num`s such as a counting type).
#[macro_export]
macro_rules! scalar_lane_items {
    ($t:ty) => {
        type Scalar = $t;
        #[inline(always)]
        fn map_lanes(self, mut f: impl FnMut($t) -> $t) -> Self {
            f(self)
        }
        #[inline(always)]
        fn zip_lanes(self, o: Self, mut f: impl FnMut($t, $t) -> $t) -> Self {
            f(self, o)
        }
        #[inline(always)]
        fn map_lanes2(self, mut f: impl FnMut($t) -> ($t, $t)) -> (Self, Self) {
            f(self)
        }
        #[inline(always)]
        fn lane(self, _l: usize) -> $t {
            self
        }
        #[inline(always)]
        fn from_lanes(mut f: impl FnMut(usize) -> $t) -> Self {
            f(0)
        }
        type Count = u32;
        /// Exact for counts below 2²⁴ (f32) or 2⁵³ (f64).
        #[inline(always)]
        fn from_count(c: u32) -> Self {
            <$t as $crate::real::Num>::from_f64(c as f64)
        }
        /// Truncates, as `as u32` does.
        #[inline(always)]
        fn to_count(self) -> u32 {
            <$t as $crate::real::Real>::to_f64(self) as u32
        }
    };
}

/// `[f(0), f(1), …, f(K − 1)]`, as `core::array::from_fn` but always inlined
/// together with `f`. In the lane kernels `from_fn`'s closure wrapper was at
/// times left out of line (it is inlined by heuristics, and the kernels are
/// large), and then compiled without the dispatch level's instructions. The
/// values are the same; only where the code runs differs.
#[inline(always)]
pub fn each<T: Copy + Default, const K: usize>(mut f: impl FnMut(usize) -> T) -> [T; K] {
    let mut r = [T::default(); K];
    for (i, x) in r.iter_mut().enumerate() {
        *x = f(i);
    }
    r
}
