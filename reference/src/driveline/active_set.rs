//! The friction couplings' torques of a prepared wheel-spin update: the
//! active-set solve of the box-constrained problem on the end-of-step slip
//! speeds (docs/model.md §6), over `Num`, so each lane keeps its own stick
//! set and stops at its own settled iteration.

use super::{solve3, CouplingBounds, DrivePrep, DriveSolve, DrivelineModel, ACTIVE_SET_ITERATIONS};
use crate::config::DiffKind;
use crate::real::{each, Flag, Mask, Num};

/// The friction torques of a prepared update: a box-constrained problem on the
/// end-of-step slip speeds (stick: gᵀ(ω + Δω) = 0 with T within [lo, hi]; slip:
/// T at the bound in the direction of slip), solved by an active-set iteration
/// warm-started from `guess` (e.g. the previous step's stick set; slipping
/// elements start at the bound in the direction of their free slip speed);
/// should that not settle, a second attempt starts with every element stuck.
/// Then Δω and the end slip speeds.
#[inline(always)]
pub fn finish_driveline<T: Num>(
    d: &DrivelineModel<T>,
    dt: T,
    omega: &[T; 4],
    prep: &DrivePrep<T>,
    bounds: &CouplingBounds<T>,
    guess: &[Flag<T>; 3],
) -> DriveSolve<T> {
    let zero = T::zero();
    let (x, v) = (&prep.x, &prep.v);
    let friction: [Flag<T>; 3] = bounds.friction.map(Flag::<T>::splat);
    let stick0: [Flag<T>; 3] = each(|k| guess[k] & friction[k]);
    // Slipping start: at the bound in the direction of the free slip speed.
    let t0: [T; 3] = each(|k| {
        let at_bound = T::select(v[k].gt(zero), bounds.hi[k], bounds.lo[k]);
        T::select(friction[k] & !stick0[k], at_bound, zero)
    });
    let any_friction = bounds.friction[0] || bounds.friction[1] || bounds.friction[2];
    let mut st = ActiveSet {
        stick: stick0,
        t: t0,
        settled: Flag::<T>::splat(!any_friction),
    };
    if !st.settled.all() {
        st = active_set(prep, bounds, st.stick, st.t);
    }
    if !st.settled.all() {
        // Second attempt, every element stuck, for the lanes that did not settle.
        let retry = active_set(prep, bounds, friction, [zero; 3]);
        st = st.or_where(!st.settled, &retry);
    }
    let t = st.t;
    let mut dw = x[0];
    for k in 0..3 {
        for i in 0..4 {
            dw[i] -= dt * x[2 + k][i] * t[k];
        }
    }
    let end: [T; 4] = each(|i| omega[i] + dw[i]);
    let mut out = DriveSolve {
        dw,
        torque: t,
        slip_end: [zero; 3],
        stick: st.stick,
    };
    for k in 0..3 {
        out.slip_end[k] = d.coupling[k].slip_speed(&end);
        if d.coupling[k].kind == DiffKind::Viscous {
            out.torque[k] = bounds.visc[k] * out.slip_end[k];
        }
    }
    out
}

/// The active-set state of the friction solve: which elements stick, the
/// torques (N·m), and whether the iteration settled (per lane).
#[derive(Clone, Copy, Debug)]
pub struct ActiveSet<T: Num> {
    pub stick: [Flag<T>; 3],
    pub t: [T; 3],
    pub settled: Flag<T>,
}

impl<T: Num> ActiveSet<T> {
    /// `o` in the lanes of `take`, `self` in the others.
    #[inline(always)]
    pub fn or_where(&self, take: Flag<T>, o: &Self) -> Self {
        ActiveSet {
            stick: each(|k| (take & o.stick[k]) | (!take & self.stick[k])),
            t: each(|k| T::select(take, o.t[k], self.t[k])),
            settled: (take & o.settled) | (!take & self.settled),
        }
    }
}

