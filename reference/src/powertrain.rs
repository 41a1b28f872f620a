//! Powertrain and energy: motor efficiency map, battery,
//! friction brakes with regeneration, series-hybrid engine-generator under
//! thermostat control, and seed 002's combustion engine with a gearbox.
//!
//! Kernel name: `powertrain`. Everything here is explicit, per step, after the
//! wheel-spin update has fixed the motor torque: the energy states (SOC,
//! engine speed) are slow next to the wheel dynamics that set the step.
//! Equations, units and sources: docs/model.md §10.

use crate::config::Powertrain;
use crate::maps::{
    bilinear_lanes, fuel_map_scale, linear_lanes, motor_map_scale, soc_table_scale, ComponentMaps,
    MapValue,
};
use crate::params::Params;
use crate::real::{Count, Flag, Mask, Num, Real};

/// Torque fractions |T|/T_peak of the motor map's rows.
pub const MOTOR_MAP_TORQUE: [f64; 6] = [0.05, 0.1, 0.25, 0.5, 0.75, 1.0];
/// Speed fractions |ω|/ω_max of the motor map's columns.
pub const MOTOR_MAP_SPEED: [f64; 7] = [0.02, 0.1, 0.25, 0.4, 0.6, 0.8, 1.0];
/// Motor (with inverter) efficiency relative to `motor.peak_efficiency`, a
/// generic permanent-magnet machine shape: copper losses dominate at high
/// torque and low speed, iron and friction losses at low torque and high speed.
pub const MOTOR_MAP: [[f64; 7]; 6] = [
    [0.60, 0.82, 0.90, 0.92, 0.92, 0.91, 0.89],
    [0.65, 0.88, 0.95, 0.96, 0.96, 0.95, 0.94],
    [0.68, 0.91, 0.98, 0.99, 0.99, 0.98, 0.97],
    [0.64, 0.90, 0.98, 1.00, 1.00, 0.99, 0.98],
    [0.58, 0.87, 0.96, 0.98, 0.98, 0.97, 0.96],
    [0.52, 0.84, 0.94, 0.96, 0.96, 0.95, 0.94],
];

/// SOC points of the open-circuit-voltage curve.
pub const OCV_SOC: [f64; 11] = [0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0];
/// Open-circuit voltage relative to the nominal voltage: a Li-ion NMC cell
/// (3.00, 3.45, 3.55, 3.62, 3.67, 3.72, 3.78, 3.85, 3.93, 4.03, 4.18 V over 3.7 V).
pub const OCV_CURVE: [f64; 11] = [
    0.811, 0.932, 0.959, 0.978, 0.992, 1.005, 1.022, 1.041, 1.062, 1.089, 1.130,
];

/// Torque fractions T/T_max(Ω) of the BSFC map's rows.
pub const BSFC_TORQUE: [f64; 6] = [0.05, 0.1, 0.25, 0.5, 0.75, 1.0];
/// Speed fractions Ω/Ω_p of the BSFC map's columns.
pub const BSFC_SPEED: [f64; 7] = [0.15, 0.3, 0.5, 0.7, 0.9, 1.1, 1.3];
/// Brake-specific fuel consumption relative to `engine.min_bsfc_gpkwh`: a
/// generic spark-ignition shape (best island at half to full load, 50 % of Ω_p).
pub const BSFC_MAP: [[f64; 7]; 6] = [
    [2.90, 2.60, 2.45, 2.50, 2.65, 2.85, 3.10],
    [2.10, 1.85, 1.75, 1.80, 1.90, 2.05, 2.25],
    [1.45, 1.30, 1.25, 1.28, 1.33, 1.42, 1.55],
    [1.25, 1.10, 1.04, 1.06, 1.12, 1.20, 1.30],
    [1.20, 1.05, 1.00, 1.02, 1.08, 1.15, 1.25],
    [1.25, 1.10, 1.03, 1.05, 1.10, 1.18, 1.30],
];

/// Below this SOC the discharge limit tapers to zero (and above 1 − this the charge limit).
pub const SOC_TAPER: f64 = 0.05;

/// Smallest motor peak torque the efficiency map's torque axis is scaled by (N·m).
pub const TORQUE_SCALE_FLOOR_NM: f64 = 1e-9;
/// Smallest motor speed in the electric power of a torque (rad/s).
pub const ELECTRIC_SPEED_FLOOR_RADPS: f64 = 1e-3;
/// Smallest internal resistance in the matched-load power V²/4R (Ω).
pub const R_INT_FLOOR_OHM: f64 = 1e-9;
/// Share of the matched-load power the battery may deliver (−).
pub const MATCHED_POWER_SHARE: f64 = 0.95;
/// Smallest engine torque capacity the genset's throttle is divided by (N·m).
pub const ENGINE_TORQUE_FLOOR_NM: f64 = 1e-6;
/// Engine speed at which the friction torque is fully developed (rad/s).
pub const ENGINE_FRICTION_SPEED_RADPS: f64 = 10.0;

