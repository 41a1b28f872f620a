//! The driveline's solves (reference/src/driveline.rs) on f64 lanes against
//! the scalar f64 oracle, bit for bit: coupling bounds, the prepared system,
//! the active-set friction solve (per-lane stick sets, warm starts and retry),
//! the sensitivities, the open solve and the motor envelope. Each trial packs
//! four different scalar driveline models and inputs into `F64s<4>` lanes
//! and checks that every lane is exactly the scalar call. The trials are drawn
//! so that the lanes of one group take different paths (some stick, some
//! slip, some need more active-set iterations), and the test asserts that
//! they did.

#![allow(clippy::needless_range_loop)]

use diffsweep_reference::driveline::{
    active_set, coupling_bounds, finish_driveline, motor_envelope, open_sensitivity,
    prepare_driveline, shaft_sensitivity, shift_shaft, solve_open, solve_spd, CouplingBounds,
    DrivePrep, DriveSolve, DrivelineModel, SpinInputs,
};
use diffsweep_reference::lanes::pack::{pack, Lanes};
use diffsweep_reference::lanes::{F64s, M64s};
use diffsweep_reference::{preset, DiffKind, Drive, Layout, Params};

#[path = "common/splitmix.rs"]
mod splitmix;
use splitmix::SplitMix64 as Rng;

const N: usize = 4;
type L = F64s<N>;
/// Trials per layout.
const TRIALS: usize = 1500;

/// Lane `l` of a lane value.
fn lane(x: L, l: usize) -> f64 {
    x.0[l]
}

fn lanes_of(f: impl Fn(usize) -> f64) -> L {
    F64s::from_fn(f)
}

fn flags_of(f: impl Fn(usize) -> bool) -> M64s<N> {
    M64s::from_fn(f)
}

#[track_caller]
fn same(what: &str, got: f64, want: f64) {
    assert_eq!(
        got.to_bits(),
        want.to_bits(),
        "{what}: lanes {got:e}, scalar {want:e}"
    );
}

/// The layouts: every coupling kind at some place, and the open layout.
fn layouts() -> Vec<Layout> {
    use DiffKind::*;
    let lay = |front, center, rear, drive| Layout {
        front,
        center,
        rear,
        drive,
    };
    vec![
        lay(Torsen, Active, ClutchLsd, Drive::Awd),
        lay(Locked, Viscous, Torsen, Drive::Awd),
        lay(ClutchLsd, ClutchLsd, Active, Drive::Awd),
        lay(Open, Locked, Open, Drive::Awd),
        lay(Open, Open, Viscous, Drive::Rwd),
        lay(Active, Open, Open, Drive::FrontPrimary),
        lay(Open, Open, Open, Drive::Awd),
    ]
}

/// A preset's parameters with the driveline, motor and coupling parameters
/// drawn around it (a clutch ramp of zero now and then behind the front: the
/// torque dependence of that coupling then differs between the lanes).
fn random_params(r: &mut Rng, base: &Params) -> Params {
    let mut p = *base;
    let d = &mut p.driveline;
    d.center_torque_ratio = r.range(0.5, 2.0);
    d.front_torque_ratio = r.range(0.8, 1.25);
    d.rear_torque_ratio = r.range(0.8, 1.25);
    d.reduction_ratio = r.range(4.0, 12.0);
    d.final_drive_front = r.range(0.8, 1.2);
    d.final_drive_rear = r.range(0.8, 1.2);
    d.efficiency = r.range(0.85, 0.98);
    p.motor.rotor_inertia_kgm2 = r.range(0.02, 0.2);
    p.motor.peak_torque_nm = r.range(100.0, 600.0);
    p.motor.peak_power_w = r.range(5e4, 4e5);
    p.motor.max_speed_radps = r.range(800.0, 2000.0);
    for place in ["front", "center", "rear"] {
        let mut set = |key: &str, v: f64| p.set(&format!("diff.{place}_{key}"), v).unwrap();
        set("tbr", r.range(1.2, 5.0));
        set("viscous_c", r.range(5.0, 200.0));
        set("viscous_n", r.range(0.3, 1.5));
        set("clutch_preload_nm", r.range(0.0, 400.0));
        // The front ramp stays positive: the group's `torque_dependent` (a
        // discrete setting the lanes share) is then the same in every lane.
        let ramp = r.range(0.01, 1.0);
        let zero_ramp = place != "front" && r.chance(0.3);
        set("clutch_ramp", if zero_ramp { 0.0 } else { ramp });
        set("active_gain_nms", r.range(5.0, 100.0));
        set("active_lag_s", r.range(0.01, 0.2));
        set("active_max_nm", r.range(100.0, 2000.0));
    }
    p
}

