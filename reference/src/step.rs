//! The model as one time step: `step(&model, &mut state, &mut out)` is the list
//! of its stages in order, each a function below with the structs it hands on
//! declared next to it; stage 6 and its sub-stages are in
//! `step/driveline_solve.rs`. shaders/step.wgsl has the same stages under the
//! same names, with the same structs, in the same order (this file, then
//! driveline_solve.rs), so the two read side by side (docs/model.md §"Step
//! order"):
//!
//! 1. `driver_inputs`: steer δ, command and drive-cycle demand at time t;
//! 2. `steer_angles`: Ackermann angles of the front wheels (UAB (1)–(2));
//! 3. `normal_loads`: static split, longitudinal and lateral transfer from the
//!    body's pitch and roll and the previous step's accelerations, saturated
//!    so the loads add up (`body_loads`); with the quarter cars, the tires'
//!    loads over the road profile and the forces on the unsprung masses and
//!    the body (`ride_loads`, UAB (3)–(11));
//! 4. `slips`: rolling radii (UAB (13)), wheel-centre velocities (UAB
//!    (22)–(23)), slips κ and α;
//! 5. `tires`: friction under each wheel (road), tire forces (magic formula or
//!    exponential law, friction ellipse) and their slip stiffness;
//! 6. `driveline_solve`: prime-mover torque, brakes, traction control and the
//!    implicit wheel-spin update (sub-stages `combustion_clutch`,
//!    `drive_cycle_demand`, `prime_mover_torque`, `friction_brakes`,
//!    `traction_limit`, `active_clutches`, `first_solve`, `traction_control`,
//!    `newton_iterations`, `torque_passes`);
//! 7. `wheel_update`: the new wheel spins, the forces they pass to the body and
//!    the wheels' energy flows;
//! 8. `powertrain_energy`: the prime mover's outputs and the powertrain's
//!    energy states (battery, genset, fuel, gear), explicitly;
//! 9. `body` (UAB (17)–(19), (40)–(42); with `roll_pitch`, the sprung mass),
//!    `kinematic_path` (UAB (37)–(39)),
//!    `quarter_cars` (UAB (9)–(10));
//! 10. accumulate: `Accumulator::update` in `sim::run`, after the divergence
//!     check (`metrics_update` in the shader's entry point).

use crate::config::Powertrain;
use crate::driveline::{CENTER, FRONT, REAR};
use crate::driver::{driver, DriverOut, Sensed};
use crate::powertrain::{
    battery_step, fuel_rate, genset_step, motor_electric_power, shift, PowertrainOut,
};
use crate::real::{Flag, Mask, Num};
use crate::sim::{Model, State, StepOut};
use crate::tire::{relaxed_slip_angle, tire_forces, tire_input, TireIn};
use crate::G_MPS2;

mod driveline_solve;

use driveline_solve::{driveline_solve, Solved};
pub use driveline_solve::{
    DEMAND_DIVISOR_FLOOR, NEWTON_TOLERANCE, TC_SLIP_RATE_FLOOR, TORQUE_PASSES,
    TORQUE_PASS_TOLERANCE,
};

/// Advance one step of `m.dt`: the stages in order.
#[inline(always)]
pub fn step<T: Num>(m: &Model<T>, s: &mut State<T>, o: &mut StepOut<T>) {
    let t = T::from_f64(s.k as f64) * m.dt;
    o.t = t;
    let d = driver_inputs(m, s, o, t);
    let steer = steer_angles(m, d.steer);
    let loads = normal_loads(m, s, o);
    let wheels = slips(m, s, o, &steer);
    let mut tires = tires(m, o, &loads, &wheels);
    let solved = driveline_solve(m, s, o, &d, &wheels, &mut tires);
    let forces = wheel_update(m, s, o, &steer, &wheels, &tires, &solved);
    powertrain_energy(m, s, o, &loads, &solved, &forces);
    body(m, s, o, &loads, &forces);
    kinematic_path(m, s, &steer);
    quarter_cars(m, s, &loads);
    s.k += 1;
}

