//! The driveline solve's sub-stages that are written over `Num`, on f64
//! lanes against the scalar f64 oracle, bit for bit. Four variants of one
//! lane group (same discrete settings, different parameters) are simulated
//! by the scalar step to different times; the stages before the driveline
//! solve give each its inputs of the next step, and the sub-stages run on
//! the packed lanes and on each variant alone, in the order
//! `driveline_solve` runs them. The groups are drawn so that the lanes go
//! different ways (braking or not, the traction control active or not,
//! couplings stuck or slipping), and the test asserts that they did.

use super::super::{
    driver_inputs, normal_loads, slips, steer_angles, step, tires as tire_stage, Tires,
    WheelKinematics,
};
use super::*;
use crate::config::{Config, DiffKind, Drive, Layout, ManeuverKind, RoadSpec, Surface};
use crate::cycle::builtin_cycle;
use crate::lanes::pack::{pack, Lanes};
use crate::lanes::{F64s, M64s};
use crate::params::Params;
use crate::powertrain::engine_max_torque;
use crate::presets::preset;
use crate::tire::TireIn;

const N: usize = 4;
type L = F64s<N>;

/// SplitMix64: the groups' draws, the same every run.
struct Rng(u64);

impl Rng {
    fn unit(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }
}

/// One variant just before its driveline solve.
struct Scene {
    m: Model<f64>,
    s: State<f64>,
    o: StepOut<f64>,
    d: DriverOut<f64>,
    w: WheelKinematics<f64>,
    tires: Tires<f64>,
}

/// Variant `p`, `cfg` after `steps` steps, with the stages of the next step
/// up to the driveline solve done.
fn scene(p: &Params, cfg: &Config, steps: usize) -> Scene {
    let m = Model::new(p, cfg).expect("valid variant");
    let mut s = State::initial(&m);
    let mut o = StepOut::default();
    for _ in 0..steps {
        step(&m, &mut s, &mut o);
    }
    let t = (s.k as f64) * m.dt;
    o.t = t;
    let d = driver_inputs(&m, &mut s, &mut o, t);
    let steer = steer_angles(&m, d.steer);
    let loads = normal_loads(&m, &s, &mut o);
    let w = slips(&m, &mut s, &mut o, &steer);
    let tires = tire_stage(&m, &mut o, &loads, &w);
    Scene {
        m,
        s,
        o,
        d,
        w,
        tires,
    }
}

/// The lane form of N scenes.
struct Packed {
    m: Model<L>,
    s: State<L>,
    o: StepOut<L>,
    d: DriverOut<L>,
    w: WheelKinematics<L>,
    tires: Tires<L>,
}

fn lanes_of(f: impl Fn(usize) -> f64) -> L {
    F64s::from_fn(f)
}

fn lanes4(f: impl Fn(usize, usize) -> f64) -> [L; 4] {
    core::array::from_fn(|i| lanes_of(|l| f(l, i)))
}

fn packed(sc: &[Scene; N]) -> Packed {
    let models: Vec<&Model<f64>> = sc.iter().map(|x| &x.m).collect();
    let m: Model<L> = pack(&models);
    for x in sc {
        assert!(m.fits(&x.m), "the group's discrete settings differ");
    }
    Packed {
        m,
        s: pack(&sc.iter().map(|x| &x.s).collect::<Vec<_>>()),
        o: pack(&sc.iter().map(|x| &x.o).collect::<Vec<_>>()),
        d: DriverOut {
            steer: lanes_of(|l| sc[l].d.steer),
            command: lanes_of(|l| sc[l].d.command),
            force_demand: lanes_of(|l| sc[l].d.force_demand),
            v_ref: lanes_of(|l| sc[l].d.v_ref),
        },
        w: WheelKinematics {
            radius: lanes4(|l, i| sc[l].w.radius[i]),
            v_long: lanes4(|l, i| sc[l].w.v_long[i]),
            v_lat: lanes4(|l, i| sc[l].w.v_lat[i]),
            den: lanes4(|l, i| sc[l].w.den[i]),
        },
        tires: Tires {
            tins: core::array::from_fn(|i| {
                TireIn::<L>::gather(&core::array::from_fn(|l| sc[l].tires.tins[i]))
            }),
            tau: lanes4(|l, i| sc[l].tires.tau[i]),
            damping: lanes4(|l, i| sc[l].tires.damping[i]),
            rolling: lanes4(|l, i| sc[l].tires.rolling[i]),
            stiff: M64s::from_fn(|l| sc[l].tires.stiff),
        },
    }
}

