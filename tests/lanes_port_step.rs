//! The step's stages other than the driveline solve (reference/src/step.rs)
//! and the metric accumulation (reference/src/accumulate.rs) on f64 lanes
//! against the scalar f64 oracle. Groups of four models of the random
//! agreement sets that may share a lane group (`Lanes::fits`: every layout,
//! maneuver, road, tire law, vertical model and powertrain) are run on the
//! scalar step to a random step of their maneuver; then each stage is called
//! on the packed lanes and on each scalar, with the same inputs (the scalar
//! stages' intermediate results, packed), and each lane must give the scalar
//! results: bit for bit where the stage has no transcendental function
//! (`body_loads`, `normal_loads` without quarter cars, `roll_pitch`,
//! `quarter_cars`, the accumulation), within a few ulp of the value's scale
//! where it has (the lanes' tan/atan/exp/sin/cos are not libm's, docs/lanes.md).

// Lane l of every value is compared with the scalar call of lane l.
#![allow(clippy::needless_range_loop)]

mod agreement_sets;

use agreement_sets::{agreement_set, Rng};
use diffsweep_reference::accumulate::Accumulator;
use diffsweep_reference::driver::DriverOut;
use diffsweep_reference::lanes::pack::{pack, Lanes};
use diffsweep_reference::lanes::F64s;
use diffsweep_reference::sim::{step, Model, State, StepOut};
use diffsweep_reference::step::{
    body, body_loads, driver_inputs, kinematic_path, normal_loads, quarter_cars, roll_pitch, slips,
    steer_angles, tires, AxleMotion, BodyForces, NormalLoads, SteerAngles, Tires, WheelKinematics,
};
use diffsweep_reference::{Num, PARAMS};

/// Lanes per group.
const L: usize = 4;
type F = F64s<L>;

/// Relative tolerance of the stages with transcendental functions: a few ulp
/// of the libm result, grown by the stage's arithmetic after it.
const TRANSCENDENTAL_TOL: f64 = 1e-13;

/// The numbers and the rest of a value's `Debug` text: two values agree when
/// their texts agree outside the numbers and each pair of numbers is equal
/// (`tol` 0: the same f64, as the shortest round-trip text says), or both
/// NaN, or within `tol` relative to the larger of the two and the value's
/// scale (its largest number: a force near zero is compared on the scale of
/// the tire's forces).
fn agree(scalar: &str, lanes: &str, tol: f64) -> Result<(), String> {
    let split = |s: &str| -> Vec<String> {
        s.split(|c: char| {
            c == ','
                || c == ' '
                || c == '['
                || c == ']'
                || c == '{'
                || c == '}'
                || c == '('
                || c == ')'
        })
        .filter(|t| !t.is_empty())
        .map(str::to_string)
        .collect()
    };
    let (a, b) = (split(scalar), split(lanes));
    if a.len() != b.len() {
        return Err(format!("shapes differ:\n{scalar}\n{lanes}"));
    }
    // The value's scale: its largest finite number.
    let scale = a
        .iter()
        .filter_map(|x| x.parse::<f64>().ok())
        .filter(|x| x.is_finite())
        .fold(0.0f64, |m, x| m.max(x.abs()));
    for (x, y) in a.iter().zip(&b) {
        match (x.parse::<f64>(), y.parse::<f64>()) {
            (Ok(u), Ok(v)) => {
                let ok = u.to_bits() == v.to_bits()
                    || (u.is_nan() && v.is_nan())
                    || (tol > 0.0 && (u - v).abs() <= tol * u.abs().max(v.abs()).max(scale));
                if !ok {
                    return Err(format!("{u:e} vs {v:e} (tolerance {tol:e})"));
                }
            }
            _ if x != y => return Err(format!("{x} vs {y}")),
            _ => {}
        }
    }
    Ok(())
}

#[track_caller]
fn check(what: &str, scalar: impl core::fmt::Debug, lanes: impl core::fmt::Debug, tol: f64) {
    if let Err(e) = agree(&format!("{scalar:?}"), &format!("{lanes:?}"), tol) {
        panic!("{what}: {e}");
    }
}

fn lane_f(x: F, l: usize) -> f64 {
    x.0[l]
}

fn lane_a<const K: usize>(x: &[F; K], l: usize) -> [f64; K] {
    core::array::from_fn(|k| x[k].0[l])
}