/// Stage 1: the driver (driver.rs): steer δ and command at time t; on a drive cycle
/// the force demand and the schedule's speed.
#[inline(always)]
pub fn driver_inputs<T: Num>(
    m: &Model<T>,
    s: &mut State<T>,
    o: &mut StepOut<T>,
    t: T,
) -> DriverOut<T> {
    let seen = Sensed {
        vx: s.vx,
        yaw_rate: s.yaw_rate,
        y: s.y,
        sin_heading: s.sin_heading,
        cos_heading: s.cos_heading,
    };
    let d = driver(&m.driver, &mut s.drv, t, &seen, m.dt);
    o.steer = d.steer;
    o.v_ref = d.v_ref;
    d
}

/// The steer angle of each wheel (the rear ones do not steer).
#[derive(Clone, Copy, Debug)]
pub struct SteerAngles<T> {
    /// tan δ of the bicycle steer angle (for the kinematic path).
    pub tan_d: T,
    pub sin_d: [T; 4],
    pub cos_d: [T; 4],
}

/// Stage 2: Ackermann steer angles of the front wheels (UAB (1)–(2)): cot δ_l = cot δ − B/2L.
/// Only tan δ_ij is needed: cos δ = 1/√(1 + tan²δ), sin δ = tan δ · cos δ.
#[inline(always)]
pub fn steer_angles<T: Num>(m: &Model<T>, steer: T) -> SteerAngles<T> {
    let zero = T::zero();
    let one = T::one();
    let tan_d = steer.tan();
    let bf = m.half_track[0];
    let tan_l = m.wheelbase * tan_d / (m.wheelbase - bf * tan_d);
    let tan_r = m.wheelbase * tan_d / (m.wheelbase + bf * tan_d);
    let cos_l = one / (one + tan_l * tan_l).sqrt();
    let cos_r = one / (one + tan_r * tan_r).sqrt();
    SteerAngles {
        tan_d,
        sin_d: [tan_l * cos_l, tan_r * cos_r, zero, zero],
        cos_d: [cos_l, cos_r, one, one],
    }
}

/// What the normal-load stage hands on besides `o.fz`: weight and drag (N),
/// each wheel centre's global position (m), the road under it (height m, its
/// rate m/s), and for the quarter cars the unsprung masses' motion and the
/// forces on the unsprung masses and the body.
#[derive(Clone, Copy, Debug)]
pub struct NormalLoads<T> {
    pub mg: T,
    pub drag: T,
    pub gx: [T; 4],
    pub gy: [T; 4],
    pub q: [T; 4],
    pub qdot: [T; 4],
    /// The axles' roll and pitch from the unsprung masses (0 without the
    /// quarter cars).
    pub axles: AxleMotion<T>,
    /// Quarter cars: net vertical force on each unsprung mass, the tire's
    /// load less what the suspension and the links put on the corner (N, up).
    pub unsprung_net: [T; 4],
    /// Quarter cars: the suspension's heave force on the body (N, up).
    pub heave: T,
}

/// The axles' own roll per axle and pitch, from the unsprung masses'
/// heights, with their rates: φ_u,j = (z_u,left − z_u,right)/t_j (rad,
/// positive right side down, as the body's), θ_u = (z̄_u,rear − z̄_u,front)/L
/// (rad, positive nose down). The suspension's springs and dampers act on
/// the body's roll and pitch relative to these (docs/model.md §2, "Ride").
#[derive(Clone, Copy, Debug)]
pub struct AxleMotion<T> {
    pub roll: [T; 2],
    pub roll_rate: [T; 2],
    pub pitch: T,
    pub pitch_rate: T,
}

impl<T: Num> AxleMotion<T> {
    /// The axles' motion from the unsprung states; level (all 0) without
    /// the quarter cars.
    #[inline(always)]
    pub fn of(m: &Model<T>, s: &State<T>) -> Self {
        let zero = T::zero();
        if !m.quarter_car {
            return AxleMotion {
                roll: [zero; 2],
                roll_rate: [zero; 2],
                pitch: zero,
                pitch_rate: zero,
            };
        }
        let half = T::from_f64(0.5);
        let roll = |z: &[T; 4], j: usize| (z[2 * j] - z[2 * j + 1]) * half / m.half_track[j];
        let pitch = |z: &[T; 4]| (z[2] + z[3] - z[0] - z[1]) * half / m.wheelbase;
        AxleMotion {
            roll: [roll(&s.zu, 0), roll(&s.zu, 1)],
            roll_rate: [roll(&s.vzu, 0), roll(&s.vzu, 1)],
            pitch: pitch(&s.zu),
            pitch_rate: pitch(&s.vzu),
        }
    }
}

