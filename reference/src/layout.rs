//! Each model struct is declared once, here or in its module, with
//! [`model_structs!`]; from that one declaration follow
//! - the documented CPU struct, generic over the number type `T: Real`;
//! - its `#[repr(C)]` Pod twin for the device (`gpu::NameGpu`, all `f32`
//!   and `u32`), uploaded byte for byte;
//! - the description of the twin's members ([`StructInfo`]: name, WGSL type,
//!   offset, size, doc), from which the host writes the WGSL declaration;
//! - the conversion `Name<f32>::to_gpu()`.
//!
//! [`local_struct!`] declares what a step computes (`StepOut` and its parts):
//! the CPU struct and the description of a WGSL struct of private memory
//! (never uploaded, so it keeps `bool` members and has no Pod twin).
//!
//! Field kinds, by their CPU type (see [`Lower`]): `T` and arrays of it (→
//! `f32`), flags `bool` (→ `u32` 0/1), codes (a vocabulary enum → its
//! position in its `ALL` table, [`Code`]), counts `u32` and `usize` (→
//! `u32`), nested model structs and arrays of them. Fields that only the CPU
//! reads go in the struct's `cpu { … }` part; fields that only the device
//! carries (step counters, Kahan compensations, per-chunk offsets) go in its
//! `gpu { … }` part, start zeroed and are set by the host or the shaders.
//!
//! The reference has no GPU dependency: this is plain data and text (the
//! Pod derive comes from `bytemuck`, a small crate without dependencies).

pub use bytemuck;

use crate::config::{DiffKind, ManeuverKind, Powertrain, RoadKind, SpeedControl};
use crate::metrics::{Finish, NanRule, Reduction};

/// One member of a struct shared with the shaders, as the Rust compiler laid
/// it out (offset and size are 0 for the structs of private memory).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Member {
    pub name: &'static str,
    /// WGSL type text.
    pub wgsl: String,
    pub offset: usize,
    pub size: usize,
    pub doc: &'static str,
}

/// A struct of the shaders: its name and doc, its size and alignment (0 for
/// the structs of private memory) and its members.
#[derive(Clone, Debug)]
pub struct StructInfo {
    pub name: &'static str,
    pub doc: &'static str,
    pub size: usize,
    pub align: usize,
    pub members: Vec<Member>,
}

/// A type with a WGSL spelling of the same size and alignment (`bool` only
/// in the structs of private memory).
pub trait Wgsl {
    /// The type as written in WGSL.
    fn wgsl() -> String;
}

impl Wgsl for f32 {
    fn wgsl() -> String {
        "f32".into()
    }
}

impl Wgsl for u32 {
    fn wgsl() -> String {
        "u32".into()
    }
}

impl Wgsl for bool {
    fn wgsl() -> String {
        "bool".into()
    }
}

impl<A: Wgsl, const N: usize> Wgsl for [A; N] {
    fn wgsl() -> String {
        format!("array<{}, {}>", A::wgsl(), N)
    }
}

/// How a field of a model at `f32` is written for the device.
pub trait Lower {
    /// The device's type (Pod).
    type Gpu: Copy + bytemuck::Pod;
    fn lower(&self) -> Self::Gpu;
}

impl Lower for f32 {
    type Gpu = f32;
    fn lower(&self) -> f32 {
        *self
    }
}

impl Lower for u32 {
    type Gpu = u32;
    fn lower(&self) -> u32 {
        *self
    }
}

/// A flag: 1 for true, 0 for false.
impl Lower for bool {
    type Gpu = u32;
    fn lower(&self) -> u32 {
        u32::from(*self)
    }
}

/// A count (e.g. patches in use): bounded by a table length, so it fits.
impl Lower for usize {
    type Gpu = u32;
    fn lower(&self) -> u32 {
        u32::try_from(*self).expect("a count of the model fits a u32")
    }
}

impl<A: Lower, const N: usize> Lower for [A; N]
where
    [A::Gpu; N]: bytemuck::Pod,
{
    type Gpu = [A::Gpu; N];
    fn lower(&self) -> Self::Gpu {
        core::array::from_fn(|i| self[i].lower())
    }
}

