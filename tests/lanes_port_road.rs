//! The road (`RoadModel::surface_at`, `RoadModel::height_at`) on f64 lanes
//! against the scalar f64 oracle: for every road kind, groups of four
//! different roads of that kind (surfaces, side scales, split line,
//! transition, patches, height profile and roughness drawn per lane) are asked at random
//! ground points, points on the boundaries included; each lane's surface and
//! friction scale are the scalar road's, bit for bit, its height and slope
//! within 4 ulp of the profile's scale (the lanes' sin/cos, docs/lanes.md).

// Lane l of every value is compared with the scalar call of lane l.
#![allow(clippy::needless_range_loop)]

use diffsweep_reference::config::{Patch, RoadSpec, MAX_PATCHES};
use diffsweep_reference::lanes::{F64s, M64s};
use diffsweep_reference::road::{RoadModel, SurfaceCoef, ROUGH_BANDS};
use diffsweep_reference::tire::gather_surfaces;
use diffsweep_reference::{preset, Mask, Params};

#[path = "common/splitmix.rs"]
mod splitmix;
use splitmix::SplitMix64 as Rng;

/// Lanes per group.
const L: usize = 4;
/// Road groups per kind, and points asked per group.
const GROUPS: usize = 200;
const POINTS: usize = 50;

/// A road of kind `kind` (0 uniform, 1 split, 2 transition, 3 patches with
/// `n_patches` patches) with its parameters drawn, rough if `rough` is 1.
fn random_road(r: &mut Rng, kind: usize, n_patches: usize, rough: f64) -> RoadModel<f64> {
    let mut p: Params = preset("suv").unwrap();
    p.road.mu_scale_left = r.range(0.2, 1.5);
    p.road.mu_scale_right = r.range(0.2, 1.5);
    p.road.split_y_m = r.range(-2.0, 2.0);
    p.road.transition_x_m = r.range(-5.0, 5.0);
    p.road.wave_amplitude_m = r.range(0.0, 0.1);
    p.road.wave_length_m = r.range(0.5, 20.0);
    p.road.roughness_m3 = rough * r.range(1e-6, 1e-3);
    p.road.profile_seed = r.range(0.0, 1e6).floor();
    let spec = match kind {
        0 => RoadSpec::Uniform {
            surface: r.surface(),
        },
        1 => RoadSpec::Split {
            left: r.surface(),
            right: r.surface(),
        },
        2 => RoadSpec::Transition {
            first: r.surface(),
            then: r.surface(),
        },
        _ => RoadSpec::Patches {
            base: r.surface(),
            patches: (0..n_patches)
                .map(|_| {
                    let (x0, y0) = (r.range(-6.0, 6.0), r.range(-3.0, 3.0));
                    Patch {
                        x_m: [x0, x0 + r.range(0.0, 4.0)],
                        y_m: [y0, y0 + r.range(0.0, 2.0)],
                        surface: r.surface(),
                    }
                })
                .collect(),
        },
    };
    RoadModel::new(&spec, &p)
}

fn lanes(f: impl FnMut(usize) -> f64) -> F64s<L> {
    F64s::from_fn(f)
}

/// A per-side, per-band table of the roads, road `l` in lane `l`.
fn bands<const B: usize>(
    roads: &[RoadModel<f64>; L],
    table: impl Fn(&RoadModel<f64>) -> &[[f64; B]; 2],
) -> [[F64s<L>; B]; 2] {
    core::array::from_fn(|side| core::array::from_fn(|k| lanes(|l| table(&roads[l])[side][k])))
}

/// The roads of a group, road `l` in lane `l` (they share kind and patch count).
fn gather(roads: &[RoadModel<f64>; L]) -> RoadModel<F64s<L>> {
    let bands = |t: fn(&RoadModel<f64>) -> &[[f64; ROUGH_BANDS]; 2]| bands(roads, t);
    let surf = |k: usize| gather_surfaces(core::array::from_fn(|l| &roads[l].surf[k]));
    let patch_surf = core::array::from_fn(|k| {
        gather_surfaces(core::array::from_fn(|l| &roads[l].patch_surf[k]))
    });
    let patch_rect =
        core::array::from_fn(|k| core::array::from_fn(|c| lanes(|l| roads[l].patch_rect[k][c])));
    RoadModel {
        kind: roads[0].kind,
        surf: [surf(0), surf(1)],
        n_patches: roads[0].n_patches,
        patch_rect,
        patch_surf,
        mu_scale_left: lanes(|l| roads[l].mu_scale_left),
        mu_scale_right: lanes(|l| roads[l].mu_scale_right),
        split_y: lanes(|l| roads[l].split_y),
        transition_x: lanes(|l| roads[l].transition_x),
        wave_amplitude: lanes(|l| roads[l].wave_amplitude),
        wave_number: lanes(|l| roads[l].wave_number),
        rough: roads[0].rough,
        rough_amplitude: bands(|r| &r.rough_amplitude),
        rough_wave_number: bands(|r| &r.rough_wave_number),
        rough_phase: bands(|r| &r.rough_phase),
    }
}

