//! Arithmetic per variant-step, counted on the model itself.
//!
//! [`Counted`] is an `f32` that counts every operation the model performs on
//! it. Running the reference's generic step over it (one source for f64, f32
//! and this type) gives the f32 operations of one variant-step in the
//! reference's equations and order, which `shaders/` mirrors line for line:
//! the basis of the "fraction of FP32 peak" figure of `gpu_throughput`.
//! Constants (`from_f64`) and conversions are free, as on the device where
//! they are literals. What is not counted: integer and boolean work (loop
//! counters, flags, `select` on booleans), loads and stores, and the device's
//! own additions (Kahan compensation of the metrics and the body state, the
//! cycle's binary search, its polynomial `atan`, counted here as one call),
//! so the count is a lower bound on the shader's instructions.

// The operator impls bump a counter (`+= 1.0`) besides doing their operation.
#![allow(clippy::suspicious_arithmetic_impl)]

use std::cell::Cell;
use std::cmp::Ordering;
use std::ops::{Add, AddAssign, Div, Mul, MulAssign, Neg, Sub, SubAssign};

use diffsweep::reference::{Num, Real};

/// Operation counts by kind (f64: exact for any count a run reaches, and
/// the same type holds the counts per step).
#[derive(Clone, Copy, Debug, Default)]
pub struct Ops {
    /// Additions and subtractions.
    pub add: f64,
    pub mul: f64,
    pub div: f64,
    pub sqrt: f64,
    /// sin, cos, tan.
    pub trig: f64,
    /// atan, atan2.
    pub atan: f64,
    /// exp and powf.
    pub exp: f64,
    /// Comparisons, min/max/clamp, abs, sign, negation, finiteness tests.
    pub cmp: f64,
}

impl Ops {
    /// The counts divided by `n` (steps).
    pub fn per(&self, n: u64) -> Ops {
        let d = n.max(1) as f64;
        Ops {
            add: self.add / d,
            mul: self.mul / d,
            div: self.div / d,
            sqrt: self.sqrt / d,
            trig: self.trig / d,
            atan: self.atan / d,
            exp: self.exp / d,
            cmp: self.cmp / d,
        }
    }

    /// Floating-point operations in the usual sense: add, sub, mul, div, one
    /// each (a fused multiply-add would count as two, as in a peak figure).
    pub fn flops(&self) -> f64 {
        self.add + self.mul + self.div
    }

    /// Transcendental calls (sqrt, trig, atan, exp/pow): special-function
    /// units or polynomial expansions on a GPU.
    pub fn transcendental(&self) -> f64 {
        self.sqrt + self.trig + self.atan + self.exp
    }
}

thread_local! {
    static OPS: Cell<Ops> = Cell::new(Ops::default());
}

#[inline(always)]
fn bump(f: impl FnOnce(&mut Ops)) {
    OPS.with(|c| {
        let mut o = c.get();
        f(&mut o);
        c.set(o);
    });
}

/// Reset this thread's counters.
pub fn reset() {
    OPS.with(|c| c.set(Ops::default()));
}

/// This thread's counters.
pub fn counts() -> Ops {
    OPS.with(|c| c.get())
}

/// An f32 that counts the operations done on it (this thread's counters).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Counted(pub f32);

impl PartialOrd for Counted {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        bump(|c| c.cmp += 1.0);
        self.0.partial_cmp(&o.0)
    }
}

macro_rules! binop {
    ($tr:ident, $f:ident, $atr:ident, $af:ident, $op:tt, $field:ident) => {
        impl $tr for Counted {
            type Output = Counted;
            #[inline(always)]
            fn $f(self, o: Counted) -> Counted {
                bump(|c| c.$field += 1.0);
                Counted(self.0 $op o.0)
            }
        }
        impl $atr for Counted {
            #[inline(always)]
            fn $af(&mut self, o: Counted) {
                *self = *self $op o;
            }
        }
    };
}

binop!(Add, add, AddAssign, add_assign, +, add);
binop!(Sub, sub, SubAssign, sub_assign, -, add);
binop!(Mul, mul, MulAssign, mul_assign, *, mul);

impl Div for Counted {
    type Output = Counted;
    #[inline(always)]
    fn div(self, o: Counted) -> Counted {
        bump(|c| c.div += 1.0);
        Counted(self.0 / o.0)
    }
}

impl Neg for Counted {
    type Output = Counted;
    #[inline(always)]
    fn neg(self) -> Counted {
        bump(|c| c.cmp += 1.0);
        Counted(-self.0)
    }
}

/// `Num` methods that count into `field` and call f32's method of the same
/// name (one argument, or two for `counted_fns2`).
macro_rules! counted_fns {
    ($($f:ident => $field:ident),* $(,)?) => {
        $(fn $f(self) -> Self {
            bump(|c| c.$field += 1.0);
            Counted(self.0.$f())
        })*
    };
}
macro_rules! counted_fns2 {
    ($($f:ident => $field:ident),* $(,)?) => {
        $(fn $f(self, x: Self) -> Self {
            bump(|c| c.$field += 1.0);
            Counted(self.0.$f(x.0))
        })*
    };
}

/// `Num` comparisons through the counting `PartialOrd` (one `cmp` each, as
/// the operators count).
macro_rules! counted_cmps {
    ($($f:ident => $op:tt),* $(,)?) => {
        $(fn $f(self, o: Self) -> bool {
            self $op o
        })*
    };
}

impl Num for Counted {
    type Mask = bool;
    diffsweep::reference::scalar_lane_items!(Counted);
    fn from_f64(x: f64) -> Self {
        Counted(x as f32)
    }
    counted_cmps! { lt => <, le => <=, gt => >, ge => >=, eq => == }
    fn select(cond: bool, t: Self, f: Self) -> Self {
        if cond {
            t
        } else {
            f
        }
    }
    counted_fns! {
        sin => trig, cos => trig, tan => trig, atan => atan, exp => exp, sqrt => sqrt,
        abs => cmp,
    }
    counted_fns2! { atan2 => atan, powf => exp }
    fn is_finite(self) -> bool {
        bump(|c| c.cmp += 1.0);
        self.0.is_finite()
    }
    fn sign(self) -> Self {
        bump(|c| c.cmp += 1.0);
        Counted(if self.0 > 0.0 {
            1.0
        } else if self.0 < 0.0 {
            -1.0
        } else {
            0.0
        })
    }
}

impl Real for Counted {
    fn to_f64(self) -> f64 {
        self.0 as f64
    }
}
