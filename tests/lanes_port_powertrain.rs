//! The powertrain (reference/src/powertrain.rs) and the driver
//! (reference/src/driver.rs) on f64 lanes against the scalar f64 oracle:
//! groups of four models of the random agreement sets (every powertrain and
//! maneuver kind; the lanes of a group share the discrete settings, as the
//! lane backend groups them) are evaluated at random inputs and states drawn
//! per lane, edges included (SOC at the thermostat's band, engine at idle,
//! gear at the shift time); each lane's results and new state are the scalar
//! call's, bit for bit (the sine-with-dwell steer, the one transcendental
//! function here, within 2 ulp of the amplitude).

// Lane l of every value is compared with the scalar call of lane l.
#![allow(clippy::needless_range_loop)]

mod agreement_sets;

use agreement_sets::{agreement_set, Rng};
use diffsweep_reference::cycle::DriveCycle;
use diffsweep_reference::driver::{driver, DriverModel, DriverOut, DriverState, Sensed};
use diffsweep_reference::lanes::{F64s, M64s, U32s};
use diffsweep_reference::maps::ComponentMaps;
use diffsweep_reference::powertrain::{
    battery_step, charge_limit, discharge_limit, engine_max_torque, engine_torque, fuel_rate,
    gear_ratio, genset_step, internal_resistance, limit_by_battery, motor_efficiency,
    motor_electric_power, open_circuit_voltage, shift, PowertrainModel, PowertrainOut,
    PowertrainState,
};
use diffsweep_reference::sim::{Model, State};
use diffsweep_reference::{ManeuverKind, Powertrain, SpeedControl};

/// Lanes per group.
const L: usize = 4;
type F = F64s<L>;

/// A scalar model field gathered into lanes: numbers lane by lane, the
/// group's discrete settings (equal in every lane) as they are.
trait Gather: Sized {
    type Lanes;
    fn gather(xs: [&Self; L]) -> Self::Lanes;
}

impl Gather for f64 {
    type Lanes = F;
    fn gather(xs: [&f64; L]) -> F {
        F64s::from_fn(|l| *xs[l])
    }
}

impl<A: Gather, const K: usize> Gather for [A; K] {
    type Lanes = [A::Lanes; K];
    fn gather(xs: [&[A; K]; L]) -> [A::Lanes; K] {
        core::array::from_fn(|k| A::gather(core::array::from_fn(|l| &xs[l][k])))
    }
}

macro_rules! uniform {
    ($($t:ty),*) => {$(
        impl Gather for $t {
            type Lanes = $t;
            fn gather(xs: [&$t; L]) -> $t {
                *xs[0]
            }
        }
    )*};
}
uniform!(
    bool,
    u32,
    Powertrain,
    ManeuverKind,
    SpeedControl,
    ComponentMaps,
    Option<&'static DriveCycle>
);

macro_rules! gather_struct {
    ($src:expr, $ty:ident { $($f:ident),* $(,)? }) => {
        $ty { $( $f: Gather::gather(core::array::from_fn(|l| &$src[l].$f)), )* }
    };
}

fn gather_pt(ms: [&PowertrainModel<f64>; L]) -> PowertrainModel<F> {
    gather_struct!(
        ms,
        PowertrainModel {
            kind,
            has_battery,
            motor_eff,
            motor_peak_torque,
            motor_max_speed,
            capacity_as,
            v_nom,
            r_int,
            p_discharge,
            p_charge,
            eta_coulomb,
            soc0,
            aux,
            soc_min,
            soc_max,
            brake_max,
            brake_share,
            regen_fade,
            e_pmax,
            e_wp,
            e_wmax,
            e_stall,
            e_idle,
            e_inertia,
            e_friction,
            bsfc_min,
            bsfc,
            idle_fuel,
            fuel_density,
            g_power,
            g_speed,
            g_eff,
            g_crank,
            g_kp,
            g_ki,
            gears,
            n_gears,
            upshift,
            light_upshift,
            downshift,
            min_gear_time,
            gb_eff,
            motor_map_scale,
            fuel_map_scale,
            fuel_map_torque_relative,
            fuel_map_flow,
            soc_table_scale,
            pack_mass,
            maps,
        }
    )
}