#[track_caller]
fn same(what: &str, got: &[L], want: &[[f64; N]]) {
    assert_eq!(got.len(), want.len(), "{what}: lengths");
    for (j, g) in got.iter().enumerate() {
        for l in 0..N {
            assert_eq!(
                g.0[l].to_bits(),
                want[j][l].to_bits(),
                "{what}[{j}] lane {l}: lanes {:e}, scalar {:e}",
                g.0[l],
                want[j][l]
            );
        }
    }
}

/// The values of lane-form `got` against the N scalar forms `want`,
/// flattened by `flat` (values) and `flags` (per-lane flags).
#[track_caller]
fn check<A, B>(
    what: &str,
    got: &A,
    want: &[B; N],
    flat: impl Fn(&A) -> Vec<L>,
    flat_s: impl Fn(&B) -> Vec<f64>,
) {
    let g = flat(got);
    let w: Vec<Vec<f64>> = want.iter().map(flat_s).collect();
    let cols: Vec<[f64; N]> = (0..g.len())
        .map(|j| core::array::from_fn(|l| w[l][j]))
        .collect();
    same(what, &g, &cols);
}

#[track_caller]
fn check_flags(what: &str, got: &[M64s<N>], want: &[[bool; N]]) {
    for (j, g) in got.iter().enumerate() {
        for l in 0..N {
            assert_eq!(g.lane(l), want[j][l], "{what}[{j}] lane {l}");
        }
    }
}

fn flat_brakes<T: Num>(b: &Brakes<T>) -> Vec<T> {
    let mut v = vec![b.fric];
    v.extend(b.tau);
    v.extend(b.k);
    v
}

fn flat_spins<T: Num>(x: &SpinSolve<T>) -> Vec<T> {
    let mut v = Vec::new();
    v.extend(x.tau_s);
    v.extend(x.damp_s);
    v.extend(x.predicted);
    v.extend(x.bounds.lo);
    v.extend(x.bounds.hi);
    v.extend(x.bounds.visc);
    if let Some(p) = &x.prep {
        for r in p.x {
            v.extend(r);
        }
        for r in p.w {
            v.extend(r);
        }
        v.extend(p.v);
    }
    v.extend(x.sol.dw);
    v.extend(x.sol.torque);
    v.extend(x.sol.slip_end);
    v.extend(x.last_eval_dw);
    v
}

/// How often the lanes of a group went different ways.
#[derive(Default, Debug)]
struct Variety {
    groups: usize,
    mixed_braking: usize,
    mixed_tc: usize,
    mixed_stick: usize,
    mixed_saturated: usize,
}

fn mixed(f: impl Fn(usize) -> bool) -> bool {
    (1..N).any(|l| f(l) != f(0))
}

