//! Road: friction coefficient per wheel from its ground position (uniform,
//! split, transition, patches), side friction scales, grade and height
//! profile (a sine under both sides plus a seeded ISO 8608 roughness of its
//! own under each side).
//!
//! Kernel name: `road` (shaders/road.wgsl mirrors this file).

use crate::config::{MagicFormula, RoadKind, RoadSpec, Surface, MAX_PATCHES};
use crate::params::Params;
use crate::real::{Flag, Num, Real};

/// Roughness bands per side: one octave each from [`ROUGH_LOWEST_CPM`] up.
pub const ROUGH_BANDS: usize = 8;
/// Lowest spatial frequency of the roughness (cycles/m): ISO 8608's 0.011;
/// eight octaves reach 2.82, the top of its range.
pub const ROUGH_LOWEST_CPM: f64 = 0.011;
/// ISO 8608's reference spatial frequency n₀ (cycles/m).
pub const ROUGH_REFERENCE_CPM: f64 = 0.1;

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
        /// Whether the roughness is on (`road.roughness_m3` > 0).
        rough: bool,
        /// Roughness of the left (0) and right (1) side, one sinusoid per
        /// octave band: amplitude (m), wave number (rad/m), phase (rad).
        rough_amplitude: [[T; ROUGH_BANDS]; 2],
        rough_wave_number: [[T; ROUGH_BANDS]; 2],
        rough_phase: [[T; ROUGH_BANDS]; 2],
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
        let bands = [0, 1].map(|side| roughness_bands(r.roughness_m3, r.profile_seed, side));
        let band = |f: fn(&RoughBand) -> f64| bands.map(|b| b.map(|x| T::from_f64(f(&x))));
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
            rough: r.roughness_m3 > 0.0,
            rough_amplitude: band(|b| b.amplitude_m),
            rough_wave_number: band(|b| b.wave_number_radpm),
            rough_phase: band(|b| b.phase_rad),
        }
    }
}

/// One sinusoid of a side's roughness: amplitude (m), wave number (rad/m)
/// and phase (rad).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RoughBand {
    pub amplitude_m: f64,
    pub wave_number_radpm: f64,
    pub phase_rad: f64,
}

/// The roughness of one side (0 left, 1 right) of a road of ISO 8608
/// displacement PSD G_d(n) = G_d(n₀) (n/n₀)⁻² (`roughness` = G_d(n₀), m³),
/// drawn from `seed`: in octave band k, [n_k, 2 n_k] with n_k = 0.011·2ᵏ
/// cycles/m, one sinusoid whose variance A²/2 is the band's power
/// ∫ G_d dn = G_d(n₀) n₀² (1/n_k − 1/(2 n_k)), at a spatial frequency drawn
/// with density ∝ G_d in the band (n = n_k/(1 − u/2), u uniform), so that the
/// expected spectrum over seeds is G_d itself, and a phase drawn uniform in
/// [0, 2π). Each side and band has its own draws (docs/model.md §2, "Road
/// profile"), so the two sides are independent and their frequencies differ.
pub fn roughness_bands(roughness: f64, seed: f64, side: usize) -> [RoughBand; ROUGH_BANDS] {
    let tau = 2.0 * std::f64::consts::PI;
    core::array::from_fn(|k| {
        let draw = |what: u64| {
            let key = seed.to_bits() ^ mix64(((side as u64) << 16) | ((k as u64) << 4) | what);
            (mix64(key) >> 11) as f64 / (1u64 << 53) as f64
        };
        let n_low = ROUGH_LOWEST_CPM * (1u64 << k) as f64;
        let power = roughness * ROUGH_REFERENCE_CPM.powi(2) * (1.0 / n_low - 0.5 / n_low);
        RoughBand {
            amplitude_m: (2.0 * power).sqrt(),
            wave_number_radpm: tau * n_low / (1.0 - 0.5 * draw(1)),
            phase_rad: tau * draw(2),
        }
    })
}

/// SplitMix64's output function (Steele, Lea and Flood, OOPSLA 2014): a
/// bijective 64-bit mix, here the road's draws from its seed.
fn mix64(x: u64) -> u64 {
    let mut z = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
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

    /// Road height q (m) and its slope dq/dX at global X under the wheels
    /// of `side` (0 left, 1 right): the sine, plus that side's roughness.
    #[inline(always)]
    pub fn height_at(&self, x: T, side: usize) -> (T, T) {
        let (sin_ph, cos_ph) = (self.wave_number * x).sin_cos();
        let mut q = self.wave_amplitude * sin_ph;
        let mut dq = self.wave_amplitude * self.wave_number * cos_ph;
        if self.rough {
            for k in 0..ROUGH_BANDS {
                let (a, n) = (
                    self.rough_amplitude[side][k],
                    self.rough_wave_number[side][k],
                );
                let (sin_b, cos_b) = (n * x + self.rough_phase[side][k]).sin_cos();
                q += a * sin_b;
                dq += a * n * cos_b;
            }
        }
        (q, dq)
    }
}
