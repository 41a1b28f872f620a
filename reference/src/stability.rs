//! The step-size limit of the explicit body update at low speed, and the slip
//! speed floor that keeps it stable (docs/model.md §3, "Low-speed stability").
//!
//! Below the slip speed floor v_ε the tire forces act as stiff dampers on the
//! body: a lateral or yaw velocity v makes a slip angle −v/v_ε and a force
//! −c_α v/v_ε at every tire. The wheels' spins are updated implicitly, but v_x,
//! v_y and ω_z are explicit Euler, which is stable only while dt·λ < 2 for the
//! largest damping rate λ. For the SUV λ ≈ 405 s⁻¹ (yaw), so dt above ≈ 4.9 ms
//! made every drive cycle (which stops and creeps, by design) chatter into a
//! left/right limit cycle that the traction control answered by cutting the
//! torque to zero: the car never left the first stop. The rates scale as 1/v_ε,
//! so the model uses the floor max(v_ε, v_stable(dt)): the parameter where it is
//! stable (every dt ≤ 2 ms for the shipped vehicles), raised just enough where
//! it is not. As dt → 0 the floor is the parameter, so results converge.

use crate::config::{Config, RoadSpec, Surface, TireModel};
use crate::params::Params;
use crate::tire::{TireAxleModel, MU_LOAD_FLOOR};
use crate::G_MPS2;

/// Fraction of the stability limit the explicit update may use (dt·λ ≤ 2·0.8).
pub const STABILITY_MARGIN: f64 = 0.8;

/// Surfaces a road can put under a wheel.
pub fn road_surfaces(road: &RoadSpec) -> Vec<Surface> {
    match road {
        RoadSpec::Uniform { surface } => vec![*surface],
        RoadSpec::Split { left, right } => vec![*left, *right],
        RoadSpec::Transition { first, then } => vec![*first, *then],
        RoadSpec::Patches { base, patches } => std::iter::once(*base)
            .chain(patches.iter().map(|p| p.surface))
            .collect(),
    }
}

/// Largest friction coefficient μ_max a wheel can meet on this road: the peak
/// factor D of its surfaces times the larger side scale.
pub fn max_friction(p: &Params, cfg: &Config) -> f64 {
    max_over_road(p, cfg, |s| s.magic_formula().d)
}

/// The largest of `per_surface` over the road's surfaces, times the larger
/// side friction scale.
fn max_over_road(p: &Params, cfg: &Config, per_surface: impl Fn(Surface) -> f64) -> f64 {
    let scale = p.road.mu_scale_left.max(p.road.mu_scale_right);
    road_surfaces(&cfg.road)
        .into_iter()
        .map(per_surface)
        .fold(0.0, f64::max)
        * scale
}

/// Largest longitudinal slip stiffness per unit load, ∂F_x/∂κ / F_z at κ = 0 (−).
fn max_slip_stiffness_per_load(p: &Params, cfg: &Config) -> f64 {
    max_over_road(p, cfg, |s| {
        let mf = s.magic_formula();
        let shape = match cfg.tire_model {
            TireModel::MagicFormula => mf.b * mf.c,
            TireModel::Exponential => p.tire_front.exp_slip_shape.max(p.tire_rear.exp_slip_shape),
        };
        shape * mf.d
    })
}