fn gather_driver(ms: [&DriverModel<f64>; L]) -> DriverModel<F> {
    gather_struct!(
        ms,
        DriverModel {
            kind,
            speed_control,
            v_hold,
            throttle,
            pedal_rise,
            amplitude,
            rate,
            t0,
            dwell,
            freq,
            radius,
            speed_kp,
            speed_ki,
            yaw_kp,
            yaw_ki,
            wheelbase,
            lane_preview,
            cycle_kp,
            cycle_ki,
            cycle_kd,
            cycle_ff,
            mass,
            drag_k,
            roll_force,
            grade_force,
            v_roll_floor,
            cycle,
        }
    )
}

fn gather_pt_state(s: &[PowertrainState<f64>; L]) -> PowertrainState<F> {
    PowertrainState {
        soc: F64s::from_fn(|l| s[l].soc),
        engine_speed: F64s::from_fn(|l| s[l].engine_speed),
        engine_on: M64s::from_fn(|l| s[l].engine_on),
        speed_int: F64s::from_fn(|l| s[l].speed_int),
        p_gen: F64s::from_fn(|l| s[l].p_gen),
        gear: U32s(core::array::from_fn(|l| s[l].gear)),
        gear_time: F64s::from_fn(|l| s[l].gear_time),
    }
}

fn gather_driver_state(s: &[DriverState<f64>; L]) -> DriverState<F> {
    DriverState {
        speed_int: F64s::from_fn(|l| s[l].speed_int),
        yaw_int: F64s::from_fn(|l| s[l].yaw_int),
        cycle_err_prev: F64s::from_fn(|l| s[l].cycle_err_prev),
        saturated: M64s::from_fn(|l| s[l].saturated),
        cycle_cursor: s[0].cycle_cursor,
    }
}

/// Every valid model of the agreement sets (with and without combustion).
fn models() -> Vec<Model<f64>> {
    [false, true]
        .iter()
        .flat_map(|&c| agreement_set(false, c))
        .filter_map(|v| Model::<f64>::new(&v.params, &v.config).ok())
        .collect()
}

/// The models in groups of `L` that share `key` (groups of fewer dropped).
fn groups<K: PartialEq + Copy>(
    ms: &[Model<f64>],
    key: impl Fn(&Model<f64>) -> K,
) -> Vec<[&Model<f64>; L]> {
    let mut keys: Vec<K> = Vec::new();
    let mut buckets: Vec<Vec<&Model<f64>>> = Vec::new();
    for m in ms {
        let k = key(m);
        match keys.iter().position(|x| *x == k) {
            Some(i) => buckets[i].push(m),
            None => {
                keys.push(k);
                buckets.push(vec![m]);
            }
        }
    }
    buckets
        .iter()
        .flat_map(|b| b.chunks_exact(L).map(|c| core::array::from_fn(|l| c[l])))
        .collect()
}

#[track_caller]
fn same(scalar: f64, lanes: F, l: usize, what: &str) {
    assert_eq!(
        scalar.to_bits(),
        lanes.0[l].to_bits(),
        "{what}, lane {l}: scalar {scalar:e}, lanes {:e}",
        lanes.0[l]
    );
}

fn same_pt_state(s: &PowertrainState<f64>, v: &PowertrainState<F>, l: usize, what: &str) {
    same(s.soc, v.soc, l, &format!("{what}: soc"));
    same(
        s.engine_speed,
        v.engine_speed,
        l,
        &format!("{what}: engine_speed"),
    );
    same(s.speed_int, v.speed_int, l, &format!("{what}: speed_int"));
    same(s.p_gen, v.p_gen, l, &format!("{what}: p_gen"));
    same(s.gear_time, v.gear_time, l, &format!("{what}: gear_time"));
    assert_eq!(
        s.engine_on,
        v.engine_on.lane(l),
        "{what}: engine_on, lane {l}"
    );
    assert_eq!(s.gear, v.gear.0[l], "{what}: gear, lane {l}");
}