/// One lane's inputs of a wheel-spin update.
#[derive(Clone, Copy)]
struct Inputs {
    jw: f64,
    shaft: f64,
    omega: [f64; 4],
    tau: [f64; 4],
    damping: [f64; 4],
    eval_dw: [f64; 4],
    t_in: [f64; 3],
    active_cap: [f64; 3],
    guess: [bool; 3],
}

fn random_inputs(r: &mut Rng) -> Inputs {
    let base = r.range(-30.0, 60.0);
    // Wheel speeds close together (couplings near sticking) or far apart.
    let spread = if r.chance(0.5) { 0.05 } else { 20.0 };
    Inputs {
        jw: r.range(0.5, 2.5),
        shaft: r.range(-800.0, 1500.0),
        omega: core::array::from_fn(|_| base + r.range(-spread, spread)),
        tau: core::array::from_fn(|_| r.range(-2500.0, 2500.0)),
        damping: core::array::from_fn(|_| {
            if r.chance(0.3) {
                r.range(0.0, 1.0)
            } else {
                r.range(0.0, 4e4)
            }
        }),
        eval_dw: core::array::from_fn(|_| r.range(-0.5, 0.5)),
        t_in: core::array::from_fn(|_| r.range(-3000.0, 3000.0)),
        active_cap: core::array::from_fn(|_| r.range(-50.0, 800.0)),
        guess: core::array::from_fn(|_| r.chance(0.5)),
    }
}

fn check_bounds(b: &CouplingBounds<L>, want: &[CouplingBounds<f64>; N]) {
    for l in 0..N {
        for k in 0..3 {
            assert_eq!(b.friction[k], want[l].friction[k], "friction {k}");
            same("bounds lo", lane(b.lo[k], l), want[l].lo[k]);
            same("bounds hi", lane(b.hi[k], l), want[l].hi[k]);
            same("bounds visc", lane(b.visc[k], l), want[l].visc[k]);
        }
    }
}

fn check_prep(p: &DrivePrep<L>, want: &[DrivePrep<f64>; N]) {
    for l in 0..N {
        for r in 0..5 {
            for i in 0..4 {
                same("prep x", lane(p.x[r][i], l), want[l].x[r][i]);
            }
        }
        for j in 0..3 {
            for k in 0..3 {
                same("prep w", lane(p.w[j][k], l), want[l].w[j][k]);
            }
            same("prep v", lane(p.v[j], l), want[l].v[j]);
        }
    }
}

fn check_solve(s: &DriveSolve<L>, want: &[DriveSolve<f64>; N]) {
    for l in 0..N {
        for i in 0..4 {
            same("dw", lane(s.dw[i], l), want[l].dw[i]);
        }
        for k in 0..3 {
            same("torque", lane(s.torque[k], l), want[l].torque[k]);
            same("slip_end", lane(s.slip_end[k], l), want[l].slip_end[k]);
            assert_eq!(s.stick[k].lane(l), want[l].stick[k], "stick {k}");
        }
    }
}

/// How often the lanes of a group went different ways.
#[derive(Default, Debug)]
struct Variety {
    /// Coupled trials.
    coupled: usize,
    /// Trials whose lanes ended with different stick sets.
    mixed_stick: usize,
    /// Trials whose lanes' first active-set attempt settled in some lanes only.
    mixed_settled: usize,
}

fn spin_inputs<'a, T: Copy>(jw: T, dt: T, shaft: T, arrays: &'a [[T; 4]; 4]) -> SpinInputs<'a, T> {
    SpinInputs {
        jw,
        dt,
        shaft_torque: shaft,
        omega: &arrays[0],
        tau: &arrays[1],
        damping: &arrays[2],
        eval_dw: &arrays[3],
    }
}

