// What the reference gets from its `Real` trait (reference/src/real.rs) and
// WGSL lacks. `Real::max`, `min`, `clamp`, `sign` and `select` are WGSL's own
// `max`, `min`, `clamp`, `sign` and `select(f, t, cond)` (equal for finite
// inputs, which is all the model feeds them).

// `Real::is_finite`: neither infinite nor NaN. Tested on the bits, because
// WGSL lets an implementation assume that floats are finite, so `x != x` or
// `abs(x) < inf` may be folded away.
fn is_finite(x: f32) -> bool {
    return (bitcast<u32>(x) & 0x7f800000u) != 0x7f800000u;
}

// A quiet NaN: the reference's NaN metrics (time_to_speed_s when never reached).
fn nan_f32() -> f32 {
    return bitcast<f32>(0x7fc00000u);
}

// 2π and 180/π rounded to f32, as the reference's `T::from_f64(..)` does.
const TWO_PI: f32 = 6.283185307179586;
const DEG_PER_RAD: f32 = 57.29577951308232;