fn packed<const K: usize>(xs: [&[f64; K]; L]) -> [F; K] {
    core::array::from_fn(|k| F64s::from_fn(|l| xs[l][k]))
}

fn steer_lane(s: &SteerAngles<F>, l: usize) -> (f64, [f64; 4], [f64; 4]) {
    (lane_f(s.tan_d, l), lane_a(&s.sin_d, l), lane_a(&s.cos_d, l))
}
fn steer_scalar(s: &SteerAngles<f64>) -> (f64, [f64; 4], [f64; 4]) {
    (s.tan_d, s.sin_d, s.cos_d)
}
fn steer_pack(s: [&SteerAngles<f64>; L]) -> SteerAngles<F> {
    SteerAngles {
        tan_d: F64s::from_fn(|l| s[l].tan_d),
        sin_d: packed(s.map(|x| &x.sin_d)),
        cos_d: packed(s.map(|x| &x.cos_d)),
    }
}

type LoadsTuple = (
    f64,
    f64,
    [f64; 4],
    [f64; 4],
    [f64; 4],
    [f64; 4],
    [f64; 4],
    f64,
);
fn loads_lane(x: &NormalLoads<F>, l: usize) -> LoadsTuple {
    (
        lane_f(x.mg, l),
        lane_f(x.drag, l),
        lane_a(&x.gx, l),
        lane_a(&x.gy, l),
        lane_a(&x.q, l),
        lane_a(&x.qdot, l),
        lane_a(&x.unsprung_net, l),
        lane_f(x.heave, l),
    )
}
fn loads_scalar(x: &NormalLoads<f64>) -> LoadsTuple {
    (
        x.mg,
        x.drag,
        x.gx,
        x.gy,
        x.q,
        x.qdot,
        x.unsprung_net,
        x.heave,
    )
}
fn loads_pack(x: [&NormalLoads<f64>; L]) -> NormalLoads<F> {
    NormalLoads {
        mg: F64s::from_fn(|l| x[l].mg),
        drag: F64s::from_fn(|l| x[l].drag),
        gx: packed(x.map(|v| &v.gx)),
        gy: packed(x.map(|v| &v.gy)),
        q: packed(x.map(|v| &v.q)),
        qdot: packed(x.map(|v| &v.qdot)),
        axles: AxleMotion {
            roll: packed(x.map(|v| &v.axles.roll)),
            roll_rate: packed(x.map(|v| &v.axles.roll_rate)),
            pitch: F64s::from_fn(|l| x[l].axles.pitch),
            pitch_rate: F64s::from_fn(|l| x[l].axles.pitch_rate),
        },
        unsprung_net: packed(x.map(|v| &v.unsprung_net)),
        heave: F64s::from_fn(|l| x[l].heave),
    }
}

type WheelsTuple = ([f64; 4], [f64; 4], [f64; 4], [f64; 4]);
fn wheels_lane(x: &WheelKinematics<F>, l: usize) -> WheelsTuple {
    (
        lane_a(&x.radius, l),
        lane_a(&x.v_long, l),
        lane_a(&x.v_lat, l),
        lane_a(&x.den, l),
    )
}
fn wheels_scalar(x: &WheelKinematics<f64>) -> WheelsTuple {
    (x.radius, x.v_long, x.v_lat, x.den)
}
fn wheels_pack(x: [&WheelKinematics<f64>; L]) -> WheelKinematics<F> {
    WheelKinematics {
        radius: packed(x.map(|v| &v.radius)),
        v_long: packed(x.map(|v| &v.v_long)),
        v_lat: packed(x.map(|v| &v.v_lat)),
        den: packed(x.map(|v| &v.den)),
    }
}

/// Continuous parameters that a lane group's variants may differ in (by the
/// factor drawn): the rest of each variant of a group is its first's.
const SIBLING_PARAMS: &[&str] = &[
    "mass_kg",
    "cg_height_m",
    "yaw_inertia_kgm2",
    "drag_coefficient",
    "spring_npm",
    "damper_nspm",
    "roll_stiffness_front_nmprad",
    "pitch_damping_nmsprad",
    "peak_torque_nm",
    "initial_soc",
    "mu_scale_left",
    "mu_scale_right",
    "steer_amplitude_rad",
    "throttle",
    "wave_amplitude_m",
];

