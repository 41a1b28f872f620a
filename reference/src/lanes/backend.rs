//! The lane backend: the model run over [`F64s<N>`], N variants per
//! instruction ([`lanes_at`] the level) (docs/lanes.md §"The lane backend").
//!
//! 1. Each variant's scalar model is derived (`Model::<f64>::new`); an invalid
//!    one is reported at once, as the scalar path does.
//! 2. Variants are grouped by what the lanes of one group must share: the
//!    discrete settings of the model ([`Lanes::fits`]: differential kinds,
//!    powertrain, maneuver, road kind, tire law, …) and, on a drive cycle, the
//!    time step.
//! 3. Each group is sorted by step count and cut into batches of N, so
//!    the lanes of a batch end close together; a last batch with fewer
//!    variants fills its spare lanes with copies of its first (their results
//!    are dropped). Batches run in parallel on the rayon pool.
//! 4. A batch is packed into one `Model`/`State`/`Accumulator` over lanes and
//!    stepped by the same `step` as the oracle, compiled for the best
//!    instruction set of the CPU ([`dispatch`]). A lane that ends (its step
//!    count reached) or diverges gets its row at once and is overwritten by a
//!    copy of a running lane, so it cannot hold the masked loops of the
//!    others back; when no lane runs, the batch stops.
//!
//! Lanes do not interact: no operation mixes lanes, and every masked loop
//! freezes a lane once it has converged. A variant's result therefore does not
//! depend on its neighbours, the batch it lands in, the chunking or the thread
//! count (tests/lanes_backend.rs checks it). A traced variant records its
//! trace from its lane (`sim::record`, the oracle's channels), so tracing
//! changes none of its figures.

use rayon::prelude::*;

use super::dispatch::{dispatch_per_level, Kernel, Level};
use core::marker::PhantomData;

use super::pack::{pack, LaneNum, Lanes};
use super::{F32s, F64s};
use crate::accumulate::Accumulator;
use crate::batch::Variant;
use crate::real::{Flag, Mask};
use crate::sim::{
    record, step, Model, State, Status, StepOut, VariantResult, MAX_SPEED_MPS,
    MAX_WHEEL_SPEED_RADPS,
};
use crate::trace::{Trace, N_CHANNELS};

/// Variants per batch of f64 lanes at each dispatch level: one register
/// (AVX-512: 8, AVX2: 4, SSE2 and NEON: 2), measured faster per variant than
/// two (benches/lane_backend.rs; docs/lanes.md). A lane's bits do not depend
/// on the width: no operation mixes lanes.
pub const fn lanes_at(level: Level) -> usize {
    match level {
        Level::Baseline => 2,
        Level::Avx2 => 4,
        Level::Avx512 => 8,
    }
}

/// Variants per batch of f32 lanes at each dispatch level: one register
/// (AVX-512: 16, AVX2: 8, SSE2 and NEON: 4).
pub const fn f32_lanes_at(level: Level) -> usize {
    2 * lanes_at(level)
}

/// The lane type of the group representatives (only its group-uniform parts
/// are read).
type RepLane = F64s<8>;

/// Simulate every variant on f64 lanes at the best instruction set of this
/// CPU, in parallel on the current rayon pool. Results are in input order and
/// carry the same statuses, messages and step counts as [`simulate`]'s.
pub fn simulate_lanes(variants: &[Variant]) -> Vec<VariantResult> {
    simulate_lanes_at(Level::detect(), variants)
}

/// [`simulate_lanes`] compiled for `level`.
///
/// # Panics
/// If this CPU lacks `level`.
pub fn simulate_lanes_at(level: Level, variants: &[Variant]) -> Vec<VariantResult> {
    simulate_in_batches(variants, lanes_at(level), |models, traces| {
        dispatch_per_level(
            level,
            Batch::<F64s<2>>::new(models, traces),
            Batch::<F64s<4>>::new(models, traces),
            Batch::<F64s<8>>::new(models, traces),
        )
    })
}

/// The model in f32 on lanes of twice the width (docs/lanes.md §"f32
/// lanes"): the model derived in f64 as the oracle's, rounded to f32, and
/// stepped in f32 arithmetic with compensated metric sums, as the GPU does.
/// Its figures agree with the oracle's to the GPU's tolerances, not to 1e-9.
pub fn simulate_lanes_f32(variants: &[Variant]) -> Vec<VariantResult> {
    simulate_lanes_f32_at(Level::detect(), variants)
}

/// [`simulate_lanes_f32`] compiled for `level`.
///
/// # Panics
/// If this CPU lacks `level`.
pub fn simulate_lanes_f32_at(level: Level, variants: &[Variant]) -> Vec<VariantResult> {
    simulate_in_batches(variants, f32_lanes_at(level), |models, traces| {
        dispatch_per_level(
            level,
            Batch::<F32s<4>>::new(models, traces),
            Batch::<F32s<8>>::new(models, traces),
            Batch::<F32s<16>>::new(models, traces),
        )
    })
}

