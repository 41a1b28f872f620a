//! Road: friction coefficient per wheel from its ground position (uniform,
//! split, transition, patches), side friction scales, grade and height profile.
//!
//! Kernel name: `road` (shaders/road.wgsl mirrors this file).

use crate::config::{MagicFormula, RoadKind, RoadSpec, Surface, MAX_PATCHES};
use crate::params::Params;
use crate::real::{Flag, Num, Real};

crate::model_structs! {
    /// Magic-formula coefficients of one surface (dimensionless): the
    /// longitudinal set of seed 002 Table 2 and the lateral shape (docs/model.md §4).
    pub struct SurfaceCoef<T> => SurfaceCoefGpu {
        /// Stiffness factor B (−).
        b: T,
        /// Shape factor C (−).
        c: T,
        /// Peak factor D: the peak friction coefficient μ_p at the nominal load (−).
        d: T,
        /// Curvature factor E (−).
        e: T,
        /// Lateral shape factor C_y (−).
        cy: T,
        /// Lateral curvature factor E_y (−).
        ey: T,
        /// Factor on the tire's dry cornering stiffness on this surface (−).
        ky_scale: T,
    }

    /// The road in the form the step reads.
    pub struct RoadModel<T> => RoadModelGpu {
        /// Road kind (ROAD_* on the device).
        kind: RoadKind,
        /// Uniform: [s, s]; split: [left, right]; transition: [first, then];
        /// patches: [base, base].
        surf: [SurfaceCoef<T>; 2],
        /// Patches in use (≤ MAX_PATCHES; 0 unless patches).
        n_patches: usize,
        /// Patch rectangles [x_min, x_max, y_min, y_max] (m).
        patch_rect: [[T; 4]; MAX_PATCHES],
        /// Surface inside each patch.
        patch_surf: [SurfaceCoef<T>; MAX_PATCHES],
        /// Friction scale of the left and right side (−).
        mu_scale_left: T,
        mu_scale_right: T,
        /// Split road: lateral position Y of the split line (m).
        split_y: T,
        /// Transition road: distance X where the second surface starts (m).
        transition_x: T,
        /// Height profile amplitude (m).
        wave_amplitude: T,
        /// 2π / wavelength (rad/m).
        wave_number: T,
    }
}

/// The lateral magic-formula shape of a surface and its cornering-stiffness
/// factor (docs/model.md §4, "Lateral shape per surface").
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LateralShape {
    /// Shape factor C_y (−).
    pub c: f64,
    /// Curvature factor E_y (−).
    pub e: f64,
    /// Cornering stiffness on this surface over the dry one (λ_Ky, −).
    pub ky_scale: f64,
}

/// The lateral shape of each surface: C_y = 1.3, the lateral shape factor
/// of Pacejka 2012 ch. 4 (the longitudinal curves of seed 002 Table 2, C
/// 1.9–2.3, are shapes for κ, not α), on every surface; E_y and λ_Ky are
/// chosen (no source gives them per surface) so that with the SUV tire at its
/// nominal load the lateral peak lies at 7.7° on dry, 7.0° wet, 5.3° on snow
/// and 3.6° on ice, and the force at 20° stays within 7 % of the peak
/// (docs/model.md §4).
pub fn lateral_shape(s: Surface) -> LateralShape {
    let (c, e, ky_scale) = match s {
        Surface::Dry => (1.3, -1.0, 1.0),
        Surface::Wet => (1.3, -1.0, 0.9),
        Surface::Snow => (1.3, -0.5, 0.5),
        Surface::Ice => (1.3, 0.0, 0.3),
    };
    LateralShape { c, e, ky_scale }
}

impl<T: Num> SurfaceCoef<T> {
    /// `a` in the lanes where `cond` holds, else `b` (field by field).
    #[inline(always)]
    pub fn select(cond: Flag<T>, a: &Self, b: &Self) -> Self {
        let sel = |x: T, y: T| T::select(cond, x, y);
        SurfaceCoef {
            b: sel(a.b, b.b),
            c: sel(a.c, b.c),
            d: sel(a.d, b.d),
            e: sel(a.e, b.e),
            cy: sel(a.cy, b.cy),
            ey: sel(a.ey, b.ey),
            ky_scale: sel(a.ky_scale, b.ky_scale),
        }
    }
}