/// Stage 3: normal loads (UAB (3)–(8), (11); docs/model.md §2): `o.fz`,
/// `o.lifted`. The axle loads and each axle's left/right transfer from the
/// body's pitch and roll and the direct parts through the pitch and roll
/// centres (`body_loads`). On rigid corners these are the wheels' loads,
/// each saturated where a wheel would pull on the road: the four add up to
/// m g cos α. With the quarter cars they are what the suspension and links
/// put on each corner (with the heave spring's share); the wheel's load is
/// its tire's force, k_t (q − z_u) + c_t (q̇ − ż_u) on the static load,
/// 0 where the tire leaves the road (`ride_loads`).
#[inline(always)]
pub fn normal_loads<T: Num>(m: &Model<T>, s: &State<T>, o: &mut StepOut<T>) -> NormalLoads<T> {
    let zero = T::zero();
    let g = T::from_f64(G_MPS2);
    let mg = m.mass * g;
    let drag = m.drag_k * s.vx * s.vx.abs();
    let axles = AxleMotion::of(m, s);
    let fz_body = body_loads(m, s, &axles, drag);
    let (sin_h, cos_h) = (s.sin_heading, s.cos_heading);
    let mut l = NormalLoads {
        mg,
        drag,
        gx: [zero; 4],
        gy: [zero; 4],
        q: [zero; 4],
        qdot: [zero; 4],
        axles,
        unsprung_net: [zero; 4],
        heave: zero,
    };
    if m.quarter_car {
        ride_loads(m, s, o, &fz_body, &mut l);
    } else {
        let mut lifted = Flag::<T>::splat(false);
        for i in 0..4 {
            l.gx[i] = s.x + m.wx[i] * cos_h - m.wy[i] * sin_h;
            l.gy[i] = s.y + m.wx[i] * sin_h + m.wy[i] * cos_h;
            lifted = lifted | fz_body[i].le(zero);
            o.fz[i] = fz_body[i].max(zero);
        }
        o.lifted = lifted;
    }
    l
}

/// The quarter cars' part of stage 3: the road under each wheel (its side's
/// profile at the wheel centre's global X), the tire's load on the road
/// (`o.fz`, 0 and `o.lifted` where the tire would pull), the heave
/// spring's force F_h = K_h (z̄_u − z) + C_h (ż̄_u − ż) on the body
/// (z̄_u = Σ w_i z_u,i, w_i the static load shares) and the net force on
/// each unsprung mass: its tire's load less `corner` and w_i F_h.
#[inline(always)]
fn ride_loads<T: Num>(
    m: &Model<T>,
    s: &State<T>,
    o: &mut StepOut<T>,
    corner: &[T; 4],
    l: &mut NormalLoads<T>,
) {
    let zero = T::zero();
    let (sin_h, cos_h) = (s.sin_heading, s.cos_heading);
    let (mut zu_mean, mut vzu_mean) = (zero, zero);
    for i in 0..4 {
        zu_mean += m.heave_share[i] * s.zu[i];
        vzu_mean += m.heave_share[i] * s.vzu[i];
    }
    l.heave = m.heave_stiffness * (zu_mean - s.heave) + m.heave_damping * (vzu_mean - s.heave_rate);
    let mut lifted = Flag::<T>::splat(false);
    for i in 0..4 {
        l.gx[i] = s.x + m.wx[i] * cos_h - m.wy[i] * sin_h;
        l.gy[i] = s.y + m.wx[i] * sin_h + m.wy[i] * cos_h;
        let (qi, dq) = m.road.height_at(l.gx[i], i % 2);
        // Global X velocity of the wheel centre.
        let vwx = (s.vx - s.yaw_rate * m.wy[i]) * cos_h - (s.vy + s.yaw_rate * m.wx[i]) * sin_h;
        l.q[i] = qi;
        l.qdot[i] = dq * vwx;
        let tire = m.fz_static[i] + m.k_t * (qi - s.zu[i]) + m.c_t * (l.qdot[i] - s.vzu[i]);
        lifted = lifted | tire.le(zero);
        o.fz[i] = tire.max(zero);
        l.unsprung_net[i] = o.fz[i] - corner[i] - m.heave_share[i] * l.heave;
    }
    o.lifted = lifted;
}

