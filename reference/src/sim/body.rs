//! The sprung mass's geometry for the roll and pitch of the body
//! (docs/model.md §2): derived once per variant by [`BodyGeometry::new`] for
//! `Model::new`, and the pitch the body starts from.

use super::Model;
use crate::params::{ParamError, Params};
use crate::real::Num;
use crate::G_MPS2;

/// The sprung mass and its roll and pitch geometry (docs/model.md §2), from
/// the parameters and the total mass m (kg, with the pack).
#[derive(Clone, Copy, Debug)]
pub struct BodyGeometry {
    /// m_s = m − 4 m_u (kg).
    pub sprung_mass: f64,
    /// Sprung CG height h_s, from m h_g = m_s h_s + 4 m_u r_0 (m).
    pub sprung_height: f64,
    /// Sprung share of each axle, m_s,f = m b/L − 2 m_u, m_s,r = m a/L − 2 m_u (kg).
    pub sprung_share: [f64; 2],
    /// Roll-axis height under the sprung CG, (m_s,f h_rf + m_s,r h_rr)/m_s (m).
    pub roll_axis_height: f64,
    /// m_s,j h_rj + 2 m_u r_0 per axle (kg·m).
    pub roll_direct: [f64; 2],
    /// m_s h', h' = h_s − roll-axis height (kg·m).
    pub roll_arm_mass: f64,
    /// K_φf + K_φr − m_s g cos α h' (N·m/rad).
    pub roll_stiffness_net: f64,
    /// I_xs + m_s h'² (kg·m²).
    pub roll_inertia: f64,
    /// m_s h_p + 4 m_u r_0 (kg·m).
    pub pitch_direct: f64,
    /// m_s h_p', h_p' = h_s − h_p (kg·m).
    pub pitch_arm_mass: f64,
    /// K_θ − m_s g cos α h_p' (N·m/rad).
    pub pitch_stiffness_net: f64,
    /// I_ys + m_s h_p'² (kg·m²).
    pub pitch_inertia: f64,
}

impl BodyGeometry {
    /// The geometry of a vehicle of total mass `mass` (kg); an error where the
    /// suspension is too soft to hold the sprung mass up against its own
    /// weight's roll or pitch moment (net stiffness ≤ 0).
    pub fn new(p: &Params, mass: f64) -> Result<Self, ParamError> {
        let (v, b) = (&p.vehicle, &p.body);
        let mu = p.suspension.unsprung_mass_kg;
        let r0 = p.tire.unloaded_radius_m;
        let l = v.cg_to_front_m + v.cg_to_rear_m;
        let g_cos = G_MPS2 * p.road.grade_rad.cos();
        let ms = mass - 4.0 * mu;
        let hs = (mass * v.cg_height_m - 4.0 * mu * r0) / ms;
        let share = [
            mass * v.cg_to_rear_m / l - 2.0 * mu,
            mass * v.cg_to_front_m / l - 2.0 * mu,
        ];
        let centres = [b.roll_centre_height_front_m, b.roll_centre_height_rear_m];
        let axis = (share[0] * centres[0] + share[1] * centres[1]) / ms;
        let arm = hs - axis;
        let pitch_arm = hs - b.pitch_centre_height_m;
        let geometry = BodyGeometry {
            sprung_mass: ms,
            sprung_height: hs,
            sprung_share: share,
            roll_axis_height: axis,
            roll_direct: [0, 1].map(|j| share[j] * centres[j] + 2.0 * mu * r0),
            roll_arm_mass: ms * arm,
            roll_stiffness_net: b.roll_stiffness_front_nmprad + b.roll_stiffness_rear_nmprad
                - ms * g_cos * arm,
            roll_inertia: b.roll_inertia_kgm2 + ms * arm * arm,
            pitch_direct: ms * b.pitch_centre_height_m + 4.0 * mu * r0,
            pitch_arm_mass: ms * pitch_arm,
            pitch_stiffness_net: b.pitch_stiffness_nmprad - ms * g_cos * pitch_arm,
            pitch_inertia: b.pitch_inertia_kgm2 + ms * pitch_arm * pitch_arm,
        };
        let soft = |path: &str, value: f64, what: &str, gravity: f64| ParamError {
            path: path.into(),
            value,
            expected: format!(
                "{what} above the sprung mass's gravity moment m_s g h' = {gravity:.0} N·m/rad \
                 (softer, the body would tip over under its own weight)"
            ),
        };
        if geometry.roll_stiffness_net <= 0.0 {
            let gravity = ms * g_cos * arm;
            return Err(soft(
                "body.roll_stiffness_front_nmprad",
                b.roll_stiffness_front_nmprad,
                "a total roll stiffness K_φf + K_φr",
                gravity,
            ));
        }
        if geometry.pitch_stiffness_net <= 0.0 {
            return Err(soft(
                "body.pitch_stiffness_nmprad",
                b.pitch_stiffness_nmprad,
                "a pitch stiffness",
                ms * g_cos * pitch_arm,
            ));
        }
        Ok(geometry)
    }

    /// Steady roll gradient φ/a_y = m_s h' / (K_φf + K_φr − m_s g cos α h') (rad per m/s²).
    pub fn roll_gradient(&self) -> f64 {
        self.roll_arm_mass / self.roll_stiffness_net
    }
}

impl<T: Num> Model<T> {
    /// The body's pitch at rest in equilibrium with the grade and the drag
    /// at the initial speed (rad).
    pub fn initial_pitch(&self) -> T {
        let g = T::from_f64(G_MPS2);
        let drag = self.drag_k * self.v0 * self.v0;
        -(self.pitch_arm_mass * g * self.sin_grade + drag * self.pitch_drag_arm)
            / self.pitch_stiffness_net
    }
}
