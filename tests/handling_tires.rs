//! Handling with per-axle, load-sensitive tires and lateral relaxation
//! (docs/model.md §4) on a body that rolls and pitches (§2): the simulated
//! steady turn against a quasi-static solution of the same tire law and the
//! steady load transfer of the roll-stiffness split, written here and found
//! by root finding (not by the step function); a neutral car; more front roll
//! stiffness; the near-neutral sedan; softer front tires; the relaxation
//! length's first-order lag; the small step steer against the linear single
//! track. Each test prints its figures.

use diffsweep_reference::road::SurfaceCoef;
use diffsweep_reference::tire::{tire_forces, tire_input, TireOut};
use diffsweep_reference::*;

/// Radius of the steady turns (m).
const RADIUS_M: f64 = 100.0;

/// Lateral accelerations of the steady turns (m/s²).
const LATERAL_MPS2: [f64; 8] = [0.5, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0];

/// One steady state: speed v_x (m/s), yaw rate (rad/s), lateral velocity
/// v_y (m/s) and road-wheel steer δ (rad).
#[derive(Clone, Copy, Debug)]
struct Turn {
    vx: f64,
    yaw_rate: f64,
    vy: f64,
    steer: f64,
}

impl Turn {
    /// Lateral acceleration v_x ω_z (m/s²).
    fn ay(&self) -> f64 {
        self.vx * self.yaw_rate
    }
    /// Understeer angle δ − L/R with R = v_x/ω_z (rad).
    fn understeer(&self, wheelbase: f64) -> f64 {
        self.steer - wheelbase * self.yaw_rate / self.vx
    }
}

fn steady_turn_config() -> Config {
    let mut cfg = Config::for_maneuver(ManeuverKind::SteadyTurn);
    cfg.road = RoadSpec::Uniform {
        surface: Surface::Dry,
    };
    cfg
}

/// Simulate a steady turn of [`RADIUS_M`] at lateral acceleration `ay` and
/// return the state averaged over its last second.
fn simulated_turn(p: &Params, ay: f64) -> Turn {
    let mut p = *p;
    p.maneuver.initial_speed_mps = (ay * RADIUS_M).sqrt();
    p.maneuver.radius_m = RADIUS_M;
    p.maneuver.duration_s = 20.0;
    p.maneuver.steer_start_s = 0.5;
    let opts = RunOptions {
        trace_decimation: Some(10),
    };
    let r = simulate::<f64>(&p, &steady_turn_config(), &opts);
    assert_eq!(r.status, Status::Ok, "{:?}", r.message);
    let tr = r.trace.expect("a trace");
    let last = |c: Channel| {
        let col = tr.column(c);
        let n = col.len() / 20; // the last second of 20
        col[col.len() - n..].iter().sum::<f64>() / n as f64
    };
    Turn {
        vx: last(Channel::Vx),
        yaw_rate: last(Channel::YawRate),
        vy: last(Channel::Vy),
        steer: last(Channel::Steer),
    }
}

/// The steady load transfer of the body (docs/model.md §2), written from the
/// parameters: the sprung mass rolls and pitches until its stiffnesses hold
/// the moments, so each axle's lateral transfer is its roll-centre part plus
/// its share of the elastic roll moment, and the longitudinal transfer the
/// whole car's moment balance with the CG shifted by the pitch.
struct SteadyBody {
    mass: f64,
    ms: f64,
    wheelbase: f64,
    cg_height: f64,
    track: [f64; 2],
    axle_static: [f64; 2],
    /// (m_s,j h_rj + 2 m_u r_0) per axle (kg·m).
    direct: [f64; 2],
    stiffness: [f64; 2],
    /// h' and the roll gradient (rad per m/s²).
    roll_gradient: f64,
    /// h_p' (m), K_θ − m_s g h_p' (N·m/rad), h_w − h_p (m), h_w (m).
    pitch_arm: f64,
    pitch_net: f64,
    drag_arm: f64,
    drag_height: f64,
}