/// The four loads the body puts down (N; FL, FR, RL, RR), through rigid
/// corners onto the road or through the suspension and links onto the
/// unsprung masses: the longitudinal transfer to the rear axle, M_x/L with
/// M_x = (m_s h_p + 4 m_u r_0)(a_x + g sin α) + P_w h_p − (K_θ θ_s + C_θ θ̇_s);
/// per axle j the transfer to the right wheel,
/// ΔF_j = ((m_s,j h_rj + 2 m_u r_0) a_y + K_φj φ_s,j + C_φj φ̇_s,j)/t_j; θ_s
/// and φ_s,j the body's pitch and roll relative to the axles' (`AxleMotion`;
/// on rigid corners the body's own). On rigid corners each is saturated so
/// that neither axle load falls below 0 and no wheel load below 0, the roll
/// moment an axle cannot take handed to the other (front, rear, front again:
/// if both saturate the car is on its two outer wheels and the rest of the
/// moment is not reacted): a lifted wheel carries exactly 0, the sum is
/// m g cos α to rounding. The suspension and links can pull: with the quarter
/// cars nothing is saturated (the tires are, `ride_loads`).
#[inline(always)]
pub fn body_loads<T: Num>(m: &Model<T>, s: &State<T>, axles: &AxleMotion<T>, drag: T) -> [T; 4] {
    let half = T::from_f64(0.5);
    let g = T::from_f64(G_MPS2);
    let specific_x = s.ax + g * m.sin_grade;
    let pitch_moment = m.pitch_stiffness * (s.pitch - axles.pitch)
        + m.pitch_damping * (s.pitch_rate - axles.pitch_rate);
    let moment_x = m.pitch_direct * specific_x + drag * m.pitch_centre - pitch_moment;
    let roll_moment = |j: usize| {
        m.roll_direct[j] * s.ay
            + m.roll_stiffness[j] * (s.roll - axles.roll[j])
            + m.roll_damping[j] * (s.roll_rate - axles.roll_rate[j])
    };
    let (bf, br) = (m.half_track[0], m.half_track[1]);
    let want_front = roll_moment(0) / (bf + bf);
    let want_rear = roll_moment(1) / (br + br);
    if m.quarter_car {
        let shift = moment_x / m.wheelbase;
        let half_front = half * (m.fz_axle[0] - shift);
        let half_rear = half * (m.fz_axle[1] + shift);
        return [
            half_front - want_front,
            half_front + want_front,
            half_rear - want_rear,
            half_rear + want_rear,
        ];
    }
    let shift = (moment_x / m.wheelbase).clamp(-m.fz_axle[1], m.fz_axle[0]);
    let half_front = half * (m.fz_axle[0] - shift);
    let half_rear = half * (m.fz_axle[1] + shift);
    let front = want_front.clamp(-half_front, half_front);
    let rear_want = want_rear + (want_front - front) * bf / br;
    let rear = rear_want.clamp(-half_rear, half_rear);
    let front = (front + (rear_want - rear) * br / bf).clamp(-half_front, half_front);
    [
        half_front - front,
        half_front + front,
        half_rear - rear,
        half_rear + rear,
    ]
}

/// Each wheel's rolling radius (m), wheel-plane speed predicted at the end of
/// the step and lateral speed (m/s), and the slip denominator (m/s).
#[derive(Clone, Copy, Debug)]
pub struct WheelKinematics<T> {
    pub radius: [T; 4],
    pub v_long: [T; 4],
    pub v_lat: [T; 4],
    pub den: [T; 4],
}

impl<T: Num> WheelKinematics<T> {
    /// Slip of wheel i at the end of the step for a wheel speed ω_i + Δω_i.
    #[inline(always)]
    pub fn end_slip(&self, i: usize, w: T) -> T {
        (w * self.radius[i] - self.v_long[i]) / self.den[i]
    }
}

