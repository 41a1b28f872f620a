//! User component tables of a vehicle file: a motor efficiency map over
//! torque × speed, an engine fuel map (BSFC or fuel flow) over torque ×
//! speed, and the battery's open-circuit voltage and internal resistance over
//! SOC. Read by [`crate::io::maps`]; looked up by `crate::powertrain` in
//! place of the built-in shapes (docs/model.md §10, "User tables").
//!
//! Tables are read once per vehicle file and interned (`&'static`), like drive
//! cycles, so [`ComponentMaps`] is `Copy` and travels inside
//! [`crate::Params`]. On the device every distinct table of a chunk lies once
//! in one shared buffer (host/src/gpu/tables.rs), read with the same lookups
//! (shaders/powertrain.wgsl); an axis of the device has at most
//! [`MAX_AXIS_POINTS`] points.

use std::sync::Mutex;

use crate::params::Params;
use crate::real::{Num, Real};

/// Halvings of the device's axis search (shaders/powertrain.wgsl `table_locate`).
pub const MAP_SEARCH_STEPS: u32 = 6;
/// Most points of one table axis the GPU backend runs (the CPU has no limit).
pub const MAX_AXIS_POINTS: usize = (1 << MAP_SEARCH_STEPS) + 1;

/// What a 2-D map's values are.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MapValue {
    /// Motor efficiency η (−), absolute.
    Efficiency,
    /// Motor efficiency relative to `motor.peak_efficiency` (−).
    EfficiencyRelative,
    /// Brake-specific fuel consumption, stored in kg/J (read as g/kWh).
    Bsfc,
    /// BSFC relative to `engine.min_bsfc_gpkwh` (−).
    BsfcRelative,
    /// Fuel mass flow, stored in kg/s (read as g/s).
    FuelFlow,
}

impl MapValue {
    /// Whether a scaling parameter multiplies the values.
    pub fn is_relative(self) -> bool {
        matches!(self, MapValue::EfficiencyRelative | MapValue::BsfcRelative)
    }
}

/// A table over torque (rows) × speed (columns), bilinear between its points
/// and clamped at its edges.
#[derive(Clone, Debug, PartialEq)]
pub struct Map2 {
    /// Torque axis, strictly increasing: N·m, or a fraction of the scale
    /// (motor: `motor.peak_torque_nm`; engine: the full-load torque at that
    /// speed) when `torque_relative`.
    pub torque: Vec<f64>,
    /// Whether `torque` holds fractions.
    pub torque_relative: bool,
    /// Speed axis, strictly increasing: rad/s, or a fraction of the scale
    /// (motor: `motor.max_speed_radps`; engine:
    /// `engine.speed_at_max_power_radps`) when `speed_relative`.
    pub speed: Vec<f64>,
    /// Whether `speed` holds fractions.
    pub speed_relative: bool,
    /// Values, row-major (`torque.len()` rows of `speed.len()`), in SI units
    /// of the kind `value` says.
    pub values: Vec<f64>,
    /// What the values are.
    pub value: MapValue,
    /// The file it was read from (for messages).
    pub origin: String,
}

/// The battery's curves over SOC, linear between points and clamped.
#[derive(Clone, Debug, PartialEq)]
pub struct SocTable {
    /// SOC axis (−), strictly increasing within [0, 1].
    pub soc: Vec<f64>,
    /// Open-circuit voltage: V, or relative to `battery.nominal_voltage_v`.
    pub ocv: Option<Vec<f64>>,
    pub ocv_relative: bool,
    /// Internal resistance: Ω, or relative to `battery.internal_resistance_ohm`.
    pub resistance: Option<Vec<f64>>,
    pub resistance_relative: bool,
    /// The file it was read from (for messages).
    pub origin: String,
}

/// The user tables of one vehicle (None: the built-in shape).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ComponentMaps {
    /// `motor.efficiency_map`.
    pub motor: Option<&'static Map2>,
    /// `engine.fuel_map`.
    pub fuel: Option<&'static Map2>,
    /// `battery.soc_table`.
    pub battery: Option<&'static SocTable>,
}

impl ComponentMaps {
    /// The longest axis of any table (0 without tables).
    pub fn longest_axis(&self) -> usize {
        let m2 = |m: Option<&Map2>| m.map_or(0, |m| m.torque.len().max(m.speed.len()));
        m2(self.motor)
            .max(m2(self.fuel))
            .max(self.battery.map_or(0, |b| b.soc.len()))
    }