impl SteadyBody {
    fn of(p: &Params) -> Self {
        let (v, b) = (&p.vehicle, &p.body);
        let mass = v.mass_kg; // the default ideal powertrain: no pack
        let mu = p.suspension.unsprung_mass_kg;
        let r0 = p.tire.unloaded_radius_m;
        let l = v.cg_to_front_m + v.cg_to_rear_m;
        let ms = mass - 4.0 * mu;
        let hs = (mass * v.cg_height_m - 4.0 * mu * r0) / ms;
        // Each axle carries its unsprung masses and a share of the sprung one.
        let share = [
            mass * v.cg_to_rear_m / l - 2.0 * mu,
            mass * v.cg_to_front_m / l - 2.0 * mu,
        ];
        let centre = [b.roll_centre_height_front_m, b.roll_centre_height_rear_m];
        let axis = (share[0] * centre[0] + share[1] * centre[1]) / ms;
        let stiffness = [b.roll_stiffness_front_nmprad, b.roll_stiffness_rear_nmprad];
        let arm = hs - axis;
        let pitch_arm = hs - b.pitch_centre_height_m;
        SteadyBody {
            mass,
            ms,
            wheelbase: l,
            cg_height: v.cg_height_m,
            track: [v.track_front_m, v.track_rear_m],
            axle_static: [
                mass * G_MPS2 * v.cg_to_rear_m / l,
                mass * G_MPS2 * v.cg_to_front_m / l,
            ],
            direct: [0, 1].map(|j| share[j] * centre[j] + 2.0 * mu * r0),
            stiffness,
            roll_gradient: ms * arm / (stiffness[0] + stiffness[1] - ms * G_MPS2 * arm),
            pitch_arm,
            pitch_net: b.pitch_stiffness_nmprad - ms * G_MPS2 * pitch_arm,
            drag_arm: v.drag_height_m - b.pitch_centre_height_m,
            drag_height: v.drag_height_m,
        }
    }

    /// The four loads (N) at accelerations a_x, a_y (m/s²) with drag P_w (N), level road.
    fn loads(&self, ax: f64, ay: f64, drag: f64) -> [f64; 4] {
        // K' θ = −m_s h_p' a_x − P_w (h_w − h_p); the CG moves back by h_p' θ.
        let pitch = -(self.ms * self.pitch_arm * ax + drag * self.drag_arm) / self.pitch_net;
        let shift = (self.mass * ax * self.cg_height + drag * self.drag_height
            - self.ms * G_MPS2 * self.pitch_arm * pitch)
            / self.wheelbase;
        let axle = [self.axle_static[0] - shift, self.axle_static[1] + shift];
        let roll = self.roll_gradient * ay;
        let dz = [0, 1].map(|j| (self.direct[j] * ay + self.stiffness[j] * roll) / self.track[j]);
        [
            0.5 * axle[0] - dz[0],
            0.5 * axle[0] + dz[0],
            0.5 * axle[1] - dz[1],
            0.5 * axle[1] + dz[1],
        ]
    }
}

/// The tire forces of every wheel, the body force and yaw moment, for a
/// steady state at (v_x, ω_z) with steer δ, lateral velocity v_y and drive
/// torque T_w at each wheel (open differentials of ratio 1: equal torques),
/// with the body's steady load transfer ([`SteadyBody`]) at a_x = −ω_z v_y,
/// a_y = ω_z v_x (the accelerations of the step have settled on these).
struct Balance {
    /// Σ F^y − m ω_z v_x (N).
    lateral: f64,
    /// Σ (x_i F^y_i − y_i F^x_i) (N·m).
    yaw: f64,
    /// Σ F^x − drag + m ω_z v_y (N).
    longitudinal: f64,
}

