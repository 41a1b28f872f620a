//! Driveline: traction motor envelope, the open differentials' torque split and
//! kinematics, and the implicit update of the wheel spins.
//!
//! Kernel name: `driveline` (shaders/driveline.wgsl mirrors this file).
//!
//! Structure. With massless gears, the three open differentials make the motor
//! speed a fixed linear combination of the wheel speeds, ω_m = Σ c_i ω_i, and by
//! the same coefficients (virtual work) the shaft torque reaches wheel i as
//! c_i·T_shaft. The coupled spin equations are therefore
//!
//!   (diag(J_w) + J_m c cᵀ) ω̇ = c·T_shaft − r_i F_x,i(ω)        (i = FL, FR, RL, RR)
//!
//! and they are integrated by linearised backward Euler: the tire force is
//! expanded as F_x(ω + Δω) ≈ F_x + (∂F_x/∂κ)(r/v_den) Δω, so the stiff
//! slip–spin coupling (large at launch, where the slip denominator is small) is
//! unconditionally stable at a 1 ms step.
//!
//! Differentials. Every differential is an open differential (the torque split
//! and carrier kinematics above) plus a coupling element between its two
//! outputs: none (open), a constraint (locked), a viscous coupling, or a friction
//! element with a torque capacity (torque-sensing bias, clutch-pack LSD, active
//! clutch). Coupling k acts on the speed difference of its outputs,
//! Δω_k = g_kᵀ ω, with the generalised force −g_k T_k (virtual work). Viscous
//! couplings enter the implicit system as dt·C_eff g gᵀ (a secant
//! linearisation, so the dissipated power T·Δω is never negative); friction
//! couplings and locks are solved with the end-of-step slip speeds as a small
//! box-constrained complementarity problem: each either sticks (Δω_k = 0 at the
//! end of the step, |T_k| within capacity) or slips at a capacity bound in the
//! direction of slip. A locked differential is a friction element of unbounded
//! capacity, i.e. an exact constraint. See docs/model.md §6.

mod active_set;

use crate::config::{DiffKind, Drive, Layout};
use crate::params::Params;
use crate::real::{each, Flag, Mask, Num, Real};

use active_set::stuck_rows;
pub use active_set::{active_set, finish_driveline, ActiveSet};

/// Wheel order everywhere: front-left, front-right, rear-left, rear-right.
pub const FL: usize = 0;
pub const FR: usize = 1;
pub const RL: usize = 2;
pub const RR: usize = 3;

/// Places of the three differentials, indexing [`DrivelineModel::coupling`].
pub const FRONT: usize = 0;
pub const CENTER: usize = 1;
pub const REAR: usize = 2;

/// Motor envelope: smallest speed the peak power is divided by (rad/s), and
/// the fraction of the largest speed over which the torque tapers to 0 (−).
pub const MOTOR_SPEED_FLOOR_RADPS: f64 = 1e-6;
pub const MOTOR_TAPER: f64 = 0.05;

/// Iterations of one attempt of the active-set friction solve
/// ([`finish_driveline`]).
pub const ACTIVE_SET_ITERATIONS: usize = 8;

/// A capacity standing for "unbounded" (locked), N·m.
pub const LOCKED_CAPACITY_NM: f64 = 1.0e12;

