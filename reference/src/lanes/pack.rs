//! Packing N scalar model structs into one struct over lanes, and reading a
//! lane back: [`Lanes`].
//!
//! A struct over `F64s<N>` holds N variants. Its `T` fields hold one value per
//! lane, its `Flag<T>` fields one flag per lane; its other fields (`bool`,
//! integers, enums, tables: the model's discrete settings and group-uniform
//! counters) are one value for the whole group. [`Lanes::fits`] says whether a
//! scalar struct has the same group-uniform values, i.e. may join the group.
//! `model_structs!` and `local_struct!` implement [`Lanes`] for every model
//! struct field by field (reference/src/layout.rs).

use super::{F32s, F64s, M32s, M64s};
use crate::accumulate::Accumulator;
use crate::real::Num;

/// A lane form `Self` of the scalar type `S`.
pub trait Lanes<S>: Sized {
    /// The lane form whose every lane is `s`.
    fn splat_from(s: &S) -> Self;
    /// Lane `l` becomes `s`. The group-uniform parts take `s`'s values, so
    /// `s` must [`fit`](Lanes::fits) (or hold the group's next values).
    fn set_lane(&mut self, l: usize, s: &S);
    /// Lane `l`, as a scalar.
    fn lane(&self, l: usize) -> S;
    /// Whether `s`'s group-uniform parts equal this group's (always true for
    /// per-lane values).
    fn fits(&self, s: &S) -> bool;
}

/// A lane number type whose structs pack from the scalar f64 oracle's:
/// its values, masks and counts each have a lane form of the scalar's.
pub trait LaneNum: Num<Mask: Lanes<bool>, Count: Lanes<u32>> + Lanes<f64> {
    /// The number of lanes.
    const LANES: usize;
}

/// The lane types of one float type as [`LaneNum`]s: values packed from f64
/// (`as $f`: f32 lanes round; read back exactly), masks from bool.
macro_rules! lane_num {
    ($F:ident, $M:ident, $f:ident, $u:ident) => {
        impl<const N: usize> LaneNum for $F<N> {
            const LANES: usize = N;
        }

        impl<const N: usize> Lanes<f64> for $F<N> {
            #[inline]
            fn splat_from(s: &f64) -> Self {
                $F::splat(*s as $f)
            }
            #[inline]
            fn set_lane(&mut self, l: usize, s: &f64) {
                self.0[l] = *s as $f;
            }
            #[inline]
            fn lane(&self, l: usize) -> f64 {
                f64::from(self.0[l])
            }
            #[inline]
            fn fits(&self, _: &f64) -> bool {
                true
            }
        }

        impl<const N: usize> Lanes<bool> for $M<N> {
            #[inline]
            fn splat_from(s: &bool) -> Self {
                $M::from_fn(|_| *s)
            }
            #[inline]
            fn set_lane(&mut self, l: usize, s: &bool) {
                self.0[l] = <$u>::MIN.wrapping_sub(<$u>::from(*s));
            }
            #[inline]
            fn lane(&self, l: usize) -> bool {
                self.0[l] != 0
            }
            #[inline]
            fn fits(&self, _: &bool) -> bool {
                true
            }
        }
    };
}

lane_num!(F64s, M64s, f64, u64);
lane_num!(F32s, M32s, f32, u32);

impl<L: Lanes<S>, S, const K: usize> Lanes<[S; K]> for [L; K] {
    fn splat_from(s: &[S; K]) -> Self {
        core::array::from_fn(|i| L::splat_from(&s[i]))
    }
    fn set_lane(&mut self, l: usize, s: &[S; K]) {
        for (d, x) in self.iter_mut().zip(s) {
            d.set_lane(l, x);
        }
    }
    fn lane(&self, l: usize) -> [S; K] {
        core::array::from_fn(|i| self[i].lane(l))
    }
    fn fits(&self, s: &[S; K]) -> bool {
        self.iter().zip(s).all(|(d, x)| d.fits(x))
    }
}

/// Types that are one value for a whole lane group: the lane form is the type
/// itself, and a scalar fits where it is equal.
macro_rules! group_uniform {
    ($($t:ty),* $(,)?) => {$(
        impl Lanes<$t> for $t {
            #[inline]
            fn splat_from(s: &$t) -> Self {
                *s
            }
            #[inline]
            fn set_lane(&mut self, _: usize, s: &$t) {
                *self = *s;
            }
            #[inline]
            fn lane(&self, _: usize) -> $t {
                *self
            }
            #[inline]
            fn fits(&self, s: &$t) -> bool {
                self == s
            }
        }
    )*};
}

group_uniform!(
    bool,
    u32,
    u64,
    usize,
    crate::config::DiffKind,
    crate::config::ManeuverKind,
    crate::config::Powertrain,
    crate::config::SpeedControl,
    crate::config::RoadKind,
    crate::maps::ComponentMaps,
    Option<&'static crate::cycle::DriveCycle>,
);

impl<L: LaneNum> Lanes<Accumulator<f64>> for Accumulator<L> {
    fn splat_from(s: &Accumulator<f64>) -> Self {
        Accumulator {
            m: Lanes::splat_from(&s.m),
            comp: Lanes::splat_from(&s.comp),
            weight: Lanes::splat_from(&s.weight),
            peak_beta_backward: Lanes::splat_from(&s.peak_beta_backward),
            tan_spin: Lanes::splat_from(&s.tan_spin),
        }
    }
    fn set_lane(&mut self, l: usize, s: &Accumulator<f64>) {
        self.m.set_lane(l, &s.m);
        self.comp.set_lane(l, &s.comp);
        self.weight.set_lane(l, &s.weight);
        self.peak_beta_backward.set_lane(l, &s.peak_beta_backward);
        self.tan_spin.set_lane(l, &s.tan_spin);
    }
    fn lane(&self, l: usize) -> Accumulator<f64> {
        Accumulator {
            m: Lanes::lane(&self.m, l),
            comp: Lanes::lane(&self.comp, l),
            weight: Lanes::lane(&self.weight, l),
            peak_beta_backward: Lanes::lane(&self.peak_beta_backward, l),
            tan_spin: Lanes::lane(&self.tan_spin, l),
        }
    }
    fn fits(&self, _: &Accumulator<f64>) -> bool {
        true
    }
}

/// The lane form of N scalars, lane `l` from `items[l]`.
pub fn pack<L: Lanes<S>, S>(items: &[&S]) -> L {
    let mut r = L::splat_from(items[0]);
    for (l, s) in items.iter().enumerate().skip(1) {
        r.set_lane(l, s);
    }
    r
}
