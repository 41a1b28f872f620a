//! Tire forces: seed 002's simplified magic formula (eq. (11)) or the UAB
//! exponential slip law (30), combined by the friction ellipse; per axle, a
//! cornering stiffness and a peak friction that depend on load and surface
//! and a lateral relaxation length (Pacejka 2012 ch. 4 and 7).
//!
//! Kernel name: `tire_forces` (shaders/tire_forces.wgsl mirrors this file).

use crate::lanes::F64s;
use crate::params::TireAxle;
use crate::real::{Mask, Num};
use crate::road::SurfaceCoef;

crate::model_structs! {
    /// The tire-force law of one axle's tires, derived from its `tire.front.*`
    /// or `tire.rear.*` set (docs/model.md §4).
    pub struct TireAxleModel<T> => TireAxleModelGpu {
        /// c₁ F_z0: the largest cornering stiffness over loads, on dry road (N/rad).
        ky_peak: T,
        /// 1/(c₂ F_z0): K_y = ky_peak sin(2 atan(F_z ky_load_inv)) (1/N).
        ky_load_inv: T,
        /// 1/F_z0, for dfz = F_z/F_z0 − 1 (1/N).
        fz0_inv: T,
        /// p_D2 in μ = D (1 + p_D2 dfz) (−).
        mu_load: T,
        /// 1/σ, the inverse relaxation length (1/m; 1e9 for σ = 0, no lag).
        relax_rate: T,
        /// Shape A of the exponential law (−).
        exp_shape: T,
    }
}

/// Smallest peak friction as a share of the surface's D under load sensitivity (−).
pub const MU_LOAD_FLOOR: f64 = 0.05;

/// Bound of the relaxation exponent dt·v/σ (−): e^−60 is 0 beside 1 in f32 and f64.
pub const RELAX_EXP_LIMIT: f64 = 60.0;

/// Inverse relaxation length standing for σ = 0 (1/m): every step's exponent
/// reaches [`RELAX_EXP_LIMIT`], so the lagged slip angle is the kinematic one.
pub const NO_LAG_RELAX_RATE: f64 = 1e9;

impl<T: Num> TireAxleModel<T> {
    /// The law of one axle's parameter set.
    pub fn new(a: &TireAxle) -> Self {
        let fz0 = a.nominal_load_n;
        let c2 = a.cornering_stiffness_load_ratio;
        // K_y(F_z0) = c₁ F_z0 sin(2 atan(1/c₂)) is the parameter.
        let ky_peak = a.cornering_stiffness_n_per_rad / (2.0 * (1.0 / c2).atan()).sin();
        let t = |x: f64| T::from_f64(x);
        TireAxleModel {
            ky_peak: t(ky_peak),
            ky_load_inv: t(1.0 / (c2 * fz0)),
            fz0_inv: t(1.0 / fz0),
            mu_load: t(a.friction_load_sensitivity),
            relax_rate: t(if a.relaxation_length_m > 0.0 {
                1.0 / a.relaxation_length_m
            } else {
                NO_LAG_RELAX_RATE
            }),
            exp_shape: t(a.exp_slip_shape),
        }
    }
}

/// Cornering stiffness of one tire at load F_z on a surface (N/rad):
/// K_y = λ_Ky c₁ F_z0 sin(2 atan(F_z/(c₂ F_z0))): the Magic Formula's form
/// without camber (Pacejka 2012 ch. 4, p_Ky1 = c₁, p_Ky2 = c₂), evaluated as
/// sin(2 atan x) = 2x/(1 + x²) (no transcendental function).
#[inline(always)]
pub fn cornering_stiffness<T: Num>(a: &TireAxleModel<T>, sc: &SurfaceCoef<T>, fz: T) -> T {
    let x = fz * a.ky_load_inv;
    sc.ky_scale * a.ky_peak * (x + x) / (T::one() + x * x)
}

/// Peak friction coefficient at load F_z: μ = D s (1 + p_D2 dfz), dfz =
/// (F_z − F_z0)/F_z0, floored at [`MU_LOAD_FLOOR`] D s (the Magic Formula's
/// μ_x, μ_y of Pacejka 2012 ch. 4 with one p_D2 for both directions); `scale`
/// is the road's side scale.
#[inline(always)]
pub fn peak_friction<T: Num>(a: &TireAxleModel<T>, sc: &SurfaceCoef<T>, scale: T, fz: T) -> T {
    let dfz = fz * a.fz0_inv - T::one();
    let factor = (T::one() + a.mu_load * dfz).max(T::from_f64(MU_LOAD_FLOOR));
    sc.d * scale * factor
}