crate::model_structs! {
    /// The coupling element across the outputs of one differential.
    pub struct CouplingModel<T> => CouplingModelGpu {
        /// The differential's kind (COUPLING_* on the device; `Open`: no element).
        kind: DiffKind,
        /// Δω = gᵀ ω: speed of output a minus speed of output b (rad/s), at the
        /// differential's outputs (before the final drives for the center);
        /// g is dimensionless.
        g: [T; 4],
        /// Viscous law T = C sgn(Δω)|Δω|ⁿ: C (N·m·(s/rad)ⁿ) and n (−).
        visc_c: T,
        visc_n: T,
        /// Torque-sensing bound factors: T ∈ [−k_a|T_in|, k_b|T_in|] (−;
        /// derived from u and TBR).
        bias_ka: T,
        bias_kb: T,
        /// Clutch-pack LSD: capacity = preload (N·m) + ramp (−)·|T_in|.
        preload: T,
        ramp: T,
        /// Active clutch: commanded capacity gain·|Δω| (N·m per rad/s),
        /// first-order lag (s), limit (N·m).
        active_gain: T,
        active_lag: T,
        active_max: T,
    }
    cpu {
        /// Internal torque ratio u_d of the differential (−; for the bias bounds).
        u: T,
        /// Torque bias ratio T_high/T_low (−; torque-sensing).
        tbr: T,
    }

    /// The driveline in the form the step reads.
    pub struct DrivelineModel<T> => DrivelineModelGpu {
        /// Kinematic coefficients (−): ω_m = Σ c_i ω_i, and wheel i receives c_i·T_shaft.
        c: [T; 4],
        /// Motor inertia J_m (kg·m²).
        jm: T,
        /// Torsional stiffness (N·m/rad) and damping (N·m·s/rad) of the
        /// driveline's compliance, referred to the motor shaft: K_m = K_w/(Σc)²,
        /// β_m = β_w/(Σc)² (both 0: rigid).
        shaft_stiffness: T,
        shaft_damping: T,
        /// Gearing efficiency η_tr (−).
        eta: T,
        /// Motor envelope: peak torque (N·m), peak power (W), largest speed (rad/s).
        peak_torque: T,
        peak_power: T,
        max_speed: T,
        /// Final drives front and rear (−; for the center's input torque).
        final_front: T,
        final_rear: T,
        /// Coupling element at each place ([`FRONT`], [`CENTER`], [`REAR`]).
        coupling: [CouplingModel<T>; 3],
        /// Whether any place has a coupling element (otherwise the cheaper open solve runs).
        has_couplings: bool,
        /// Whether any coupling's capacity depends on the input torque (torque-sensing, clutch ramp).
        torque_dependent: bool,
    }
    cpu {
        /// Internal ratios u_d of the center, front and rear differentials (−).
        u_center: T,
        u_front: T,
        u_rear: T,
        /// Motor-to-center reduction (−).
        reduction: T,
    }
}

impl<T: Real> CouplingModel<T> {
    fn new(kind: DiffKind, g: [f64; 4], u: f64, p: &crate::params::DiffPlace) -> Self {
        let t = T::from_f64;
        // Output torques T_a = T_in/(1+u) − T, T_b = u T_in/(1+u) + T with
        // (T_b/u)/T_a and T_a/(T_b/u) both ≤ TBR give these bounds.
        let tbr = p.tbr;
        let bias_kb = u * (tbr - 1.0) / ((1.0 + u) * (1.0 + u * tbr));
        let bias_ka = u * (tbr - 1.0) / ((1.0 + u) * (u + tbr));
        CouplingModel {
            bias_ka: t(bias_ka),
            bias_kb: t(bias_kb),
            kind,
            g: g.map(t),
            u: t(u),
            visc_c: t(p.viscous_c),
            visc_n: t(p.viscous_n),
            tbr: t(p.tbr),
            preload: t(p.clutch_preload_nm),
            ramp: t(p.clutch_ramp),
            active_gain: t(p.active_gain_nms),
            active_lag: t(p.active_lag_s),
            active_max: t(p.active_max_nm),
        }
    }
}

impl<T: Num> CouplingModel<T> {
    /// Whether the capacity depends on the input torque (torque-sensing, clutch
    /// ramp), per lane (the ramp is a per-variant parameter).
    #[inline(always)]
    pub fn torque_dependent(&self) -> Flag<T> {
        match self.kind {
            DiffKind::Torsen => Flag::<T>::splat(true),
            DiffKind::ClutchLsd => self.ramp.gt(T::zero()),
            _ => Flag::<T>::splat(false),
        }
    }