/// The Num sub-stages of one group, lanes against scalars, in the order of
/// `driveline_solve` (the Real ones, combustion_clutch, the engine's torque
/// and the battery limit, are done per lane by the scalar code and packed).
fn run_group(sc: &mut [Scene; N], variety: &mut Variety) {
    let mut pk = packed(sc);
    let (m, dl) = (&pk.m, &pk.m.driveline);
    let combustion = m.pt.kind == Powertrain::Combustion;
    variety.groups += 1;

    let omega_m = dl.motor_speed(&pk.s.omega);
    let omega_s: [f64; N] = core::array::from_fn(|l| sc[l].m.driveline.motor_speed(&sc[l].s.omega));
    same("omega_m", &[omega_m], &[omega_s]);
    let envelope = if combustion {
        L::zero()
    } else {
        motor_envelope(dl, omega_m)
    };
    let envelope_s: [f64; N] = core::array::from_fn(|l| {
        if combustion {
            0.0
        } else {
            motor_envelope(&sc[l].m.driveline, omega_s[l])
        }
    });
    same("envelope", &[envelope], &[envelope_s]);

    // The clutch (a Real stage) per lane, packed.
    let clutch_s: [Clutch<f64>; N] =
        core::array::from_fn(|l| combustion_clutch(&sc[l].m, &sc[l].s, omega_s[l]));
    let clutch = Clutch {
        ig: lanes_of(|l| clutch_s[l].ig),
        w_kin: lanes_of(|l| clutch_s[l].w_kin),
        locked: M64s::from_fn(|l| clutch_s[l].locked),
        w_engine: lanes_of(|l| clutch_s[l].w_engine),
    };

    // Stage 6b.
    let (demand, demand_s): (Demand<L>, [Demand<f64>; N]) = if m.drive_cycle && combustion {
        let max_s: [f64; N] =
            core::array::from_fn(|l| engine_max_torque(&sc[l].m.pt, clutch_s[l].w_engine));
        let dm = combustion_cycle_demand(m, &mut pk.s, &pk.d, &clutch, lanes_of(|l| max_s[l]));
        let ds = core::array::from_fn(|l| {
            let x = &mut sc[l];
            combustion_cycle_demand(&x.m, &mut x.s, &x.d, &clutch_s[l], max_s[l])
        });
        (dm, ds)
    } else if m.drive_cycle {
        let dm = electric_cycle_demand(m, &mut pk.s, &pk.d, envelope);
        let ds = core::array::from_fn(|l| {
            let x = &mut sc[l];
            electric_cycle_demand(&x.m, &mut x.s, &x.d, envelope_s[l])
        });
        (dm, ds)
    } else {
        let dm = Demand {
            command: pk.d.command,
            brake_demand: L::zero(),
        };
        let ds = core::array::from_fn(|l| Demand {
            command: sc[l].d.command,
            brake_demand: 0.0,
        });
        (dm, ds)
    };
    check(
        "demand",
        &demand,
        &demand_s,
        |d| vec![d.command, d.brake_demand],
        |d| vec![d.command, d.brake_demand],
    );
    check_flags(
        "saturated",
        &[pk.s.drv.saturated],
        &[core::array::from_fn(|l| sc[l].s.drv.saturated)],
    );
    if mixed(|l| sc[l].s.drv.saturated) {
        variety.mixed_saturated += 1;
    }

    // Stage 6c (the engine torque and the battery limit per lane by the scalar code).
    let (mut torque, mut torque_s): (Torques<L>, [Torques<f64>; N]) = if combustion {
        let te_s: [f64; N] = core::array::from_fn(|l| {
            let throttle = demand_s[l].command.clamp(0.0, 1.0);
            let c = &clutch_s[l];
            engine_torque(&sc[l].m.pt, throttle, c.w_engine, c.locked)
        });
        let t = engine_shaft_torque(m, &clutch, lanes_of(|l| te_s[l]));
        let ts = core::array::from_fn(|l| engine_shaft_torque(&sc[l].m, &clutch_s[l], te_s[l]));
        (t, ts)
    } else {
        let tm = motor_demand_torque(m, &pk.s, &demand, envelope, omega_m);
        let tm_s: [f64; N] = core::array::from_fn(|l| {
            motor_demand_torque(&sc[l].m, &sc[l].s, &demand_s[l], envelope_s[l], omega_s[l])
        });
        same("motor demand", &[tm], &[tm_s]);
        let t = motor_shaft_torque(m, tm, omega_m);
        let ts = core::array::from_fn(|l| motor_shaft_torque(&sc[l].m, tm_s[l], omega_s[l]));
        (t, ts)
    };
    let flat_t = |t: &Torques<L>| vec![t.tm, t.shaft];
    let flat_ts = |t: &Torques<f64>| vec![t.tm, t.shaft];
    check("torques", &torque, &torque_s, flat_t, flat_ts);

    // Stage 6d.
    let brakes = friction_brakes(m, &pk.s, torque.shaft, demand.brake_demand);
    let brakes_s: [Brakes<f64>; N] = core::array::from_fn(|l| {
        friction_brakes(
            &sc[l].m,
            &sc[l].s,
            torque_s[l].shaft,
            demand_s[l].brake_demand,
        )
    });
    check("brakes", &brakes, &brakes_s, flat_brakes, flat_brakes);
    if mixed(|l| brakes_s[l].fric > 0.0) {
        variety.mixed_braking += 1;
    }

    // Stage 6e.
    let tc = traction_limit(m, &pk.s, &mut torque);
    let tc_s: [bool; N] =
        core::array::from_fn(|l| traction_limit(&sc[l].m, &sc[l].s, &mut torque_s[l]));
    check_flags("tc_active", &[tc], &[tc_s]);
    check("limited torques", &torque, &torque_s, flat_t, flat_ts);
    if mixed(|l| tc_s[l]) {
        variety.mixed_tc += 1;
    }

    // Stage 6f (on the driveline without the engine's inertia: the same
    // function either way).
    active_clutches(dl, &mut pk.s, m.dt);
    for x in sc.iter_mut() {
        active_clutches(&x.m.driveline, &mut x.s, x.m.dt);
    }
    same(
        "clutch_cap",
        &pk.s.clutch_cap,
        &core::array::from_fn::<_, 3, _>(|k| core::array::from_fn(|l| sc[l].s.clutch_cap[k])),
    );

    // Stage 6g.
    let mut spins = first_solve(m, dl, &pk.s, &pk.tires, &brakes, torque.shaft);
    let mut spins_s: [SpinSolve<f64>; N] = core::array::from_fn(|l| {
        let x = &sc[l];
        first_solve(
            &x.m,
            &x.m.driveline,
            &x.s,
            &x.tires,
            &brakes_s[l],
            torque_s[l].shaft,
        )
    });
    check("first solve", &spins, &spins_s, flat_spins, flat_spins);

    // The traction control's cut (stage 6h's search) from the first solve.
    let k_end_s: [[f64; 4]; N] = core::array::from_fn(|l| {
        let x = &sc[l];
        core::array::from_fn(|i| x.w.end_slip(i, x.s.omega[i] + spins_s[l].sol.dw[i]))
    });
    let k_end: [L; 4] = lanes4(|l, i| k_end_s[l][i]);
    let cut = traction_cut(m, dl, &pk.w, &k_end, &spins);
    let cut_s: [f64; N] = core::array::from_fn(|l| {
        let x = &sc[l];
        traction_cut(&x.m, &x.m.driveline, &x.w, &k_end_s[l], &spins_s[l])
    });
    same("traction cut", &[cut], &[cut_s]);

    // Stage 6j.
    torque_passes(m, dl, &pk.s, &pk.o, &pk.w, &pk.tires, &brakes, &mut spins);
    for l in 0..N {
        let x = &sc[l];
        torque_passes(
            &x.m,
            &x.m.driveline,
            &x.s,
            &x.o,
            &x.w,
            &x.tires,
            &brakes_s[l],
            &mut spins_s[l],
        );
    }
    check("torque passes", &spins, &spins_s, flat_spins, flat_spins);
    let stick_s: [[bool; N]; 3] =
        core::array::from_fn(|k| core::array::from_fn(|l| spins_s[l].sol.stick[k]));
    check_flags("stick", &spins.sol.stick, &stick_s);
    if (0..3).any(|k| mixed(|l| stick_s[k][l])) {
        variety.mixed_stick += 1;
    }
}

