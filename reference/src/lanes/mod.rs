//! SIMD lanes: `F64s<N>`, N f64 values that every operation treats lane by
//! lane, and `M64s<N>`, the mask of their comparisons. Both implement the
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
//! The transcendental functions ([`math`]) are polynomial or rational
//! approximations with argument reduction; their error bounds are in
//! [`math`] and docs/lanes.md, measured by tests/lanes_math.rs.

pub mod backend;
pub mod dispatch;
pub mod math;
pub mod pack;

use core::ops::{Add, AddAssign, BitAnd, BitOr, Div, Mul, MulAssign, Neg, Not, Sub, SubAssign};

use crate::real::{Mask, Num};

pub use dispatch::{dispatch, Kernel, Level};

/// N f64 lanes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct F64s<const N: usize>(pub [f64; N]);

/// One comparison result per lane of an [`F64s`]: all bits set (true) or none.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct M64s<const N: usize>(pub [u64; N]);

/// Four f64 lanes (one AVX2 register).
pub type F64x4 = F64s<4>;
/// Eight f64 lanes (one AVX-512 register, two AVX2 registers).
pub type F64x8 = F64s<8>;

impl<const N: usize> Default for M64s<N> {
    /// Every lane false.
    #[inline(always)]
    fn default() -> Self {
        M64s([0; N])
    }
}

impl<const N: usize> Default for F64s<N> {
    #[inline(always)]
    fn default() -> Self {
        F64s([0.0; N])
    }
}

impl<const N: usize> F64s<N> {
    /// Every lane `x`.
    #[inline(always)]
    pub fn splat(x: f64) -> Self {
        F64s([x; N])
    }
    /// Lane `i` is `f(i)`.
    #[inline(always)]
    pub fn from_fn(f: impl FnMut(usize) -> f64) -> Self {
        F64s(core::array::from_fn(f))
    }
    /// `f` applied to each lane.
    #[inline(always)]
    pub fn map(self, f: impl Fn(f64) -> f64) -> Self {
        let mut r = self.0;
        for x in r.iter_mut() {
            *x = f(*x);
        }
        F64s(r)
    }
    /// `f` applied to each pair of lanes.
    #[inline(always)]
    pub fn zip(self, o: Self, f: impl Fn(f64, f64) -> f64) -> Self {
        let mut r = self.0;
        for i in 0..N {
            r[i] = f(r[i], o.0[i]);
        }
        F64s(r)
    }
    /// The lanes' bit patterns.
    #[inline(always)]
    pub fn to_bits(self) -> M64s<N> {
        let mut r = [0u64; N];
        for i in 0..N {
            r[i] = self.0[i].to_bits();
        }
        M64s(r)
    }
    /// The lanes whose bit patterns are `b`.
    #[inline(always)]
    pub fn from_bits(b: M64s<N>) -> Self {
        let mut r = [0.0; N];
        for i in 0..N {
            r[i] = f64::from_bits(b.0[i]);
        }
        F64s(r)
    }
    /// Lane-wise comparison by `f`, as a mask.
    #[inline(always)]
    fn compare(self, o: Self, f: impl Fn(f64, f64) -> bool) -> M64s<N> {
        let mut r = [0u64; N];
        for i in 0..N {
            r[i] = 0u64.wrapping_sub(f(self.0[i], o.0[i]) as u64);
        }
        M64s(r)
    }
}

impl<const N: usize> M64s<N> {
    /// Lane `i` set where `f(i)`.
    #[inline(always)]
    pub fn from_fn(mut f: impl FnMut(usize) -> bool) -> Self {
        M64s(core::array::from_fn(|i| 0u64.wrapping_sub(f(i) as u64)))
    }
    /// Lane-wise `f` on the bit patterns.
    #[inline(always)]
    pub fn zip(self, o: Self, f: impl Fn(u64, u64) -> u64) -> Self {
        let mut r = self.0;
        for i in 0..N {
            r[i] = f(r[i], o.0[i]);
        }
        M64s(r)
    }
    /// Lane-wise `f` on the bit pattern.
    #[inline(always)]
    pub fn map(self, f: impl Fn(u64) -> u64) -> Self {
        let mut r = self.0;
        for x in r.iter_mut() {
            *x = f(*x);
        }
        M64s(r)
    }
    /// Every lane the bit pattern `b`.
    #[inline(always)]
    pub fn splat_bits(b: u64) -> Self {
        M64s([b; N])
    }
    /// Whether lane `i` is set.
    #[inline(always)]
    pub fn lane(self, i: usize) -> bool {
        self.0[i] != 0
    }
}