fn balance(m: &Model<f64>, body: &SteadyBody, vx: f64, yaw_rate: f64, x: [f64; 3]) -> Balance {
    let [steer, vy, torque] = x;
    let mass = m.mass;
    let (ax, ay) = (-yaw_rate * vy, yaw_rate * vx);
    let drag = m.drag_k * vx * vx.abs();
    let fz = body.loads(ax, ay, drag);
    // Ackermann angles (UAB (1)–(2)).
    let tan_d = steer.tan();
    let bf = m.half_track[0];
    let tan_w = [
        m.wheelbase * tan_d / (m.wheelbase - bf * tan_d),
        m.wheelbase * tan_d / (m.wheelbase + bf * tan_d),
        0.0,
        0.0,
    ];
    let dry = SurfaceCoef::<f64>::of(Surface::Dry);
    let mut sum = Balance {
        lateral: -mass * yaw_rate * vx,
        yaw: 0.0,
        longitudinal: -drag + mass * yaw_rate * vy,
    };
    for i in 0..4 {
        let d = tan_w[i].atan();
        let (sd, cd) = d.sin_cos();
        let vxw = vx - yaw_rate * m.wy[i];
        let vyw = vy + yaw_rate * m.wx[i];
        let vl = vxw * cd + vyw * sd;
        let v_lat = -vxw * sd + vyw * cd;
        let dn = vl.abs().max(m.v_floor);
        let alpha = -(v_lat / dn).atan();
        let radius = (m.r0 - fz[i] / m.c_z).max(0.5 * m.r0);
        let law = &m.tire[i / 2];
        let force = |kappa: f64| -> TireOut<f64> {
            tire_forces(
                &tire_input(law, &dry, 1.0, fz[i], kappa, alpha),
                m.tire_exponential,
            )
        };
        let kappa = root(|k| force(k).fx - torque / radius, -0.05, 0.05);
        let f = force(kappa);
        let rolling = m.f_roll * fz[i] * (vl / vl.abs().max(m.v_roll_floor));
        let fxw = f.fx - rolling;
        let fxb = fxw * cd - f.fy * sd;
        let fyb = fxw * sd + f.fy * cd;
        sum.lateral += fyb;
        sum.longitudinal += fxb;
        sum.yaw += m.wx[i] * fyb - m.wy[i] * fxb;
    }
    sum
}