crate::model_structs! {
    /// Powertrain data in the model's number type.
    pub struct PowertrainModel<T> => PowertrainModelGpu {
        /// The powertrain (POWERTRAIN_* on the device).
        kind: Powertrain,
        /// Whether it has a traction battery.
        has_battery: bool,
        /// Motor efficiency map (−; absolute: the relative map times the peak
        /// efficiency), rows MOTOR_MAP_TORQUE, columns MOTOR_MAP_SPEED.
        motor_eff: [[T; 7]; 6],
        /// Motor peak torque (N·m) and largest speed (rad/s), the map's scales.
        motor_peak_torque: T,
        motor_max_speed: T,
        /// Battery capacity (A·s).
        capacity_as: T,
        /// Battery nominal voltage (V) and internal resistance (Ω).
        v_nom: T,
        r_int: T,
        /// Battery's largest discharge and charge power (W).
        p_discharge: T,
        p_charge: T,
        /// Coulombic efficiency of charging (−).
        eta_coulomb: T,
        /// Initial, lowest and highest state of charge (−).
        soc0: T,
        /// Accessory load (W; 0 without a battery).
        aux: T,
        soc_min: T,
        soc_max: T,
        /// Largest friction-brake torque of all wheels together (N·m).
        brake_max: T,
        /// Friction-brake share of each wheel (−, sums to 1).
        brake_share: [T; 4],
        /// Speed below which regeneration fades out (m/s).
        regen_fade: T,
        /// Engine: largest power (W), speed at it (rad/s), largest and stall
        /// speeds (rad/s), idle speed (rad/s), inertia (kg·m²), friction
        /// torque (N·m).
        e_pmax: T,
        e_wp: T,
        e_wmax: T,
        e_stall: T,
        e_idle: T,
        e_inertia: T,
        e_friction: T,
        /// Lowest BSFC (kg/J), and the relative BSFC map (−; rows BSFC_TORQUE,
        /// columns BSFC_SPEED).
        bsfc_min: T,
        bsfc: [[T; 7]; 6],
        /// Idle fuel flow (kg/s).
        idle_fuel: T,
        /// Fuel density (kg/L).
        fuel_density: T,
        /// Genset: electrical power (W), set speed (rad/s), efficiency (−),
        /// crank torque (N·m), PI gains on the speed error giving the
        /// throttle: proportional (s/rad) and integral (1/rad).
        g_power: T,
        g_speed: T,
        g_eff: T,
        g_crank: T,
        g_kp: T,
        g_ki: T,
        /// Gearbox ratios (−; 0 = unused).
        gears: [T; 6],
        /// Gears in use.
        n_gears: u32,
        /// Shift speeds of the engine: full-load and light-load upshift,
        /// downshift (rad/s).
        upshift: T,
        light_upshift: T,
        downshift: T,
        /// Shortest time in gear (s).
        min_gear_time: T,
        /// Gearbox efficiency (−).
        gb_eff: T,
        /// User motor map (`motor.efficiency_map`): what its torque and speed
        /// coordinates are divided by (N·m and rad/s: the peak torque and
        /// largest speed for fraction axes, else 1) and what its values are
        /// multiplied by (`motor.peak_efficiency` for relative values, else 1).
        motor_map_scale: [T; 3],
        /// User fuel map (`engine.fuel_map`): what its speed coordinate is
        /// divided by (rad/s: Ω_p for a fraction axis, else 1) and what its
        /// values are multiplied by (kg/J: the lowest BSFC for relative
        /// values, else 1).
        fuel_map_scale: [T; 2],
        /// Whether the fuel map's torque axis is a fraction of T_max(Ω).
        fuel_map_torque_relative: bool,
        /// Whether the fuel map gives the fuel flow (kg/s) rather than BSFC.
        fuel_map_flow: bool,
        /// User SOC table (`battery.soc_table`): what its OCV (V) and
        /// resistance (Ω) are multiplied by (the nominal voltage and internal
        /// resistance for relative columns, else 1).
        soc_table_scale: [T; 2],
    }
    cpu {
        /// Pack mass added to the vehicle (kg; in Model::mass).
        pack_mass: T,
        /// The user tables (None: the built-in shapes).
        maps: ComponentMaps,
    }
    gpu {
        /// Where the user motor map lies in the chunk's table buffer: offset,
        /// torque points, speed points (0 points: the built-in map; set by the host).
        motor_table: [u32; 3],
        /// The same for the fuel map.
        fuel_table: [u32; 3],
        /// The SOC table: offset, SOC points (0: built-in curves), whether it
        /// has an OCV column, whether it has a resistance column.
        soc_table: [u32; 4],
    }

    /// Energy states carried between steps.
    pub struct PowertrainState<T> => PowertrainStateGpu {
        /// Battery state of charge (−).
        soc: T,
        /// Engine speed (rad/s): the genset's, or the combustion engine's.
        engine_speed: T,
        /// Thermostat state E (series hybrid) / engine fuelled.
        engine_on: Flag<T>,
        /// Integral of the genset's engine-speed error (rad).
        speed_int: T,
        /// Generator electrical power of the last step (W, + charging).
        p_gen: T,
        /// Engaged gear, 1-based (combustion).
        gear: Count<T>,
    }
    cpu {
        /// Time since the last shift (s).
        gear_time: T,
    }
    gpu {
        /// Kahan compensation of `soc` (−; an f32 adaptation, docs/gpu.md).
        soc_comp: f32,
        /// Steps since the last shift (the CPU's `gear_time` is this times
        /// dt; counted exactly, as the time metrics are).
        gear_steps: u32,
    }
}

