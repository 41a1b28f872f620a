//! The tire law (`tire::tire_input`, `tire::tire_forces_by_lane`) on f64 lanes
//! against the scalar f64 oracle, on 10⁵ random tires of each kind of lane
//! group over every surface and both tire laws (mixed within a group too),
//! edge cases included (zero and tiny load, huge slip, slip angles of ±π/2):
//! the inputs (no transcendental function) are bit-identical, the forces agree
//! within a few ulp of the tire's force scale μF_z; a NaN stays in its lane;
//! the results do not depend on the lane width or the dispatch level.

use diffsweep_reference::lanes::{dispatch, F64s, Kernel, Level, M64s};
use diffsweep_reference::params::TireAxle;
use diffsweep_reference::road::SurfaceCoef;
use diffsweep_reference::tire::{
    gather_surfaces, tire_forces, tire_forces_by_lane, tire_input, TireAxleModel, TireIn, TireOut,
};
use diffsweep_reference::{preset, Surface};

/// Tires per kind of lane group.
const TIRES: usize = 100_000;

/// Largest difference from the oracle of a force (fx, fy, fy0) and of grip,
/// relative to μF_z (−); of ∂F_x/∂κ relative to μF_z·max(B C, A).
/// The largest seen over several seeds is 1.3e-15 (6 ulp of the scale, the grip of the magic formula).
const FORCE_TOL: f64 = 4e-15;

#[path = "common/splitmix.rs"]
mod splitmix;
/// The fixtures' generator (SplitMix64, seeded: the same points every run).
use splitmix::SplitMix64 as Rng;

/// One tire evaluation: its axle's law, surface, side scale, load, slips and law.
#[derive(Clone, Copy)]
struct Case {
    axle: TireAxleModel<f64>,
    surf: SurfaceCoef<f64>,
    scale: f64,
    fz: f64,
    kappa: f64,
    alpha: f64,
    exponential: bool,
}

/// Both axles of every preset.
fn preset_axles() -> Vec<TireAxle> {
    ["suv", "seed002", "seed002_engine"]
        .iter()
        .flat_map(|n| {
            let p = preset(n).unwrap();
            [p.tire_axle(0), p.tire_axle(1)]
        })
        .collect()
}

/// A preset's axle with every parameter drawn around it.
fn random_axle(r: &mut Rng, presets: &[TireAxle]) -> TireAxleModel<f64> {
    let base = presets[r.below(presets.len())];
    let a = TireAxle {
        cornering_stiffness_n_per_rad: base.cornering_stiffness_n_per_rad * r.range(0.5, 2.0),
        cornering_stiffness_load_ratio: r.range(0.5, 3.0),
        nominal_load_n: base.nominal_load_n * r.range(0.5, 2.0),
        friction_load_sensitivity: r.range(-0.4, 0.0),
        relaxation_length_m: r.range(0.0, 1.0),
        exp_slip_shape: r.range(5.0, 40.0),
    };
    TireAxleModel::new(&a)
}

fn random_case(r: &mut Rng, presets: &[TireAxle], law: Option<bool>) -> Case {
    let axle = random_axle(r, presets);
    let surfaces: Vec<Surface> = Surface::ALL.iter().map(|s| s.0).collect();
    let surf = SurfaceCoef::of(surfaces[r.below(surfaces.len())]);
    let fz0 = 1.0 / axle.fz0_inv;
    let fz = match r.below(10) {
        0 => 0.0,
        1 => r.range(0.0, 1e-3),
        _ => r.range(0.0, 3.0 * fz0),
    };
    let kappa = match r.below(10) {
        0 => 0.0,
        1 | 2 => r.signed_log(-8.0, 4.0),
        _ => r.range(-0.4, 0.4),
    };
    let alpha = match r.below(12) {
        0 => 0.0,
        1 => std::f64::consts::FRAC_PI_2 * if r.below(2) == 0 { 1.0 } else { -1.0 },
        2 => r.signed_log(-10.0, 0.2),
        _ => r.range(-0.3, 0.3),
    };
    Case {
        axle,
        surf,
        scale: r.range(0.2, 1.2),
        fz,
        kappa,
        alpha,
        exponential: law.unwrap_or_else(|| r.below(2) == 0),
    }
}

/// The oracle: the step's scalar calls.
fn scalar(c: &Case) -> (TireIn<f64>, TireOut<f64>) {
    let tin = tire_input(&c.axle, &c.surf, c.scale, c.fz, c.kappa, c.alpha);
    (tin, tire_forces(&tin, c.exponential))
}

/// The same tires on N lanes.
#[inline(always)]
fn lanes<const N: usize>(cs: &[Case; N]) -> (TireIn<F64s<N>>, TireOut<F64s<N>>) {
    let axle = TireAxleModel::gather(core::array::from_fn(|l| &cs[l].axle));
    let surf = gather_surfaces(core::array::from_fn(|l| &cs[l].surf));
    let f = |g: fn(&Case) -> f64| F64s::from_fn(|l| g(&cs[l]));
    let tin = tire_input(
        &axle,
        &surf,
        f(|c| c.scale),
        f(|c| c.fz),
        f(|c| c.kappa),
        f(|c| c.alpha),
    );
    let law = M64s::from_fn(|l| cs[l].exponential);
    (tin, tire_forces_by_lane(&tin, law))
}