    /// Speed difference of the outputs for wheel speeds ω (rad/s).
    #[inline(always)]
    pub fn slip_speed(&self, omega: &[T; 4]) -> T {
        self.g[0] * omega[0] + self.g[1] * omega[1] + self.g[2] * omega[2] + self.g[3] * omega[3]
    }
}

/// Speed below which the viscous law is linearised (rad/s), so C_eff stays
/// finite for exponents n < 1.
pub const VISCOUS_SPEED_FLOOR_RADPS: f64 = 0.05;

/// What the couplings allow this step.
#[derive(Clone, Copy, Debug, Default)]
pub struct CouplingBounds<T> {
    /// Friction (or lock) elements: torque bounds [lo, hi], lo ≤ 0 ≤ hi; positive
    /// T moves torque from output a to output b (it resists Δω > 0).
    pub friction: [bool; 3],
    pub lo: [T; 3],
    pub hi: [T; 3],
    /// Viscous elements: secant coefficient C_eff = T(Δω₀)/Δω₀ (N·m·s/rad).
    pub visc: [T; 3],
}

impl<T: Num> CouplingBounds<T> {
    /// Coupling `k` is a friction (or lock) element with torque bounds [lo, hi].
    #[inline(always)]
    fn set_friction(&mut self, k: usize, lo: T, hi: T) {
        self.friction[k] = true;
        self.lo[k] = lo;
        self.hi[k] = hi;
    }
}

impl<T: Num> CouplingBounds<T> {
    /// `o` in the lanes of `take`, `self` in the others (the friction flags
    /// follow the kinds, equal in both).
    #[inline(always)]
    pub fn or_where(&self, take: Flag<T>, o: &Self) -> Self {
        let pick = |a: &[T; 3], b: &[T; 3]| -> [T; 3] { each(|k| T::select(take, b[k], a[k])) };
        CouplingBounds {
            friction: self.friction,
            lo: pick(&self.lo, &o.lo),
            hi: pick(&self.hi, &o.hi),
            visc: pick(&self.visc, &o.visc),
        }
    }
}

/// Bounds and viscous coefficients of the three couplings for this step, from
/// the input torques of the previous step, the active-clutch capacities and the
/// slip speeds at the start of the step.
#[inline(always)]
pub fn coupling_bounds<T: Num>(
    d: &DrivelineModel<T>,
    omega: &[T; 4],
    t_in: &[T; 3],
    active_cap: &[T; 3],
) -> CouplingBounds<T> {
    let zero = T::zero();
    let one = T::one();
    let mut b = CouplingBounds::default();
    for k in 0..3 {
        let c = &d.coupling[k];
        let tin = t_in[k].abs();
        match c.kind {
            DiffKind::Locked => {
                let cap = T::from_f64(LOCKED_CAPACITY_NM);
                b.set_friction(k, -cap, cap);
            }
            DiffKind::Viscous => {
                let w = c
                    .slip_speed(omega)
                    .abs()
                    .max(T::from_f64(VISCOUS_SPEED_FLOOR_RADPS));
                b.visc[k] = c.visc_c * w.powf(c.visc_n - one);
            }
            DiffKind::Torsen => b.set_friction(k, -c.bias_ka * tin, c.bias_kb * tin),
            DiffKind::ClutchLsd => {
                let cap = c.preload + c.ramp * tin;
                b.set_friction(k, -cap, cap);
            }
            DiffKind::Active => {
                let cap = active_cap[k].max(zero);
                b.set_friction(k, -cap, cap);
            }
            _ => {}
        }
    }
    b
}

/// One implicit solve of the coupled wheel spins.
#[derive(Clone, Copy, Debug)]
pub struct DriveSolve<T: Num> {
    /// Δω of the four wheels.
    pub dw: [T; 4],
    /// Coupling torque at each place (friction, lock or viscous), N·m.
    pub torque: [T; 3],
    /// Slip speed of each coupling at the end of the step, rad/s.
    pub slip_end: [T; 3],
    /// Which friction couplings ended stuck (per lane).
    pub stick: [Flag<T>; 3],
}