crate::local_struct! {
    /// What the powertrain did in one step (for metrics and traces).
    pub struct PowertrainOut<T> {
        /// Motor electrical input power (W; negative when regenerating).
        p_motor_elec: T,
        /// Battery terminal power (W, + discharge).
        p_battery: T,
        /// Battery current (A, + discharge).
        i_battery: T,
        /// The battery's I²R loss (W).
        p_battery_loss: T,
        /// Generator electrical output (W, + charging; negative while cranking).
        p_gen: T,
        /// Friction-brake dissipation (W).
        p_brake: T,
        /// Fuel mass flow (kg/s).
        fuel_rate: T,
        /// Engine speed (rad/s; combustion).
        engine_speed: T,
        /// Engaged gear (combustion).
        gear: Count<T>,
        /// Whether the engine is fuelled this step.
        engine_on: Flag<T>,
        /// Whether the engine was started this step.
        engine_start: Flag<T>,
        /// Gear and clutch losses of the combustion path (W).
        p_clutch_loss: T,
    }
}

impl crate::params::Battery {
    /// Mass of the traction pack, C_Ah·V_nom / specific energy (kg).
    pub fn pack_mass_kg(&self) -> f64 {
        self.capacity_ah * self.nominal_voltage_v / self.specific_energy_whpkg
    }
}

impl<T: Real> PowertrainModel<T> {
    /// Derive the powertrain. The relations between its parameters (SOC band,
    /// engine speeds, gear ratios, shift hysteresis) are rules of
    /// `crate::consistency`, checked before this is called.
    pub fn new(p: &Params, kind: Powertrain) -> Self {
        let t = |x: f64| T::from_f64(x);
        let b = &p.battery;
        let e = &p.engine;
        let gb = &p.gearbox;
        let gs = &p.genset;
        let ratios = [
            gb.gear_1, gb.gear_2, gb.gear_3, gb.gear_4, gb.gear_5, gb.gear_6,
        ];
        let n_gears = ratios.iter().take_while(|r| **r > 0.0).count();
        let has_battery = kind.has_battery();
        let pack_mass = if has_battery { b.pack_mass_kg() } else { 0.0 };
        let fs = p.brake.front_share;
        PowertrainModel {
            kind,
            has_battery,
            motor_eff: MOTOR_MAP.map(|r| r.map(|x| t(x * p.motor.peak_efficiency))),
            motor_peak_torque: t(p.motor.peak_torque_nm),
            motor_max_speed: t(p.motor.max_speed_radps),
            capacity_as: t(b.capacity_ah * 3600.0),
            v_nom: t(b.nominal_voltage_v),
            r_int: t(b.internal_resistance_ohm),
            p_discharge: t(b.max_discharge_power_w),
            p_charge: t(b.max_charge_power_w),
            eta_coulomb: t(b.coulombic_efficiency),
            soc0: t(b.initial_soc),
            aux: t(if has_battery { b.aux_power_w } else { 0.0 }),
            soc_min: t(b.soc_min),
            soc_max: t(b.soc_max),
            pack_mass: t(pack_mass),
            brake_max: t(p.brake.max_torque_nm),
            brake_share: [fs / 2.0, fs / 2.0, (1.0 - fs) / 2.0, (1.0 - fs) / 2.0].map(t),
            regen_fade: t(p.brake.regen_fade_speed_mps),
            e_pmax: t(e.max_power_w),
            e_wp: t(e.speed_at_max_power_radps),
            e_wmax: t(e.max_speed_radps),
            e_stall: t(e.stall_speed_radps),
            e_idle: t(e.idle_speed_radps),
            e_inertia: t(e.inertia_kgm2),
            e_friction: t(e.friction_torque_nm),
            bsfc_min: t(e.min_bsfc_gpkwh / 3.6e9),
            bsfc: BSFC_MAP.map(|r| r.map(t)),
            idle_fuel: t(e.idle_fuel_gps / 1000.0),
            fuel_density: t(e.fuel_density_kgpl),
            g_power: t(gs.power_w),
            g_speed: t(gs.speed_radps),
            g_eff: t(gs.efficiency),
            g_crank: t(gs.crank_torque_nm),
            g_kp: t(gs.speed_kp),
            g_ki: t(gs.speed_ki),
            gears: ratios.map(t),
            n_gears: n_gears as u32,
            upshift: t(gb.upshift_speed_radps),
            light_upshift: t(gb.light_upshift_speed_radps),
            downshift: t(gb.downshift_speed_radps),
            min_gear_time: t(gb.min_gear_time_s),
            gb_eff: t(gb.efficiency),
            motor_map_scale: motor_map_scale(p).map(t),
            fuel_map_scale: fuel_map_scale(p).map(t),
            fuel_map_torque_relative: p.maps.fuel.is_some_and(|m| m.torque_relative),
            fuel_map_flow: p.maps.fuel.is_some_and(|m| m.value == MapValue::FuelFlow),
            soc_table_scale: soc_table_scale(p).map(t),
            maps: p.maps,
        }
    }