fn layout(front: DiffKind, center: DiffKind, rear: DiffKind, drive: Drive) -> Layout {
    Layout {
        front,
        center,
        rear,
        drive,
    }
}

/// Group `g` of `cfg`: four variants around `base` with different motor,
/// mass, friction, traction control, brakes and couplings, at different times.
fn group(r: &mut Rng, base: &Params, cfg: &Config, max_steps: f64) -> [Scene; N] {
    core::array::from_fn(|l| {
        let mut p = *base;
        p.vehicle.mass_kg *= r.range(0.8, 1.3);
        p.motor.peak_torque_nm *= r.range(0.7, 1.5);
        p.road.mu_scale_left = r.range(0.6, 1.0);
        p.road.mu_scale_right = p.road.mu_scale_left;
        p.maneuver.slip_limit = if l == 3 { 0.0 } else { r.range(0.05, 0.2) };
        p.brake.max_torque_nm = r.range(2000.0, 12000.0);
        p.brake.regen_fade_speed_mps = r.range(0.0, 5.0);
        for place in ["front", "center", "rear"] {
            let mut set = |key: &str, v: f64| p.set(&format!("diff.{place}_{key}"), v).unwrap();
            set("tbr", r.range(1.5, 4.0));
            set("clutch_preload_nm", r.range(0.0, 200.0));
            set("clutch_ramp", r.range(0.05, 0.8));
            set("active_gain_nms", r.range(10.0, 100.0));
        }
        scene(&p, cfg, r.range(0.0, max_steps) as usize)
    })
}

