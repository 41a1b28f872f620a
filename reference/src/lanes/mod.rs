//! SIMD lanes: `F64s<N>`, N f64 values that every operation treats lane by
//! lane, and `M64s<N>`, the mask of their comparisons; `F32s<N>` and
//! `M32s<N>` the same over f32 (the f32 lane backend). They implement the
//! model's number traits ([`Num`], [`crate::real::Mask`]), so a stage written
//! over `Num` runs on N variants at once from the same source as the scalar
//! oracle (docs/lanes.md).
//!
//! The types are plain arrays: every operation is a loop over the lanes in an
//! `#[inline(always)]` function, which LLVM turns into vector instructions of
//! whatever width the enclosing function is compiled for. [`dispatch`] runs a
//! kernel compiled for the best instruction set the CPU has (AVX-512, AVX2,
//! SSE2; NEON on aarch64), chosen at run time. No operation is fused
//! (no FMA contraction): an `F64s` gives the same bits at every dispatch level.
//!
//! The transcendental functions ([`math`] for f64, [`math32`] for f32) are
//! polynomial or rational approximations with argument reduction; their error
//! bounds are in those modules and docs/lanes.md, measured by
//! tests/lanes_math.rs.

pub mod backend;
pub mod dispatch;
pub mod math;
pub mod math32;
pub mod pack;

use core::ops::{Add, AddAssign, BitAnd, BitOr, Div, Mul, MulAssign, Neg, Not, Sub, SubAssign};

use crate::real::{Mask, Num};

pub use dispatch::{dispatch, Kernel, Level};

macro_rules! lane_binop {
    ($ty:ident, $tr:ident, $f:ident, $atr:ident, $af:ident, $op:tt) => {
        impl<const N: usize> $tr for $ty<N> {
            type Output = Self;
            #[inline(always)]
            fn $f(self, o: Self) -> Self {
                let mut r = [0.0; N];
                for i in 0..N {
                    r[i] = self.0[i] $op o.0[i];
                }
                $ty(r)
            }
        }
        impl<const N: usize> $atr for $ty<N> {
            #[inline(always)]
            fn $af(&mut self, o: Self) {
                *self = *self $op o;
            }
        }
    };
}

macro_rules! mask_binop {
    ($ty:ident, $tr:ident, $f:ident, $op:tt) => {
        impl<const N: usize> $tr for $ty<N> {
            type Output = Self;
            #[inline(always)]
            fn $f(self, o: Self) -> Self {
                self.zip(o, |a, b| a $op b)
            }
        }
    };
}