/// The pure-slip inputs of one tire of an axle on a surface at load F_z
/// (what the step's `tires` stage evaluates, and a steady-state solver can
/// call with the same law).
#[inline(always)]
pub fn tire_input<T: Num>(
    a: &TireAxleModel<T>,
    sc: &SurfaceCoef<T>,
    scale: T,
    fz: T,
    kappa: T,
    alpha: T,
) -> TireIn<T> {
    TireIn {
        kappa,
        alpha,
        fz,
        mu: peak_friction(a, sc, scale, fz),
        b: sc.b,
        c: sc.c,
        e: sc.e,
        cy: sc.cy,
        ey: sc.ey,
        c_alpha: cornering_stiffness(a, sc, fz),
        exp_shape: a.exp_shape,
    }
}

/// The slip angle the tire feels after one step of its lateral relaxation
/// (Pacejka 2012 ch. 7, σ dα'/dt + |v| α' = |v| α): the exact solution over
/// the step for a constant kinematic α and speed, α' = α − (α − α'₀) e^(−dt v/σ),
/// so it is stable at any dt; `speed` is the slip denominator max(|v_l|, v_ε).
#[inline(always)]
pub fn relaxed_slip_angle<T: Num>(
    a: &TireAxleModel<T>,
    alpha: T,
    alpha_prev: T,
    speed: T,
    dt: T,
) -> T {
    let x = (dt * speed * a.relax_rate).min(T::from_f64(RELAX_EXP_LIMIT));
    alpha - (alpha - alpha_prev) * (-x).exp()
}

/// Magic-formula shape function y = sin(C·atan(Bx − E(Bx − atan Bx))) and its
/// derivative dy/dx; the peak factor D is applied by the caller.
#[inline(always)]
pub fn magic_formula<T: Num>(x: T, b: T, c: T, e: T) -> (T, T) {
    let bx = b * x;
    let atan_bx = bx.atan();
    let phi = bx - e * (bx - atan_bx);
    let ang = c * phi.atan();
    let y = ang.sin();
    // d phi/dx = B − E(B − B/(1 + (Bx)²))
    let one = T::one();
    let dphi = b - e * (b - b / (one + bx * bx));
    let dy = ang.cos() * c / (one + phi * phi) * dphi;
    (y, dy)
}

/// Pure-slip inputs of one tire.
#[derive(Clone, Copy, Debug, Default)]
pub struct TireIn<T> {
    /// Longitudinal slip ratio κ (−).
    pub kappa: T,
    /// Slip angle α (rad), positive gives a force to the left of the wheel.
    pub alpha: T,
    /// Normal load F_z (N), ≥ 0.
    pub fz: T,
    /// Peak friction coefficient μ_p (the surface's D times the road's friction scale).
    pub mu: T,
    /// Surface B, C, E (longitudinal).
    pub b: T,
    pub c: T,
    pub e: T,
    /// Surface C_y, E_y (lateral shape).
    pub cy: T,
    pub ey: T,
    /// Cornering stiffness K_y at this load and surface (N/rad).
    pub c_alpha: T,
    /// UAB exponential shape A (−).
    pub exp_shape: T,
}

crate::local_struct! {
    /// Combined-slip forces of one tire in the wheel frame.
    pub struct TireOut<T> {
        /// Pure-slip lateral force F_y0 before combination (N), kept so the
        /// longitudinal force can be re-evaluated at a new slip (Newton iteration).
        fy0: T,
        /// Longitudinal (circumferential) force R_x (N).
        fx: T,
        /// Lateral force R_y (N).
        fy: T,
        /// ∂F_x/∂κ at the current point, for the implicit wheel-spin update (N).
        dfx_dkappa: T,
        /// Gripping utilisation factor K = √(F_x² + F_y²)/(μ_p F_z), UAB (43) (−).
        grip: T,
    }
}

/// Minimum load used inside the lateral stiffness factor, so B_y stays finite at lift-off.
pub const FZ_FLOOR_N: f64 = 1.0;

/// Smallest friction capacity μF_z a force is divided by (N).
pub const MU_FZ_FLOOR_N: f64 = 1e-9;

/// Smallest friction coefficient inside the lateral stiffness factor (−).
pub const MU_FLOOR: f64 = 1e-6;