/// Up to [`ACTIVE_SET_ITERATIONS`] active-set iterations from (stick, t): one
/// attempt of [`finish_driveline`]. Each lane stops at its own settled
/// iteration (its state is then held) while the others go on.
#[inline(always)]
pub fn active_set<T: Num>(
    prep: &DrivePrep<T>,
    bounds: &CouplingBounds<T>,
    stick_in: [Flag<T>; 3],
    t_in: [T; 3],
) -> ActiveSet<T> {
    let mut st = ActiveSet {
        stick: stick_in,
        t: t_in,
        settled: Flag::<T>::splat(false),
    };
    for _ in 0..ACTIVE_SET_ITERATIONS {
        let (next, changed) = active_set_iteration(prep, bounds, &st);
        let running = !st.settled;
        st = st.or_where(running, &next);
        st.settled = st.settled | (running & !changed);
        if st.settled.all() {
            break;
        }
    }
    st
}

/// One active-set iteration: solve the stuck elements' torques, release those
/// beyond a bound; if none was released, stick the slipping ones whose end
/// speed reversed. The new state and, per lane, whether the set changed.
#[inline(always)]
fn active_set_iteration<T: Num>(
    prep: &DrivePrep<T>,
    bounds: &CouplingBounds<T>,
    st: &ActiveSet<T>,
) -> (ActiveSet<T>, Flag<T>) {
    let zero = T::zero();
    let (w, v) = (&prep.w, &prep.v);
    let mut stick = st.stick;
    let mut t = st.t;
    // Solve W_SS T_S = v_S − W_SB T_B (identity rows for the others).
    let mut rs = [zero; 3];
    for j in 0..3 {
        let mut r = v[j];
        for k in 0..3 {
            r = T::select(stick[k], r, r - w[j][k] * t[k]);
        }
        rs[j] = T::select(stick[j], r, t[j]);
    }
    let ts = solve3(stuck_rows(w, &stick), rs);
    for k in 0..3 {
        t[k] = T::select(stick[k], ts[k], t[k]);
    }
    let mut released = Flag::<T>::splat(false);
    for k in 0..3 {
        let beyond = stick[k] & (t[k].gt(bounds.hi[k]) | t[k].lt(bounds.lo[k]));
        t[k] = T::select(beyond, t[k].clamp(bounds.lo[k], bounds.hi[k]), t[k]);
        stick[k] = stick[k] & !beyond;
        released = released | beyond;
    }
    let mut changed = released;
    if !released.all() {
        // A slipping element whose end speed reversed must stick instead.
        for k in 0..3 {
            if bounds.friction[k] {
                let mut vk = v[k];
                for j in 0..3 {
                    vk -= w[k][j] * t[j];
                }
                let wrong =
                    (t[k].ge(bounds.hi[k]) & vk.lt(zero)) | (t[k].le(bounds.lo[k]) & vk.gt(zero));
                let now_stuck = !released & !stick[k] & wrong;
                stick[k] = stick[k] | now_stuck;
                changed = changed | now_stuck;
            }
        }
    }
    let next = ActiveSet {
        stick,
        t,
        settled: st.settled,
    };
    (next, changed)
}

/// The matrix of the stuck couplings' system: row j of a stuck coupling holds
/// W_jk of the stuck k (0 elsewhere), the row of a slipping one is the identity's.
#[inline(always)]
pub(super) fn stuck_rows<T: Num>(w: &[[T; 3]; 3], stick: &[Flag<T>; 3]) -> [[T; 3]; 3] {
    let zero = T::zero();
    let one = T::one();
    let mut ws = [[zero; 3]; 3];
    for j in 0..3 {
        for k in 0..3 {
            let slipping = if j == k { one } else { zero };
            ws[j][k] = T::select(stick[j], T::select(stick[k], w[j][k], zero), slipping);
        }
    }
    ws
}