fn same_pt_out(s: &PowertrainOut<f64>, v: &PowertrainOut<F>, l: usize, what: &str) {
    same(s.fuel_rate, v.fuel_rate, l, &format!("{what}: fuel_rate"));
    same(
        s.engine_speed,
        v.engine_speed,
        l,
        &format!("{what}: engine_speed"),
    );
    assert_eq!(
        s.engine_on,
        v.engine_on.lane(l),
        "{what}: engine_on, lane {l}"
    );
    assert_eq!(
        s.engine_start,
        v.engine_start.lane(l),
        "{what}: engine_start, lane {l}"
    );
}

/// A value near `edge` (exactly on it a third of the time), else in [lo, hi].
fn near(r: &mut Rng, edge: f64, lo: f64, hi: f64) -> f64 {
    match r.below(3) {
        0 => edge,
        1 => edge * (1.0 + r.range(-1e-3, 1e-3)),
        _ => r.range(lo, hi),
    }
}

/// A random powertrain state of model `pm` (SOC, engine speed and gear time
/// often at the edges where the model switches).
fn random_pt_state(r: &mut Rng, pm: &PowertrainModel<f64>) -> PowertrainState<f64> {
    let soc_edge = if r.chance(0.5) {
        pm.soc_min
    } else {
        pm.soc_max
    };
    let w_edge = if r.chance(0.5) { pm.e_idle } else { pm.g_speed };
    PowertrainState {
        soc: near(r, soc_edge, 0.0, 1.0),
        engine_speed: near(r, w_edge, 0.0, 1.3 * pm.e_wmax),
        engine_on: r.chance(0.5),
        speed_int: r.range(-20.0, 20.0),
        p_gen: r.range(-2e4, 8e4),
        gear: 1 + r.below(pm.n_gears.max(1) as usize) as u32,
        gear_time: near(r, pm.min_gear_time, 0.0, 3.0 * pm.min_gear_time),
    }
}

/// Four draws, one per lane.
fn draw(r: &mut Rng, f: impl FnMut(&mut Rng, usize) -> f64) -> [f64; L] {
    let mut f = f;
    core::array::from_fn(|l| f(r, l))
}

const DRAWS: usize = 40;