#[test]
fn num_sub_stages_on_lanes_are_the_scalar_ones_bit_for_bit() {
    use DiffKind::*;
    let suv = preset("suv").unwrap();
    let engine = preset("seed002_engine").unwrap();
    let udds = builtin_cycle("udds").expect("shipped cycle");
    let cycle = |powertrain, layout| Config {
        layout,
        maneuver: ManeuverKind::DriveCycle,
        speed_control: ManeuverKind::DriveCycle.default_speed_control(),
        powertrain,
        cycle: Some(udds),
        ..Config::default()
    };
    let launch = |powertrain, layout| Config {
        layout,
        road: RoadSpec::Split {
            left: Surface::Ice,
            right: Surface::Dry,
        },
        powertrain,
        ..Config::default()
    };
    let cases: [(&Params, Config, f64); 5] = [
        (
            &suv,
            launch(
                Powertrain::Electric,
                layout(Torsen, Active, ClutchLsd, Drive::Awd),
            ),
            3000.0,
        ),
        (
            &suv,
            launch(Powertrain::Ideal, layout(Open, Open, Open, Drive::Awd)),
            3000.0,
        ),
        (
            &suv,
            cycle(
                Powertrain::Electric,
                layout(Locked, Viscous, Torsen, Drive::Awd),
            ),
            40000.0,
        ),
        (
            &suv,
            cycle(Powertrain::Ideal, layout(Open, ClutchLsd, Open, Drive::Awd)),
            40000.0,
        ),
        (
            &engine,
            cycle(
                Powertrain::Combustion,
                layout(ClutchLsd, Open, Open, Drive::Fwd),
            ),
            40000.0,
        ),
    ];
    let mut r = Rng(0x15);
    let mut variety = Variety::default();
    for (base, cfg, max_steps) in cases {
        for _ in 0..6 {
            let mut sc = group(&mut r, base, &cfg, max_steps);
            run_group(&mut sc, &mut variety);
        }
    }
    println!("{variety:?}");
    assert!(variety.mixed_braking > 0, "{variety:?}");
    assert!(variety.mixed_tc > 0, "{variety:?}");
    assert!(variety.mixed_stick > 0, "{variety:?}");
}