/// The lane types of one float type: `$F<N>` (N `$f` lanes, implementing
/// [`Num`] with the transcendental functions of `$math`) and `$M<N>` (their
/// masks, `$u` per lane); `$extra` are further items of the `Num` impl.
macro_rules! lane_types {
    ($F:ident, $M:ident, $f:ident, $u:ident, $math:ident, { $($extra:tt)* }) => {
#[doc = concat!("N ", stringify!($f), " lanes.")]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct $F<const N: usize>(pub [$f; N]);

#[doc = concat!("One comparison result per lane of an [`", stringify!($F), "`]: all bits set (true) or none.")]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct $M<const N: usize>(pub [$u; N]);

impl<const N: usize> Default for $M<N> {
    /// Every lane false.
    #[inline(always)]
    fn default() -> Self {
        $M([0; N])
    }
}

impl<const N: usize> Default for $F<N> {
    #[inline(always)]
    fn default() -> Self {
        $F([0.0; N])
    }
}

impl<const N: usize> $F<N> {
    /// Every lane `x`.
    #[inline(always)]
    pub fn splat(x: $f) -> Self {
        $F([x; N])
    }
    /// Lane `i` is `f(i)`.
    #[inline(always)]
    pub fn from_fn(f: impl FnMut(usize) -> $f) -> Self {
        $F(core::array::from_fn(f))
    }
    /// `f` applied to each lane.
    #[inline(always)]
    pub fn map(self, f: impl Fn($f) -> $f) -> Self {
        let mut r = self.0;
        for x in r.iter_mut() {
            *x = f(*x);
        }
        $F(r)
    }
    /// `f` applied to each pair of lanes.
    #[inline(always)]
    pub fn zip(self, o: Self, f: impl Fn($f, $f) -> $f) -> Self {
        let mut r = self.0;
        for i in 0..N {
            r[i] = f(r[i], o.0[i]);
        }
        $F(r)
    }
    /// The lanes' bit patterns.
    #[inline(always)]
    pub fn to_bits(self) -> $M<N> {
        let mut r = [0 as $u; N];
        for i in 0..N {
            r[i] = self.0[i].to_bits();
        }
        $M(r)
    }
    /// The lanes whose bit patterns are `b`.
    #[inline(always)]
    pub fn from_bits(b: $M<N>) -> Self {
        let mut r = [0.0; N];
        for i in 0..N {
            r[i] = $f::from_bits(b.0[i]);
        }
        $F(r)
    }
    /// Lane-wise comparison by `f`, as a mask.
    #[inline(always)]
    fn compare(self, o: Self, f: impl Fn($f, $f) -> bool) -> $M<N> {
        let mut r = [0 as $u; N];
        for i in 0..N {
            r[i] = (0 as $u).wrapping_sub(f(self.0[i], o.0[i]) as $u);
        }
        $M(r)
    }
}

impl<const N: usize> $M<N> {
    /// Lane `i` set where `f(i)`.
    #[inline(always)]
    pub fn from_fn(mut f: impl FnMut(usize) -> bool) -> Self {
        $M(core::array::from_fn(|i| (0 as $u).wrapping_sub(f(i) as $u)))
    }
    /// Lane-wise `f` on the bit patterns.
    #[inline(always)]
    pub fn zip(self, o: Self, f: impl Fn($u, $u) -> $u) -> Self {
        let mut r = self.0;
        for i in 0..N {
            r[i] = f(r[i], o.0[i]);
        }
        $M(r)
    }
    /// Lane-wise `f` on the bit pattern.
    #[inline(always)]
    pub fn map(self, f: impl Fn($u) -> $u) -> Self {
        let mut r = self.0;
        for x in r.iter_mut() {
            *x = f(*x);
        }
        $M(r)
    }
    /// Every lane the bit pattern `b`.
    #[inline(always)]
    pub fn splat_bits(b: $u) -> Self {
        $M([b; N])
    }
    /// Whether lane `i` is set.
    #[inline(always)]
    pub fn lane(self, i: usize) -> bool {
        self.0[i] != 0
    }
}

impl<const N: usize> Div for $F<N> {
    type Output = Self;
    #[inline(always)]
    fn div(self, o: Self) -> Self {
        self.zip(o, |a, b| a / b)
    }
}

impl<const N: usize> Neg for $F<N> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        self.map(|a| -a)
    }
}

impl<const N: usize> Not for $M<N> {
    type Output = Self;
    #[inline(always)]
    fn not(self) -> Self {
        self.map(|a| !a)
    }
}

impl<const N: usize> Mask for $M<N> {
    #[inline(always)]
    fn splat(b: bool) -> Self {
        $M([(0 as $u).wrapping_sub(b as $u); N])
    }
    #[inline(always)]
    fn any(self) -> bool {
        self.0.iter().fold(0, |a, &b| a | b) != 0
    }
    #[inline(always)]
    fn all(self) -> bool {
        self.0.iter().fold($u::MAX, |a, &b| a & b) != 0
    }
}

impl<const N: usize> Num for $F<N> {
    type Mask = $M<N>;

    #[inline(always)]
    fn from_f64(x: f64) -> Self {
        Self::splat(x as $f)
    }
    #[inline(always)]
    fn sin(self) -> Self {
        $math::sin_cos(self).0
    }
    #[inline(always)]
    fn cos(self) -> Self {
        $math::sin_cos(self).1
    }
    #[inline(always)]
    fn sin_cos(self) -> (Self, Self) {
        $math::sin_cos(self)
    }
    #[inline(always)]
    fn tan(self) -> Self {
        $math::tan(self)
    }
    #[inline(always)]
    fn atan(self) -> Self {
        $math::atan(self)
    }
    #[inline(always)]
    fn atan2(self, x: Self) -> Self {
        $math::atan2(self, x)
    }
    #[inline(always)]
    fn exp(self) -> Self {
        $math::exp(self)
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        self.map($f::sqrt)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        Self::from_bits(self.to_bits().map(|b| b & !$math::SIGN_BIT))
    }
    #[inline(always)]
    fn powf(self, e: Self) -> Self {
        $math::powf(self, e)
    }
    #[inline(always)]
    fn is_finite(self) -> $M<N> {
        // Finite ⇔ the exponent field is not all ones.
        let exp = $math::EXP_MASK;
        self.to_bits()
            .map(|b| (0 as $u).wrapping_sub(((b & exp) != exp) as $u))
    }
    #[inline(always)]
    fn sign(self) -> Self {
        let z = Self::zero();
        let one = Self::one();
        Self::select(self.gt(z), one, Self::select(self.lt(z), -one, z))
    }
    #[inline(always)]
    fn lt(self, o: Self) -> $M<N> {
        self.compare(o, |a, b| a < b)
    }
    #[inline(always)]
    fn le(self, o: Self) -> $M<N> {
        self.compare(o, |a, b| a <= b)
    }
    #[inline(always)]
    fn gt(self, o: Self) -> $M<N> {
        self.compare(o, |a, b| a > b)
    }
    #[inline(always)]
    fn ge(self, o: Self) -> $M<N> {
        self.compare(o, |a, b| a >= b)
    }
    #[inline(always)]
    fn eq(self, o: Self) -> $M<N> {
        self.compare(o, |a, b| a == b)
    }
    #[inline(always)]
    fn select(cond: $M<N>, t: Self, f: Self) -> Self {
        let (tb, fb) = (t.to_bits(), f.to_bits());
        let mut r = [0 as $u; N];
        for i in 0..N {
            r[i] = (cond.0[i] & tb.0[i]) | (!cond.0[i] & fb.0[i]);
        }
        Self::from_bits($M(r))
    }