/// Stage 4: rolling radii (UAB (13)), wheel-centre velocities (UAB (22)–(23)) and
/// slips: `o.kappa`, `o.alpha` (the slip angle after the lateral relaxation,
/// also kept in `s.alpha_lag`).
#[inline(always)]
pub fn slips<T: Num>(
    m: &Model<T>,
    s: &mut State<T>,
    o: &mut StepOut<T>,
    steer: &SteerAngles<T>,
) -> WheelKinematics<T> {
    let zero = T::zero();
    let half = T::from_f64(0.5);
    let dt = m.dt;
    let mut w = WheelKinematics {
        radius: [zero; 4],
        v_long: [zero; 4],
        v_lat: [zero; 4],
        den: [zero; 4],
    };
    for i in 0..4 {
        let fz = o.fz[i];
        let r = (m.r0 - fz / m.c_z).max(half * m.r0);
        let vxw = s.vx - s.yaw_rate * m.wy[i];
        let vyw = s.vy + s.yaw_rate * m.wx[i];
        let (sd, cd) = (steer.sin_d[i], steer.cos_d[i]);
        // Wheel-plane speed predicted at the end of the step (the body is
        // integrated after the wheels): the slip is that of the end state,
        // which removes a splitting error of order a·dt/v that is large at launch.
        let dvxw = s.dvx - s.dyaw * m.wy[i];
        let dvyw = s.dvy + s.dyaw * m.wx[i];
        let vl = vxw * cd + vyw * sd + (dvxw * cd + dvyw * sd) * dt;
        let v_lat = -vxw * sd + vyw * cd;
        let dn = vl.abs().max(m.v_floor);
        let kappa = (s.omega[i] * r - vl) / dn;
        // The tire feels the kinematic slip angle through its lateral
        // relaxation length (a new state per wheel).
        let alpha_kin = -(v_lat / dn).atan();
        let alpha = relaxed_slip_angle(&m.tire[i / 2], alpha_kin, s.alpha_lag[i], dn, dt);
        s.alpha_lag[i] = alpha;
        w.radius[i] = r;
        w.v_long[i] = vl;
        w.v_lat[i] = v_lat;
        w.den[i] = dn;
        o.kappa[i] = kappa;
        o.alpha[i] = alpha;
    }
    w
}

/// The tires as the wheel-spin update sees them: their inputs, the torque each
/// puts on its wheel (N·m) and its stabilising part −∂τ/∂ω (N·m·s/rad), both
/// updated by the Newton iterations; rolling resistance (N); whether any
/// wheel's spin–slip coupling is stiff enough to need Newton iterations.
#[derive(Clone, Copy, Debug)]
pub struct Tires<T: Num> {
    pub tins: [TireIn<T>; 4],
    pub tau: [T; 4],
    pub damping: [T; 4],
    pub rolling: [T; 4],
    pub stiff: Flag<T>,
}

/// Stage 5: friction under each wheel (road), the axle's tire law at the wheel's
/// load and surface (cornering stiffness and peak friction, `tire::tire_input`),
/// tire forces and rolling resistance: `o.tire`, `o.mu` (the peak friction at the load).
#[inline(always)]
pub fn tires<T: Num>(
    m: &Model<T>,
    o: &mut StepOut<T>,
    loads: &NormalLoads<T>,
    w: &WheelKinematics<T>,
) -> Tires<T> {
    let zero = T::zero();
    let dt = m.dt;
    let mut tr = Tires {
        tins: [TireIn::<T>::default(); 4],
        tau: [zero; 4],
        damping: [zero; 4],
        rolling: [zero; 4],
        stiff: Flag::<T>::splat(false),
    };
    for i in 0..4 {
        let (fz, r, vl, dn) = (o.fz[i], w.radius[i], w.v_long[i], w.den[i]);
        let (sc, scale) = m
            .road
            .surface_at(loads.gx[i], loads.gy[i], Mask::splat(i % 2 == 0));
        let axle = &m.tire[i / 2];
        let tin = tire_input(axle, &sc, scale, fz, o.kappa[i], o.alpha[i]);
        let mu = tin.mu;
        let tf = tire_forces(&tin, m.tire_exponential);
        // Rolling resistance R_f = f R_z (UAB (12)) opposing the wheel's travel.
        tr.rolling[i] = m.f_roll * fz * (vl / vl.abs().max(m.v_roll_floor));
        tr.tins[i] = tin;
        // Largest slip stiffness the wheel can meet (at zero slip): decides
        // whether the spin update is stiff enough to need Newton iterations.
        let k0 = if m.tire_exponential {
            axle.exp_shape
        } else {
            sc.b * sc.c
        } * mu
            * fz;
        tr.stiff = tr.stiff | (dt * r * r * k0 / dn).gt(m.jw);
        tr.tau[i] = -r * tf.fx;
        // −∂τ/∂ω = r (∂F_x/∂κ)(r/den); only the stabilising part is implicit.
        tr.damping[i] = (r * r * tf.dfx_dkappa / dn).max(zero);
        o.tire[i] = tf;
        o.mu[i] = mu;
    }
    tr
}