#[test]
fn powertrain_on_lanes_is_the_scalar_powertrain_in_every_lane() {
    let ms = models();
    let gs = groups(&ms, |m| (m.pt.kind, m.pt.n_gears));
    let mut r = Rng(0x7077_7274);
    let mut kinds = Vec::new();
    for (g, group) in gs.iter().enumerate() {
        let pms: [&PowertrainModel<f64>; L] = core::array::from_fn(|l| &group[l].pt);
        let pm = gather_pt(pms);
        if !kinds.contains(&pm.kind) {
            kinds.push(pm.kind);
        }
        for k in 0..DRAWS {
            let what = format!("group {g} ({:?}), draw {k}", pm.kind);
            let tq = draw(&mut r, |r, l| r.range(-1.2, 1.2) * pms[l].motor_peak_torque);
            let w = draw(&mut r, |r, l| r.range(-0.1, 1.1) * pms[l].motor_max_speed);
            let we = draw(&mut r, |r, l| {
                near(r, pms[l].e_stall, 0.0, 1.1 * pms[l].e_wmax)
            });
            let soc = draw(&mut r, |r, _| r.range(-0.05, 1.05));
            let p = draw(&mut r, |r, _| r.range(-1.5e5, 3e5));
            let th = draw(&mut r, |r, _| r.range(-0.2, 1.2));
            let dt = F64s::from_fn(|l| group[l].dt);
            let (tq_v, w_v, we_v) = (F64s(tq), F64s(w), F64s(we));
            let (soc_v, p_v, th_v) = (F64s(soc), F64s(p), F64s(th));
            let locked = M64s::from_fn(|l| (k + l) % 2 == 0);
            let states: [PowertrainState<f64>; L] =
                core::array::from_fn(|l| random_pt_state(&mut r, pms[l]));
            let mut sv = gather_pt_state(&states);
            let eff = motor_efficiency(&pm, tq_v, w_v);
            let pel = motor_electric_power(&pm, tq_v, w_v);
            let lim = limit_by_battery(&pm, &sv, tq_v, w_v);
            let ocv = open_circuit_voltage(&pm, soc_v);
            let rint = internal_resistance(&pm, soc_v);
            let dis = discharge_limit(&pm, soc_v);
            let chg = charge_limit(&pm, soc_v);
            let emax = engine_max_torque(&pm, we_v);
            let etq = engine_torque(&pm, th_v, we_v, locked);
            let fuel = fuel_rate(&pm, F64s(tq).map(f64::abs), we_v);
            let ratio = gear_ratio(&pm, sv.gear);
            let mut sb = sv;
            let (ib, loss) = battery_step(&pm, &mut sb, p_v, dt);
            let mut sg = sv;
            let mut og = PowertrainOut::<F>::default();
            let pgen = genset_step(&pm, &mut sg, dt, &mut og);
            shift(&pm, &mut sv, we_v, th_v, dt);
            for l in 0..L {
                let ps = pms[l];
                let what = &what;
                same(
                    motor_efficiency(ps, tq[l], w[l]),
                    eff,
                    l,
                    &format!("{what}: motor_efficiency"),
                );
                same(
                    motor_electric_power(ps, tq[l], w[l]),
                    pel,
                    l,
                    &format!("{what}: p_motor"),
                );
                same(
                    limit_by_battery(ps, &states[l], tq[l], w[l]),
                    lim,
                    l,
                    &format!("{what}: limit_by_battery"),
                );
                same(
                    open_circuit_voltage(ps, soc[l]),
                    ocv,
                    l,
                    &format!("{what}: ocv"),
                );
                same(
                    internal_resistance(ps, soc[l]),
                    rint,
                    l,
                    &format!("{what}: r_int"),
                );
                same(
                    discharge_limit(ps, soc[l]),
                    dis,
                    l,
                    &format!("{what}: discharge_limit"),
                );
                same(
                    charge_limit(ps, soc[l]),
                    chg,
                    l,
                    &format!("{what}: charge_limit"),
                );
                same(
                    engine_max_torque(ps, we[l]),
                    emax,
                    l,
                    &format!("{what}: engine_max_torque"),
                );
                same(
                    engine_torque(ps, th[l], we[l], locked.lane(l)),
                    etq,
                    l,
                    &format!("{what}: engine_torque"),
                );
                same(
                    fuel_rate(ps, tq[l].abs(), we[l]),
                    fuel,
                    l,
                    &format!("{what}: fuel_rate"),
                );
                same(
                    gear_ratio(ps, states[l].gear),
                    ratio,
                    l,
                    &format!("{what}: gear_ratio"),
                );
                let mut s = states[l];
                let (i_s, loss_s) = battery_step(ps, &mut s, p[l], group[l].dt);
                same(i_s, ib, l, &format!("{what}: battery current"));
                same(loss_s, loss, l, &format!("{what}: battery loss"));
                same_pt_state(&s, &sb, l, &format!("{what}: battery_step"));
                let mut s = states[l];
                let mut o = PowertrainOut::<f64>::default();
                same(
                    genset_step(ps, &mut s, group[l].dt, &mut o),
                    pgen,
                    l,
                    &format!("{what}: p_gen"),
                );
                same_pt_state(&s, &sg, l, &format!("{what}: genset_step"));
                same_pt_out(&o, &og, l, &format!("{what}: genset_step"));
                let mut s = states[l];
                shift(ps, &mut s, we[l], th[l], group[l].dt);
                same_pt_state(&s, &sv, l, &format!("{what}: shift"));
            }
        }
    }
    for kind in [
        Powertrain::Ideal,
        Powertrain::Electric,
        Powertrain::SeriesHybrid,
        Powertrain::Combustion,
    ] {
        assert!(kinds.contains(&kind), "no group of {kind:?}");
    }
}