/// Bound of the exponent 2x in the exponential law's tanh (−): e^60 is far
/// from overflow in f32, and tanh(30) is 1 to the last bit.
pub const TANH_ARG_LIMIT: f64 = 60.0;

/// Pacejka's combined-slip coefficients r_Bx1, r_Bx2, r_By1, r_By2 (−):
/// B_xα = r_Bx1 cos(atan(r_Bx2 κ)), B_yκ = r_By1 cos(atan(r_By2 α)).
pub const R_BX1: f64 = 13.0;
pub const R_BX2: f64 = 10.0;
pub const R_BY1: f64 = 10.6;
pub const R_BY2: f64 = 7.8;

/// Pure longitudinal force F_x0(κ) and its slope ∂F_x0/∂κ (N): the magic
/// formula of seed 002 eq. (11), or the UAB exponential law (30).
#[inline(always)]
pub fn long_force<T: Num>(i: &TireIn<T>, exponential: bool) -> (T, T) {
    long_force_by_lane(i, T::Mask::splat(exponential))
}

/// [`long_force`] with the law chosen per lane (`exponential` set: the
/// exponential law). A law no lane uses is not evaluated, so on a scalar this
/// is exactly `long_force`; each law is inlined once.
#[inline(always)]
pub fn long_force_by_lane<T: Num>(i: &TireIn<T>, exponential: T::Mask) -> (T, T) {
    let z = (T::zero(), T::zero());
    let (fe, de) = if exponential.any() {
        long_force_exp(i)
    } else {
        z
    };
    let (fm, dm) = if exponential.all() {
        z
    } else {
        long_force_mf(i)
    };
    (
        T::select(exponential, fe, fm),
        T::select(exponential, de, dm),
    )
}

// The laws are functions, not closures: a closure is not always inlined, and
// one left out of line is compiled without the dispatch level's instructions.

/// F_x0 and ∂F_x0/∂κ of the UAB exponential law (30).
#[inline(always)]
fn long_force_exp<T: Num>(i: &TireIn<T>) -> (T, T) {
    let mu_fz = i.mu * i.fz;
    let ek = (-(i.exp_shape * i.kappa.abs())).exp();
    (
        mu_fz * (T::one() - ek) * i.kappa.sign(),
        mu_fz * i.exp_shape * ek,
    )
}

/// F_x0 and ∂F_x0/∂κ of the magic formula (seed 002 eq. (11)).
#[inline(always)]
fn long_force_mf<T: Num>(i: &TireIn<T>) -> (T, T) {
    let mu_fz = i.mu * i.fz;
    let (yx, dyx) = magic_formula(i.kappa, i.b, i.c, i.e);
    (mu_fz * yx, mu_fz * dyx)
}

/// Pure lateral force F_y0(α) (N), slope k_y at zero slip in both laws.
#[inline(always)]
pub fn lat_force<T: Num>(i: &TireIn<T>, exponential: bool) -> T {
    lat_force_by_lane(i, T::Mask::splat(exponential))
}

/// [`lat_force`] with the law chosen per lane (as [`long_force_by_lane`]).
#[inline(always)]
pub fn lat_force_by_lane<T: Num>(i: &TireIn<T>, exponential: T::Mask) -> T {
    let fe = if exponential.any() {
        lat_force_exp(i)
    } else {
        T::zero()
    };
    let fm = if exponential.all() {
        T::zero()
    } else {
        lat_force_mf(i)
    };
    T::select(exponential, fe, fm)
}

/// F_y0 of the exponential law's lateral part: F_y = μF_z·tanh(k_y α / (μ F_z)),
/// the linear law (20) saturated at μ F_z.
#[inline(always)]
fn lat_force_exp<T: Num>(i: &TireIn<T>) -> T {
    let mu_fz = i.mu * i.fz;
    let one = T::one();
    let cap = mu_fz.max(T::from_f64(MU_FZ_FLOOR_N));
    let x = i.c_alpha * i.alpha / cap;
    let x2 = (x + x).clamp(T::from_f64(-TANH_ARG_LIMIT), T::from_f64(TANH_ARG_LIMIT));
    mu_fz * (one - (one + one) / (x2.exp() + one))
}

/// F_y0 of the magic formula with the slope C_y·D·B_y·F_z = K_y, so
/// B_y = K_y / (C_y μ F_z).
#[inline(always)]
fn lat_force_mf<T: Num>(i: &TireIn<T>) -> T {
    let mu_fz = i.mu * i.fz;
    let fz_safe = i.fz.max(T::from_f64(FZ_FLOOR_N));
    let mu_safe = i.mu.max(T::from_f64(MU_FLOOR));
    let by = i.c_alpha / (i.cy * mu_safe * fz_safe);
    let (yy, _) = magic_formula(i.alpha, by, i.cy, i.ey);
    mu_fz * yy
}