fn fields(t: &TireIn<f64>) -> [f64; 11] {
    [
        t.kappa,
        t.alpha,
        t.fz,
        t.mu,
        t.b,
        t.c,
        t.e,
        t.cy,
        t.ey,
        t.c_alpha,
        t.exp_shape,
    ]
}

/// Largest relative difference of lane from oracle over the output fields
/// (see FORCE_TOL), and the field's name.
fn difference(o: &TireOut<f64>, l: &TireOut<f64>, tin: &TireIn<f64>) -> (f64, &'static str) {
    let cap = tin.mu * tin.fz;
    let slope = cap * (tin.b * tin.c).max(tin.exp_shape);
    let rel = |a: f64, b: f64, s: f64| {
        if a.to_bits() == b.to_bits() {
            0.0
        } else if s > 0.0 {
            (a - b).abs() / s
        } else {
            f64::INFINITY
        }
    };
    [
        (rel(o.fx, l.fx, cap), "fx"),
        (rel(o.fy, l.fy, cap), "fy"),
        (rel(o.fy0, l.fy0, cap), "fy0"),
        (rel(o.dfx_dkappa, l.dfx_dkappa, slope), "dfx_dkappa"),
        (rel(o.grip, l.grip, 1.0), "grip"),
    ]
    .into_iter()
    .fold((0.0, ""), |a, b| if b.0 > a.0 { b } else { a })
}

fn check_groups(name: &str, law: Option<bool>, seed: u64) {
    const W: usize = 8;
    let mut r = Rng(seed);
    let presets = preset_axles();
    let mut worst = (0.0, "", 0usize);
    for g in 0..TIRES / W {
        let cs: [Case; W] = core::array::from_fn(|_| random_case(&mut r, &presets, law));
        let (tin, out) = lanes(&cs);
        for (l, case) in cs.iter().enumerate() {
            let (sin, sout) = scalar(case);
            let lin = tin.lane(l);
            assert!(
                fields(&sin).map(f64::to_bits) == fields(&lin).map(f64::to_bits),
                "{name}: tire {}: inputs differ: {sin:?} vs {lin:?}",
                g * W + l
            );
            let (d, field) = difference(&sout, &out.lane(l), &sin);
            if d > worst.0 {
                worst = (d, field, g * W + l);
            }
            assert!(
                d <= FORCE_TOL,
                "{name}: tire {} {field}: {d:e} of the scale; oracle {sout:?}, lanes {:?}, input {sin:?}",
                g * W + l,
                out.lane(l)
            );
        }
    }
    println!(
        "{name}: largest difference {:e} ({}, tire {})",
        worst.0, worst.1, worst.2
    );
}

#[test]
fn magic_formula_lanes_agree_with_the_oracle() {
    check_groups("magic formula", Some(false), 1);
}

#[test]
fn exponential_lanes_agree_with_the_oracle() {
    check_groups("exponential", Some(true), 2);
}

#[test]
fn mixed_law_lanes_agree_with_the_oracle() {
    check_groups("mixed laws", None, 3);
}

/// A NaN slip in one lane gives NaN forces there and changes no other lane's bits.
#[test]
fn nan_stays_in_its_lane() {
    const W: usize = 8;
    let mut r = Rng(4);
    let presets = preset_axles();
    for _ in 0..1000 {
        let cs: [Case; W] = core::array::from_fn(|_| random_case(&mut r, &presets, None));
        let (_, clean) = lanes(&cs);
        let mut bad = cs;
        let l_bad = r.below(W);
        bad[l_bad].kappa = f64::NAN;
        let (_, out) = lanes(&bad);
        for l in 0..W {
            let (a, b) = (out.lane(l), clean.lane(l));
            if l == l_bad {
                assert!(
                    a.fx.is_nan() && a.fy.is_nan() && a.dfx_dkappa.is_nan(),
                    "{a:?}"
                );
            } else {
                assert_eq!(format!("{a:?}"), format!("{b:?}"), "lane {l}");
            }
        }
    }
}

/// The tire law on 4 and 8 lanes at one dispatch level: the bits of every lane.
struct Widths<'a>(&'a [Case]);

impl Kernel for Widths<'_> {
    type Output = Vec<u64>;
    #[inline(always)]
    fn run(self) -> Vec<u64> {
        let bits = |o: TireOut<f64>| [o.fx, o.fy, o.fy0, o.dfx_dkappa, o.grip].map(f64::to_bits);
        let mut v = Vec::new();
        for c in self.0.chunks_exact(8) {
            let (_, o8) = lanes::<8>(c.try_into().unwrap());
            for (half, c4) in c.chunks_exact(4).enumerate() {
                let (_, o4) = lanes::<4>(c4.try_into().unwrap());
                for l in 0..4 {
                    let o8l = o8.lane(4 * half + l);
                    assert_eq!(bits(o8l), bits(o4.lane(l)), "4 vs 8 lanes");
                    v.extend(bits(o8l));
                }
            }
        }
        v
    }
}

#[test]
fn lane_width_and_dispatch_level_change_no_bit() {
    let mut r = Rng(5);
    let presets = preset_axles();
    let cs: Vec<Case> = (0..20_000)
        .map(|_| random_case(&mut r, &presets, None))
        .collect();
    let base = dispatch(Level::Baseline, Widths(&cs));
    for l in Level::available() {
        assert!(dispatch(l, Widths(&cs)) == base, "{} differs", l.name());
    }
}