    /// Initial energy states.
    pub fn initial_state(&self) -> PowertrainState<T> {
        PowertrainState {
            soc: self.soc0,
            engine_speed: T::zero(),
            engine_on: false,
            speed_int: T::zero(),
            p_gen: T::zero(),
            gear: 1,
            gear_time: T::zero(),
        }
    }
}

/// Index i and weight w of x on a grid (clamped at both ends).
#[inline(always)]
fn locate<T: Real, const N: usize>(grid: &[f64; N], x: T) -> (usize, T) {
    crate::maps::locate_in(grid, x)
}

/// Bilinear interpolation in a table over (row grid, column grid), clamped;
/// lane by lane, each lane in its own table (scalars: the one table).
#[inline(always)]
fn bilinear<T: Num, const R: usize, const C: usize>(
    rows: &[f64; R],
    cols: &[f64; C],
    table: &[[T; C]; R],
    x: T,
    y: T,
) -> T {
    T::from_lanes(|l| bilinear_at(rows, cols, |i, j| table[i][j].lane(l), x.lane(l), y.lane(l)))
}

/// Bilinear interpolation of the table `v(i, j)` over (row grid, column grid), clamped.
#[inline(always)]
fn bilinear_at<S: Real, const R: usize, const C: usize>(
    rows: &[f64; R],
    cols: &[f64; C],
    v: impl Fn(usize, usize) -> S,
    x: S,
    y: S,
) -> S {
    let (i, wx) = locate(rows, x);
    let (j, wy) = locate(cols, y);
    let one = S::one();
    let a = v(i, j) * (one - wy) + v(i, j + 1) * wy;
    let b = v(i + 1, j) * (one - wy) + v(i + 1, j + 1) * wy;
    a * (one - wx) + b * wx
}

/// Motor efficiency η_m(T, ω) from the map (bilinear, clamped at its edges).
#[inline(always)]
pub fn motor_efficiency<T: Num>(pm: &PowertrainModel<T>, torque: T, speed: T) -> T {
    if let Some(map) = pm.maps.motor {
        let [ts, ss, vs] = pm.motor_map_scale;
        return bilinear_lanes(map, torque.abs() / ts, speed.abs() / ss) * vs;
    }
    bilinear(
        &MOTOR_MAP_TORQUE,
        &MOTOR_MAP_SPEED,
        &pm.motor_eff,
        torque.abs() / pm.motor_peak_torque.max(T::from_f64(TORQUE_SCALE_FLOOR_NM)),
        speed.abs() / pm.motor_max_speed,
    )
}

/// Motor electrical input power (UAB (46)): P_out/η motoring, P_out·η generating (W).
#[inline(always)]
pub fn motor_electric_power<T: Num>(pm: &PowertrainModel<T>, torque: T, speed: T) -> T {
    electric_power(torque * speed, motor_efficiency(pm, torque, speed))
}

/// Electrical power of a machine delivering mechanical power `p_out` at
/// efficiency `eta`: P_out/η motoring, P_out·η generating (W).
#[inline(always)]
pub fn electric_power<T: Num>(p_out: T, eta: T) -> T {
    T::select(p_out.ge(T::zero()), p_out / eta, p_out * eta)
}

