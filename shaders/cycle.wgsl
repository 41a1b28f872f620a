// Drive cycles: the schedule's speed v_ref(t) and slope for the
// `drive_cycle` maneuver. Mirrors `DriveCycle::sample` of
// reference/src/cycle.rs.
//
// The samples of every cycle in the chunk lie in one buffer, (time, speed)
// pairs in f32, a model's cycle at `cycle_offset` (its first sample) with
// `cycle_len` samples (host/src/gpu/mod.rs builds the buffer per chunk).
//
// The reference keeps a cursor (the segment used last) and advances it with a
// `while` loop, which on the device would be a loop of data-dependent length
// per step (lavapipe's loop budget, docs/gpu.md). Here the segment is found by
// a branch-free binary search of CYCLE_SEARCH_STEPS halvings, written out
// without a loop: the same segment as the reference's cursor ends on (the
// largest i ≤ n − 2 with t_i ≤ t_c, the times increasing strictly from 0), so
// the state carries no cursor.

@group(0) @binding(5) var<storage, read> cycles: array<f32>;

// The schedule's speed (m/s) and its slope (m/s²).
struct CycleSample {
    v_ref: f32,
    a_ref: f32,
}

fn cycle_time(offset: u32, i: u32) -> f32 {
    return cycles[2u * (offset + i)];
}

fn cycle_speed(offset: u32, i: u32) -> f32 {
    return cycles[2u * (offset + i) + 1u];
}

// One halving of the search: (base, len) with t_base ≤ t_c and the segment in
// [base, base + len).
fn cycle_halve(b: vec2<u32>, offset: u32, tc: f32) -> vec2<u32> {
    let half = b.y / 2u;
    let mid = b.x + half;
    return vec2<u32>(select(b.x, mid, cycle_time(offset, mid) <= tc), b.y - half);
}

// Target speed and slope at time t of a run, the cycle repeating after its
// last sample.
fn cycle_sample(offset: u32, n: u32, t: f32) -> CycleSample {
    let period = cycle_time(offset, n - 1u);
    let tc = t - floor(t / period) * period;
    // CYCLE_SEARCH_STEPS = 16 halvings cover up to 2^16 segments.
    var b = vec2<u32>(0u, n - 1u);
    b = cycle_halve(b, offset, tc);
    b = cycle_halve(b, offset, tc);
    b = cycle_halve(b, offset, tc);
    b = cycle_halve(b, offset, tc);
    b = cycle_halve(b, offset, tc);
    b = cycle_halve(b, offset, tc);
    b = cycle_halve(b, offset, tc);
    b = cycle_halve(b, offset, tc);
    b = cycle_halve(b, offset, tc);
    b = cycle_halve(b, offset, tc);
    b = cycle_halve(b, offset, tc);
    b = cycle_halve(b, offset, tc);
    b = cycle_halve(b, offset, tc);
    b = cycle_halve(b, offset, tc);
    b = cycle_halve(b, offset, tc);
    b = cycle_halve(b, offset, tc);
    let i = b.x;
    let t0 = cycle_time(offset, i);
    let t1 = cycle_time(offset, i + 1u);
    let v0 = cycle_speed(offset, i);
    let v1 = cycle_speed(offset, i + 1u);
    let slope = (v1 - v0) / (t1 - t0);
    return CycleSample(v0 + slope * (tc - t0), slope);
}