/// Derive, group and batch `variants` (batches of `width`) and run each
/// batch with `run`, in parallel.
fn simulate_in_batches(
    variants: &[Variant],
    width: usize,
    run: impl Fn(&[&Model<f64>], &[Option<u32>]) -> Vec<VariantResult> + Sync,
) -> Vec<VariantResult> {
    let mut results: Vec<Option<VariantResult>> = vec![None; variants.len()];
    let mut models: Vec<(usize, Model<f64>)> = Vec::with_capacity(variants.len());
    for (i, v) in variants.iter().enumerate() {
        match Model::<f64>::new(&v.params, &v.config) {
            Ok(m) => models.push((i, m)),
            Err(e) => results[i] = Some(VariantResult::failed(Status::Invalid, e.to_string(), 0)),
        }
    }
    let batches = batches(&models, width);
    let done: Vec<Vec<(usize, VariantResult)>> = batches
        .par_iter()
        .map(|b| {
            let ms: Vec<&Model<f64>> = b.iter().map(|&j| &models[j].1).collect();
            let traces: Vec<Option<u32>> = b
                .iter()
                .map(|&j| variants[models[j].0].options.trace_decimation)
                .collect();
            let out = run(&ms, &traces);
            b.iter().map(|&j| models[j].0).zip(out).collect()
        })
        .collect();
    for (i, mut r) in done.into_iter().flatten() {
        let v = &variants[i];
        crate::plausibility::classify(&v.params, &v.config, &mut r);
        results[i] = Some(r);
    }
    results
        .into_iter()
        .map(|r| r.expect("every variant has a result"))
        .collect()
}

/// The batches of at most `width` indices into `models`: grouped by
/// [`same_group`], each group sorted by step count (stable), so that the
/// lanes of a batch end close together.
fn batches(models: &[(usize, Model<f64>)], width: usize) -> Vec<Vec<usize>> {
    let mut groups: Vec<(Model<RepLane>, Vec<usize>)> = Vec::new();
    for (j, (_, m)) in models.iter().enumerate() {
        match groups
            .iter_mut()
            .find(|(rep, members)| same_group(rep, &models[members[0]].1, m))
        {
            Some((_, members)) => members.push(j),
            None => groups.push((Lanes::splat_from(m), vec![j])),
        }
    }
    groups
        .into_iter()
        .flat_map(|(_, mut members)| {
            members.sort_by_key(|&j| models[j].1.n_steps);
            members
                .chunks(width)
                .map(<[usize]>::to_vec)
                .collect::<Vec<_>>()
        })
        .collect()
}

/// Whether `m` may share lanes with the group of `rep` (whose first member is
/// `first`): the same discrete settings, and on a drive cycle the same time
/// step (the cycle's sample cursor is one per group and follows t = k·dt).
fn same_group(rep: &Model<RepLane>, first: &Model<f64>, m: &Model<f64>) -> bool {
    let probe = Model {
        n_steps: first.n_steps,
        ..*m
    };
    rep.fits(&probe) && (!m.drive_cycle || first.dt.to_bits() == m.dt.to_bits())
}

/// One batch: up to `L::LANES` scalar models of one group, run on lanes `L`.
struct Batch<'a, L> {
    models: &'a [&'a Model<f64>],
    /// Each model's trace decimation (None: no trace).
    traces: &'a [Option<u32>],
    lanes: PhantomData<L>,
}

impl<'a, L> Batch<'a, L> {
    fn new(models: &'a [&'a Model<f64>], traces: &'a [Option<u32>]) -> Self {
        Batch {
            models,
            traces,
            lanes: PhantomData,
        }
    }
}

impl<L: LaneNum> Kernel for Batch<'_, L> {
    type Output = Vec<VariantResult>;
    #[inline(always)]
    fn run(self) -> Vec<VariantResult> {
        run_batch::<L>(self.models, self.traces)
    }
}