/// Combined-slip weighting factors of Pacejka's magic formula with C = 1
/// (H. B. Pacejka, *Tyre and Vehicle Dynamics*, 2nd ed., 2006, ch. 4), where
/// cos(atan x) = 1/√(1 + x²):
/// G_xα = cos(atan(B_xα α)), B_xα = 13 cos(atan(10 κ)) weights the longitudinal
/// force; G_yκ = cos(atan(B_yκ κ)), B_yκ = 10.6 cos(atan(7.8 α)) the lateral one.
/// The coefficients are Pacejka's example-tyre values as recalled, not checked
/// against the book (docs/model.md §4).
#[inline(always)]
pub fn combined_weights<T: Num>(kappa: T, alpha: T) -> (T, T) {
    let bxa = T::from_f64(R_BX1) * inv_hyp(T::from_f64(R_BX2) * kappa);
    let byk = T::from_f64(R_BY1) * inv_hyp(T::from_f64(R_BY2) * alpha);
    (inv_hyp(bxa * alpha), inv_hyp(byk * kappa))
}

/// cos(atan x) = 1/√(1 + x²).
#[inline(always)]
fn inv_hyp<T: Num>(x: T) -> T {
    let one = T::one();
    one / (one + x * x).sqrt()
}

/// Combined-slip tire forces (kernel `tire_forces`).
#[inline(always)]
pub fn tire_forces<T: Num>(i: &TireIn<T>, exponential: bool) -> TireOut<T> {
    tire_forces_by_lane(i, T::Mask::splat(exponential))
}

/// [`tire_forces`] with the law chosen per lane (`exponential` set: the
/// exponential law); on a scalar exactly `tire_forces`.
#[inline(always)]
pub fn tire_forces_by_lane<T: Num>(i: &TireIn<T>, exponential: T::Mask) -> TireOut<T> {
    let (fx0, dfx0) = long_force_by_lane(i, exponential);
    let fy0 = lat_force_by_lane(i, exponential);
    combine(fx0, fy0, dfx0, i.mu * i.fz, i.kappa, i.alpha)
}

/// Tire forces with the magic formula of seed 002 (longitudinal and lateral).
pub fn tire_forces_mf<T: Num>(i: &TireIn<T>) -> TireOut<T> {
    tire_forces(i, false)
}

/// Tire forces with the UAB exponential slip law (30) and a linear lateral law
/// (20) saturated smoothly at μ_p F_z.
pub fn tire_forces_exp<T: Num>(i: &TireIn<T>) -> TireOut<T> {
    tire_forces(i, true)
}

/// Combined slip: Pacejka's weighting of the pure-slip forces (lateral force
/// falls with longitudinal slip and vice versa), then the friction ellipse
/// scales both so that the resultant never exceeds μ_p F_z.
#[inline(always)]
pub fn combine<T: Num>(fx0: T, fy0: T, dfx0: T, mu_fz: T, kappa: T, alpha: T) -> TireOut<T> {
    let (gx, gy) = combined_weights(kappa, alpha);
    let fxw = fx0 * gx;
    let fyw = fy0 * gy;
    let cap = mu_fz.max(T::from_f64(MU_FZ_FLOOR_N));
    let s = (fxw * fxw + fyw * fyw).sqrt() / cap;
    let scale = T::one() / s.max(T::one());
    TireOut {
        fy0,
        fx: fxw * scale,
        fy: fyw * scale,
        dfx_dkappa: dfx0 * gx * scale,
        grip: T::select(
            mu_fz.gt(T::from_f64(MU_FZ_FLOOR_N)),
            s.min(T::one()),
            T::zero(),
        ),
    }
}

/// Lane `l` of every field: the struct of N scalar ones, lane by lane.
macro_rules! gather_fields {
    ($src:expr, $ty:ident { $($f:ident),* $(,)? }) => {
        $ty { $( $f: F64s::from_fn(|l| $src[l].$f), )* }
    };
}

impl<const N: usize> TireIn<F64s<N>> {
    /// The inputs of N tires, tire `l` in lane `l`.
    #[inline(always)]
    pub fn gather(tires: &[TireIn<f64>; N]) -> Self {
        gather_fields!(
            tires,
            TireIn {
                kappa,
                alpha,
                fz,
                mu,
                b,
                c,
                e,
                cy,
                ey,
                c_alpha,
                exp_shape
            }
        )
    }
}