/// Motor torque within the battery's power limits at this SOC: the motor's
/// electrical power plus the accessories, less the generator, must stay within
/// the discharge and charge limits (the efficiency is taken at the requested
/// torque). N·m.
#[inline(always)]
pub fn limit_by_battery<T: Num>(
    pt: &PowertrainModel<T>,
    s: &PowertrainState<T>,
    tm: T,
    omega_m: T,
) -> T {
    let zero = T::zero();
    let eta = motor_efficiency(pt, tm, omega_m);
    let p_motor = electric_power(tm * omega_m, eta);
    let w = omega_m.abs().max(T::from_f64(ELECTRIC_SPEED_FLOOR_RADPS));
    let max_in = (discharge_limit(pt, s.soc) - pt.aux + s.p_gen).max(zero);
    let max_out = (charge_limit(pt, s.soc) + pt.aux - s.p_gen).max(zero);
    let charge_capped = T::select((-p_motor).gt(max_out), tm.sign() * max_out / (eta * w), tm);
    T::select(
        p_motor.gt(max_in),
        tm.sign() * max_in * eta / w,
        charge_capped,
    )
}

/// Open-circuit voltage V_oc(SOC) (V), linear between the table's points.
#[inline(always)]
pub fn open_circuit_voltage<T: Num>(pm: &PowertrainModel<T>, soc: T) -> T {
    if let Some((b, ocv)) = pm.maps.battery.and_then(|b| b.ocv.as_ref().map(|o| (b, o))) {
        return linear_lanes(&b.soc, ocv, soc) * pm.soc_table_scale[0];
    }
    let v = soc.map_lanes(|soc| {
        let (i, w) = locate(&OCV_SOC, soc);
        let at = |k: usize| <T::Scalar as Num>::from_f64(OCV_CURVE[k]);
        at(i) * (<T::Scalar as Num>::one() - w) + at(i + 1) * w
    });
    v * pm.v_nom
}

/// Internal resistance R(SOC) (Ω): the user table's, else `r_int`.
#[inline(always)]
pub fn internal_resistance<T: Num>(pm: &PowertrainModel<T>, soc: T) -> T {
    match pm
        .maps
        .battery
        .and_then(|b| b.resistance.as_ref().map(|r| (b, r)))
    {
        Some((b, r)) => linear_lanes(&b.soc, r, soc) * pm.soc_table_scale[1],
        None => pm.r_int,
    }
}

/// Largest terminal power the battery may deliver at this SOC (W): the rated
/// limit, the matched-load limit V_oc²/4R, tapering to zero over the last 5 % of SOC.
#[inline(always)]
pub fn discharge_limit<T: Num>(pm: &PowertrainModel<T>, soc: T) -> T {
    let voc = open_circuit_voltage(pm, soc);
    let r = internal_resistance(pm, soc);
    let matched = voc * voc / (T::from_f64(4.0) * r.max(T::from_f64(R_INT_FLOOR_OHM)));
    let taper = (soc / T::from_f64(SOC_TAPER)).clamp(T::zero(), T::one());
    pm.p_discharge
        .min(T::from_f64(MATCHED_POWER_SHARE) * matched)
        * taper
}

/// Largest terminal power the battery may accept at this SOC (W), tapering to
/// zero over the last 5 % below full.
#[inline(always)]
pub fn charge_limit<T: Num>(pm: &PowertrainModel<T>, soc: T) -> T {
    let taper = ((T::one() - soc) / T::from_f64(SOC_TAPER)).clamp(T::zero(), T::one());
    pm.p_charge * taper
}

/// Battery current for a terminal power P (+ discharge): P = V_oc I − R I², the
/// root that tends to P/V_oc as R → 0 (A). Beyond V_oc²/4R (never reached
/// inside [`discharge_limit`]) it returns the matched-load current. `r` is
/// the internal resistance at this SOC ([`internal_resistance`]).
#[inline(always)]
pub fn battery_current<T: Num>(voc: T, r: T, p: T) -> T {
    let four = T::from_f64(4.0);
    let disc = (voc * voc - four * r * p).max(T::zero());
    // 2P / (V + √disc) is the same root as (V − √disc)/2R without cancellation.
    (p + p) / (voc + disc.sqrt())
}

/// Advance the SOC by one step of terminal power P (UAB (51), η_b on charging).
/// Returns (current A, I²R loss W).
#[inline(always)]
pub fn battery_step<T: Num>(
    pm: &PowertrainModel<T>,
    s: &mut PowertrainState<T>,
    p: T,
    dt: T,
) -> (T, T) {
    let voc = open_circuit_voltage(pm, s.soc);
    let r = internal_resistance(pm, s.soc);
    let i = battery_current(voc, r, p);
    let eta = T::select(i.lt(T::zero()), pm.eta_coulomb, T::one());
    s.soc -= eta * i * dt / pm.capacity_as;
    (i, i * i * r)
}

/// Fraction of the largest engine speed over which the full-load torque tapers
/// to zero (the rev limiter's soft cut, like the motor envelope's taper).
pub const ENGINE_TAPER: f64 = 0.05;