/// A vocabulary enum read by the shaders as its position in `ALL`; the WGSL
/// constants `PREFIX_NAME` follow from the same table ([`code_constants`]).
pub trait Code: Copy + PartialEq + 'static {
    /// Every variant with its name and description (the vocabulary's `ALL`).
    fn all() -> &'static [(Self, &'static str, &'static str)];
    /// Prefix of the WGSL constants (`COUPLING`, `ROAD`, …).
    const PREFIX: &'static str;
    /// Position in [`Code::all`].
    fn code(self) -> u32 {
        Self::all()
            .iter()
            .position(|(v, _, _)| *v == self)
            .expect("every variant is in its ALL table") as u32
    }
}

macro_rules! codes {
    ($($ty:ident => $prefix:literal),* $(,)?) => {
        $(
            impl Code for $ty {
                fn all() -> &'static [(Self, &'static str, &'static str)] {
                    $ty::ALL
                }
                const PREFIX: &'static str = $prefix;
            }
            impl Lower for $ty {
                type Gpu = u32;
                fn lower(&self) -> u32 {
                    self.code()
                }
            }
        )*
    };
}

codes! {
    DiffKind => "COUPLING",
    RoadKind => "ROAD",
    ManeuverKind => "MANEUVER",
    SpeedControl => "SPEED_CONTROL",
    Powertrain => "POWERTRAIN",
    Reduction => "REDUCTION",
    Finish => "FINISH",
    NanRule => "NAN_RULE",
}

/// The WGSL constants of a code: `PREFIX_NAME` (the name in capitals) = its
/// position, as (name, WGSL type, value text).
pub fn code_constants<C: Code>() -> Vec<(String, &'static str, String)> {
    C::all()
        .iter()
        .enumerate()
        .map(|(i, (_, name, _))| {
            (
                format!("{}_{}", C::PREFIX, name.to_uppercase()),
                "u32",
                format!("{i}u"),
            )
        })
        .collect()
}