fn same_driver(s: &DriverOut<f64>, v: &DriverOut<F>, l: usize, what: &str, steer_tol: f64) {
    let ds = (s.steer - v.steer.0[l]).abs();
    assert!(
        ds <= steer_tol || s.steer.to_bits() == v.steer.0[l].to_bits(),
        "{what}: steer, lane {l}: scalar {:e}, lanes {:e}",
        s.steer,
        v.steer.0[l]
    );
    same(s.command, v.command, l, &format!("{what}: command"));
    same(
        s.force_demand,
        v.force_demand,
        l,
        &format!("{what}: force_demand"),
    );
    same(s.v_ref, v.v_ref, l, &format!("{what}: v_ref"));
}

#[test]
fn driver_on_lanes_is_the_scalar_driver_in_every_lane() {
    let ms = models();
    let gs = groups(&ms, |m| {
        (
            m.driver.kind,
            m.driver.speed_control,
            m.driver.cycle.map(|c| c as *const DriveCycle),
            m.dt.to_bits(),
        )
    });
    let mut r = Rng(0x6472_6976);
    let mut kinds = Vec::new();
    for (g, group) in gs.iter().enumerate() {
        let dms: [&DriverModel<f64>; L] = core::array::from_fn(|l| &group[l].driver);
        let dm = gather_driver(dms);
        if !kinds.contains(&dm.kind) {
            kinds.push(dm.kind);
        }
        let dt = group[0].dt;
        let mut states: [DriverState<f64>; L] =
            core::array::from_fn(|l| State::initial(group[l]).drv);
        let mut sv = gather_driver_state(&states);
        // Steps over the whole maneuver (the steer profiles' corners), a few
        // hundred per group, the cursor of a cycle moving forward.
        let n = 300usize;
        let stride = ((group[0].n_steps as usize) / n).max(1);
        for k in 0..n {
            let t = (k * stride) as f64 * dt;
            let what = format!("group {g} ({:?}), t = {t}", dm.kind);
            let vx = draw(&mut r, |r, _| r.range(-1.0, 40.0));
            let yaw = draw(&mut r, |r, _| r.range(-1.0, 1.0));
            let y = draw(&mut r, |r, _| r.range(-3.0, 3.0));
            let heading = draw(&mut r, |r, _| r.range(-0.5, 0.5));
            let sat = M64s::from_fn(|l| (k + l) % 3 == 0);
            sv.saturated = sat;
            let seen = Sensed {
                vx: F64s(vx),
                yaw_rate: F64s(yaw),
                y: F64s(y),
                sin_heading: F64s(heading.map(f64::sin)),
                cos_heading: F64s(heading.map(f64::cos)),
            };
            let out = driver(&dm, &mut sv, F64s::splat(t), &seen, F64s::splat(dt));
            for l in 0..L {
                states[l].saturated = sat.lane(l);
                let seen_l = Sensed {
                    vx: vx[l],
                    yaw_rate: yaw[l],
                    y: y[l],
                    sin_heading: heading[l].sin(),
                    cos_heading: heading[l].cos(),
                };
                let o = driver(dms[l], &mut states[l], t, &seen_l, dt);
                let tol = 2.0 * f64::EPSILON * dms[l].amplitude.abs();
                same_driver(&o, &out, l, &what, tol);
                same(
                    states[l].speed_int,
                    sv.speed_int,
                    l,
                    &format!("{what}: speed_int"),
                );
                same(
                    states[l].yaw_int,
                    sv.yaw_int,
                    l,
                    &format!("{what}: yaw_int"),
                );
                same(
                    states[l].cycle_err_prev,
                    sv.cycle_err_prev,
                    l,
                    &format!("{what}: cycle_err_prev"),
                );
                assert_eq!(
                    states[l].cycle_cursor, sv.cycle_cursor,
                    "{what}: cycle cursor"
                );
            }
        }
    }
    assert!(kinds.len() >= 8, "maneuver kinds covered: {kinds:?}");
}