/// The generic engine's power curve g(x) = x + x² − x³ at x = Ω/Ω_p (seed 002),
/// as the largest torque at speed Ω (N·m); zero below stall, and tapering
/// linearly to zero over the last 5 % below the largest speed.
#[inline(always)]
pub fn engine_max_torque<T: Num>(pm: &PowertrainModel<T>, w: T) -> T {
    let x = w / pm.e_wp;
    let torque = pm.e_pmax / pm.e_wp * (T::one() + x - x * x);
    let taper =
        ((pm.e_wmax - w) / (T::from_f64(ENGINE_TAPER) * pm.e_wmax)).clamp(T::zero(), T::one());
    T::select(w.ge(pm.e_stall), torque.max(T::zero()) * taper, T::zero())
}

/// Engine torque of the combustion path at throttle θ ∈ [0, 1] (N·m): through a
/// locked clutch the closed-throttle interpolation θ T_max(Ω) − (1 − θ) T_fric,
/// continuous from full load to engine braking; behind a slipping clutch θ T_max(Ω)
/// (the engine idles on its own, nothing is dragged).
#[inline(always)]
pub fn engine_torque<T: Num>(pm: &PowertrainModel<T>, throttle: T, w: T, locked: Flag<T>) -> T {
    let fric = T::select(locked, pm.e_friction, T::zero());
    throttle * engine_max_torque(pm, w) - (T::one() - throttle) * fric
}

/// Initial gear of the combustion path for an input-shaft speed ω_m: the lowest
/// gear whose engine speed i_g ω_m is below the light-throttle upshift speed
/// (where the shift schedule settles), else the top gear.
pub fn initial_gear<T: Real>(pm: &PowertrainModel<T>, omega_m: T) -> u32 {
    (1..=pm.n_gears)
        .find(|&g| gear_ratio(pm, g) * omega_m.abs() < pm.light_upshift)
        .unwrap_or(pm.n_gears.max(1))
}

/// Fuel flow (kg/s) of a fuelled engine delivering torque T ≥ 0 at speed Ω:
/// BSFC(T/T_max, Ω/Ω_p)·T·Ω plus the idle flow scaled with speed.
#[inline(always)]
pub fn fuel_rate<T: Num>(pm: &PowertrainModel<T>, torque: T, w: T) -> T {
    let tmax = engine_max_torque(pm, w).max(T::from_f64(ENGINE_TORQUE_FLOOR_NM));
    let tf = (torque / tmax).max(T::zero());
    if let Some(map) = pm.maps.fuel {
        return user_fuel_rate(pm, map, torque, w, tf);
    }
    let rel = bilinear(&BSFC_TORQUE, &BSFC_SPEED, &pm.bsfc, tf, w / pm.e_wp);
    rel * pm.bsfc_min * (torque * w).max(T::zero()) + pm.idle_fuel * w / pm.e_idle
}

/// Fuel flow (kg/s) from the user fuel map at torque T, speed Ω (`tf` =
/// T/T_max(Ω), clamped at 0): a fuel-flow map as given; a BSFC map times the
/// delivered power, plus the idle flow as for the built-in map.
#[inline(always)]
fn user_fuel_rate<T: Num>(
    pm: &PowertrainModel<T>,
    map: &crate::maps::Map2,
    torque: T,
    w: T,
    tf: T,
) -> T {
    let x = if pm.fuel_map_torque_relative {
        tf
    } else {
        torque.max(T::zero())
    };
    let v = bilinear_lanes(map, x, w / pm.fuel_map_scale[0]) * pm.fuel_map_scale[1];
    if pm.fuel_map_flow {
        return v.max(T::zero());
    }
    v * (torque * w).max(T::zero()) + pm.idle_fuel * w / pm.e_idle
}