impl<T: Real> SurfaceCoef<T> {
    /// The coefficients of a surface: seed 002's longitudinal set and [`lateral_shape`].
    pub fn of(s: Surface) -> Self {
        let mf: MagicFormula = s.magic_formula();
        let lat = lateral_shape(s);
        SurfaceCoef {
            b: T::from_f64(mf.b),
            c: T::from_f64(mf.c),
            d: T::from_f64(mf.d),
            e: T::from_f64(mf.e),
            cy: T::from_f64(lat.c),
            ey: T::from_f64(lat.e),
            ky_scale: T::from_f64(lat.ky_scale),
        }
    }
}

impl<T: Real> RoadModel<T> {
    pub fn new(spec: &RoadSpec, p: &Params) -> Self {
        let sc = |s: Surface| SurfaceCoef::<T>::of(s);
        let dry = sc(Surface::Dry);
        let mut patch_rect = [[T::zero(); 4]; MAX_PATCHES];
        let mut patch_surf = [dry; MAX_PATCHES];
        let (kind, surf, n_patches) = match spec {
            RoadSpec::Uniform { surface } => (RoadKind::Uniform, [sc(*surface), sc(*surface)], 0),
            RoadSpec::Split { left, right } => (RoadKind::Split, [sc(*left), sc(*right)], 0),
            RoadSpec::Transition { first, then } => {
                (RoadKind::Transition, [sc(*first), sc(*then)], 0)
            }
            RoadSpec::Patches { base, patches } => {
                for (k, pt) in patches.iter().take(MAX_PATCHES).enumerate() {
                    patch_rect[k] = [pt.x_m[0], pt.x_m[1], pt.y_m[0], pt.y_m[1]].map(T::from_f64);
                    patch_surf[k] = sc(pt.surface);
                }
                (
                    RoadKind::Patches,
                    [sc(*base), sc(*base)],
                    patches.len().min(MAX_PATCHES),
                )
            }
        };
        let r = &p.road;
        RoadModel {
            kind,
            surf,
            n_patches,
            patch_rect,
            patch_surf,
            mu_scale_left: T::from_f64(r.mu_scale_left),
            mu_scale_right: T::from_f64(r.mu_scale_right),
            split_y: T::from_f64(r.split_y_m),
            transition_x: T::from_f64(r.transition_x_m),
            wave_amplitude: T::from_f64(r.wave_amplitude_m),
            wave_number: T::from_f64(2.0 * std::f64::consts::PI / r.wave_length_m),
        }
    }
}

impl<T: Num> RoadModel<T> {
    /// Surface coefficients and friction scale at ground point (x, y), per lane.
    /// `left` says which side scale applies for non-split roads (the wheel's side).
    #[inline(always)]
    pub fn surface_at(&self, x: T, y: T, left: Flag<T>) -> (SurfaceCoef<T>, T) {
        let side_scale = |left: Flag<T>| T::select(left, self.mu_scale_left, self.mu_scale_right);
        match self.kind {
            RoadKind::Split => {
                let on_left = y.gt(self.split_y);
                (
                    SurfaceCoef::select(on_left, &self.surf[0], &self.surf[1]),
                    side_scale(on_left),
                )
            }
            RoadKind::Transition => {
                let first = x.lt(self.transition_x);
                (
                    SurfaceCoef::select(first, &self.surf[0], &self.surf[1]),
                    side_scale(left),
                )
            }
            RoadKind::Patches => {
                let mut s = self.surf[0];
                for k in (0..self.n_patches).rev() {
                    let r = self.patch_rect[k];
                    let inside = x.ge(r[0]) & x.le(r[1]) & y.ge(r[2]) & y.le(r[3]);
                    s = SurfaceCoef::select(inside, &self.patch_surf[k], &s);
                }
                (s, side_scale(left))
            }
            _ => (self.surf[0], side_scale(left)),
        }
    }

    /// Road height q (m) and its slope dq/dX at global X.
    #[inline(always)]
    pub fn height_at(&self, x: T) -> (T, T) {
        let (sin_ph, cos_ph) = (self.wave_number * x).sin_cos();
        (
            self.wave_amplitude * sin_ph,
            self.wave_amplitude * self.wave_number * cos_ph,
        )
    }
}