impl<T: Num> DriveSolve<T> {
    /// `o` in the lanes of `take`, `self` in the others.
    #[inline(always)]
    pub fn or_where(&self, take: Flag<T>, o: &Self) -> Self {
        DriveSolve {
            dw: each(|i| T::select(take, o.dw[i], self.dw[i])),
            torque: each(|k| T::select(take, o.torque[k], self.torque[k])),
            slip_end: each(|k| T::select(take, o.slip_end[k], self.slip_end[k])),
            stick: each(|k| (take & o.stick[k]) | (!take & self.stick[k])),
        }
    }
}

impl<T: Num> Default for DriveSolve<T> {
    fn default() -> Self {
        let zero = T::zero();
        DriveSolve {
            dw: [zero; 4],
            torque: [zero; 3],
            slip_end: [zero; 3],
            stick: [Flag::<T>::splat(false); 3],
        }
    }
}

/// ∂Δω/∂T_shaft of a prepared update with its final stick set (for the traction
/// control): stuck couplings keep their slip speed at zero, slipping ones hold
/// their torque.
#[inline(always)]
pub fn shaft_sensitivity<T: Num>(
    d: &DrivelineModel<T>,
    dt: T,
    prep: &DrivePrep<T>,
    stick: &[Flag<T>; 3],
) -> [T; 4] {
    let zero = T::zero();
    let (x, w) = (&prep.x, &prep.w);
    let mut sens = x[1];
    if (stick[0] | stick[1] | stick[2]).any() {
        let mut rs = [zero; 3];
        for j in 0..3 {
            let g = &d.coupling[j].g;
            let r = g[0] * x[1][0] + g[1] * x[1][1] + g[2] * x[1][2] + g[3] * x[1][3];
            rs[j] = T::select(stick[j], r, zero);
        }
        let dt_s = solve3(stuck_rows(w, stick), rs);
        for k in 0..3 {
            for i in 0..4 {
                sens[i] = T::select(stick[k], sens[i] - dt * x[2 + k][i] * dt_s[k], sens[i]);
            }
        }
    }
    sens
}