/// Smallest slip speed floor (m/s) at which the explicit body update is stable
/// at `p.sim.dt_s`, for a vehicle of total mass `mass_kg` (with its pack).
///
/// Two modes bound it, each damped ∝ 1/v_ε:
/// - lateral and yaw velocity through the cornering stiffness: the largest
///   eigenvalue of (c_α/v_ε)·[[4/m, Σx_i/m], [Σx_i/J_z, Σx_i²/J_z]];
/// - longitudinal and left/right (yaw) velocity through the longitudinal slip
///   stiffness k = (∂F_x/∂κ) at the heaviest static corner, softened by the
///   implicit wheel: each wheel passes at most 1/(v_ε/k + dt r²/J_w) per m/s to
///   the body. The slip uses a speed extrapolated by one step, which lowers this
///   mode's limit from dt·λ < 2 to dt·λ < 2/3.
pub fn stable_slip_floor_mps(p: &Params, cfg: &Config, mass_kg: f64) -> f64 {
    let v = &p.vehicle;
    let dt = p.sim.dt_s;
    let (a, b) = (v.cg_to_front_m, v.cg_to_rear_m);
    let jz = v.yaw_inertia_kgm2;
    // Lateral/yaw block (per unit c_α/v_ε).
    let sx = 2.0 * (a - b);
    let sx2 = 2.0 * (a * a + b * b);
    let (d11, d12, d21, d22) = (4.0 / mass_kg, sx / mass_kg, sx / jz, sx2 / jz);
    let half_trace = 0.5 * (d11 + d22);
    let det = d11 * d22 - d12 * d21;
    let eig = half_trace + (half_trace * half_trace - det).max(0.0).sqrt();
    // The largest cornering stiffness a tire reaches at any load (c₁ F_z0).
    let ky_max = [0, 1]
        .map(|k| TireAxleModel::<f64>::new(&p.tire_axle(k)).ky_peak)
        .into_iter()
        .fold(0.0, f64::max);
    let lateral = ky_max * eig * dt / (2.0 * STABILITY_MARGIN);
    // Longitudinal block: four equal wheels at the heaviest static corner load.
    let l = a + b;
    let fz = 0.5 * mass_kg * G_MPS2 * a.max(b) / l;
    // Load sensitivity of the peak friction at that load (the larger axle's).
    let mu_factor = [0, 1]
        .map(|k| {
            let a = p.tire_axle(k);
            (1.0 + a.friction_load_sensitivity * (fz / a.nominal_load_n - 1.0)).max(MU_LOAD_FLOOR)
        })
        .into_iter()
        .fold(0.0, f64::max);
    let k = max_slip_stiffness_per_load(p, cfg) * mu_factor * fz;
    let half_track = 0.5 * v.track_front_m.max(v.track_rear_m);
    let per_speed = (1.0 / mass_kg).max(half_track * half_track / jz);
    // 4·d·per_speed·dt ≤ (2/3)·margin with d = 1/(v_ε/k + dt r²/J_w).
    let d_max = (2.0 / 3.0) * STABILITY_MARGIN / (4.0 * per_speed * dt);
    let r = p.tire.unloaded_radius_m;
    let longitudinal = k * (1.0 / d_max - dt * r * r / p.tire.wheel_inertia_kgm2);
    lateral.max(longitudinal).max(0.0)
}

/// The slip speed floor the model uses: the parameter, raised to the stable
/// floor where `sim.dt_s` needs it (m/s).
pub fn effective_slip_floor_mps(p: &Params, cfg: &Config, mass_kg: f64) -> f64 {
    p.sim
        .slip_speed_floor_mps
        .max(stable_slip_floor_mps(p, cfg, mass_kg))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::ManeuverKind;
    use crate::presets::{preset, preset_names};

    /// The floor is the parameter for every preset at dt ≤ 2 ms (the steps the
    /// tests and the GPU agreement run at), so those results are unchanged.
    #[test]
    fn presets_keep_their_floor_up_to_2_ms() {
        let cfg = Config::for_maneuver(ManeuverKind::DriveCycle);
        for name in preset_names() {
            let mut p = preset(name).unwrap();
            p.sim.dt_s = 0.002;
            let m = p.vehicle.mass_kg * 1.5;
            let v = stable_slip_floor_mps(&p, &cfg, m);
            assert!(v < p.sim.slip_speed_floor_mps, "{name}: {v}");
        }
    }

    /// SUV with its pack at the 6 ms: the predicted limit (≈ 4.9 ms at
    /// v_ε = 0.5 m/s, found at 5.0–5.1 ms by running US06) needs a higher floor.
    #[test]
    fn suv_needs_a_higher_floor_above_5_ms() {
        let cfg = Config::for_maneuver(ManeuverKind::DriveCycle);
        let mut p = preset("suv").unwrap();
        p.sim.dt_s = 0.006;
        let v = stable_slip_floor_mps(&p, &cfg, 2525.0);
        assert!(v > 0.6 && v < 1.0, "{v}");
    }
}