/// A root of the increasing function `f` in [lo, hi], by bisection.
fn root(f: impl Fn(f64) -> f64, mut lo: f64, mut hi: f64) -> f64 {
    assert!(f(lo) < 0.0 && f(hi) > 0.0, "no sign change in [{lo}, {hi}]");
    for _ in 0..80 {
        let mid = 0.5 * (lo + hi);
        if f(mid) < 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// The quasi-static steady turn at (v_x, ω_z): steer, lateral velocity and
/// drive torque that balance lateral force, yaw moment and longitudinal
/// force, by Newton's method with a finite-difference Jacobian.
fn quasi_static_turn(m: &Model<f64>, body: &SteadyBody, vx: f64, yaw_rate: f64) -> Turn {
    let residual = |x: [f64; 3]| {
        let b = balance(m, body, vx, yaw_rate, x);
        [b.lateral, b.yaw, b.longitudinal]
    };
    let mut x = [m.wheelbase * yaw_rate / vx, 0.0, 0.0];
    let scale = [1e-6, 1e-6, 1e-3];
    for _ in 0..40 {
        let r0 = residual(x);
        let mut jac = [[0.0; 3]; 3];
        for j in 0..3 {
            let mut xp = x;
            xp[j] += scale[j];
            let rp = residual(xp);
            for i in 0..3 {
                jac[i][j] = (rp[i] - r0[i]) / scale[j];
            }
        }
        let dx = solve3(jac, r0.map(|v| -v));
        for j in 0..3 {
            x[j] += dx[j];
        }
        if dx[0].abs() < 1e-12 && dx[1].abs() < 1e-12 {
            break;
        }
    }
    let r = residual(x);
    assert!(
        r[0].abs() < 1e-6 && r[1].abs() < 1e-6 && r[2].abs() < 1e-6,
        "quasi-static residual {r:?}"
    );
    Turn {
        vx,
        yaw_rate,
        vy: x[1],
        steer: x[0],
    }
}

/// Solve the 3×3 system a x = b (Cramer's rule).
fn solve3(a: [[f64; 3]; 3], b: [f64; 3]) -> [f64; 3] {
    let det = |m: [[f64; 3]; 3]| {
        m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
            - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
    };
    let d = det(a);
    core::array::from_fn(|k| {
        let mut ak = a;
        for i in 0..3 {
            ak[i][k] = b[i];
        }
        det(ak) / d
    })
}

/// Understeer gradients (rad per m/s²) between consecutive turns: the slope
/// of δ − L/R over a_y.
fn gradients(turns: &[Turn], wheelbase: f64) -> Vec<f64> {
    turns
        .windows(2)
        .map(|w| {
            (w[1].understeer(wheelbase) - w[0].understeer(wheelbase)) / (w[1].ay() - w[0].ay())
        })
        .collect()
}

/// Degrees per g of an understeer gradient in rad per m/s².
fn deg_per_g(k: f64) -> f64 {
    k.to_degrees() * G_MPS2
}

/// Simulated and quasi-static turns of a vehicle over [`LATERAL_MPS2`].
fn simulated_and_quasi_static(p: &Params) -> (Vec<Turn>, Vec<Turn>, f64) {
    let m = Model::<f64>::new(p, &steady_turn_config()).expect("valid vehicle");
    let body = SteadyBody::of(p);
    let sim: Vec<Turn> = LATERAL_MPS2.iter().map(|&a| simulated_turn(p, a)).collect();
    let qs: Vec<Turn> = sim
        .iter()
        .map(|t| quasi_static_turn(&m, &body, t.vx, t.yaw_rate))
        .collect();
    (sim, qs, m.wheelbase)
}

fn check_against_quasi_static(name: &str, p: &Params) {
    let (sim, qs, l) = simulated_and_quasi_static(p);
    for (s, q) in sim.iter().zip(&qs) {
        println!(
            "{name}: a_y {:.3} m/s² (v {:.2} m/s): steer {:.6} rad simulated, {:.6} quasi-static; v_y {:.4} vs {:.4} m/s",
            s.ay(),
            s.vx,
            s.steer,
            q.steer,
            s.vy,
            q.vy
        );
    }
    let (ks, kq) = (gradients(&sim, l), gradients(&qs, l));
    for (j, (a, b)) in ks.iter().zip(&kq).enumerate() {
        let e = a / b - 1.0;
        println!(
            "{name}: K over a_y {:.1}..{:.1} m/s²: {:.4} deg/g simulated, {:.4} deg/g quasi-static ({:+.2} %, limit 5 %)",
            LATERAL_MPS2[j],
            LATERAL_MPS2[j + 1],
            deg_per_g(*a),
            deg_per_g(*b),
            e * 100.0
        );
        assert!(e.abs() < 0.05, "{name}: gradient {j} off by {e}");
    }
    // The turns reached the range (the speed hold and the yaw controller settled).
    assert!((sim[0].ay() - 0.5).abs() < 0.02 && (sim[7].ay() - 7.0).abs() < 0.2);
    // The load sensitivity makes the gradient grow with a_y (understeer rises).
    assert!(kq[6] > kq[0], "{kq:?}");
}

#[test]
fn steady_turn_matches_the_quasi_static_solution() {
    check_against_quasi_static("suv", &preset("suv").unwrap());
}

#[test]
fn steady_turn_with_different_axles_matches_the_quasi_static_solution() {
    let mut p = preset("suv").unwrap();
    p.set("tire.front.cornering_stiffness_n_per_rad", 80000.0)
        .unwrap();
    p.set("tire.rear.cornering_stiffness_n_per_rad", 105000.0)
        .unwrap();
    p.set("tire.rear.nominal_load_n", 4500.0).unwrap();
    p.set("tire.front.friction_load_sensitivity", -0.15)
        .unwrap();
    check_against_quasi_static("suv, front 80 / rear 105 kN/rad", &p);
}

/// The SUV with the CG midway (a = b), the same tires front and rear and
/// the same roll stiffness, damping and roll-centre height on both axles:
/// equal axle loads and equal lateral transfer, so equal axle stiffness per
/// load. Without rolling
/// resistance: R_f acts along the wheel heading, so on the steered front
/// wheels it (and the drive force that overcomes it) has a lateral part that
/// is not a tire-stiffness effect (with it, K = 0.04–0.06 deg/g here).
fn neutral_car() -> Params {
    let mut p = preset("suv").unwrap();
    let l = p.vehicle.cg_to_front_m + p.vehicle.cg_to_rear_m;
    p.vehicle.cg_to_front_m = 0.5 * l;
    p.vehicle.cg_to_rear_m = 0.5 * l;
    p.vehicle.rolling_resistance = 0.0;
    let b = &mut p.body;
    let k = 0.5 * (b.roll_stiffness_front_nmprad + b.roll_stiffness_rear_nmprad);
    (b.roll_stiffness_front_nmprad, b.roll_stiffness_rear_nmprad) = (k, k);
    b.roll_damping_rear_nmsprad = b.roll_damping_front_nmsprad;
    b.roll_centre_height_rear_m = b.roll_centre_height_front_m;
    p
}

/// The simulated understeer gradient over a_y 0.5..2 m/s², the linear range
/// (rad per m/s²).
fn linear_gradient(p: &Params) -> f64 {
    let l = p.vehicle.cg_to_front_m + p.vehicle.cg_to_rear_m;
    let turns = [simulated_turn(p, 0.5), simulated_turn(p, 2.0)];
    gradients(&turns, l)[0]
}

#[test]
fn a_car_built_neutral_is_neutral() {
    let k = deg_per_g(linear_gradient(&neutral_car()));
    println!("a = b, equal tires: K = {k:+.4} deg/g over a_y 0.5..2 m/s² (limit ±0.05)");
    assert!(k.abs() < 0.05, "K = {k} deg/g");
}

/// The simulated understeer gradient over a_y 4..6 m/s², where the lateral
/// transfer has grown large enough to cost the more loaded axle grip (rad
/// per m/s²).
fn upper_gradient(p: &Params) -> f64 {
    let l = p.vehicle.cg_to_front_m + p.vehicle.cg_to_rear_m;
    let turns = [simulated_turn(p, 4.0), simulated_turn(p, 6.0)];
    gradients(&turns, l)[0]
}

#[test]
fn more_front_roll_stiffness_understeers_more() {
    // The same total roll stiffness, 70 % front against 30 % front: the
    // front axle takes more of the lateral transfer, and with load-sensitive
    // tires its lateral stiffness falls.
    let base = neutral_car();
    let split = |front: f64| {
        let mut p = base;
        let total = p.body.roll_stiffness_front_nmprad + p.body.roll_stiffness_rear_nmprad;
        p.body.roll_stiffness_front_nmprad = front * total;
        p.body.roll_stiffness_rear_nmprad = (1.0 - front) * total;
        p
    };
    let (k_front, k_even, k_rear) = (
        deg_per_g(upper_gradient(&split(0.7))),
        deg_per_g(upper_gradient(&base)),
        deg_per_g(upper_gradient(&split(0.3))),
    );
    println!(
        "K over a_y 4..6 m/s² with 70 % / 50 % / 30 % of the roll stiffness on the front: {k_front:+.4} / {k_even:+.4} / {k_rear:+.4} deg/g"
    );
    assert!(
        k_front > k_even + 0.2 && k_even > k_rear + 0.2,
        "{k_front} {k_even} {k_rear}"
    );
}

#[test]
fn the_sedan_is_near_neutral_and_matches_the_quasi_static_solution() {
    let p = preset("sedan").unwrap();
    check_against_quasi_static("sedan", &p);
    let k = deg_per_g(linear_gradient(&p));
    println!("sedan: K = {k:+.4} deg/g over a_y 0.5..2 m/s²");
    assert!(k > 0.0 && k < 0.5, "sedan K = {k} deg/g");
    let suv = deg_per_g(linear_gradient(&preset("suv").unwrap()));
    assert!(k < suv, "sedan {k} vs suv {suv}");
}

#[test]
fn softer_front_tires_understeer_more() {
    let base = neutral_car();
    let mut soft = base;
    soft.set("tire.front.cornering_stiffness_n_per_rad", 70000.0)
        .unwrap();
    let (k0, k1) = (
        deg_per_g(linear_gradient(&base)),
        deg_per_g(linear_gradient(&soft)),
    );
    // Linear single track: K = m/L (b/C_f − a/C_r); with a = b, C_f 70/90 of C_r.
    println!("neutral car K = {k0:+.4} deg/g; front tires 70 kN/rad: K = {k1:+.4} deg/g");
    assert!(k1 > k0 + 0.5, "K {k0} -> {k1}");
}

/// Front-left slip angle the tire feels after each step of a step steer of
/// `amplitude` at `speed` with the body pinned (velocities held, as if it
/// were infinitely heavy), so the kinematic slip angle is the wheel's steer
/// angle: returns (elapsed time since the steer, α', that steer angle, the
/// wheel-plane speed).
fn pinned_step_steer(p: &Params, speed: f64, amplitude: f64) -> Vec<(f64, f64, f64, f64)> {
    let mut p = *p;
    p.maneuver.initial_speed_mps = speed;
    p.maneuver.steer_amplitude_rad = amplitude;
    p.maneuver.steer_rate_radps = 100.0;
    p.maneuver.steer_start_s = 0.1;
    p.maneuver.duration_s = 0.4;
    let cfg = Config::for_maneuver(ManeuverKind::StepSteer);
    let m = Model::<f64>::new(&p, &cfg).unwrap();
    let mut s = State::initial(&m);
    let mut o = StepOut::default();
    let mut out = Vec::new();
    let mut t_on = None;
    for _ in 0..m.n_steps {
        step(&m, &mut s, &mut o);
        (s.vx, s.vy, s.yaw_rate) = (speed, 0.0, 0.0);
        (s.dvx, s.dvy, s.dyaw, s.ax, s.ay) = (0.0, 0.0, 0.0, 0.0, 0.0);
        if o.steer == amplitude && t_on.is_none() {
            t_on = Some(o.t);
        }
        if let Some(t0) = t_on {
            // Ackermann angle of the front-left wheel.
            let tan_d = amplitude.tan();
            let bf = m.half_track[0];
            let d_fl = (m.wheelbase * tan_d / (m.wheelbase - bf * tan_d)).atan();
            out.push((o.t - t0 + m.dt, o.alpha[0], d_fl, speed * d_fl.cos()));
        }
    }
    out
}

/// The time at which α' first reaches 1 − 1/e of its final value (s), by
/// linear interpolation between steps.
fn time_constant(resp: &[(f64, f64, f64, f64)]) -> f64 {
    let target = (1.0 - (-1.0f64).exp()) * resp[0].2;
    let (mut t_prev, mut a_prev) = (0.0, 0.0);
    for &(t, a, _, _) in resp {
        if a >= target {
            return t_prev + (target - a_prev) / (a - a_prev) * (t - t_prev);
        }
        (t_prev, a_prev) = (t, a);
    }
    panic!("α' never reached {target}")
}

#[test]
fn slip_angle_lags_by_the_relaxation_length() {
    let mut p = preset("suv").unwrap();
    for (sigma, speed, dt) in [
        (0.5, 20.0, 0.001),
        (0.5, 10.0, 0.001),
        (0.8, 25.0, 0.001),
        (0.5, 20.0, 0.005),
    ] {
        p.set("tire.relaxation_length_m", sigma).unwrap();
        p.sim.dt_s = dt;
        let resp = pinned_step_steer(&p, speed, 0.02);
        let v_l = resp[0].3;
        let tau = sigma / v_l;
        let measured = time_constant(&resp);
        // Every step against the first-order lag 1 − e^(−t v/σ).
        let worst = resp
            .iter()
            .map(|&(t, a, d, _)| (a - d * (1.0 - (-t / tau).exp())).abs() / d)
            .fold(0.0, f64::max);
        println!(
            "σ = {sigma} m, v = {speed} m/s, dt = {} ms: time constant {:.2} ms vs σ/v = {:.2} ms ({:+.2} %); worst deviation from the lag {:.2e} of the step",
            dt * 1e3,
            measured * 1e3,
            tau * 1e3,
            (measured / tau - 1.0) * 100.0,
            worst
        );
        // Interpolating the exponential linearly between steps errs by
        // ≲ (dt/τ)²/8 of the step: within 3 % of τ at dt/τ = 0.3.
        assert!((measured / tau - 1.0).abs() < 0.03, "{measured} vs {tau}");
        assert!(worst < 0.01, "worst {worst}");
    }
    // Without relaxation the slip angle is the kinematic one at once.
    p.set("tire.relaxation_length_m", 0.0).unwrap();
    p.sim.dt_s = 0.001;
    let resp = pinned_step_steer(&p, 20.0, 0.02);
    assert!((resp[0].1 / resp[0].2 - 1.0).abs() < 1e-12, "{:?}", resp[0]);
}

#[test]
fn relaxation_slows_the_yaw_response() {
    // Free body, SUV at 20 m/s, a small step steer: the yaw rate reaches half
    // its final value later with the relaxation length than without it, by
    // about σ/v (the lag adds to the rise time).
    let half_time = |sigma: f64| {
        let mut p = preset("suv").unwrap();
        p.set("tire.relaxation_length_m", sigma).unwrap();
        p.maneuver.initial_speed_mps = 20.0;
        p.maneuver.steer_amplitude_rad = 0.01;
        p.maneuver.steer_rate_radps = 100.0;
        p.maneuver.steer_start_s = 0.1;
        p.maneuver.duration_s = 3.0;
        let cfg = Config::for_maneuver(ManeuverKind::StepSteer);
        let opts = RunOptions {
            trace_decimation: Some(1),
        };
        let r = simulate::<f64>(&p, &cfg, &opts);
        let tr = r.trace.unwrap();
        let (t, yaw) = (tr.column(Channel::Time), tr.column(Channel::YawRate));
        let last = *yaw.last().unwrap();
        let k = yaw.iter().position(|&w| w >= 0.5 * last).unwrap();
        t[k] - 0.1
    };
    let (t0, t1) = (half_time(0.0), half_time(0.6));
    let lag = t1 - t0;
    println!(
        "yaw rate at half its final value {:.1} ms after the step without relaxation, {:.1} ms with σ = 0.6 m (later by {:.1} ms; σ/v = 30 ms)",
        t0 * 1e3,
        t1 * 1e3,
        lag * 1e3
    );
    assert!(lag > 0.015 && lag < 0.045, "lag {lag}");
}

/// Yaw-rate response of the linear single-track model with relaxation to a
/// step steer δ at speed v: states v_y, ω_z and the axles' lagged slip
/// angles, axle stiffnesses C_f, C_r and relaxation lengths σ_f, σ_r
/// (classical RK4 at 0.1 ms). Returns (t, ω_z) samples every 1 ms.
struct SingleTrack {
    mass: f64,
    inertia: f64,
    a: f64,
    b: f64,
    cf: f64,
    cr: f64,
    sigma_f: f64,
    sigma_r: f64,
}

impl SingleTrack {
    fn yaw_response(&self, v: f64, steer: f64, duration: f64) -> Vec<(f64, f64)> {
        let deriv = |x: [f64; 4]| {
            let [vy, r, af, ar] = x;
            let alpha_f = steer - (vy + self.a * r) / v;
            let alpha_r = -(vy - self.b * r) / v;
            let (fyf, fyr) = (self.cf * af, self.cr * ar);
            [
                (fyf + fyr) / self.mass - v * r,
                (self.a * fyf - self.b * fyr) / self.inertia,
                v / self.sigma_f * (alpha_f - af),
                v / self.sigma_r * (alpha_r - ar),
            ]
        };
        let h = 1e-4;
        let mut x = [0.0; 4];
        let mut out = vec![(0.0, 0.0)];
        let n = (duration / h).round() as usize;
        for k in 1..=n {
            let add = |x: [f64; 4], d: [f64; 4], s: f64| core::array::from_fn(|i| x[i] + s * d[i]);
            let k1 = deriv(x);
            let k2 = deriv(add(x, k1, 0.5 * h));
            let k3 = deriv(add(x, k2, 0.5 * h));
            let k4 = deriv(add(x, k3, h));
            x = core::array::from_fn(|i| {
                x[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
            });
            if k % 10 == 0 {
                out.push((k as f64 * h, x[1]));
            }
        }
        out
    }
}

/// Response time (to 90 % of the final value, s) and overshoot (peak over
/// final, −) of a yaw-rate response; the final value is the mean of the last
/// 0.5 s.
fn response_figures(resp: &[(f64, f64)]) -> (f64, f64, f64) {
    let tail: Vec<f64> = resp
        .iter()
        .filter(|(t, _)| *t > resp.last().unwrap().0 - 0.5)
        .map(|x| x.1)
        .collect();
    let fin = tail.iter().sum::<f64>() / tail.len() as f64;
    let k = resp.iter().position(|&(_, w)| w >= 0.9 * fin).unwrap();
    let (t0, w0, t1, w1) = (resp[k - 1].0, resp[k - 1].1, resp[k].0, resp[k].1);
    let t90 = t0 + (0.9 * fin - w0) / (w1 - w0) * (t1 - t0);
    let peak = resp.iter().map(|x| x.1).fold(f64::MIN, f64::max);
    (t90, peak / fin, fin)
}

#[test]
fn small_step_steer_matches_the_linear_single_track_with_relaxation() {
    let (v, steer, t0) = (20.0, 0.005, 0.1);
    for (name, sigma_f, sigma_r, kf) in [
        ("σ 0.5 m", 0.5, 0.5, 90000.0),
        ("σ 0.8/0.4 m, front 75 kN/rad", 0.8, 0.4, 75000.0),
    ] {
        let mut p = preset("suv").unwrap();
        p.set("tire.front.relaxation_length_m", sigma_f).unwrap();
        p.set("tire.rear.relaxation_length_m", sigma_r).unwrap();
        p.set("tire.front.cornering_stiffness_n_per_rad", kf)
            .unwrap();
        p.maneuver.initial_speed_mps = v;
        p.maneuver.steer_amplitude_rad = steer;
        p.maneuver.steer_rate_radps = 100.0;
        p.maneuver.steer_start_s = t0;
        p.maneuver.duration_s = t0 + 3.0;
        let cfg = Config::for_maneuver(ManeuverKind::StepSteer);
        let m = Model::<f64>::new(&p, &cfg).unwrap();
        let r = simulate::<f64>(
            &p,
            &cfg,
            &RunOptions {
                trace_decimation: Some(1),
            },
        );
        let tr = r.trace.unwrap();
        let sim: Vec<(f64, f64)> = tr
            .column(Channel::Time)
            .into_iter()
            .zip(tr.column(Channel::YawRate))
            .filter(|(t, _)| *t >= t0)
            .map(|(t, w)| (t - t0, w))
            .collect();
        // The same car as a linear single track: axle stiffness 2 K_y at the
        // static loads, the Ackermann mean steer.
        let dry = SurfaceCoef::<f64>::of(Surface::Dry);
        let static_load = |lever: f64| 0.5 * m.mass * G_MPS2 * lever / m.wheelbase;
        let ky = |k: usize, fz: f64| tire::cornering_stiffness(&m.tire[k], &dry, fz);
        let lin = SingleTrack {
            mass: m.mass,
            inertia: m.yaw_inertia,
            a: m.a,
            b: m.b,
            cf: 2.0 * ky(0, static_load(m.b)),
            cr: 2.0 * ky(1, static_load(m.a)),
            sigma_f,
            sigma_r,
        }
        .yaw_response(v, steer, 3.0);
        let (ts, os, fs) = response_figures(&sim);
        let (tl, ol, fl) = response_figures(&lin);
        println!(
            "{name}: 90 % yaw-rate time {:.1} ms simulated, {:.1} ms linear ({:+.2} %); peak/final {:.4} vs {:.4}; final {:.5} vs {:.5} rad/s ({:+.2} %)",
            ts * 1e3,
            tl * 1e3,
            (ts / tl - 1.0) * 100.0,
            os,
            ol,
            fs,
            fl,
            (fs / fl - 1.0) * 100.0
        );
        assert!(
            (ts / tl - 1.0).abs() < 0.05,
            "{name}: response time {ts} vs {tl}"
        );
        // Overshoot: the peak yaw rate within 5 %, its excess over the
        // final value within 1 % of the final value.
        assert!(
            (os * fs / (ol * fl) - 1.0).abs() < 0.05,
            "{name}: peak {} vs {}",
            os * fs,
            ol * fl
        );
        assert!((os - ol).abs() < 0.01, "{name}: overshoot {os} vs {ol}");
        assert!((fs / fl - 1.0).abs() < 0.05, "{name}: final {fs} vs {fl}");
    }
}
