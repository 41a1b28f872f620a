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

// A compensated sum (the metric integrals, the SOC).
struct Kahan {
    sum: f32,
    comp: f32,
}

// A zero the shader compiler cannot know: `main` sets it from the uniform
// `Dispatch.zero`, which the host always writes as 0.
var<private> opaque_zero: u32;

// x, through an operation the compiler cannot see through. Mesa's NIR treats
// SPIR-V float arithmetic as inexact (naga emits no NoContraction) and
// simplifies (s + y) − s to y, which makes a Kahan compensation exactly 0:
// measured on lavapipe, the SOC with and without compensation came out bit
// for bit the same. Passing the sum through `opaque` stops that fold.
fn opaque(x: f32) -> f32 {
    return bitcast<f32>(bitcast<u32>(x) | opaque_zero);
}

// sum + x with Kahan compensation (values, not pointers: naga 30's SPIR-V
// writer fails on pointers to array elements passed to functions).
fn kahan_add(sum: f32, comp: f32, x: f32) -> Kahan {
    let y = x - comp;
    let t = opaque(sum + y);
    return Kahan(t, (t - sum) - y);
}

// atan(x) to about 2 ulp (Cephes `atanf`: reduction to |x| ≤ tan(π/8), then
// an odd polynomial), in place of the driver's `atan`: lavapipe's is off by
// up to ~3e-6 absolute, which moves the slip angles and the tire forces by
// more than the f32 rounding the agreement tolerances allow for.
fn atan_f32(x: f32) -> f32 {
    let a = abs(x);
    var y0 = 0.0;
    var t = a;
    if a > 2.414213562373095 {
        y0 = 1.5707963267948966;
        t = -1.0 / a;
    } else if a > 0.4142135623730950 {
        y0 = 0.7853981633974483;
        t = (a - 1.0) / (a + 1.0);
    }
    let z = t * t;
    let p = (((8.05374449538e-2 * z - 1.38776856032e-1) * z + 1.99777106478e-1) * z - 3.33329491539e-1) * z * t + t;
    return sign(x) * (y0 + p);
}