/// One trial: four lanes of one layout, every driveline function on lanes
/// against the scalar calls.
fn trial(r: &mut Rng, base: &Params, layout: &Layout, variety: &mut Variety) {
    let dt = 1e-3;
    let models: [DrivelineModel<f64>; N] =
        core::array::from_fn(|_| DrivelineModel::new(&random_params(r, base), layout));
    let dl: DrivelineModel<L> = pack(&models.each_ref());
    for m in &models {
        assert!(dl.fits(m), "the lanes' discrete settings differ");
    }
    let inp: [Inputs; N] = core::array::from_fn(|_| random_inputs(r));
    let arrays: [[[f64; 4]; 4]; N] =
        core::array::from_fn(|l| [inp[l].omega, inp[l].tau, inp[l].damping, inp[l].eval_dw]);
    let arrays_l: [[L; 4]; 4] =
        core::array::from_fn(|a| core::array::from_fn(|i| lanes_of(|l| arrays[l][a][i])));
    let omega_l = arrays_l[0];
    let dt_l = L::splat(dt);
    let jw_l = lanes_of(|l| inp[l].jw);
    let shaft_l = lanes_of(|l| inp[l].shaft);
    let t_in_l: [L; 3] = core::array::from_fn(|k| lanes_of(|l| inp[l].t_in[k]));
    let cap_l: [L; 3] = core::array::from_fn(|k| lanes_of(|l| inp[l].active_cap[k]));
    let guess_l: [M64s<N>; 3] = core::array::from_fn(|k| flags_of(|l| inp[l].guess[k]));

    // Per-coupling quantities and the motor.
    for k in 0..3 {
        let td = dl.coupling[k].torque_dependent();
        let slip = dl.coupling[k].slip_speed(&omega_l);
        for l in 0..N {
            assert_eq!(td.lane(l), models[l].coupling[k].torque_dependent());
            same(
                "slip_speed",
                lane(slip, l),
                models[l].coupling[k].slip_speed(&inp[l].omega),
            );
        }
    }
    let wm = dl.motor_speed(&omega_l);
    let env = motor_envelope(&dl, wm * L::splat(30.0));
    for l in 0..N {
        let wm_s = models[l].motor_speed(&inp[l].omega);
        same("motor_speed", lane(wm, l), wm_s);
        same(
            "motor_envelope",
            lane(env, l),
            motor_envelope(&models[l], wm_s * 30.0),
        );
    }

    let u_l = spin_inputs(jw_l, dt_l, shaft_l, &arrays_l);
    let u = |l: usize| spin_inputs(inp[l].jw, dt, inp[l].shaft, &arrays[l]);
    if !dl.has_couplings {
        let sol = solve_open(&dl, &u_l);
        let want: [DriveSolve<f64>; N] = core::array::from_fn(|l| solve_open(&models[l], &u(l)));
        check_solve(&sol, &want);
        let sens = open_sensitivity(&dl, jw_l, dt_l, &arrays_l[2]);
        for l in 0..N {
            let want = open_sensitivity(&models[l], inp[l].jw, dt, &arrays[l][2]);
            for i in 0..4 {
                same("open_sensitivity", lane(sens[i], l), want[i]);
            }
        }
        return;
    }
    variety.coupled += 1;

    let bounds = coupling_bounds(&dl, &omega_l, &t_in_l, &cap_l);
    let bounds_s: [CouplingBounds<f64>; N] = core::array::from_fn(|l| {
        coupling_bounds(&models[l], &inp[l].omega, &inp[l].t_in, &inp[l].active_cap)
    });
    check_bounds(&bounds, &bounds_s);

    let prep = prepare_driveline(&dl, &u_l, &bounds);
    let prep_s: [DrivePrep<f64>; N] =
        core::array::from_fn(|l| prepare_driveline(&models[l], &u(l), &bounds_s[l]));
    check_prep(&prep, &prep_s);

    let sol = finish_driveline(&dl, dt_l, &omega_l, &prep, &bounds, &guess_l);
    let sol_s: [DriveSolve<f64>; N] = core::array::from_fn(|l| {
        finish_driveline(
            &models[l],
            dt,
            &inp[l].omega,
            &prep_s[l],
            &bounds_s[l],
            &inp[l].guess,
        )
    });
    check_solve(&sol, &sol_s);
    if (1..N).any(|l| sol_s[l].stick != sol_s[0].stick) {
        variety.mixed_stick += 1;
    }

    // The first attempt on its own (from the guess), its settled flags per lane.
    let t0: [L; 3] = core::array::from_fn(|k| lanes_of(|l| inp[l].t_in[k] * 0.1));
    let guess_f: [M64s<N>; 3] =
        core::array::from_fn(|k| flags_of(|l| inp[l].guess[k] && bounds.friction[k]));
    let st = active_set(&prep, &bounds, guess_f, t0);
    let mut settled = [false; N];
    for l in 0..N {
        let guess_s: [bool; 3] = core::array::from_fn(|k| inp[l].guess[k] && bounds.friction[k]);
        let st_s = active_set(
            &prep_s[l],
            &bounds_s[l],
            guess_s,
            core::array::from_fn(|k| inp[l].t_in[k] * 0.1),
        );
        settled[l] = st_s.settled;
        assert_eq!(st.settled.lane(l), st_s.settled, "settled");
        for k in 0..3 {
            same("active_set t", lane(st.t[k], l), st_s.t[k]);
            assert_eq!(st.stick[k].lane(l), st_s.stick[k], "active_set stick");
        }
    }
    if settled.iter().any(|&s| s) && settled.iter().any(|&s| !s) {
        variety.mixed_settled += 1;
    }

    // The sensitivity with the final stick sets, and a shifted shaft torque
    // re-solved from the previous stick sets.
    let sens = shaft_sensitivity(&dl, dt_l, &prep, &sol.stick);
    let mut shifted = prep;
    let delta = lanes_of(|l| -0.3 * inp[l].shaft);
    shift_shaft(&dl, &mut shifted, delta);
    let again = finish_driveline(&dl, dt_l, &omega_l, &shifted, &bounds, &sol.stick);
    let again_s: [DriveSolve<f64>; N] = core::array::from_fn(|l| {
        let want = shaft_sensitivity(&models[l], dt, &prep_s[l], &sol_s[l].stick);
        for i in 0..4 {
            same("shaft_sensitivity", lane(sens[i], l), want[i]);
        }
        let mut p = prep_s[l];
        shift_shaft(&models[l], &mut p, -0.3 * inp[l].shaft);
        finish_driveline(
            &models[l],
            dt,
            &inp[l].omega,
            &p,
            &bounds_s[l],
            &sol_s[l].stick,
        )
    });
    check_solve(&again, &again_s);
}