impl<T: Real> DrivelineModel<T> {
    pub fn new(p: &Params, layout: &Layout) -> Self {
        let d = &p.driveline;
        let drive = layout.drive;
        // Share of the center-differential input torque reaching each axle (UAB (25)).
        // On-demand layouts drive the primary axle and couple the other through the
        // center element.
        let (front_share, rear_share) = match drive {
            Drive::Awd => (
                1.0 / (1.0 + d.center_torque_ratio),
                d.center_torque_ratio / (1.0 + d.center_torque_ratio),
            ),
            Drive::Fwd | Drive::FrontPrimary => (1.0, 0.0),
            Drive::Rwd | Drive::RearPrimary => (0.0, 1.0),
        };
        let left = |u: f64| 1.0 / (1.0 + u);
        let right = |u: f64| u / (1.0 + u);
        let gf = d.reduction_ratio * d.final_drive_front * front_share;
        let gr = d.reduction_ratio * d.final_drive_rear * rear_share;
        let c = [
            gf * left(d.front_torque_ratio),
            gf * right(d.front_torque_ratio),
            gr * left(d.rear_torque_ratio),
            gr * right(d.rear_torque_ratio),
        ];
        // Coupling directions: axle outputs are the wheels; the center's outputs
        // are the front and rear final-drive inputs, ω_o = u_final·ω_carrier.
        let uf = d.front_torque_ratio;
        let ur = d.rear_torque_ratio;
        let g_front = [1.0, -1.0, 0.0, 0.0];
        let g_rear = [0.0, 0.0, 1.0, -1.0];
        let g_center = [
            d.final_drive_front / (1.0 + uf),
            d.final_drive_front * uf / (1.0 + uf),
            -d.final_drive_rear / (1.0 + ur),
            -d.final_drive_rear * ur / (1.0 + ur),
        ];
        // The center element exists only where a center is present.
        let center_kind = match drive {
            Drive::Fwd | Drive::Rwd => DiffKind::Open,
            _ => layout.center,
        };
        let center_u = if drive == Drive::Awd {
            d.center_torque_ratio
        } else {
            1.0
        };
        let sum_c: f64 = c.iter().sum();
        let coupling: [CouplingModel<T>; 3] = [
            CouplingModel::new(layout.front, g_front, uf, &p.diff.place(FRONT)),
            CouplingModel::new(center_kind, g_center, center_u, &p.diff.place(CENTER)),
            CouplingModel::new(layout.rear, g_rear, ur, &p.diff.place(REAR)),
        ];
        DrivelineModel {
            has_couplings: coupling.iter().any(|c| c.kind != DiffKind::Open),
            torque_dependent: coupling.iter().any(|c| {
                c.kind == DiffKind::Torsen || (c.kind == DiffKind::ClutchLsd && c.ramp > T::zero())
            }),
            coupling,
            c: c.map(T::from_f64),
            jm: T::from_f64(p.motor.rotor_inertia_kgm2),
            shaft_stiffness: T::from_f64(d.shaft_stiffness_nmprad / (sum_c * sum_c)),
            shaft_damping: T::from_f64(d.shaft_damping_nmsprad / (sum_c * sum_c)),
            eta: T::from_f64(d.efficiency),
            peak_torque: T::from_f64(p.motor.peak_torque_nm),
            peak_power: T::from_f64(p.motor.peak_power_w),
            max_speed: T::from_f64(p.motor.max_speed_radps),
            u_center: T::from_f64(d.center_torque_ratio),
            u_front: T::from_f64(d.front_torque_ratio),
            u_rear: T::from_f64(d.rear_torque_ratio),
            reduction: T::from_f64(d.reduction_ratio),
            final_front: T::from_f64(d.final_drive_front),
            final_rear: T::from_f64(d.final_drive_rear),
        }
    }
}

impl<T: Num> DrivelineModel<T> {
    /// Motor speed from the wheel speeds (carrier kinematics, UAB (35)–(36), (45)).
    #[inline(always)]
    pub fn motor_speed(&self, omega: &[T; 4]) -> T {
        self.c[0] * omega[0] + self.c[1] * omega[1] + self.c[2] * omega[2] + self.c[3] * omega[3]
    }

    /// Whether the driveline has a torsional compliance (per lane): then the
    /// motor shaft's speed and the twist are states of their own.
    #[inline(always)]
    pub fn compliant(&self) -> Flag<T> {
        self.shaft_stiffness.gt(T::zero()) | self.shaft_damping.gt(T::zero())
    }

    /// The motor shaft's speed (rad/s): the state `motor_speed` where the
    /// driveline is compliant, else the wheels' kinematic combination Σ c_i ω_i.
    #[inline(always)]
    pub fn shaft_speed(&self, motor_speed: T, omega: &[T; 4]) -> T {
        let rigid = self.motor_speed(omega);
        let compliant = self.compliant();
        if compliant.any() {
            T::select(compliant, motor_speed, rigid)
        } else {
            rigid
        }
    }
}

/// Motor torque envelope: T_peak up to the base speed P/T_peak, P/|ω| above it,
/// tapering linearly to zero over the last 5 % below the maximum speed (a
/// step to zero there would make the torque chatter at the speed limit), N·m.
#[inline(always)]
pub fn motor_envelope<T: Num>(d: &DrivelineModel<T>, omega_m: T) -> T {
    let w = omega_m.abs();
    let by_power = d.peak_power / w.max(T::from_f64(MOTOR_SPEED_FLOOR_RADPS));
    let taper =
        ((d.max_speed - w) / (T::from_f64(MOTOR_TAPER) * d.max_speed)).clamp(T::zero(), T::one());
    d.peak_torque.min(by_power) * taper
}