/// Every variant of the agreement sets (every 6th) with three siblings drawn
/// around it, as lane groups of valid models that fit one group (`Lanes::fits`).
fn groups() -> Vec<[Model<f64>; L]> {
    let mut r = Rng(0x7369_626c);
    let mut out = Vec::new();
    let sets = [(false, false), (false, true), (true, false)];
    for v in sets
        .iter()
        .flat_map(|&(c, e)| agreement_set(c, e))
        .step_by(6)
    {
        let Ok(first) = Model::<f64>::new(&v.params, &v.config) else {
            continue;
        };
        let probe: Model<F> = pack(&[&first]);
        let mut group = vec![first];
        for _ in 0..20 {
            if group.len() == L {
                break;
            }
            let mut p = v.params;
            for d in PARAMS
                .iter()
                .filter(|d| SIBLING_PARAMS.iter().any(|n| d.path.ends_with(n)))
            {
                let x = p.get(d.path).unwrap() * r.range(0.97, 1.03);
                let _ = p.set(d.path, x.clamp(d.min, d.max));
            }
            if let Ok(m) = Model::<f64>::new(&p, &v.config) {
                if probe.fits(&m) {
                    group.push(m);
                }
            }
        }
        if let Ok(g) = <[Model<f64>; L]>::try_from(group) {
            out.push(g);
        }
    }
    out
}

/// The scalar runs of a group to step `k`: state, last step's output and metric sums.
fn run_to(ms: &[Model<f64>; L], k: u64) -> [(State<f64>, StepOut<f64>, Accumulator<f64>); L] {
    core::array::from_fn(|l| {
        let m = &ms[l];
        let mut s = State::initial(m);
        let mut o = StepOut::default();
        let mut acc = Accumulator::new(m);
        for _ in 0..k {
            step(m, &mut s, &mut o);
            acc.update(m, &s, &o);
        }
        (s, o, acc)
    })
}

/// What each stage gave on one scalar model.
struct ScalarStages {
    d: DriverOut<f64>,
    steer: SteerAngles<f64>,
    fz_body: [f64; 4],
    loads: NormalLoads<f64>,
    w: WheelKinematics<f64>,
    tr: Tires<f64>,
    f: BodyForces<f64>,
    /// State and output before the body (the slips' and tires' results in them).
    s_before: State<f64>,
    o_before: StepOut<f64>,
    /// After the body.
    s_after: State<f64>,
    o_after: StepOut<f64>,
    /// `s_before` after roll_pitch, kinematic_path, quarter_cars alone.
    s_rp: State<f64>,
    s_kp: State<f64>,
    s_qc: State<f64>,
    /// The metric sums after the step.
    acc: Accumulator<f64>,
}

/// The stages in order on one scalar model from its run to step `k`, with
/// body forces drawn.
fn scalar_stages(
    m: &Model<f64>,
    run: &(State<f64>, StepOut<f64>, Accumulator<f64>),
    k: u64,
    r: &mut Rng,
) -> ScalarStages {
    let (mut s, mut o, mut acc) = *run;
    let d = driver_inputs(m, &mut s, &mut o, k as f64 * m.dt);
    let steer = steer_angles(m, d.steer);
    let fz_body = body_loads(m, &s, &AxleMotion::of(m, &s), m.drag_k * s.vx * s.vx.abs());
    let loads = normal_loads(m, &s, &mut o);
    let w = slips(m, &mut s, &mut o, &steer);
    let tr = tires(m, &mut o, &loads, &w);
    let f = BodyForces {
        fx: r.range(-2e4, 2e4),
        fy: r.range(-2e4, 2e4),
        mz: r.range(-1e4, 1e4),
        p_brake: r.range(0.0, 1e5),
    };
    let (s_before, o_before) = (s, o);
    body(m, &mut s, &mut o, &loads, &f);
    let (mut s_rp, mut s_kp, mut s_qc) = (s_before, s_before, s_before);
    roll_pitch(m, &mut s_rp, &loads);
    kinematic_path(m, &mut s_kp, &steer);
    quarter_cars(m, &mut s_qc, &loads);
    acc.update(m, &s, &o);
    ScalarStages {
        d,
        steer,
        fz_body,
        loads,
        w,
        tr,
        f,
        s_before,
        o_before,
        s_after: s,
        o_after: o,
        s_rp,
        s_kp,
        s_qc,
        acc,
    }
}

