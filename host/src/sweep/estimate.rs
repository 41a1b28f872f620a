//! How long a plan would take on a backend, from a short calibration run of
//! variants of the plan itself (what `diffsweep check` prints).
//!
//! The calibration simulates a few variants spread evenly over the plan's ids
//! (so every layout and the spread of the varied parameters take part), each
//! cut short to a fixed number of integration steps (a shorter
//! `maneuver.duration_s`, or the first seconds of the drive cycle), and times
//! the backend on them. Rounds double the steps until one takes at least
//! [`MIN_ROUND_S`]; the last round's variant-steps per second, times the
//! plan's estimated variant-steps, is the estimate. A GPU backend gets a first
//! round that is not counted (pipeline creation) and a full chunk of variants
//! (its throughput depends on the batch size). The estimate ignores the
//! Parquet writing and the planning, which overlap with the simulation.

use std::time::Instant;

use anyhow::Result;
use diffsweep_reference::{DriveCycle, ManeuverKind, RunOptions, Variant};

use super::plan::Plan;
use crate::backend::Backend;

/// A calibration round must take at least this long to count (s).
pub const MIN_ROUND_S: f64 = 0.15;
/// Steps of each calibration variant in the first round.
const FIRST_STEPS: u64 = 64;
/// Most calibration variants on the CPU (per worker thread: 2).
const CPU_VARIANTS_PER_THREAD: usize = 2;

/// The result of a calibration.
#[derive(Clone, Debug)]
pub struct Estimate {
    /// Backend name (`cpu`, `gpu`).
    pub backend: &'static str,
    /// Calibration variants in the counted round.
    pub variants: usize,
    /// Steps per calibration variant in the counted round (at most).
    pub steps_per_variant: u64,
    /// Measured throughput (variant-steps per second).
    pub steps_per_s: f64,
    /// The plan's estimated variant-steps.
    pub total_steps: f64,
}

impl Estimate {
    /// Estimated wall time of the whole plan (s).
    pub fn seconds(&self) -> f64 {
        self.total_steps / self.steps_per_s
    }
}

/// A duration of a second or more in words: `45 s`, `12 min 5 s`, `3 h 20 min`, `4.2 days`.
pub fn human_duration(s: f64) -> String {
    if !s.is_finite() {
        return "forever".into();
    }
    let whole = s.round() as u64;
    let days = s / 86_400.0;
    if days >= 365.0 {
        format!("{:.3e} years", days / 365.25)
    } else if days >= 2.0 {
        format!("{days:.1} days")
    } else if whole >= 3600 {
        format!("{} h {} min", whole / 3600, whole % 3600 / 60)
    } else if whole >= 60 {
        format!("{} min {} s", whole / 60, whole % 60)
    } else {
        format!("{whole} s")
    }
}

/// Calibrate `backend` on variants of `plan` and extrapolate to the whole plan.
pub fn estimate(plan: &Plan, backend: &mut dyn Backend, threads: usize) -> Result<Estimate> {
    let is_gpu = !crate::backend::is_cpu_backend(backend.name());
    let wanted = if is_gpu {
        backend.preferred_chunk()
    } else {
        threads.max(1) * CPU_VARIANTS_PER_THREAD
    };
    let base = calibration_variants(plan, wanted);
    let longest = base.iter().map(full_steps).max().unwrap_or(1).max(1);
    let mut steps = FIRST_STEPS.min(longest);
    let mut rounds = 0;
    loop {
        let variants: Vec<Variant> = base.iter().map(|v| shortened(v, steps)).collect();
        let t0 = Instant::now();
        let out = backend.run(&variants)?;
        let wall = t0.elapsed().as_secs_f64().max(1e-9);
        rounds += 1;
        let done: u64 = out.iter().map(|r| r.steps).sum();
        let warm = !is_gpu || rounds >= 2;
        if warm && (wall >= MIN_ROUND_S || steps >= longest) {
            return Ok(Estimate {
                backend: backend.name(),
                variants: variants.len(),
                steps_per_variant: steps,
                steps_per_s: done.max(1) as f64 / wall,
                total_steps: plan.estimated_steps(),
            });
        }
        if warm {
            steps = (steps * 2).min(longest);
        }
    }
}

/// Up to `wanted` variants spread evenly over the plan's ids.
fn calibration_variants(plan: &Plan, wanted: usize) -> Vec<Variant> {
    let n = plan.n_variants();
    let k = (wanted.max(1) as u64).min(n);
    (0..k)
        .map(|j| {
            // j·n/k without overflow: every id is below n.
            let id = (j as u128 * n as u128 / k as u128) as u64;
            plan.variants(id..id + 1, &|_| RunOptions::default())
                .pop()
                .expect("one variant per id")
                .variant
        })
        .collect()
}

/// Integration steps of a variant run to its end.
fn full_steps(v: &Variant) -> u64 {
    diffsweep_reference::run_steps(&v.params, &v.config).max(1.0) as u64
}

/// The variant cut to about `steps` integration steps.
fn shortened(v: &Variant, steps: u64) -> Variant {
    let mut v = v.clone();
    let dt = v.params.sim.dt_s;
    let duration = steps as f64 * dt;
    if v.config.maneuver == ManeuverKind::DriveCycle {
        if let Some(c) = v.config.cycle {
            v.config.cycle = Some(cycle_head(c, duration));
            v.params.maneuver.cycle_repeats = 1.0;
        }
    } else {
        v.params.maneuver.duration_s = v.params.maneuver.duration_s.min(duration.max(dt));
    }
    v
}

/// The first `duration_s` of a drive cycle (at least its first two samples),
/// interned like any user cycle.
fn cycle_head(c: &'static DriveCycle, duration_s: f64) -> &'static DriveCycle {
    if duration_s >= c.duration_s() {
        return c;
    }
    let keep = c
        .time_s
        .iter()
        .take_while(|t| **t <= duration_s)
        .count()
        .max(2);
    diffsweep_reference::cycle::intern(DriveCycle {
        name: c.name.clone(),
        time_s: c.time_s[..keep].to_vec(),
        speed_mps: c.speed_mps[..keep].to_vec(),
    })
}

#[cfg(test)]
mod tests {
    use super::human_duration;

    #[test]
    fn durations_read_naturally() {
        let cases = [
            (45.2, "45 s"),
            (725.0, "12 min 5 s"),
            (12_000.0, "3 h 20 min"),
            (4.2 * 86_400.0, "4.2 days"),
            (f64::INFINITY, "forever"),
        ];
        for (seconds, text) in cases {
            assert_eq!(human_duration(seconds), text, "{seconds} s");
        }
    }
}
