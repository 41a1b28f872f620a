//! The body's geometry and the closed forms of its steady roll and load
//! transfer (docs/model.md §2), written from the parameters, not taken from
//! the model, and the steady turn they are checked on: shared by the body and
//! ride tests.
#![allow(dead_code)]

use diffsweep_reference::{
    step, Config, ManeuverKind, Model, Params, State, StepOut, Vertical, G_MPS2,
};

/// The body's geometry as the closed forms need it, from the parameters.
pub struct Closed {
    /// Total mass (kg), sprung mass (kg), unsprung mass of a corner (kg).
    pub mass: f64,
    pub ms: f64,
    pub mu: f64,
    /// Unloaded radius r_0 (m), tracks (m), wheelbase (m).
    pub r0: f64,
    pub track: [f64; 2],
    pub wheelbase: f64,
    /// Sprung share per axle (kg) and roll-centre heights (m).
    pub share: [f64; 2],
    pub centre: [f64; 2],
    /// Sprung CG above the roll axis h' (m), roll stiffness per axle (N·m/rad).
    pub arm: f64,
    pub stiffness: [f64; 2],
}

impl Closed {
    pub fn of(p: &Params) -> Self {
        let (v, b) = (&p.vehicle, &p.body);
        let mass = v.mass_kg; // the default ideal powertrain: no pack
        let mu = p.suspension.unsprung_mass_kg;
        let r0 = p.tire.unloaded_radius_m;
        let l = v.cg_to_front_m + v.cg_to_rear_m;
        let ms = mass - 4.0 * mu;
        // m h_g = m_s h_s + 4 m_u r_0.
        let hs = (mass * v.cg_height_m - 4.0 * mu * r0) / ms;
        // The sprung CG lies where the whole CG and the unsprung masses put it.
        let xs = -(2.0 * mu * v.cg_to_front_m - 2.0 * mu * v.cg_to_rear_m) / ms;
        let share = [
            ms * (v.cg_to_rear_m + xs) / l,
            ms * (v.cg_to_front_m - xs) / l,
        ];
        let centre = [b.roll_centre_height_front_m, b.roll_centre_height_rear_m];
        // Roll axis through the two roll centres, at the sprung CG.
        let axis = centre[0] + (centre[1] - centre[0]) * (v.cg_to_front_m - xs) / l;
        Closed {
            mass,
            ms,
            mu,
            r0,
            track: [v.track_front_m, v.track_rear_m],
            wheelbase: l,
            share,
            centre,
            arm: hs - axis,
            stiffness: [b.roll_stiffness_front_nmprad, b.roll_stiffness_rear_nmprad],
        }
    }

    /// Roll gradient φ/a_y = m_s h' / (K_φf + K_φr − m_s g h') (rad per m/s²).
    pub fn roll_gradient(&self) -> f64 {
        self.ms * self.arm / (self.stiffness[0] + self.stiffness[1] - self.ms * G_MPS2 * self.arm)
    }

    /// Steady transfer to the outer wheel of axle j at lateral acceleration
    /// a_y (N): (m_s,j h_rj + 2 m_u r_0) a_y + K_φj φ, over the track.
    pub fn axle_transfer(&self, j: usize, ay: f64) -> f64 {
        let roll = self.roll_gradient() * ay;
        ((self.share[j] * self.centre[j] + 2.0 * self.mu * self.r0) * ay + self.stiffness[j] * roll)
            / self.track[j]
    }
}

impl Closed {
    /// Steady roll φ (rad) and each axle's transfer to the outer wheel ΔF_j
    /// (N) at lateral acceleration `ay` when the wheels stand on tires of
    /// vertical stiffness `k_t` (N/m) and the suspension acts on the body's
    /// roll relative to each axle's (the quarter cars): the outer tire
    /// compresses by ΔF_j/k_t and the inner extends as much, so the axle rolls
    /// φ_u,j = 2 ΔF_j/(k_t t_j), with
    ///   ΔF_j t_j = D_j a_y + K_φj (φ − φ_u,j),
    ///   (K_φf + K_φr − m_s g h') φ = m_s h' a_y + Σ_j K_φj φ_u,j,
    /// D_j = m_s,j h_rj + 2 m_u r_0; solved for φ, then ΔF_j.
    pub fn on_tires(&self, k_t: f64, ay: f64) -> (f64, [f64; 2]) {
        let k = self.stiffness;
        let t = self.track;
        let d = [0, 1].map(|j| self.share[j] * self.centre[j] + 2.0 * self.mu * self.r0);
        // ΔF_j = (D_j a_y + K_j φ)/e_j.
        let e = [0, 1].map(|j| t[j] + 2.0 * k[j] / (k_t * t[j]));
        let net = k[0] + k[1] - self.ms * G_MPS2 * self.arm;
        let lhs = net
            - (0..2)
                .map(|j| 2.0 * k[j] * k[j] / (k_t * t[j] * e[j]))
                .sum::<f64>();
        let rhs = self.ms * self.arm
            + (0..2)
                .map(|j| 2.0 * k[j] * d[j] / (k_t * t[j] * e[j]))
                .sum::<f64>();
        let roll = rhs / lhs * ay;
        (roll, [0, 1].map(|j| (d[j] * ay + k[j] * roll) / e[j]))
    }
}

/// A steady turn of 100 m at lateral acceleration `ay`: the step loop run
/// for 12 s on the normal-load model `vertical`, then the body roll, the lateral acceleration and each axle's
/// half load difference averaged over the last 2 s.
pub fn steady_turn(p: &Params, ay: f64, vertical: Vertical) -> (f64, f64, [f64; 2]) {
    let mut p = *p;
    p.maneuver.initial_speed_mps = (ay * 100.0).sqrt();
    p.maneuver.radius_m = 100.0;
    p.maneuver.duration_s = 12.0;
    p.maneuver.steer_start_s = 0.5;
    let mut cfg = Config::for_maneuver(ManeuverKind::SteadyTurn);
    cfg.vertical = vertical;
    let m = Model::<f64>::new(&p, &cfg).expect("valid vehicle");
    let mut s = State::initial(&m);
    let mut o = StepOut::default();
    let (mut roll, mut lat, mut dz, mut n) = (0.0, 0.0, [0.0; 2], 0.0);
    for k in 0..m.n_steps {
        step(&m, &mut s, &mut o);
        if k >= m.n_steps - 2000 {
            roll += s.roll;
            lat += o.ay;
            dz[0] += 0.5 * (o.fz[1] - o.fz[0]);
            dz[1] += 0.5 * (o.fz[3] - o.fz[2]);
            n += 1.0;
        }
    }
    (roll / n, lat / n, dz.map(|x| x / n))
}