#[test]
fn stages_on_lanes_are_the_scalar_stages_in_every_lane() {
    let gs = groups();
    assert!(gs.len() > 500, "only {} lane groups", gs.len());
    let mut r = Rng(0x7374_6167);
    let (mut quarter, mut exact_loads) = (0, 0);
    for (g, ms) in gs.iter().enumerate() {
        let n = ms.iter().map(|m| m.n_steps).min().unwrap();
        let k = (r.unit() * n as f64) as u64;
        let what = |stage: &str, l: usize| format!("group {g}, step {k}, lane {l}: {stage}");
        let runs = run_to(ms, k);
        let mref: [&Model<f64>; L] = core::array::from_fn(|l| &ms[l]);
        let ml: Model<F> = pack(&mref);
        let sl0: State<F> = pack(&core::array::from_fn::<_, L, _>(|l| &runs[l].0));
        let ol0: StepOut<F> = pack(&core::array::from_fn::<_, L, _>(|l| &runs[l].1));
        let mut acc_l: Accumulator<F> = pack(&core::array::from_fn::<_, L, _>(|l| &runs[l].2));
        let t = F64s::from_fn(|l| k as f64 * ms[l].dt);
        let quarter_car = ms[0].quarter_car;
        quarter += quarter_car as usize;
        let sc: Vec<ScalarStages> = (0..L)
            .map(|l| scalar_stages(&ms[l], &runs[l], k, &mut r))
            .collect();
        // Stage by stage on lanes, from the packed scalar inputs.
        let (mut sl, mut ol) = (sl0, ol0);
        let d = driver_inputs(&ml, &mut sl, &mut ol, t);
        for l in 0..L {
            check(
                &what("driver_inputs", l),
                (
                    sc[l].d.steer,
                    sc[l].d.command,
                    sc[l].d.force_demand,
                    sc[l].d.v_ref,
                ),
                (
                    d.steer.0[l],
                    d.command.0[l],
                    d.force_demand.0[l],
                    d.v_ref.0[l],
                ),
                TRANSCENDENTAL_TOL,
            );
            check(
                &what("driver state", l),
                sc[l].s_before.drv,
                sl.drv.lane(l),
                TRANSCENDENTAL_TOL,
            );
        }
        let steer_in = F64s::from_fn(|l| sc[l].d.steer);
        let steer = steer_angles(&ml, steer_in);
        let fz_body = body_loads(
            &ml,
            &sl0,
            &AxleMotion::of(&ml, &sl0),
            ml.drag_k * sl0.vx * sl0.vx.abs(),
        );
        let mut ol_loads = ol0;
        let loads = normal_loads(&ml, &sl0, &mut ol_loads);
        let loads_tol = if quarter_car { TRANSCENDENTAL_TOL } else { 0.0 };
        exact_loads += (!quarter_car) as usize;
        for l in 0..L {
            check(
                &what("steer_angles", l),
                steer_scalar(&sc[l].steer),
                steer_lane(&steer, l),
                TRANSCENDENTAL_TOL,
            );
            check(
                &what("body_loads", l),
                sc[l].fz_body,
                lane_a(&fz_body, l),
                0.0,
            );
            check(
                &what("normal_loads", l),
                loads_scalar(&sc[l].loads),
                loads_lane(&loads, l),
                loads_tol,
            );
            check(
                &what("normal_loads fz", l),
                sc[l].o_before.fz,
                lane_a(&ol_loads.fz, l),
                loads_tol,
            );
            assert_eq!(
                sc[l].o_before.lifted,
                ol_loads.lifted.lane(l),
                "{}",
                what("lifted", l)
            );
        }
        // Slips from the scalar steer and loads.
        let steer_p = steer_pack(core::array::from_fn(|l| &sc[l].steer));
        let loads_p = loads_pack(core::array::from_fn(|l| &sc[l].loads));
        let s_in: State<F> = pack(&core::array::from_fn::<_, L, _>(|l| &runs[l].0));
        let mut s_slip = s_in;
        // The output of the last step with o.fz as the scalar normal loads left it.
        let mut o_slip: StepOut<F> = pack(&core::array::from_fn::<_, L, _>(|l| &runs[l].1));
        o_slip.fz = packed(core::array::from_fn(|l| &sc[l].o_before.fz));
        let w = slips(&ml, &mut s_slip, &mut o_slip, &steer_p);
        for l in 0..L {
            check(
                &what("slips", l),
                wheels_scalar(&sc[l].w),
                wheels_lane(&w, l),
                TRANSCENDENTAL_TOL,
            );
            check(
                &what("slips kappa", l),
                sc[l].o_before.kappa,
                lane_a(&o_slip.kappa, l),
                TRANSCENDENTAL_TOL,
            );
            check(
                &what("slips alpha", l),
                sc[l].o_before.alpha,
                lane_a(&o_slip.alpha, l),
                TRANSCENDENTAL_TOL,
            );
        }
        // Tires from the scalar slips.
        let w_p = wheels_pack(core::array::from_fn(|l| &sc[l].w));
        let mut o_tire = o_slip;
        o_tire.kappa = packed(core::array::from_fn(|l| &sc[l].o_before.kappa));
        o_tire.alpha = packed(core::array::from_fn(|l| &sc[l].o_before.alpha));
        let tr = tires(&ml, &mut o_tire, &loads_p, &w_p);
        for l in 0..L {
            let t = &sc[l].tr;
            check(
                &what("tires tau", l),
                t.tau,
                lane_a(&tr.tau, l),
                TRANSCENDENTAL_TOL,
            );
            check(
                &what("tires damping", l),
                t.damping,
                lane_a(&tr.damping, l),
                TRANSCENDENTAL_TOL,
            );
            check(
                &what("tires rolling", l),
                t.rolling,
                lane_a(&tr.rolling, l),
                0.0,
            );
            check(
                &what("tires inputs", l),
                t.tins,
                tr.tins.map(|x| x.lane(l)),
                0.0,
            );
            assert_eq!(t.stiff, tr.stiff.lane(l), "{}", what("tires stiff", l));
            check(
                &what("tires o.tire", l),
                sc[l].o_before.tire,
                o_tire.lane(l).tire,
                TRANSCENDENTAL_TOL,
            );
            check(
                &what("tires o.mu", l),
                sc[l].o_before.mu,
                lane_a(&o_tire.mu, l),
                0.0,
            );
        }
        // The body and its parts from the state before it.
        let sb: State<F> = pack(&core::array::from_fn::<_, L, _>(|l| &sc[l].s_before));
        let ob: StepOut<F> = pack(&core::array::from_fn::<_, L, _>(|l| &sc[l].o_before));
        let f = BodyForces {
            fx: F64s::from_fn(|l| sc[l].f.fx),
            fy: F64s::from_fn(|l| sc[l].f.fy),
            mz: F64s::from_fn(|l| sc[l].f.mz),
            p_brake: F64s::from_fn(|l| sc[l].f.p_brake),
        };
        let (mut s_body, mut o_body) = (sb, ob);
        body(&ml, &mut s_body, &mut o_body, &loads_p, &f);
        let (mut s_rp, mut s_kp, mut s_qc) = (sb, sb, sb);
        roll_pitch(&ml, &mut s_rp, &loads_p);
        kinematic_path(&ml, &mut s_kp, &steer_p);
        quarter_cars(&ml, &mut s_qc, &loads_p);
        let mut acc_s = acc_l;
        let so: State<F> = pack(&core::array::from_fn::<_, L, _>(|l| &sc[l].s_after));
        let oo: StepOut<F> = pack(&core::array::from_fn::<_, L, _>(|l| &sc[l].o_after));
        acc_s.update(&ml, &so, &oo);
        acc_l = acc_s;
        for l in 0..L {
            check(
                &what("body", l),
                sc[l].s_after,
                s_body.lane(l),
                TRANSCENDENTAL_TOL,
            );
            check(
                &what("body out", l),
                (sc[l].o_after.ax, sc[l].o_after.ay, sc[l].o_after.yaw_accel),
                (o_body.ax.0[l], o_body.ay.0[l], o_body.yaw_accel.0[l]),
                0.0,
            );
            check(&what("roll_pitch", l), sc[l].s_rp, s_rp.lane(l), 0.0);
            check(
                &what("kinematic_path", l),
                sc[l].s_kp,
                s_kp.lane(l),
                TRANSCENDENTAL_TOL,
            );
            check(&what("quarter_cars", l), sc[l].s_qc, s_qc.lane(l), 0.0);
            check(
                &what("Accumulator::update", l),
                sc[l].acc,
                acc_l.lane(l),
                0.0,
            );
            assert_eq!(
                sc[l].acc.finish(&ms[l]).map(f64::to_bits),
                acc_l.lane(l).finish(&ms[l]).map(f64::to_bits),
                "{}",
                what("metrics", l)
            );
        }
    }
    assert!(
        quarter > 0 && exact_loads > 0,
        "quarter-car groups {quarter}, static {exact_loads}"
    );
}