#[test]
fn driveline_solves_on_lanes_are_the_scalar_ones_bit_for_bit() {
    let base = preset("suv").unwrap();
    let mut r = Rng(0x5eed_d1ff);
    let mut variety = Variety::default();
    for layout in layouts() {
        for _ in 0..TRIALS {
            trial(&mut r, &base, &layout, &mut variety);
        }
    }
    println!("{variety:?}");
    // The lanes of a group must have gone different ways, or the masks were
    // not tested.
    assert!(variety.mixed_stick > variety.coupled / 20, "{variety:?}");
    assert!(variety.mixed_settled > 0, "{variety:?}");
}

#[test]
fn spd_solve_on_lanes_is_the_scalar_one_bit_for_bit() {
    let mut r = Rng(42);
    for _ in 0..2000 {
        let mats: [[[f64; 4]; 4]; N] = core::array::from_fn(|_| {
            let m: [[f64; 4]; 4] =
                core::array::from_fn(|_| core::array::from_fn(|_| r.range(-1.0, 1.0)));
            // MᵀM + εI: symmetric positive definite.
            let eps = r.range(1e-6, 2.0);
            core::array::from_fn(|i| {
                core::array::from_fn(|j| {
                    (0..4).map(|k| m[k][i] * m[k][j]).sum::<f64>() + if i == j { eps } else { 0.0 }
                })
            })
        });
        let rhs: [[[f64; 4]; 2]; N] = core::array::from_fn(|_| {
            core::array::from_fn(|_| core::array::from_fn(|_| r.range(-10.0, 10.0)))
        });
        let a: [[L; 4]; 4] =
            core::array::from_fn(|i| core::array::from_fn(|j| lanes_of(|l| mats[l][i][j])));
        let b: [[L; 4]; 2] =
            core::array::from_fn(|q| core::array::from_fn(|i| lanes_of(|l| rhs[l][q][i])));
        let x = solve_spd(a, b);
        for l in 0..N {
            let want = solve_spd(mats[l], rhs[l]);
            for q in 0..2 {
                for i in 0..4 {
                    same("solve_spd", lane(x[q][i], l), want[q][i]);
                }
            }
        }
    }
}