/// Series hybrid: thermostat (UAB; on below SOC_min, off above SOC_max, hold
/// between), engine rotational dynamics (UAB (47)) with a PI speed governor,
/// generator load (UAB (48)–(50)). Explicit Euler over dt. Fills the genset
/// part of `out` and returns the generator electrical power (W, + charging).
#[inline(always)]
pub fn genset_step<T: Num>(
    pm: &PowertrainModel<T>,
    s: &mut PowertrainState<T>,
    dt: T,
    out: &mut PowertrainOut<T>,
) -> T {
    let zero = T::zero();
    let one = T::one();
    let was_on = s.engine_on;
    s.engine_on = s.soc.lt(pm.soc_min) | (!s.soc.gt(pm.soc_max) & was_on);
    out.engine_start = s.engine_on & !was_on;
    let w = s.engine_speed;
    // Cranking: the generator motors the engine up to idle, fuel off.
    let cranking = s.engine_on & w.lt(pm.e_idle);
    let running = s.engine_on & !cranking;
    // Generator torque at the engine shaft (+ loads the engine).
    let (t_engine, t_gen_running) = if running.any() {
        genset_running(pm, s, dt, running)
    } else {
        (zero, zero)
    };
    let t_gen = T::select(
        running,
        t_gen_running,
        T::select(cranking, -pm.g_crank, zero),
    );
    s.speed_int = T::select(cranking, zero, s.speed_int);
    let friction = pm.e_friction * (w / T::from_f64(ENGINE_FRICTION_SPEED_RADPS)).clamp(zero, one);
    let p_gen = T::select(t_gen.ge(zero), t_gen * w * pm.g_eff, t_gen * w / pm.g_eff);
    s.engine_speed = (w + (t_engine - t_gen - friction) / pm.e_inertia * dt).max(zero);
    out.fuel_rate = T::select(running, fuel_rate(pm, t_engine, w), zero);
    out.engine_on = running;
    out.engine_speed = w;
    s.p_gen = p_gen;
    p_gen
}

/// The running genset (engine on, at or above idle) in the lanes of
/// `running`: the PI governor's throttle (its integral held while saturated:
/// anti-windup), and the engine torque and generator load (N·m), the load
/// ramping in with speed above idle so the engine is not stalled.
#[inline(always)]
fn genset_running<T: Num>(
    pm: &PowertrainModel<T>,
    s: &mut PowertrainState<T>,
    dt: T,
    running: Flag<T>,
) -> (T, T) {
    let zero = T::zero();
    let one = T::one();
    let w = s.engine_speed;
    let err = pm.g_speed - w;
    let tmax = engine_max_torque(pm, w);
    let u = pm.g_kp * err + pm.g_ki * s.speed_int;
    let saturated = (u.ge(one) & err.gt(zero)) | (u.le(zero) & err.lt(zero));
    s.speed_int = T::select(running & !saturated, s.speed_int + err * dt, s.speed_int);
    let throttle = u.clamp(zero, one);
    let t_engine = T::select(running, throttle * tmax, zero);
    let ramp = ((w - pm.e_idle) / (pm.g_speed - pm.e_idle)).clamp(zero, one);
    let t_gen = pm.g_power / (pm.g_eff * pm.g_speed) * ramp;
    (t_engine, t_gen)
}

/// Combustion path: gearbox shift schedule on engine speed (the upshift speed
/// rising linearly with throttle from the light-load to the full-load value),
/// with a shortest time in gear. `w_engine` is the engine speed the engaged
/// gear implies.
#[inline(always)]
pub fn shift<T: Num>(
    pm: &PowertrainModel<T>,
    s: &mut PowertrainState<T>,
    w_engine: T,
    throttle: T,
    dt: T,
) {
    s.gear_time += dt;
    let may_shift = !s.gear_time.lt(pm.min_gear_time);
    let up =
        pm.light_upshift + throttle.clamp(T::zero(), T::one()) * (pm.upshift - pm.light_upshift);
    let gear = T::from_count(s.gear);
    let top = T::from_f64(pm.n_gears as f64);
    let one = T::one();
    let shift_up = may_shift & w_engine.gt(up) & gear.lt(top);
    let shift_down = may_shift & !shift_up & w_engine.lt(pm.downshift) & gear.gt(one);
    let next = T::select(
        shift_up,
        gear + one,
        T::select(shift_down, gear - one, gear),
    );
    s.gear = next.to_count();
    s.gear_time = T::select(shift_up | shift_down, T::zero(), s.gear_time);
}