/// A ground coordinate: random, or exactly on a boundary of lane `l`'s road.
fn coordinate(r: &mut Rng, edges: &[f64]) -> f64 {
    if !edges.is_empty() && r.chance(0.3) {
        edges[r.below(edges.len())]
    } else {
        r.range(-8.0, 8.0)
    }
}

fn same_surface(a: &SurfaceCoef<f64>, lanes: &SurfaceCoef<F64s<L>>, l: usize, what: &str) {
    let pairs = [
        (a.b, lanes.b),
        (a.c, lanes.c),
        (a.d, lanes.d),
        (a.e, lanes.e),
        (a.cy, lanes.cy),
        (a.ey, lanes.ey),
        (a.ky_scale, lanes.ky_scale),
    ];
    for (k, (s, v)) in pairs.iter().enumerate() {
        assert_eq!(s.to_bits(), v.0[l].to_bits(), "{what}: coefficient {k}");
    }
}

#[test]
fn road_on_lanes_is_the_scalar_road_in_every_lane() {
    let mut r = Rng(0x0ad5_15ce);
    let mut checked = 0;
    for kind in 0..4 {
        for g in 0..GROUPS {
            let n_patches = if kind == 3 { g % (MAX_PATCHES + 1) } else { 0 };
            let roads: [RoadModel<f64>; L] =
                core::array::from_fn(|_| random_road(&mut r, kind, n_patches, (g % 2) as f64));
            let lane_road = gather(&roads);
            for _ in 0..POINTS {
                let xs: [f64; L] = core::array::from_fn(|l| {
                    let mut e = vec![roads[l].transition_x];
                    e.extend(
                        roads[l].patch_rect[..n_patches]
                            .iter()
                            .flat_map(|p| [p[0], p[1]]),
                    );
                    coordinate(&mut r, &e)
                });
                let ys: [f64; L] = core::array::from_fn(|l| {
                    let mut e = vec![roads[l].split_y];
                    e.extend(
                        roads[l].patch_rect[..n_patches]
                            .iter()
                            .flat_map(|p| [p[2], p[3]]),
                    );
                    coordinate(&mut r, &e)
                });
                let sides: [bool; L] = core::array::from_fn(|_| r.chance(0.5));
                let (x, y) = (F64s(xs), F64s(ys));
                let left = M64s::from_fn(|l| sides[l]);
                let (sc, scale) = lane_road.surface_at(x, y, left);
                let side = r.below(2);
                let (q, dq) = lane_road.height_at(x, side);
                let (sc_one_side, _) = lane_road.surface_at(x, y, M64s::splat(true));
                for l in 0..L {
                    let what = format!("kind {kind}, group {g}, lane {l}, ({}, {})", xs[l], ys[l]);
                    let (s_sc, s_scale) = roads[l].surface_at(xs[l], ys[l], sides[l]);
                    same_surface(&s_sc, &sc, l, &what);
                    assert_eq!(s_scale.to_bits(), scale.0[l].to_bits(), "{what}: scale");
                    let (s_sc, _) = roads[l].surface_at(xs[l], ys[l], true);
                    same_surface(&s_sc, &sc_one_side, l, &what);
                    let (s_q, s_dq) = roads[l].height_at(xs[l], side);
                    // The lanes' sin/cos are not libm's: within a few ulp of
                    // the amplitudes (of the slope: times the wave numbers);
                    // the phases are the same operations, so the same bits.
                    let rd = &roads[l];
                    let amp = rd.wave_amplitude * (1.0 + rd.wave_number)
                        + (0..ROUGH_BANDS)
                            .map(|k| {
                                let (a, n) =
                                    (rd.rough_amplitude[side][k], rd.rough_wave_number[side][k]);
                                a * (1.0 + n)
                            })
                            .sum::<f64>();
                    assert!(
                        (s_q - q.0[l]).abs() <= 4.0 * f64::EPSILON * amp,
                        "{what}: q"
                    );
                    assert!(
                        (s_dq - dq.0[l]).abs() <= 4.0 * f64::EPSILON * amp,
                        "{what}: dq"
                    );
                    checked += 1;
                }
            }
        }
    }
    assert_eq!(checked, 4 * GROUPS * POINTS * L);
}