    type Scalar = $f;
    #[inline(always)]
    fn map_lanes(self, mut f: impl FnMut($f) -> $f) -> Self {
        let mut r = self.0;
        for x in r.iter_mut() {
            *x = f(*x);
        }
        $F(r)
    }
    #[inline(always)]
    fn zip_lanes(self, o: Self, mut f: impl FnMut($f, $f) -> $f) -> Self {
        let mut r = self.0;
        for i in 0..N {
            r[i] = f(r[i], o.0[i]);
        }
        $F(r)
    }
    #[inline(always)]
    fn map_lanes2(self, mut f: impl FnMut($f) -> ($f, $f)) -> (Self, Self) {
        let (mut a, mut b) = (self.0, self.0);
        for i in 0..N {
            (a[i], b[i]) = f(self.0[i]);
        }
        ($F(a), $F(b))
    }
    #[inline(always)]
    fn lane(self, l: usize) -> $f {
        self.0[l]
    }
    #[inline(always)]
    fn from_lanes(f: impl FnMut(usize) -> $f) -> Self {
        Self::from_fn(f)
    }
    $($extra)*
    type Count = U32s<N>;
    #[inline(always)]
    fn from_count(c: U32s<N>) -> Self {
        $F(core::array::from_fn(|i| c.0[i] as $f))
    }
    #[inline(always)]
    fn to_count(self) -> U32s<N> {
        U32s(core::array::from_fn(|i| self.0[i] as u32))
    }
}

lane_binop!($F, Add, add, AddAssign, add_assign, +);
lane_binop!($F, Sub, sub, SubAssign, sub_assign, -);
lane_binop!($F, Mul, mul, MulAssign, mul_assign, *);

mask_binop!($M, BitAnd, bitand, &);
mask_binop!($M, BitOr, bitor, |);

    };
}

lane_types!(F64s, M64s, f64, u64, math, {
    /// Plain addition, as the f64 oracle's (`comp` stays 0): the lanes' sums
    /// are the oracle's, bit for bit.
    #[inline(always)]
    fn compensated_add(sum: &mut Self, _comp: &mut Self, x: Self) {
        *sum += x;
    }
});

// f32 lanes keep the trait's compensated (Kahan) sums, as the scalar f32
// model and the shaders do.
lane_types!(F32s, M32s, f32, u32, math32, {});

/// Four f64 lanes (one AVX2 register).
pub type F64x4 = F64s<4>;
/// Eight f64 lanes (one AVX-512 register, two AVX2 registers).
pub type F64x8 = F64s<8>;

/// One count per lane of an [`F64s`] or [`F32s`] (the lanes' [`crate::real::Count`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct U32s<const N: usize>(pub [u32; N]);

impl<const N: usize> Default for U32s<N> {
    /// Every lane 0.
    #[inline(always)]
    fn default() -> Self {
        U32s([0; N])
    }
}

impl<const N: usize> pack::Lanes<u32> for U32s<N> {
    #[inline]
    fn splat_from(s: &u32) -> Self {
        U32s([*s; N])
    }
    #[inline]
    fn set_lane(&mut self, l: usize, s: &u32) {
        self.0[l] = *s;
    }
    #[inline]
    fn lane(&self, l: usize) -> u32 {
        self.0[l]
    }
    #[inline]
    fn fits(&self, _: &u32) -> bool {
        true
    }
}