macro_rules! lane_binop {
    ($tr:ident, $f:ident, $atr:ident, $af:ident, $op:tt) => {
        impl<const N: usize> $tr for F64s<N> {
            type Output = Self;
            #[inline(always)]
            fn $f(self, o: Self) -> Self {
                let mut r = [0.0; N];
                for i in 0..N {
                    r[i] = self.0[i] $op o.0[i];
                }
                F64s(r)
            }
        }
        impl<const N: usize> $atr for F64s<N> {
            #[inline(always)]
            fn $af(&mut self, o: Self) {
                *self = *self $op o;
            }
        }
    };
}

lane_binop!(Add, add, AddAssign, add_assign, +);
lane_binop!(Sub, sub, SubAssign, sub_assign, -);
lane_binop!(Mul, mul, MulAssign, mul_assign, *);

impl<const N: usize> Div for F64s<N> {
    type Output = Self;
    #[inline(always)]
    fn div(self, o: Self) -> Self {
        self.zip(o, |a, b| a / b)
    }
}

impl<const N: usize> Neg for F64s<N> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        self.map(|a| -a)
    }
}

macro_rules! mask_binop {
    ($tr:ident, $f:ident, $op:tt) => {
        impl<const N: usize> $tr for M64s<N> {
            type Output = Self;
            #[inline(always)]
            fn $f(self, o: Self) -> Self {
                self.zip(o, |a, b| a $op b)
            }
        }
    };
}

mask_binop!(BitAnd, bitand, &);
mask_binop!(BitOr, bitor, |);

impl<const N: usize> Not for M64s<N> {
    type Output = Self;
    #[inline(always)]
    fn not(self) -> Self {
        self.map(|a| !a)
    }
}

impl<const N: usize> Mask for M64s<N> {
    #[inline(always)]
    fn splat(b: bool) -> Self {
        M64s([0u64.wrapping_sub(b as u64); N])
    }
    #[inline(always)]
    fn any(self) -> bool {
        self.0.iter().fold(0, |a, &b| a | b) != 0
    }
    #[inline(always)]
    fn all(self) -> bool {
        self.0.iter().fold(u64::MAX, |a, &b| a & b) != 0
    }
}

impl<const N: usize> Num for F64s<N> {
    type Mask = M64s<N>;

    #[inline(always)]
    fn from_f64(x: f64) -> Self {
        Self::splat(x)
    }
    #[inline(always)]
    fn sin(self) -> Self {
        math::sin_cos(self).0
    }
    #[inline(always)]
    fn cos(self) -> Self {
        math::sin_cos(self).1
    }
    #[inline(always)]
    fn sin_cos(self) -> (Self, Self) {
        math::sin_cos(self)
    }
    #[inline(always)]
    fn tan(self) -> Self {
        math::tan(self)
    }
    #[inline(always)]
    fn atan(self) -> Self {
        math::atan(self)
    }
    #[inline(always)]
    fn atan2(self, x: Self) -> Self {
        math::atan2(self, x)
    }
    #[inline(always)]
    fn exp(self) -> Self {
        math::exp(self)
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        self.map(f64::sqrt)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        Self::from_bits(self.to_bits().map(|b| b & !math::SIGN_BIT))
    }
    #[inline(always)]
    fn powf(self, e: Self) -> Self {
        math::powf(self, e)
    }
    #[inline(always)]
    fn is_finite(self) -> M64s<N> {
        // Finite ⇔ the exponent field is not all ones.
        let exp = math::EXP_MASK;
        self.to_bits()
            .map(|b| 0u64.wrapping_sub(((b & exp) != exp) as u64))
    }
    #[inline(always)]
    fn sign(self) -> Self {
        let z = Self::zero();
        let one = Self::one();
        Self::select(self.gt(z), one, Self::select(self.lt(z), -one, z))
    }
    #[inline(always)]
    fn lt(self, o: Self) -> M64s<N> {
        self.compare(o, |a, b| a < b)
    }
    #[inline(always)]
    fn le(self, o: Self) -> M64s<N> {
        self.compare(o, |a, b| a <= b)
    }
    #[inline(always)]
    fn gt(self, o: Self) -> M64s<N> {
        self.compare(o, |a, b| a > b)
    }
    #[inline(always)]
    fn ge(self, o: Self) -> M64s<N> {
        self.compare(o, |a, b| a >= b)
    }
    #[inline(always)]
    fn eq(self, o: Self) -> M64s<N> {
        self.compare(o, |a, b| a == b)
    }
    #[inline(always)]
    fn select(cond: M64s<N>, t: Self, f: Self) -> Self {
        let (tb, fb) = (t.to_bits(), f.to_bits());
        let mut r = [0u64; N];
        for i in 0..N {
            r[i] = (cond.0[i] & tb.0[i]) | (!cond.0[i] & fb.0[i]);
        }
        Self::from_bits(M64s(r))
    }
}