    /// Why the GPU backend cannot run these tables, if it cannot: an axis
    /// longer than [`MAX_AXIS_POINTS`].
    pub fn gpu_limit_error(&self) -> Option<String> {
        let too_long = |what: &str, origin: &str, n: usize| {
            (n > MAX_AXIS_POINTS).then(|| {
                format!(
                    "{origin}: the {what} has {n} points; the GPU backend takes at most {MAX_AXIS_POINTS} per axis (run it with --backend cpu, or resample the table)"
                )
            })
        };
        let m2 = |key: &str, m: Option<&Map2>| {
            m.and_then(|m| {
                too_long(&format!("{key} torque axis"), &m.origin, m.torque.len())
                    .or_else(|| too_long(&format!("{key} speed axis"), &m.origin, m.speed.len()))
            })
        };
        m2("motor.efficiency_map", self.motor)
            .or_else(|| m2("engine.fuel_map", self.fuel))
            .or_else(|| {
                self.battery
                    .and_then(|b| too_long("battery.soc_table SOC axis", &b.origin, b.soc.len()))
            })
    }
}

/// Intern a table: equal tables share one address (the GPU packs each
/// distinct address once per chunk).
pub fn intern_map(m: Map2) -> &'static Map2 {
    static POOL: Mutex<Vec<&'static Map2>> = Mutex::new(Vec::new());
    crate::util::intern(&POOL, m)
}

/// Intern a SOC table (see [`intern_map`]).
pub fn intern_soc_table(t: SocTable) -> &'static SocTable {
    static POOL: Mutex<Vec<&'static SocTable>> = Mutex::new(Vec::new());
    crate::util::intern(&POOL, t)
}

/// `scale` for a relative quantity, 1 for an absolute one.
fn scale_if(relative: bool, scale: f64) -> f64 {
    if relative {
        scale
    } else {
        1.0
    }
}

/// The user motor map's scales (torque N·m, speed rad/s, value −), see
/// `crate::powertrain::PowertrainModel::motor_map_scale`; 1s without a map.
pub fn motor_map_scale(p: &Params) -> [f64; 3] {
    let m0 = &p.motor;
    let floor = crate::powertrain::TORQUE_SCALE_FLOOR_NM;
    p.maps.motor.map_or([1.0; 3], |m| {
        [
            scale_if(m.torque_relative, m0.peak_torque_nm.max(floor)),
            scale_if(m.speed_relative, m0.max_speed_radps),
            scale_if(m.value.is_relative(), m0.peak_efficiency),
        ]
    })
}

/// The user fuel map's scales (speed rad/s, value kg/J or 1).
pub fn fuel_map_scale(p: &Params) -> [f64; 2] {
    let e = &p.engine;
    p.maps.fuel.map_or([1.0; 2], |m| {
        [
            scale_if(m.speed_relative, e.speed_at_max_power_radps),
            scale_if(m.value.is_relative(), e.min_bsfc_gpkwh / 3.6e9),
        ]
    })
}

/// The user SOC table's scales (OCV V, resistance Ω or 1).
pub fn soc_table_scale(p: &Params) -> [f64; 2] {
    let b = &p.battery;
    p.maps.battery.map_or([1.0; 2], |t| {
        [
            scale_if(t.ocv_relative, b.nominal_voltage_v),
            scale_if(t.resistance_relative, b.internal_resistance_ohm),
        ]
    })
}

/// Index i and weight w of x on a grid of at least two points (clamped at
/// both ends): the same arithmetic as the built-in maps' lookup.
#[inline(always)]
pub fn locate_in<T: Real>(grid: &[f64], x: T) -> (usize, T) {
    let n = grid.len();
    let mut i = 0;
    while i + 2 < n && x > T::from_f64(grid[i + 1]) {
        i += 1;
    }
    let (g0, g1) = (T::from_f64(grid[i]), T::from_f64(grid[i + 1]));
    (i, ((x - g0) / (g1 - g0)).clamp(T::zero(), T::one()))
}

