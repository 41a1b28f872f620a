//! Drive cycles: speed schedules v(t) for the `drive_cycle` maneuver.
//!
//! The EPA schedules UDDS, HWFET and US06 ship with the crate
//! (`reference/cycles/*.csv`, public domain, see the README there); users may
//! give their own CSV with the columns `time_s,speed_mps` (other columns are
//! ignored; the road grade is `road.grade_rad`, not the cycle's). A cycle is
//! loaded once and interned (`&'static`), so the model that reads it stays a
//! plain `Copy` value and every variant of a sweep shares one copy. The CSV
//! reading is in [`crate::io::cycle_csv`].

use std::sync::{Mutex, OnceLock};

/// One speed schedule, linearly interpolated between samples.
#[derive(Debug, PartialEq)]
pub struct DriveCycle {
    /// `udds`, `hwfet`, `us06` or the file name of a user cycle.
    pub name: String,
    /// Sample times, strictly increasing from 0 (s).
    pub time_s: Vec<f64>,
    /// Target speed at each sample (m/s, ≥ 0).
    pub speed_mps: Vec<f64>,
}

/// Longest drive cycle (s), as long as the longest `maneuver.duration_s`: with
/// `maneuver.cycle_repeats` ≤ 100 and `sim.dt_s` ≥ 10 µs a run has at most
/// 2·10¹¹ steps.
pub const MAX_CYCLE_S: f64 = 20000.0;

/// The cycles shipped with the crate: name, description, CSV text.
pub const BUILTIN_CYCLES: &[(&str, &str, &str)] = &[
    (
        "udds",
        "EPA Urban Dynamometer Driving Schedule (city, FTP-75 first part): 1369 s, 11.99 km",
        include_str!("../cycles/udds.csv"),
    ),
    (
        "hwfet",
        "EPA Highway Fuel Economy Test: 765 s, 16.51 km",
        include_str!("../cycles/hwfet.csv"),
    ),
    (
        "us06",
        "EPA US06 Supplemental FTP (aggressive): 600 s, 12.89 km",
        include_str!("../cycles/us06.csv"),
    ),
];

impl DriveCycle {
    /// Length of one pass (s).
    pub fn duration_s(&self) -> f64 {
        *self.time_s.last().unwrap()
    }

    /// Distance of one pass by the trapezoidal rule (m).
    pub fn distance_m(&self) -> f64 {
        let mut d = 0.0;
        for i in 1..self.time_s.len() {
            d += 0.5
                * (self.speed_mps[i] + self.speed_mps[i - 1])
                * (self.time_s[i] - self.time_s[i - 1]);
        }
        d
    }

    /// Target speed (m/s) and its slope (m/s²) at time t of a run, the cycle
    /// repeating after its last sample. `cursor` is the index of the segment
    /// used last (advanced in place; time only moves forward within a pass).
    #[inline]
    pub fn sample(&self, t: f64, cursor: &mut usize) -> (f64, f64) {
        let n = self.time_s.len();
        let period = self.duration_s();
        let tc = t - (t / period).floor() * period;
        if *cursor >= n - 1 || self.time_s[*cursor] > tc {
            *cursor = 0;
        }
        while *cursor + 1 < n - 1 && self.time_s[*cursor + 1] <= tc {
            *cursor += 1;
        }
        let i = *cursor;
        let (t0, t1) = (self.time_s[i], self.time_s[i + 1]);
        let (v0, v1) = (self.speed_mps[i], self.speed_mps[i + 1]);
        let slope = (v1 - v0) / (t1 - t0);
        (v0 + slope * (tc - t0), slope)
    }
}

/// A shipped cycle by name (parsed once).
pub fn builtin_cycle(name: &str) -> Option<&'static DriveCycle> {
    static CACHE: OnceLock<Vec<&'static DriveCycle>> = OnceLock::new();
    let all = CACHE.get_or_init(|| {
        BUILTIN_CYCLES
            .iter()
            .map(|(n, _, text)| {
                &*Box::leak(Box::new(
                    DriveCycle::parse_csv(n, text).expect("shipped cycle parses"),
                ))
            })
            .collect()
    });
    all.iter().copied().find(|c| c.name == name)
}

/// Intern a user cycle: equal cycles share one allocation, which lives for the
/// rest of the process (a cycle is a few kB; a process loads a handful).
pub fn intern(cycle: DriveCycle) -> &'static DriveCycle {
    static POOL: Mutex<Vec<&'static DriveCycle>> = Mutex::new(Vec::new());
    crate::util::intern(&POOL, cycle)
}

/// Names of the shipped cycles.
pub fn builtin_names() -> Vec<&'static str> {
    BUILTIN_CYCLES.iter().map(|c| c.0).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shipped_cycles_match_epa_figures() {
        for (name, dur, km) in [
            ("udds", 1369.0, 11.99),
            ("hwfet", 765.0, 16.51),
            ("us06", 600.0, 12.89),
        ] {
            let c = builtin_cycle(name).unwrap();
            assert_eq!(c.duration_s(), dur, "{name}");
            assert!(
                (c.distance_m() / 1000.0 - km).abs() < 0.02,
                "{name}: {}",
                c.distance_m()
            );
        }
    }

    #[test]
    fn sampling_interpolates_and_repeats() {
        let c = DriveCycle::parse_csv("t", "time_s,speed_mps\n0,0\n10,5\n20,5\n").unwrap();
        let mut cur = 0;
        assert_eq!(c.sample(5.0, &mut cur), (2.5, 0.5));
        assert_eq!(c.sample(15.0, &mut cur), (5.0, 0.0));
        assert_eq!(c.sample(25.0, &mut cur), (2.5, 0.5));
    }

    #[test]
    fn bad_csv_names_the_line() {
        let e = DriveCycle::parse_csv("t", "time_s,speed_mps\n0,0\n1,x\n").unwrap_err();
        assert_eq!(e.0, 3);
        assert!(e.1.contains("not a number"), "{}", e.1);
        let e = DriveCycle::parse_csv("t", "time_s,speed_mps\n0,0\n0,1\n").unwrap_err();
        assert!(e.0 == 3 && e.1.contains("does not increase"), "{e:?}");
        let e = DriveCycle::parse_csv("t", "t,v\n0,0\n").unwrap_err();
        assert!(e.0 == 1 && e.1.contains("time_s"), "{e:?}");
    }

    #[test]
    fn cycles_longer_than_the_longest_maneuver_are_refused() {
        let e = DriveCycle::parse_csv("t", "time_s,speed_mps\n0,0\n1e9,5\n").unwrap_err();
        assert!(e.0 == 3 && e.1.contains("longest cycle"), "{e:?}");
    }

    #[test]
    fn a_byte_order_mark_is_accepted() {
        let plain = DriveCycle::parse_csv("t", "time_s,speed_mps\n0,0\n10,5\n").unwrap();
        let bom = DriveCycle::parse_csv("t", "\u{feff}time_s,speed_mps\n0,0\n10,5\n").unwrap();
        assert_eq!(plain, bom);
    }
}
