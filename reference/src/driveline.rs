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
//! unconditionally stable at a 1 ms step. The limited-slip, locked, viscous and
//! active differentials of the next issue enter the same 4×4 system as coupling
//! rows g gᵀ (viscous) or constraints (locked, stuck clutch).

use crate::config::Drive;
use crate::params::Params;
use crate::real::Real;

/// Wheel order everywhere: front-left, front-right, rear-left, rear-right.
pub const FL: usize = 0;
pub const FR: usize = 1;
pub const RL: usize = 2;
pub const RR: usize = 3;

/// The driveline in the form the step reads.
#[derive(Clone, Copy, Debug)]
pub struct DrivelineModel<T> {
    /// Kinematic coefficients: ω_m = Σ c_i ω_i, and wheel i receives c_i·T_shaft.
    pub c: [T; 4],
    /// Motor inertia J_m (kg·m²).
    pub jm: T,
    /// Gearing efficiency η_tr.
    pub eta: T,
    pub peak_torque: T,
    pub peak_power: T,
    pub max_speed: T,
    /// Internal ratios u_d of the center, front and rear differentials.
    pub u_center: T,
    pub u_front: T,
    pub u_rear: T,
    /// Motor-to-center reduction and final drives.
    pub reduction: T,
    pub final_front: T,
    pub final_rear: T,
}

impl<T: Real> DrivelineModel<T> {
    pub fn new(p: &Params, drive: Drive) -> Self {
        let d = &p.driveline;
        // Share of the center-differential input torque reaching each axle (UAB (25)).
        let (front_share, rear_share) = match drive {
            Drive::Awd => (
                1.0 / (1.0 + d.center_torque_ratio),
                d.center_torque_ratio / (1.0 + d.center_torque_ratio),
            ),
            Drive::Fwd => (1.0, 0.0),
            Drive::Rwd => (0.0, 1.0),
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
        DrivelineModel {
            c: c.map(T::from_f64),
            jm: T::from_f64(p.motor.rotor_inertia_kgm2),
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

    /// Motor speed from the wheel speeds (carrier kinematics, UAB (35)–(36), (45)).
    #[inline(always)]
    pub fn motor_speed(&self, omega: &[T; 4]) -> T {
        self.c[0] * omega[0] + self.c[1] * omega[1] + self.c[2] * omega[2] + self.c[3] * omega[3]
    }
}

/// Motor torque envelope: T_peak up to the base speed P/T_peak, P/|ω| above it,
/// zero beyond the maximum speed (N·m).
#[inline(always)]
pub fn motor_envelope<T: Real>(d: &DrivelineModel<T>, omega_m: T) -> T {
    let w = omega_m.abs();
    let by_power = d.peak_power / w.max(T::from_f64(1e-6));
    T::select(w <= d.max_speed, d.peak_torque.min(by_power), T::zero())
}

/// Motor torque for a command in [−1, 1] and the shaft torque after the gearing
/// efficiency (η in traction, 1/η in regeneration, UAB (44)). Returns
/// (motor torque, shaft torque) in N·m.
#[inline(always)]
pub fn motor_torque<T: Real>(d: &DrivelineModel<T>, command: T, omega_m: T) -> (T, T) {
    let tm = command * motor_envelope(d, omega_m);
    let motoring = tm * omega_m >= T::zero();
    let shaft = T::select(motoring, tm * d.eta, tm / d.eta);
    (tm, shaft)
}

/// One linearised backward-Euler update of the wheel spins.
///
/// `tau` is the torque on each wheel other than the driveline's (−r F_x, brakes),
/// `damping` its stabilising derivative −∂τ/∂ω ≥ 0. Returns Δω.
#[inline(always)]
pub fn solve_wheel_spin<T: Real>(
    d: &DrivelineModel<T>,
    jw: T,
    dt: T,
    shaft_torque: T,
    tau: &[T; 4],
    damping: &[T; 4],
) -> [T; 4] {
    // A = diag(J_w + dt·k_i) + J_m c cᵀ, b = dt (c T_shaft + τ).
    let mut a = [[T::zero(); 4]; 4];
    let mut b = [T::zero(); 4];
    for i in 0..4 {
        for j in 0..4 {
            a[i][j] = d.jm * d.c[i] * d.c[j];
        }
        a[i][i] += jw + dt * damping[i];
        b[i] = dt * (d.c[i] * shaft_torque + tau[i]);
    }
    solve4(a, b)
}

/// Newton correction δ of a wheel-spin update Δω, with τ and its stabilising
/// derivative re-evaluated at ω + Δω:
/// (M + dt·K) δ = dt (c T_shaft + τ) − M Δω, M = diag(J_w) + J_m c cᵀ.
#[inline(always)]
pub fn newton_correction<T: Real>(
    d: &DrivelineModel<T>,
    jw: T,
    dt: T,
    shaft_torque: T,
    tau: &[T; 4],
    damping: &[T; 4],
    dw: &[T; 4],
) -> [T; 4] {
    let c_dw = d.c[0] * dw[0] + d.c[1] * dw[1] + d.c[2] * dw[2] + d.c[3] * dw[3];
    let mut a = [[T::zero(); 4]; 4];
    let mut b = [T::zero(); 4];
    for i in 0..4 {
        for j in 0..4 {
            a[i][j] = d.jm * d.c[i] * d.c[j];
        }
        a[i][i] += jw + dt * damping[i];
        b[i] = dt * (d.c[i] * shaft_torque + tau[i]) - (jw * dw[i] + d.jm * d.c[i] * c_dw);
    }
    solve4(a, b)
}

/// Solve a symmetric positive-definite 4×4 system by Gaussian elimination
/// (no pivoting needed for SPD matrices).
#[inline(always)]
pub fn solve4<T: Real>(mut a: [[T; 4]; 4], mut b: [T; 4]) -> [T; 4] {
    for k in 0..4 {
        let inv = T::one() / a[k][k];
        for i in (k + 1)..4 {
            let f = a[i][k] * inv;
            for j in k..4 {
                let akj = a[k][j];
                a[i][j] -= f * akj;
            }
            let bk = b[k];
            b[i] -= f * bk;
        }
    }
    let mut x = [T::zero(); 4];
    for k in (0..4).rev() {
        let mut s = b[k];
        for j in (k + 1)..4 {
            s -= a[k][j] * x[j];
        }
        x[k] = s / a[k][k];
    }
    x
}

#[cfg(test)]
mod tests {
    use super::*;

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
        let x = solve4(a, b);
        for i in 0..4 {
            assert!((x[i] - x_true[i]).abs() < 1e-12);
        }
    }

    #[test]
    fn envelope_is_constant_torque_then_constant_power() {
        let p = Params::default();
        let d = DrivelineModel::<f64>::new(&p, Drive::Awd);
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
        let d = DrivelineModel::<f64>::new(&p, Drive::Awd);
        // Rear/front torque ratio equals u_center (with equal final drives).
        let front = d.c[FL] + d.c[FR];
        let rear = d.c[RL] + d.c[RR];
        assert!((rear / front - 1.5).abs() < 1e-12);
        assert!((d.c[FR] / d.c[FL] - 1.2).abs() < 1e-12);
    }
}