/// The inputs of one wheel-spin update that every solve shares: the wheel
/// inertia J_w (kg·m²), the time step (s), the shaft torque (N·m), the wheel
/// speeds ω at the start of the step (rad/s), and the tire (plus brake)
/// torques τ_eval (N·m) and stiffnesses K = −∂τ/∂ω (N·m·s/rad) evaluated at
/// ω + Δω_eval, with Δω_eval (rad/s; 0 for the linearised update, the last
/// iterate for Newton).
#[derive(Clone, Copy, Debug)]
pub struct SpinInputs<'a, T> {
    pub jw: T,
    pub dt: T,
    pub shaft_torque: T,
    pub omega: &'a [T; 4],
    pub tau: &'a [T; 4],
    pub damping: &'a [T; 4],
    pub eval_dw: &'a [T; 4],
}

/// The part of a wheel-spin update that does not depend on the friction
/// bounds: the factorised system's free solution, A⁻¹(dt·c), A⁻¹g_k, the Schur
/// complement W and the free end-of-step slip speeds. The torque-dependent
/// bound passes and the traction control reuse it.
#[derive(Clone, Copy, Debug)]
pub struct DrivePrep<T> {
    /// [0] free update, [1] A⁻¹(dt·c), [2 + k] A⁻¹ g_k.
    pub x: [[T; 4]; 5],
    /// W_jk = dt g_jᵀ A⁻¹ g_k.
    pub w: [[T; 3]; 3],
    /// Free end-of-step slip speeds g_kᵀ(ω + x₀).
    pub v: [T; 3],
}

impl<T: Num> DrivePrep<T> {
    /// `o` in the lanes of `take`, `self` in the others.
    #[inline(always)]
    pub fn or_where(&self, take: Flag<T>, o: &Self) -> Self {
        DrivePrep {
            x: each(|r| each(|i| T::select(take, o.x[r][i], self.x[r][i]))),
            w: each(|j| each(|k| T::select(take, o.w[j][k], self.w[j][k]))),
            v: each(|k| T::select(take, o.v[k], self.v[k])),
        }
    }
}

/// Build and factorise the implicit system of one wheel-spin update.
///
/// The tire torque is linearised about the evaluation point ω + Δω_eval:
/// τ(ω + Δω) ≈ τ_eval − K (Δω − Δω_eval), K = diag(`damping`) ≥ 0. With
/// M = diag(J_w) + J_m c cᵀ + dt Σ C_eff g gᵀ (viscous couplings) the update is
///
///   (M + dt K) Δω = dt (c T_shaft + τ_eval + K Δω_eval − Σ_visc C_eff g gᵀω) − dt Σ_fric g T_k,
///
/// with the friction torques T_k found by [`finish_driveline`].
#[inline(always)]
pub fn prepare_driveline<T: Num>(
    d: &DrivelineModel<T>,
    u: &SpinInputs<'_, T>,
    bounds: &CouplingBounds<T>,
) -> DrivePrep<T> {
    let SpinInputs {
        jw,
        dt,
        shaft_torque,
        omega,
        tau,
        damping,
        eval_dw,
    } = *u;
    let zero = T::zero();
    let mut a = [[zero; 4]; 4];
    let mut rhs = [[zero; 4]; 5];
    let mut g_omega = [zero; 3];
    for k in 0..3 {
        g_omega[k] = d.coupling[k].slip_speed(omega);
    }
    // Lanes with a viscous coefficient add the viscous terms (all three, as
    // the scalar did), the others keep the plain sums.
    let visc = |k: usize| !bounds.visc[k].eq(zero);
    let lane_visc = visc(0) | visc(1) | visc(2);
    let any_visc = lane_visc.any();
    for i in 0..4 {
        for j in 0..4 {
            let mut aij = d.jm * d.c[i] * d.c[j];
            if any_visc {
                let mut with_visc = aij;
                for k in 0..3 {
                    with_visc += dt * bounds.visc[k] * d.coupling[k].g[i] * d.coupling[k].g[j];
                }
                aij = T::select(lane_visc, with_visc, aij);
            }
            a[i][j] = aij;
        }
        a[i][i] += jw + dt * damping[i];
        let mut b = d.c[i] * shaft_torque + tau[i] + damping[i] * eval_dw[i];
        if any_visc {
            let mut with_visc = b;
            for k in 0..3 {
                with_visc -= bounds.visc[k] * d.coupling[k].g[i] * g_omega[k];
            }
            b = T::select(lane_visc, with_visc, b);
        }
        rhs[0][i] = dt * b;
        rhs[1][i] = dt * d.c[i];
        for k in 0..3 {
            rhs[2 + k][i] = d.coupling[k].g[i];
        }
    }
    let x = solve4_multi(a, rhs);
    let mut w = [[zero; 3]; 3];
    let mut v = [zero; 3];
    for j in 0..3 {
        let g = &d.coupling[j].g;
        for k in 0..3 {
            w[j][k] = dt
                * (g[0] * x[2 + k][0]
                    + g[1] * x[2 + k][1]
                    + g[2] * x[2 + k][2]
                    + g[3] * x[2 + k][3]);
        }
        v[j] = g_omega[j] + g[0] * x[0][0] + g[1] * x[0][1] + g[2] * x[0][2] + g[3] * x[0][3];
    }
    DrivePrep { x, w, v }
}