/// The force and yaw moment the tires put on the body (body axes, N and N·m)
/// and the friction brakes' dissipation (W).
#[derive(Clone, Copy, Debug)]
pub struct BodyForces<T> {
    pub fx: T,
    pub fy: T,
    pub mz: T,
    pub p_brake: T,
}

/// Stage 7: the wheels take their new spins: `o.fx`, `o.drive_torque`, `o.kappa`
/// and the tires' energy flows at the end of the step; the differentials'
/// input torques for next step's capacities.
#[inline(always)]
fn wheel_update<T: Num>(
    m: &Model<T>,
    s: &mut State<T>,
    o: &mut StepOut<T>,
    steer: &SteerAngles<T>,
    w: &WheelKinematics<T>,
    tires: &Tires<T>,
    solved: &Solved<T>,
) -> BodyForces<T> {
    let zero = T::zero();
    let dt = m.dt;
    let (dw, last_eval_dw) = (&solved.dw, &solved.last_eval_dw);
    let (tau_b, k_b) = (&solved.brakes.tau, &solved.brakes.k);
    let (motor_speed, twist) =
        solved
            .compliance
            .end_of_step(&m.driveline, s, dt, solved.torque.shaft, dw);
    s.motor_speed = motor_speed;
    s.shaft_twist = twist;
    let mut fx_body = zero;
    let mut fy_body = zero;
    let mut mz = zero;
    let mut p_slip = zero;
    let mut p_roll = zero;
    let mut p_brake = zero;
    for i in 0..4 {
        // Tire force at the end of the step, linearised about the last
        // evaluation (at ω + Δω_prev): the wheel and the body feel the same
        // force, so momentum passes between them without loss.
        let step_from_eval = dw[i] - last_eval_dw[i];
        let fx = o.tire[i].fx + tires.damping[i] * step_from_eval / w.radius[i];
        let brake_end = tau_b[i] - k_b[i] * step_from_eval;
        // Delivered driveline torque recovered from the wheel's own equation:
        // J_w Δω/dt = T_drive − r F_x(end of step) + T_brake.
        o.drive_torque[i] = m.jw * dw[i] / dt + w.radius[i] * fx - brake_end;
        o.kappa[i] = w.end_slip(i, s.omega[i] + dw[i]);
        s.omega[i] += dw[i];
        o.fx[i] = fx;
        // Energy flows at the end-of-step wheel speed: slip power F_x(ωr − v)
        // plus lateral sliding −F_y v_lat, rolling resistance, brakes. (The
        // body has not moved yet: v_lat is the one of the slips above.)
        p_slip += fx * (s.omega[i] * w.radius[i] - w.v_long[i]) - o.tire[i].fy * w.v_lat[i];
        p_roll += tires.rolling[i] * w.v_long[i];
        p_brake -= brake_end * s.omega[i];
        let fxw = fx - tires.rolling[i];
        let (sd, cd) = (steer.sin_d[i], steer.cos_d[i]);
        let fxb = fxw * cd - o.tire[i].fy * sd;
        let fyb = fxw * sd + o.tire[i].fy * cd;
        fx_body += fxb;
        fy_body += fyb;
        mz += m.wx[i] * fyb - m.wy[i] * fxb;
    }
    o.p_tire_slip = p_slip;
    o.p_rolling = p_roll;
    // Input torques of the differentials, for next step's capacities.
    let td = &o.drive_torque;
    let front_in = td[0] + td[1];
    let rear_in = td[2] + td[3];
    s.diff_input_prev = s.diff_input;
    s.diff_input[FRONT] = front_in;
    s.diff_input[REAR] = rear_in;
    s.diff_input[CENTER] = front_in / m.driveline.final_front + rear_in / m.driveline.final_rear;
    BodyForces {
        fx: fx_body,
        fy: fy_body,
        mz,
        p_brake,
    }
}