/// Declare the model structs of one module of this crate (invoke it once per
/// module: the Pod twins live in its `gpu` submodule, which sees the module's
/// items and reads `T` as `f32`).
///
/// ```ignore
/// model_structs! {
///     /// Doc of the struct.
///     pub struct Name<T> => NameGpu {
///         /// Doc with the unit (m).
///         field: [T; 4],
///     }
///     cpu { /// Only the CPU reads it.
///           cpu_field: Option<&'static X>, }
///     gpu { /// Only the device carries it (starts 0).
///           gpu_field: u32, }
/// }
/// ```
#[macro_export]
macro_rules! model_structs {
    ($(
        $(#[doc = $sdoc:literal])*
        pub struct $name:ident<T> => $gpu:ident {
            $( $(#[doc = $fdoc:literal])* $field:ident : $ty:ty, )*
        }
        $( cpu { $( $(#[doc = $cdoc:literal])* $cfield:ident : $cty:ty, )* } )?
        $( gpu { $( $(#[doc = $gdoc:literal])* $gfield:ident : $gty:ty, )* } )?
    )*) => {
        $(
            $(#[doc = $sdoc])*
            #[derive(Clone, Copy, Debug)]
            pub struct $name<T: $crate::real::Num> {
                $( $(#[doc = $fdoc])* pub $field: $ty, )*
                $($( $(#[doc = $cdoc])* pub $cfield: $cty, )*)?
            }

            impl $name<f32> {
                /// The device's copy (the `gpu { … }` fields zeroed).
                pub fn to_gpu(&self) -> gpu::$gpu {
                    gpu::$gpu {
                        $( $field: $crate::layout::Lower::lower(&self.$field), )*
                        $($( $gfield: $crate::layout::bytemuck::Zeroable::zeroed(), )*)?
                    }
                }
            }

            impl<L: $crate::lanes::pack::LaneNum> $crate::lanes::pack::Lanes<$name<f64>> for $name<L> {
                fn splat_from(s: &$name<f64>) -> Self {
                    $name {
                        $( $field: $crate::lanes::pack::Lanes::splat_from(&s.$field), )*
                        $($( $cfield: $crate::lanes::pack::Lanes::splat_from(&s.$cfield), )*)?
                    }
                }
                fn set_lane(&mut self, l: usize, s: &$name<f64>) {
                    $( self.$field.set_lane(l, &s.$field); )*
                    $($( self.$cfield.set_lane(l, &s.$cfield); )*)?
                }
                fn lane(&self, l: usize) -> $name<f64> {
                    $name {
                        $( $field: $crate::lanes::pack::Lanes::lane(&self.$field, l), )*
                        $($( $cfield: $crate::lanes::pack::Lanes::lane(&self.$cfield, l), )*)?
                    }
                }
                fn fits(&self, s: &$name<f64>) -> bool {
                    true $( && self.$field.fits(&s.$field) )* $($( && self.$cfield.fits(&s.$cfield) )*)?
                }
            }

            impl $crate::layout::Lower for $name<f32> {
                type Gpu = gpu::$gpu;
                fn lower(&self) -> gpu::$gpu {
                    self.to_gpu()
                }
            }

            impl $crate::layout::Wgsl for gpu::$gpu {
                fn wgsl() -> String {
                    stringify!($name).into()
                }
            }

            impl gpu::$gpu {
                /// The members as the Rust compiler laid them out.
                pub fn info() -> $crate::layout::StructInfo {
                    $crate::layout::StructInfo {
                        name: stringify!($name),
                        doc: concat!($($sdoc, "\n"),*),
                        size: core::mem::size_of::<Self>(),
                        align: core::mem::align_of::<Self>(),
                        members: vec![
                            $( $crate::layout::gpu_member!(gpu::$gpu, $field, concat!($($fdoc, "\n"),*)), )*
                            $($( $crate::layout::gpu_member!(gpu::$gpu, $gfield, concat!($($gdoc, "\n"),*)), )*)?
                        ],
                    }
                }
            }
        )*

        /// The `#[repr(C)]` Pod twins of this module's model structs.
        pub mod gpu {
            #![allow(unused_imports)]
            use super::*;
            /// The device's number type.
            type T = f32;
            $(
                #[doc = concat!("The device's `", stringify!($name), "` (see [`super::", stringify!($name), "`]).")]
                #[repr(C)]
                #[derive(Clone, Copy, Debug, PartialEq, $crate::layout::bytemuck::Pod, $crate::layout::bytemuck::Zeroable)]
                #[bytemuck(crate = "crate::layout::bytemuck")]
                pub struct $gpu {
                    $( $(#[doc = $fdoc])* pub $field: <$ty as $crate::layout::Lower>::Gpu, )*
                    $($( $(#[doc = $gdoc])* pub $gfield: $gty, )*)?
                }
            )*
        }
    };
}

/// Declare a struct of what a step computes: the CPU struct and the
/// description of its WGSL twin in private memory (`Name::<f32>::info()`).
#[macro_export]
macro_rules! local_struct {
    (
        $(#[doc = $sdoc:literal])*
        pub struct $name:ident<T> {
            $( $(#[doc = $fdoc:literal])* $field:ident : $ty:ty, )*
        }
        $( cpu { $( $(#[doc = $cdoc:literal])* $cfield:ident : $cty:ty, )* } )?
    ) => {
        $(#[doc = $sdoc])*
        #[derive(Clone, Copy, Debug, Default)]
        pub struct $name<T: $crate::real::Num> {
            $( $(#[doc = $fdoc])* pub $field: $ty, )*
            $($( $(#[doc = $cdoc])* pub $cfield: $cty, )*)?
        }

        impl $crate::layout::Wgsl for $name<f32> {
            fn wgsl() -> String {
                stringify!($name).into()
            }
        }

        impl<L: $crate::lanes::pack::LaneNum> $crate::lanes::pack::Lanes<$name<f64>> for $name<L> {
            fn splat_from(s: &$name<f64>) -> Self {
                $name {
                    $( $field: $crate::lanes::pack::Lanes::splat_from(&s.$field), )*
                    $($( $cfield: $crate::lanes::pack::Lanes::splat_from(&s.$cfield), )*)?
                }
            }
            fn set_lane(&mut self, l: usize, s: &$name<f64>) {
                $( self.$field.set_lane(l, &s.$field); )*
                $($( self.$cfield.set_lane(l, &s.$cfield); )*)?
            }
            fn lane(&self, l: usize) -> $name<f64> {
                $name {
                    $( $field: $crate::lanes::pack::Lanes::lane(&self.$field, l), )*
                    $($( $cfield: $crate::lanes::pack::Lanes::lane(&self.$cfield, l), )*)?
                }
            }
            fn fits(&self, s: &$name<f64>) -> bool {
                true $( && self.$field.fits(&s.$field) )* $($( && self.$cfield.fits(&s.$cfield) )*)?
            }
        }

        impl $name<f32> {
            /// The members of the WGSL struct (offsets do not apply).
            pub fn info() -> $crate::layout::StructInfo {
                type T = f32;
                $crate::layout::StructInfo {
                    name: stringify!($name),
                    doc: concat!($($sdoc, "\n"),*),
                    size: 0,
                    align: 0,
                    members: vec![ $( $crate::layout::Member {
                        name: stringify!($field),
                        wgsl: <$ty as $crate::layout::Wgsl>::wgsl(),
                        offset: 0,
                        size: 0,
                        doc: concat!($($fdoc, "\n"),*),
                    }, )* ],
                }
            }
        }
    };
}

/// One member of a Pod twin (used by [`model_structs!`]).
#[doc(hidden)]
#[macro_export]
macro_rules! __gpu_member {
    ($s:ty, $field:ident, $doc:expr) => {
        $crate::layout::Member {
            name: stringify!($field),
            wgsl: {
                fn wgsl_of<F: $crate::layout::Wgsl>(_: fn(&$s) -> &F) -> String {
                    F::wgsl()
                }
                wgsl_of(|s: &$s| &s.$field)
            },
            offset: core::mem::offset_of!($s, $field),
            size: {
                fn size_of_member<F>(_: fn(&$s) -> &F) -> usize {
                    core::mem::size_of::<F>()
                }
                size_of_member(|s: &$s| &s.$field)
            },
            doc: $doc,
        }
    };
}

#[doc(inline)]
pub use crate::__gpu_member as gpu_member;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::driveline::CouplingModel;

    #[test]
    fn codes_are_positions_in_all() {
        for (i, (k, _, _)) in DiffKind::ALL.iter().enumerate() {
            assert_eq!(k.lower(), i as u32);
        }
        assert_eq!(DiffKind::ClutchLsd.code(), 4);
        let names: Vec<String> = code_constants::<RoadKind>()
            .into_iter()
            .map(|c| c.0)
            .collect();
        assert_eq!(
            names,
            [
                "ROAD_UNIFORM",
                "ROAD_SPLIT",
                "ROAD_TRANSITION",
                "ROAD_PATCHES"
            ]
        );
    }

    #[test]
    fn to_gpu_lowers_every_kind_and_skips_cpu_fields() {
        let c = CouplingModel::<f32> {
            kind: DiffKind::Viscous,
            g: [1.0, -1.0, 0.0, 0.0],
            visc_c: 2.5,
            visc_n: 0.5,
            bias_ka: 0.1,
            bias_kb: 0.2,
            preload: 3.0,
            ramp: 0.4,
            active_gain: 5.0,
            active_lag: 0.05,
            active_max: 600.0,
            u: 1.0,
            tbr: 2.0,
        };
        let g = c.to_gpu();
        assert_eq!(g.kind, 2);
        assert_eq!(g.g, c.g);
        assert_eq!((g.visc_c, g.active_max), (2.5, 600.0));
        let info = crate::driveline::gpu::CouplingModelGpu::info();
        assert_eq!(info.name, "CouplingModel");
        assert_eq!(info.members.len(), 11, "u and tbr stay on the CPU");
        assert_eq!(info.members[1].wgsl, "array<f32, 4>");
        assert_eq!(info.size, 4 * (1 + 4 + 9));
        assert!(true.lower() == 1 && false.lower() == 0);
    }
}