/// Change the shaft torque of a prepared update by `delta` (the system is linear in it).
#[inline(always)]
pub fn shift_shaft<T: Num>(d: &DrivelineModel<T>, prep: &mut DrivePrep<T>, delta: T) {
    for i in 0..4 {
        let xi = prep.x[1][i];
        prep.x[0][i] += delta * xi;
    }
    for k in 0..3 {
        let g = &d.coupling[k].g;
        prep.v[k] += delta
            * (g[0] * prep.x[1][0]
                + g[1] * prep.x[1][1]
                + g[2] * prep.x[1][2]
                + g[3] * prep.x[1][3]);
    }
}

/// The implicit solve of the coupled wheel spins for layouts without coupling
/// elements (all open): (M + dt K) Δω = dt (c T_shaft + τ_eval + K Δω_eval),
/// M = diag(J_w) + J_m c cᵀ. Coupled layouts use [`prepare_driveline`] then
/// [`finish_driveline`].
#[inline(always)]
pub fn solve_open<T: Num>(d: &DrivelineModel<T>, u: &SpinInputs<'_, T>) -> DriveSolve<T> {
    let zero = T::zero();
    let a = spin_matrix(d, u.jw, u.dt, u.damping);
    let rhs: [[T; 4]; 1] = [each(|i| {
        u.dt * (d.c[i] * u.shaft_torque + u.tau[i] + u.damping[i] * u.eval_dw[i])
    })];
    let x = solve4_multi(a, rhs);
    let mut end = [zero; 4];
    for i in 0..4 {
        end[i] = u.omega[i] + x[0][i];
    }
    DriveSolve {
        dw: x[0],
        torque: [zero; 3],
        slip_end: [
            d.coupling[0].slip_speed(&end),
            d.coupling[1].slip_speed(&end),
            d.coupling[2].slip_speed(&end),
        ],
        stick: [Flag::<T>::splat(false); 3],
    }
}

/// The open layouts' system matrix diag(J_w) + J_m c cᵀ + dt K, K = diag(`damping`).
#[inline(always)]
fn spin_matrix<T: Num>(d: &DrivelineModel<T>, jw: T, dt: T, damping: &[T; 4]) -> [[T; 4]; 4] {
    let mut a = [[T::zero(); 4]; 4];
    for i in 0..4 {
        for j in 0..4 {
            a[i][j] = d.jm * d.c[i] * d.c[j];
        }
        a[i][i] += jw + dt * damping[i];
    }
    a
}