/// Stage 8: the prime mover's outputs, the gear loss, drag and grade power, and the
/// powertrain's energy states (explicit, after the wheels fixed the torque):
/// `o.pt`.
#[inline(always)]
fn powertrain_energy<T: Num>(
    m: &Model<T>,
    s: &mut State<T>,
    o: &mut StepOut<T>,
    loads: &NormalLoads<T>,
    solved: &Solved<T>,
    forces: &BodyForces<T>,
) {
    let zero = T::zero();
    let dt = m.dt;
    let pt = &m.pt;
    let (tm, shaft, omega_m) = (solved.torque.tm, solved.torque.shaft, solved.omega_m);
    let c = &solved.clutch;
    let combustion = pt.kind == Powertrain::Combustion;
    o.motor_torque = tm;
    o.shaft_torque = shaft;
    o.motor_speed = if combustion { c.w_engine } else { omega_m };
    o.p_gear_loss = (tm * c.ig - shaft) * omega_m;
    o.p_drag = loads.drag * s.vx;
    o.p_grade = loads.mg * m.sin_grade * s.vx;
    let mut po = PowertrainOut {
        p_brake: forces.p_brake,
        engine_speed: c.w_engine,
        gear: s.pt.gear,
        ..PowertrainOut::default()
    };
    match pt.kind {
        Powertrain::Ideal => {}
        Powertrain::Electric | Powertrain::SeriesHybrid => {
            let p_gen = if pt.kind == Powertrain::SeriesHybrid {
                genset_step(pt, &mut s.pt, dt, &mut po)
            } else {
                zero
            };
            let p_motor = motor_electric_power(pt, tm, omega_m);
            let p_term = p_motor + pt.aux - p_gen;
            let (i_b, loss) = battery_step(pt, &mut s.pt, p_term, dt);
            po.p_motor_elec = p_motor;
            po.p_gen = p_gen;
            po.p_battery = p_term;
            po.i_battery = i_b;
            po.p_battery_loss = loss;
        }
        Powertrain::Combustion => {
            // The engine runs all the time: fuelled while it delivers torque or
            // idles behind a slipping clutch; fuel cut while engine braking (T_e ≤ 0).
            let fuelled = tm.gt(zero) | !c.locked;
            po.engine_on = fuelled;
            po.fuel_rate = T::select(fuelled, fuel_rate(pt, tm.max(zero), c.w_engine), zero);
            po.p_clutch_loss = T::select(c.locked, zero, tm.max(zero) * (c.w_engine - c.w_kin));
            po.engine_speed = c.w_engine;
            let w_next = c.ig * m.driveline.shaft_speed(s.motor_speed, &s.omega);
            shift(pt, &mut s.pt, w_next, solved.command, dt);
        }
    }
    o.pt = po;
}

/// Stage 9: the body (UAB (17)–(19)): accelerations with the tire forces the wheels
/// felt, explicit update of v_x, v_y, ω_z, then the pose with the new
/// velocities (UAB (40)–(42)).
#[inline(always)]
pub fn body<T: Num>(
    m: &Model<T>,
    s: &mut State<T>,
    o: &mut StepOut<T>,
    loads: &NormalLoads<T>,
    f: &BodyForces<T>,
) {
    let dt = m.dt;
    let ax = (f.fx - loads.drag - loads.mg * m.sin_grade) / m.mass;
    let ay = f.fy / m.mass;
    let yaw_acc = f.mz / m.yaw_inertia;
    let dvx = ax + s.yaw_rate * s.vy;
    let dvy = ay - s.yaw_rate * s.vx;
    s.vx += dvx * dt;
    s.vy += dvy * dt;
    s.yaw_rate += yaw_acc * dt;
    s.dvx = dvx;
    s.dvy = dvy;
    s.dyaw = yaw_acc;
    s.ax += m.transfer_alpha * (ax - s.ax);
    s.ay += m.transfer_alpha * (ay - s.ay);
    o.ax = ax;
    o.ay = ay;
    o.yaw_accel = yaw_acc;
    roll_pitch(m, s, loads);
    s.heading += s.yaw_rate * dt;
    let (sin_h, cos_h) = s.heading.sin_cos();
    s.sin_heading = sin_h;
    s.cos_heading = cos_h;
    s.x += (s.vx * cos_h - s.vy * sin_h) * dt;
    s.y += (s.vx * sin_h + s.vy * cos_h) * dt;
}