/// Ratio of the engaged gear.
#[inline(always)]
pub fn gear_ratio<T: Num>(pm: &PowertrainModel<T>, gear: Count<T>) -> T {
    // pm.gears[clamp(gear, 1, 6) − 1], lane by lane.
    let g = T::from_count(gear);
    let mut ratio = pm.gears[0];
    for (k, r) in pm.gears.iter().enumerate().skip(1) {
        ratio = T::select(g.ge(T::from_f64((k + 1) as f64)), *r, ratio);
    }
    ratio
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::presets::preset;

    fn model(kind: Powertrain) -> PowertrainModel<f64> {
        PowertrainModel::new(&preset("suv").unwrap(), kind)
    }

    #[test]
    fn bilinear_hits_grid_points_and_interpolates() {
        let pm = model(Powertrain::Electric);
        let peak = preset("suv").unwrap().motor.peak_efficiency;
        let t = pm.motor_peak_torque;
        let w = pm.motor_max_speed;
        assert!((motor_efficiency(&pm, 0.5 * t, 0.4 * w) - peak).abs() < 1e-12);
        let mid = motor_efficiency(&pm, 0.625 * t, 0.5 * w);
        let expect = peak * 0.25 * (1.00 + 1.00 + 0.98 + 0.98);
        assert!((mid - expect).abs() < 1e-12, "{mid} {expect}");
        // Clamped outside the grid.
        assert_eq!(
            motor_efficiency(&pm, 2.0 * t, 2.0 * w),
            MOTOR_MAP[5][6] * peak
        );
    }

    #[test]
    fn battery_current_solves_the_power_equation() {
        let pm = model(Powertrain::Electric);
        for p in [-80e3, -1e3, 0.0, 5e3, 150e3] {
            let voc = open_circuit_voltage(&pm, 0.5);
            let i = battery_current(voc, pm.r_int, p);
            let back = voc * i - pm.r_int * i * i;
            assert!((back - p).abs() < 1e-6 * p.abs().max(1.0), "{p}: {back}");
        }
    }

    #[test]
    fn soc_integral_counts_ampere_hours() {
        let pm = model(Powertrain::Electric);
        let mut s = pm.initial_state();
        let voc = open_circuit_voltage(&pm, s.soc);
        // Draw 10 A for one hour in 1 s steps (power re-derived from V_oc each step).
        for _ in 0..3600 {
            let v = open_circuit_voltage(&pm, s.soc);
            let p = v * 10.0 - pm.r_int * 100.0;
            battery_step(&pm, &mut s, p, 1.0);
        }
        let used_ah = (pm.soc0 - s.soc) * pm.capacity_as / 3600.0;
        assert!((used_ah - 10.0).abs() < 1e-6, "{used_ah} (V_oc {voc})");
    }

    #[test]
    fn engine_curve_peaks_at_rated_power() {
        let pm = model(Powertrain::Combustion);
        let p = |w: f64| engine_max_torque(&pm, w) * w;
        assert!((p(pm.e_wp) - pm.e_pmax).abs() < 1e-6);
        assert!(p(0.9 * pm.e_wp) < pm.e_pmax && p(1.1 * pm.e_wp) < pm.e_pmax);
        assert_eq!(engine_max_torque(&pm, 0.5 * pm.e_stall), 0.0);
    }

    #[test]
    fn engine_torque_is_continuous_at_the_largest_speed_and_to_engine_braking() {
        let pm = model(Powertrain::Combustion);
        let wmax = pm.e_wmax;
        // Tapers linearly over the last 5 %: full below, half midway, 0 at and above.
        let w0 = (1.0 - ENGINE_TAPER) * wmax;
        let full = |w: f64| pm.e_pmax / pm.e_wp * (1.0 + w / pm.e_wp - (w / pm.e_wp).powi(2));
        assert!((engine_max_torque(&pm, w0) - full(w0)).abs() < 1e-9);
        let mid = 0.5 * (w0 + wmax);
        assert!((engine_max_torque(&pm, mid) - 0.5 * full(mid)).abs() < 1e-9);
        assert_eq!(engine_max_torque(&pm, wmax), 0.0);
        assert_eq!(engine_max_torque(&pm, 1.1 * wmax), 0.0);
        // Throttle 0 is engine braking through a locked clutch, 1 full load.
        let w = 0.5 * pm.e_wp;
        assert_eq!(engine_torque(&pm, 0.0, w, true), -pm.e_friction);
        assert_eq!(engine_torque(&pm, 0.0, w, false), 0.0);
        assert!((engine_torque(&pm, 1.0, w, true) - engine_max_torque(&pm, w)).abs() < 1e-12);
        assert!((engine_torque(&pm, 1e-9, w, true) + pm.e_friction).abs() < 1e-6);
    }

    #[test]
    fn initial_gear_is_where_the_shift_schedule_settles() {
        let pm = model(Powertrain::Combustion);
        assert_eq!(initial_gear(&pm, 0.0), 1);
        for w in [1.0, 20.0, 60.0, 150.0, 400.0] {
            let g = initial_gear(&pm, w);
            if g < pm.n_gears {
                assert!(gear_ratio(&pm, g) * w < pm.light_upshift, "{w}: gear {g}");
            }
            if g > 1 {
                assert!(
                    gear_ratio(&pm, g - 1) * w >= pm.light_upshift,
                    "{w}: gear {g}"
                );
            }
        }
        assert_eq!(initial_gear(&pm, 1e4), pm.n_gears);
    }

    #[test]
    fn gear_checks_name_the_key() {
        let mut p = preset("suv").unwrap();
        p.gearbox.gear_3 = 2.5;
        let cfg = |powertrain| crate::config::Config {
            powertrain,
            ..Default::default()
        };
        let e = crate::consistency::check(&p, &cfg(Powertrain::Combustion)).unwrap_err();
        assert_eq!(e.path, "gearbox.gear_3");
        assert!(crate::consistency::check(&p, &cfg(Powertrain::Electric)).is_ok());
    }
}