/// Bilinear interpolation in a map at (torque coordinate x, speed coordinate y).
#[inline(always)]
pub fn bilinear_in<T: Real>(m: &Map2, x: T, y: T) -> T {
    let (i, wx) = locate_in(&m.torque, x);
    let (j, wy) = locate_in(&m.speed, y);
    let c = m.speed.len();
    let v = |r: usize, k: usize| T::from_f64(m.values[r * c + k]);
    let one = T::one();
    let a = v(i, j) * (one - wy) + v(i, j + 1) * wy;
    let b = v(i + 1, j) * (one - wy) + v(i + 1, j + 1) * wy;
    a * (one - wx) + b * wx
}

/// Linear interpolation of `values` over `grid` at x, clamped.
#[inline(always)]
pub fn linear_in<T: Real>(grid: &[f64], values: &[f64], x: T) -> T {
    let (i, w) = locate_in(grid, x);
    T::from_f64(values[i]) * (T::one() - w) + T::from_f64(values[i + 1]) * w
}

/// [`bilinear_in`] lane by lane (scalars: exactly `bilinear_in`).
#[inline(always)]
pub fn bilinear_lanes<T: Num>(m: &Map2, x: T, y: T) -> T {
    x.zip_lanes(y, |x, y| bilinear_in(m, x, y))
}

/// [`linear_in`] lane by lane (scalars: exactly `linear_in`).
#[inline(always)]
pub fn linear_lanes<T: Num>(grid: &[f64], values: &[f64], x: T) -> T {
    x.map_lanes(|x| linear_in(grid, values, x))
}

/// A map's f32 words for the device's table buffer: torque axis, speed axis,
/// values (row-major), as the f32 reference's `T::from_f64` rounds them.
pub fn pack_map(m: &Map2) -> Vec<f32> {
    m.torque
        .iter()
        .chain(&m.speed)
        .chain(&m.values)
        .map(|x| *x as f32)
        .collect()
}

/// A SOC table's f32 words: SOC axis, OCV, resistance (a missing curve as
/// zeros: its flag tells the device to use the built-in one).
pub fn pack_soc_table(t: &SocTable) -> Vec<f32> {
    let n = t.soc.len();
    let zeros = vec![0.0; n];
    t.soc
        .iter()
        .chain(t.ocv.as_ref().unwrap_or(&zeros))
        .chain(t.resistance.as_ref().unwrap_or(&zeros))
        .map(|x| *x as f32)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::real::Num;

    fn map() -> Map2 {
        Map2 {
            torque: vec![0.0, 100.0, 200.0],
            torque_relative: false,
            speed: vec![0.0, 500.0],
            speed_relative: false,
            values: vec![0.5, 0.7, 0.8, 0.9, 0.6, 0.95],
            value: MapValue::Efficiency,
            origin: "m.csv".into(),
        }
    }

    #[test]
    fn bilinear_hits_points_interpolates_and_clamps() {
        let m = map();
        assert_eq!(bilinear_in(&m, 100.0, 500.0), 0.9);
        assert!((bilinear_in(&m, 50.0, 250.0) - 0.25 * (0.5 + 0.7 + 0.8 + 0.9)).abs() < 1e-15);
        assert_eq!(bilinear_in(&m, 500.0, 900.0), 0.95);
        assert_eq!(bilinear_in(&m, -5.0, -1.0), 0.5);
    }

    #[test]
    fn locate_counts_interior_points_below() {
        let g = [0.0, 1.0, 2.0, 3.0];
        assert_eq!(locate_in(&g, 0.5).0, 0);
        assert_eq!(locate_in(&g, 1.0).0, 0);
        assert_eq!(locate_in(&g, 1.5).0, 1);
        assert_eq!(locate_in(&g, 9.0), (2, 1.0));
    }

    #[test]
    fn interning_shares_equal_tables_and_the_limit_names_the_axis() {
        let a = intern_map(map());
        let b = intern_map(map());
        assert!(std::ptr::eq(a, b));
        let mut long = map();
        long.speed = (0..70).map(f64::from).collect();
        long.values = vec![0.9; 3 * 70];
        let maps = ComponentMaps {
            motor: Some(intern_map(long)),
            ..Default::default()
        };
        let e = maps.gpu_limit_error().unwrap();
        assert!(
            e.contains("m.csv") && e.contains("speed axis has 70 points"),
            "{e}"
        );
        assert_eq!(maps.longest_axis(), 70);
        assert!(ComponentMaps::default().gpu_limit_error().is_none());
    }
}