/// The sprung mass's roll and pitch (part of stage 9), driven by the
/// accelerations the load transfer uses:
/// I_φ φ̈ = m_s h' a_y − (K_φ − m_s g cos α h') φ − C_φ φ̇ and
/// I_θ θ̈ = −m_s h_p' (a_x + g sin α) − P_w (h_w − h_p) − (K_θ − m_s g cos α h_p') θ − C_θ θ̇,
/// each by backward Euler in its linear terms (the drive explicit), stable at
/// any dt. With the quarter cars the springs and dampers act on the angles
/// relative to the axles' (`AxleMotion`): Σ_j (K_φj φ_u,j + C_φj φ̇_u,j) and
/// K_θ θ_u + C_θ θ̇_u join the drives.
#[inline(always)]
pub fn roll_pitch<T: Num>(m: &Model<T>, s: &mut State<T>, loads: &NormalLoads<T>) {
    let one = T::one();
    let dt = m.dt;
    let g = T::from_f64(G_MPS2);
    let ax = &loads.axles;
    let k = m.roll_stiffness_net;
    let c = m.roll_damping[0] + m.roll_damping[1];
    let h = dt / m.roll_inertia;
    let mut drive = m.roll_arm_mass * s.ay - k * s.roll;
    if m.quarter_car {
        drive += m.roll_stiffness[0] * ax.roll[0] + m.roll_damping[0] * ax.roll_rate[0];
        drive += m.roll_stiffness[1] * ax.roll[1] + m.roll_damping[1] * ax.roll_rate[1];
    }
    s.roll_rate = (s.roll_rate + h * drive) / (one + h * (c + dt * k));
    s.roll += s.roll_rate * dt;
    let k = m.pitch_stiffness_net;
    let h = dt / m.pitch_inertia;
    let specific_x = s.ax + g * m.sin_grade;
    let mut drive = -(m.pitch_arm_mass * specific_x + loads.drag * m.pitch_drag_arm) - k * s.pitch;
    if m.quarter_car {
        drive += m.pitch_stiffness * ax.pitch + m.pitch_damping * ax.pitch_rate;
    }
    s.pitch_rate = (s.pitch_rate + h * drive) / (one + h * (m.pitch_damping + dt * k));
    s.pitch += s.pitch_rate * dt;
}

/// Stage 9b: kinematic path (UAB (37)–(39)): tan β = b tan δ / L and speed v_x / cos β,
/// so Ẋ = v_x (cos φ_t − tan β sin φ_t), Ẏ = v_x (sin φ_t + tan β cos φ_t).
#[inline(always)]
pub fn kinematic_path<T: Num>(m: &Model<T>, s: &mut State<T>, steer: &SteerAngles<T>) {
    let dt = m.dt;
    let tan_d = steer.tan_d;
    let tan_beta = m.b * tan_d / m.wheelbase;
    s.kheading += s.vx * tan_d / m.wheelbase * dt;
    let (sin_k, cos_k) = s.kheading.sin_cos();
    s.kx += s.vx * (cos_k - tan_beta * sin_k) * dt;
    s.ky += s.vx * (sin_k + tan_beta * cos_k) * dt;
}

/// Stage 9c: quarter cars (UAB (9)–(10), coupled to the body: docs/model.md
/// §2, "Ride"), semi-implicit Euler: each unsprung mass under its net force
/// (`ride_loads`), m_u z̈_u,i = R_z,i − P_i − w_i F_h, and the body's heave,
/// m_s z̈ = F_h (roll and pitch in `roll_pitch`).
#[inline(always)]
pub fn quarter_cars<T: Num>(m: &Model<T>, s: &mut State<T>, loads: &NormalLoads<T>) {
    let dt = m.dt;
    if m.quarter_car {
        for i in 0..4 {
            s.vzu[i] += loads.unsprung_net[i] / m.m_unsprung * dt;
            s.zu[i] += s.vzu[i] * dt;
        }
        s.heave_rate += loads.heave / m.sprung_mass * dt;
        s.heave += s.heave_rate * dt;
    }
}