impl<const N: usize> TireIn<F64s<N>> {
    /// The inputs of the tire in lane `l`.
    #[inline(always)]
    pub fn lane(&self, l: usize) -> TireIn<f64> {
        TireIn {
            kappa: self.kappa.0[l],
            alpha: self.alpha.0[l],
            fz: self.fz.0[l],
            mu: self.mu.0[l],
            b: self.b.0[l],
            c: self.c.0[l],
            e: self.e.0[l],
            cy: self.cy.0[l],
            ey: self.ey.0[l],
            c_alpha: self.c_alpha.0[l],
            exp_shape: self.exp_shape.0[l],
        }
    }
}

impl<const N: usize> TireOut<F64s<N>> {
    /// The forces of the tire in lane `l`.
    #[inline(always)]
    pub fn lane(&self, l: usize) -> TireOut<f64> {
        TireOut {
            fy0: self.fy0.0[l],
            fx: self.fx.0[l],
            fy: self.fy.0[l],
            dfx_dkappa: self.dfx_dkappa.0[l],
            grip: self.grip.0[l],
        }
    }
}

impl<const N: usize> TireAxleModel<F64s<N>> {
    /// The laws of N axles, axle `l` in lane `l`.
    #[inline(always)]
    pub fn gather(models: [&TireAxleModel<f64>; N]) -> Self {
        gather_fields!(
            models,
            TireAxleModel {
                ky_peak,
                ky_load_inv,
                fz0_inv,
                mu_load,
                relax_rate,
                exp_shape
            }
        )
    }
}

/// The coefficients of N surfaces, surface `l` in lane `l`.
#[inline(always)]
pub fn gather_surfaces<const N: usize>(s: [&SurfaceCoef<f64>; N]) -> SurfaceCoef<F64s<N>> {
    gather_fields!(
        s,
        SurfaceCoef {
            b,
            c,
            d,
            e,
            cy,
            ey,
            ky_scale
        }
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn input(kappa: f64, alpha: f64) -> TireIn<f64> {
        TireIn {
            kappa,
            alpha,
            fz: 4000.0,
            mu: 1.0,
            b: 10.0,
            c: 1.9,
            e: 0.97,
            cy: 1.3,
            ey: -1.0,
            c_alpha: 90000.0,
            exp_shape: 20.0,
        }
    }

    #[test]
    fn magic_formula_derivative_matches_finite_difference() {
        for &x in &[-0.5, -0.1, 0.0, 0.03, 0.1, 0.3, 1.0] {
            let (_, d) = magic_formula(x, 10.0, 1.9, 0.97);
            let h = 1e-6;
            let fd = (magic_formula(x + h, 10.0, 1.9, 0.97).0
                - magic_formula(x - h, 10.0, 1.9, 0.97).0)
                / (2.0 * h);
            assert!((d - fd).abs() < 1e-5, "x={x}: {d} vs {fd}");
        }
    }

    #[test]
    fn lateral_slope_is_the_cornering_stiffness() {
        for f in [tire_forces_mf::<f64>, tire_forces_exp::<f64>] {
            let a = 1e-5;
            let slope = f(&input(0.0, a)).fy / a;
            assert!((slope / 90000.0 - 1.0).abs() < 1e-4, "slope {slope}");
        }
    }

    #[test]
    fn resultant_never_exceeds_friction() {
        for f in [tire_forces_mf::<f64>, tire_forces_exp::<f64>] {
            for &k in &[-1.0, -0.2, 0.0, 0.05, 0.12, 0.5, 2.0] {
                for &a in &[-0.5, -0.05, 0.0, 0.02, 0.2, 1.0] {
                    let o = f(&input(k, a));
                    let r = (o.fx * o.fx + o.fy * o.fy).sqrt();
                    assert!(r <= 4000.0 * (1.0 + 1e-12), "k={k} a={a}: {r}");
                    assert!(o.grip <= 1.0 + 1e-12);
                }
            }
        }
    }

    #[test]
    fn dry_peak_is_mu_fz() {
        let peak = (0..2000)
            .map(|i| tire_forces_mf(&input(i as f64 * 5e-4, 0.0)).fx)
            .fold(0.0, f64::max);
        assert!((peak / 4000.0 - 1.0).abs() < 1e-3, "{peak}");
    }
}