/// Pack `models` (1..=`L::LANES` of one group) into lanes, run each to its own
/// step count and return one result per model, with its trace where
/// `traces` asks for one.
#[inline(always)]
fn run_batch<L: LaneNum>(models: &[&Model<f64>], traces: &[Option<u32>]) -> Vec<VariantResult> {
    let n = models.len();
    let mut traces: Vec<Option<Trace>> = traces
        .iter()
        .zip(models)
        .map(|(d, m)| d.map(|dec| new_trace(m, dec)))
        .collect();
    let width = L::LANES;
    let scalars: Vec<&Model<f64>> = (0..width)
        .map(|l| if l < n { models[l] } else { models[0] })
        .collect();
    let mut m: Model<L> = pack(&scalars);
    let states: Vec<State<f64>> = scalars.iter().map(|x| State::initial(x)).collect();
    let mut s: State<L> = pack(&states.iter().collect::<Vec<_>>());
    let accs: Vec<Accumulator<f64>> = scalars.iter().map(|x| Accumulator::new(x)).collect();
    let mut acc: Accumulator<L> = pack(&accs.iter().collect::<Vec<_>>());
    let mut o = StepOut::<L>::default();
    let mut out: Vec<Option<VariantResult>> = vec![None; n];
    let mut running = vec![false; width];
    running[..n].fill(true);
    let last = models.iter().map(|x| x.n_steps).max().unwrap_or(0);
    for k in 0..last {
        step_lanes(&m, &mut s, &mut o);
        let bad = out_of_bounds(&s);
        let mut stopped = false;
        if bad.any() {
            for l in 0..n {
                if !(running[l] && bad_lane::<L>(bad, l)) {
                    continue;
                }
                let t = Lanes::<f64>::lane(&o.t, l);
                out[l] = Some(VariantResult::failed(
                    Status::Diverged,
                    format!("state left its bounds at t = {t:.4} s"),
                    k + 1,
                ));
                running[l] = false;
                stopped = true;
            }
        }
        update_lanes(&mut acc, &m, &s, &o);
        for (l, tr) in traces.iter_mut().enumerate() {
            if let Some(tr) = tr.as_mut().filter(|_| running[l]) {
                if k % u64::from(tr.decimation) == 0 || k + 1 == models[l].n_steps {
                    record_lane(tr, models[l], &s, &o, l);
                }
            }
        }
        for l in 0..n {
            if !(running[l] && models[l].n_steps == k + 1) {
                continue;
            }
            out[l] = Some(finished(&acc, models[l], l, traces[l].take()));
            running[l] = false;
            stopped = true;
        }
        if stopped {
            let Some(g) = (0..width).find(|&l| running[l]) else {
                break;
            };
            for l in (0..width).filter(|&l| !running[l]) {
                copy_lane(&mut m, &mut s, &mut acc, g, l);
            }
        }
    }
    out.into_iter()
        .enumerate()
        .map(|(l, r)| r.unwrap_or_else(|| finished(&acc, models[l], l, traces[l].take())))
        .collect()
}

/// An empty trace of `m` recording every `decimation`-th step.
fn new_trace(m: &Model<f64>, decimation: u32) -> Trace {
    let dec = decimation.max(1);
    Trace {
        decimation: dec,
        data: Vec::with_capacity(((m.n_steps / u64::from(dec)) as usize + 2) * N_CHANNELS),
    }
}

/// One trace row of lane `l` (the oracle's channels, from the lane's state).
#[inline(never)]
fn record_lane<L: LaneNum>(
    tr: &mut Trace,
    model: &Model<f64>,
    s: &State<L>,
    o: &StepOut<L>,
    l: usize,
) {
    record(&mut tr.data, model, &s.lane(l), &o.lane(l));
}

/// The result of lane `l`, run to its end: its metrics reduced as the scalar
/// oracle does.
fn finished<L: LaneNum>(
    acc: &Accumulator<L>,
    model: &Model<f64>,
    l: usize,
    trace: Option<Trace>,
) -> VariantResult {
    VariantResult {
        status: Status::Ok,
        metrics: acc.lane(l).finish(model),
        message: None,
        steps: model.n_steps,
        trace,
    }
}

/// Lane `l` of a mask.
#[inline(always)]
fn bad_lane<L: LaneNum>(mask: Flag<L>, l: usize) -> bool {
    Lanes::<bool>::lane(&mask, l)
}

/// The lanes whose state left the divergence bounds of `sim::run` (the same
/// test: a non-finite body velocity, or a speed or wheel spin beyond its bound).
#[inline(always)]
fn out_of_bounds<L: LaneNum>(s: &State<L>) -> Flag<L> {
    let vmax = L::from_f64(MAX_SPEED_MPS);
    let wmax = L::from_f64(MAX_WHEEL_SPEED_RADPS);
    let finite = s.vx.is_finite() & s.vy.is_finite() & s.yaw_rate.is_finite();
    let mut bad = !finite | s.vx.abs().gt(vmax) | s.vy.abs().gt(vmax);
    for w in s.omega {
        bad = bad | !w.is_finite() | w.abs().gt(wmax);
    }
    bad
}

/// Lane `to` becomes a copy of lane `from` (model, state and sums), so that a
/// lane with no variant of its own follows a running one.
#[inline(never)]
fn copy_lane<L: LaneNum>(
    m: &mut Model<L>,
    s: &mut State<L>,
    acc: &mut Accumulator<L>,
    from: usize,
    to: usize,
) {
    m.set_lane(to, &m.lane(from));
    s.set_lane(to, &s.lane(from));
    acc.set_lane(to, &acc.lane(from));
}

/// One step of every lane: the oracle's `step` over lanes.
#[inline(always)]
fn step_lanes<L: LaneNum>(m: &Model<L>, s: &mut State<L>, o: &mut StepOut<L>) {
    step(m, s, o);
}

/// The metric sums of every lane after a step.
#[inline(always)]
fn update_lanes<L: LaneNum>(acc: &mut Accumulator<L>, m: &Model<L>, s: &State<L>, o: &StepOut<L>) {
    acc.update(m, s, o);
}