/// ∂Δω/∂T_shaft = A⁻¹(dt·c) for layouts without coupling elements.
#[inline(always)]
pub fn open_sensitivity<T: Num>(d: &DrivelineModel<T>, jw: T, dt: T, damping: &[T; 4]) -> [T; 4] {
    let rhs: [[T; 4]; 1] = [each(|i| dt * d.c[i])];
    solve4_multi(spin_matrix(d, jw, dt, damping), rhs)[0]
}

/// Solve the N×N symmetric positive-definite system A X = B for R right-hand
/// sides by Gaussian elimination (no pivoting is needed for SPD matrices).
#[inline(always)]
pub fn solve_spd<T: Num, const N: usize, const R: usize>(
    mut a: [[T; N]; N],
    mut b: [[T; N]; R],
) -> [[T; N]; R] {
    for k in 0..N {
        let inv = T::one() / a[k][k];
        for i in (k + 1)..N {
            let f = a[i][k] * inv;
            for j in k..N {
                let akj = a[k][j];
                a[i][j] -= f * akj;
            }
            for r in 0..R {
                let bk = b[r][k];
                b[r][i] -= f * bk;
            }
        }
    }
    let mut x = [[T::zero(); N]; R];
    for r in 0..R {
        for k in (0..N).rev() {
            let mut s = b[r][k];
            for j in (k + 1)..N {
                s -= a[k][j] * x[r][j];
            }
            x[r][k] = s / a[k][k];
        }
    }
    x
}

/// The 4×4 wheel-spin system for several right-hand sides.
#[inline(always)]
pub fn solve4_multi<T: Num, const R: usize>(a: [[T; 4]; 4], b: [[T; 4]; R]) -> [[T; 4]; R] {
    solve_spd(a, b)
}

/// The 3×3 coupling (Schur complement) system.
#[inline(always)]
pub fn solve3<T: Num>(a: [[T; 3]; 3], b: [T; 3]) -> [T; 3] {
    solve_spd(a, [b])[0]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::real::Num;

    #[test]
    fn solve4_solves() {
        let a = [
            [4.0, 1.0, 0.5, 0.2],
            [1.0, 3.0, 0.3, 0.1],
            [0.5, 0.3, 2.0, 0.4],
            [0.2, 0.1, 0.4, 5.0],
        ];
        let x_true = [1.0, -2.0, 0.5, 3.0];
        let mut b = [0.0; 4];
        for i in 0..4 {
            for j in 0..4 {
                b[i] += a[i][j] * x_true[j];
            }
        }
        let x = solve4_multi(a, [b])[0];
        for i in 0..4 {
            assert!((x[i] - x_true[i]).abs() < 1e-12);
        }
    }

    #[test]
    fn envelope_is_constant_torque_then_constant_power() {
        let p = Params::default();
        let d = DrivelineModel::<f64>::new(&p, &Layout::default());
        let base = p.motor.peak_power_w / p.motor.peak_torque_nm;
        assert_eq!(motor_envelope(&d, 0.5 * base), p.motor.peak_torque_nm);
        let w = 2.0 * base;
        assert!((motor_envelope(&d, w) * w - p.motor.peak_power_w).abs() < 1e-6);
        assert_eq!(motor_envelope(&d, p.motor.max_speed_radps * 1.01), 0.0);
    }

    #[test]
    fn coefficients_conserve_power_and_split_torque() {
        let mut p = Params::default();
        p.driveline.center_torque_ratio = 1.5;
        p.driveline.front_torque_ratio = 1.2;
        let d = DrivelineModel::<f64>::new(&p, &Layout::default());
        // Rear/front torque ratio equals u_center (with equal final drives).
        let front = d.c[FL] + d.c[FR];
        let rear = d.c[RL] + d.c[RR];
        assert!((rear / front - 1.5).abs() < 1e-12);
        assert!((d.c[FR] / d.c[FL] - 1.2).abs() < 1e-12);
    }
}
