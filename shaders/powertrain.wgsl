// Powertrain: motor efficiency map, battery (open-circuit voltage, current,
// power limits, SOC step), the battery limit of the motor torque, the
// engine's torque curve and fuel map, the series hybrid's genset under
// thermostat control and the combustion path's shift schedule. Mirrors
// reference/src/powertrain.rs (kernel name `powertrain`).
//
// The reference's `locate` is a `while` loop over a grid; the grids here are
// small and fixed (MOTOR_MAP_TORQUE and BSFC_TORQUE 6, MOTOR_MAP_SPEED and
// BSFC_SPEED 7, OCV_SOC 11 points),
// so the index is a sum of comparisons written out without a loop: for an
// increasing grid, the count of interior points below x is where the
// reference's loop stops (no loop-budget cost).

// Index i and weight w of x on a grid (clamped at both ends).
struct Locate {
    i: u32,
    w: f32,
}

fn above(x: f32, g: f32) -> u32 {
    return select(0u, 1u, x > g);
}

// The rows (6 torque points) and columns (7 speed points) of the motor and
// BSFC maps, unrolled (no loop: lavapipe's loop budget).
fn locate6(grid: array<f32, 6>, x: f32) -> Locate {
    var g = grid;
    let i = above(x, g[1]) + above(x, g[2]) + above(x, g[3]) + above(x, g[4]);
    return Locate(i, clamp((x - g[i]) / (g[i + 1u] - g[i]), 0.0, 1.0));
}

fn locate7(grid: array<f32, 7>, x: f32) -> Locate {
    var g = grid;
    let i = above(x, g[1]) + above(x, g[2]) + above(x, g[3]) + above(x, g[4]) + above(x, g[5]);
    return Locate(i, clamp((x - g[i]) / (g[i + 1u] - g[i]), 0.0, 1.0));
}

fn locate_ocv(x: f32) -> Locate {
    var g = OCV_SOC;
    let i = above(x, g[1]) + above(x, g[2]) + above(x, g[3]) + above(x, g[4]) + above(x, g[5])
        + above(x, g[6]) + above(x, g[7]) + above(x, g[8]) + above(x, g[9]);
    return Locate(i, clamp((x - g[i]) / (g[i + 1u] - g[i]), 0.0, 1.0));
}

// Bilinear interpolation in a 6 × 7 table over (row grid, column grid),
// clamped (the reference's `bilinear`; both maps are 6 × 7).
fn bilinear67(rows: array<f32, 6>, cols: array<f32, 7>, table: array<array<f32, 7>, 6>, x: f32, y: f32) -> f32 {
    let lx = locate6(rows, x);
    let ly = locate7(cols, y);
    let i = lx.i;
    let j = ly.i;
    let wx = lx.w;
    let wy = ly.w;
    var t = table;
    let a = t[i][j] * (1.0 - wy) + t[i][j + 1u] * wy;
    let b = t[i + 1u][j] * (1.0 - wy) + t[i + 1u][j + 1u] * wy;
    return a * (1.0 - wx) + b * wx;
}

// User tables (reference/src/maps.rs): every distinct table of the chunk lies
// once in `tables` (host/src/gpu/tables.rs), a model's at the offset its
// `motor_table`/`fuel_table`/`soc_table` names, 0 points meaning the built-in
// shape. A 2-D map is its torque axis, its speed axis, then its values
// row-major; a SOC table its SOC axis, OCV and resistance.
@group(0) @binding(6) var<storage, read> tables: array<f32>;

// Whether the chunk holds user tables. The host compiles the kernel twice
// (host/src/gpu/context.rs): with USER_TABLES false for the chunks without
// any, where the table branches below vanish when the pipeline is compiled
// (untaken, they still cost lavapipe about a quarter of the kernel's time).
override USER_TABLES: bool = true;

// The axis search is a binary search over (base, len), the answer in
// [base, base + len) and base = 0 or g[base] < x: each step tests the
// point at `search_mid` and keeps the upper half if it lies below x.
fn search_mid(b: vec2<u32>) -> u32 {
    return b.x + b.y / 2u;
}

fn search_step(b: vec2<u32>, below: bool) -> vec2<u32> {
    return vec2<u32>(select(b.x, search_mid(b), below), b.y - b.y / 2u);
}

// Index i and weight w of x on the axis of n points at `at` (clamped): the
// reference's `locate_in` (the count of interior points below x), found by
// MAP_SEARCH_STEPS = 6 search steps written out (up to 65 points; no loop).
fn table_locate(at: u32, n: u32, x: f32) -> Locate {
    var b = vec2<u32>(0u, n - 1u);
    b = search_step(b, tables[at + search_mid(b)] < x);
    b = search_step(b, tables[at + search_mid(b)] < x);
    b = search_step(b, tables[at + search_mid(b)] < x);
    b = search_step(b, tables[at + search_mid(b)] < x);
    b = search_step(b, tables[at + search_mid(b)] < x);
    b = search_step(b, tables[at + search_mid(b)] < x);
    let i = b.x;
    let g0 = tables[at + i];
    let g1 = tables[at + i + 1u];
    return Locate(i, clamp((x - g0) / (g1 - g0), 0.0, 1.0));
}

// Bilinear interpolation in the user map `d` = (offset, torque points, speed
// points) at torque coordinate x, speed coordinate y (reference `bilinear_in`).
fn table_bilinear(d: vec3<u32>, x: f32, y: f32) -> f32 {
    let lx = table_locate(d.x, d.y, x);
    let ly = table_locate(d.x + d.y, d.z, y);
    let v = d.x + d.y + d.z + lx.i * d.z + ly.i;
    let wx = lx.w;
    let wy = ly.w;
    let a = tables[v] * (1.0 - wy) + tables[v + 1u] * wy;
    let b = tables[v + d.z] * (1.0 - wy) + tables[v + d.z + 1u] * wy;
    return a * (1.0 - wx) + b * wx;
}

// Linear interpolation of the SOC table's column `col` (1 OCV, 2
// resistance) at x (reference `linear_in`).
fn table_linear(offset: u32, n: u32, col: u32, x: f32) -> f32 {
    let l = table_locate(offset, n, x);
    let v = offset + col * n + l.i;
    return tables[v] * (1.0 - l.w) + tables[v + 1u] * l.w;
}

fn motor_table(m: ptr<function, Model>) -> vec3<u32> {
    let d = (*m).pt.motor_table;
    return vec3<u32>(d[0], d[1], d[2]);
}

// Motor efficiency η_m(T, ω) from the map (bilinear, clamped at its edges).
fn motor_efficiency(m: ptr<function, Model>, torque: f32, speed: f32) -> f32 {
    let d = motor_table(m);
    if USER_TABLES && d.y > 0u {
        let sc = (*m).pt.motor_map_scale;
        return table_bilinear(d, abs(torque) / sc[0], abs(speed) / sc[1]) * sc[2];
    }
    return bilinear67(
        MOTOR_MAP_TORQUE,
        MOTOR_MAP_SPEED,
        (*m).pt.motor_eff,
        abs(torque) / max((*m).pt.motor_peak_torque, TORQUE_SCALE_FLOOR_NM),
        abs(speed) / (*m).pt.motor_max_speed,
    );
}

// Motor electrical input power (UAB (46)): P_out/η motoring, P_out·η generating (W).
fn motor_electric_power(m: ptr<function, Model>, torque: f32, speed: f32) -> f32 {
    return electric_power(torque * speed, motor_efficiency(m, torque, speed));
}

// P_out/η motoring, P_out·η generating (W).
fn electric_power(p_out: f32, eta: f32) -> f32 {
    return select(p_out * eta, p_out / eta, p_out >= 0.0);
}

// Open-circuit voltage V_oc(SOC) (V), linear between the table's points.
fn open_circuit_voltage(m: ptr<function, Model>, soc: f32) -> f32 {
    let d = (*m).pt.soc_table;
    if USER_TABLES && d[1] > 0u && d[2] != 0u {
        return table_linear(d[0], d[1], 1u, soc) * (*m).pt.soc_table_scale[0];
    }
    let l = locate_ocv(soc);
    var c = OCV_CURVE;
    let v = c[l.i] * (1.0 - l.w) + c[l.i + 1u] * l.w;
    return v * (*m).pt.v_nom;
}

// Internal resistance R(SOC) (Ω): the user table's, else r_int.
fn internal_resistance(m: ptr<function, Model>, soc: f32) -> f32 {
    let d = (*m).pt.soc_table;
    if USER_TABLES && d[1] > 0u && d[3] != 0u {
        return table_linear(d[0], d[1], 2u, soc) * (*m).pt.soc_table_scale[1];
    }
    return (*m).pt.r_int;
}

// Largest terminal power the battery may deliver at this SOC (W).
fn discharge_limit(m: ptr<function, Model>, soc: f32) -> f32 {
    let voc = open_circuit_voltage(m, soc);
    let matched = voc * voc / (4.0 * max(internal_resistance(m, soc), R_INT_FLOOR_OHM));
    let taper = clamp(soc / SOC_TAPER, 0.0, 1.0);
    return min((*m).pt.p_discharge, MATCHED_POWER_SHARE * matched) * taper;
}

// Largest terminal power the battery may accept at this SOC (W).
fn charge_limit(m: ptr<function, Model>, soc: f32) -> f32 {
    let taper = clamp((1.0 - soc) / SOC_TAPER, 0.0, 1.0);
    return (*m).pt.p_charge * taper;
}

// Battery current for a terminal power P (+ discharge): the root of
// P = V_oc I − R I² that tends to P/V_oc as R → 0 (A), R the internal
// resistance at this SOC.
fn battery_current(voc: f32, r: f32, p: f32) -> f32 {
    let disc = max(voc * voc - 4.0 * r * p, 0.0);
    return (p + p) / (voc + sqrt(disc));
}

// Motor torque within the battery's power limits at this SOC (reference
// `limit_by_battery`), N·m.
fn limit_by_battery(m: ptr<function, Model>, soc: f32, p_gen: f32, tm: f32, omega_m: f32) -> f32 {
    let eta = motor_efficiency(m, tm, omega_m);
    let p_motor = electric_power(tm * omega_m, eta);
    let w = max(abs(omega_m), ELECTRIC_SPEED_FLOOR_RADPS);
    let max_in = max(discharge_limit(m, soc) - (*m).pt.aux + p_gen, 0.0);
    let max_out = max(charge_limit(m, soc) + (*m).pt.aux - p_gen, 0.0);
    if p_motor > max_in {
        return sign(tm) * max_in * eta / w;
    } else if -p_motor > max_out {
        return sign(tm) * max_out / (eta * w);
    }
    return tm;
}

// What one battery step did: current (A, + discharge), I²R loss (W), and the
// SOC after the step with its Kahan compensation.
struct BatteryStep {
    current: f32,
    loss: f32,
    soc: f32,
    soc_comp: f32,
}

// Advance the SOC by one step of terminal power P (UAB (51), η_b on
// charging). The SOC is a sum of ~1e-7 increments: it carries a Kahan
// compensation term, like the metric integrals (docs/gpu.md).
fn battery_step(m: ptr<function, Model>, soc: f32, soc_comp: f32, p: f32, dt: f32) -> BatteryStep {
    let voc = open_circuit_voltage(m, soc);
    let r = internal_resistance(m, soc);
    let i = battery_current(voc, r, p);
    let eta = select(1.0, (*m).pt.eta_coulomb, i < 0.0);
    let k = kahan_add(soc, soc_comp, -(eta * i * dt / (*m).pt.capacity_as));
    return BatteryStep(i, i * i * r, k.sum, k.comp);
}

// The generic engine's power curve g(x) = x + x² − x³ at x = Ω/Ω_p as the
// largest torque at speed Ω (N·m); zero below stall, tapering linearly to zero
// over the last 5 % below the largest speed (reference ENGINE_TAPER).
fn engine_max_torque(m: ptr<function, Model>, w: f32) -> f32 {
    let x = w / (*m).pt.e_wp;
    let torque = (*m).pt.e_pmax / (*m).pt.e_wp * (1.0 + x - x * x);
    let taper = clamp(((*m).pt.e_wmax - w) / (ENGINE_TAPER * (*m).pt.e_wmax), 0.0, 1.0);
    return select(0.0, max(torque, 0.0) * taper, w >= (*m).pt.e_stall);
}

// Engine torque of the combustion path at throttle θ (reference
// `engine_torque`): θ T_max(Ω) − (1 − θ) T_fric through a locked clutch,
// θ T_max(Ω) behind a slipping one.
fn engine_torque(m: ptr<function, Model>, throttle: f32, w: f32, locked: bool) -> f32 {
    let fric = select(0.0, (*m).pt.e_friction, locked);
    return throttle * engine_max_torque(m, w) - (1.0 - throttle) * fric;
}

// Fuel flow (kg/s) of a fuelled engine delivering torque T ≥ 0 at speed Ω.
fn fuel_rate(m: ptr<function, Model>, torque: f32, w: f32) -> f32 {
    let tmax = max(engine_max_torque(m, w), ENGINE_TORQUE_FLOOR_NM);
    let tf = max(torque / tmax, 0.0);
    let d = (*m).pt.fuel_table;
    if USER_TABLES && d[1] > 0u {
        return user_fuel_rate(m, vec3<u32>(d[0], d[1], d[2]), torque, w, tf);
    }
    let rel = bilinear67(BSFC_TORQUE, BSFC_SPEED, (*m).pt.bsfc, tf, w / (*m).pt.e_wp);
    return rel * (*m).pt.bsfc_min * max(torque * w, 0.0) + (*m).pt.idle_fuel * w / (*m).pt.e_idle;
}

// Fuel flow (kg/s) from the user fuel map (reference `user_fuel_rate`).
fn user_fuel_rate(m: ptr<function, Model>, d: vec3<u32>, torque: f32, w: f32, tf: f32) -> f32 {
    let x = select(max(torque, 0.0), tf, (*m).pt.fuel_map_torque_relative != 0u);
    let v = table_bilinear(d, x, w / (*m).pt.fuel_map_scale[0]) * (*m).pt.fuel_map_scale[1];
    if (*m).pt.fuel_map_flow != 0u {
        return max(v, 0.0);
    }
    return v * max(torque * w, 0.0) + (*m).pt.idle_fuel * w / (*m).pt.e_idle;
}

// What the genset did in one step.
struct GensetOut {
    // Generator electrical power (W, + charging; negative while cranking).
    p_gen: f32,
    fuel_rate: f32,
    // Fuelled this step; started this step.
    engine_on: bool,
    engine_start: bool,
}

// Series hybrid: thermostat (on below SOC_min, off above SOC_max, hold
// between), engine dynamics with a PI speed governor, generator load;
// explicit Euler over dt (reference `genset_step`). Updates the thermostat,
// the governor's integral, the engine speed and p_gen of the state.
fn genset_step(m: ptr<function, Model>, s: ptr<function, State>, dt: f32) -> GensetOut {
    let was_on = (*s).pt.engine_on != 0u;
    var on = was_on;
    if (*s).pt.soc < (*m).pt.soc_min {
        on = true;
    } else if (*s).pt.soc > (*m).pt.soc_max {
        on = false;
    }
    (*s).pt.engine_on = select(0u, 1u, on);
    let w = (*s).pt.engine_speed;
    var t_engine = 0.0;
    // Generator torque at the engine shaft (+ loads the engine).
    var t_gen = 0.0;
    var fuelled = false;
    if on {
        if w < (*m).pt.e_idle {
            // Cranking: the generator motors the engine up to idle, fuel off.
            t_gen = -(*m).pt.g_crank;
            (*s).pt.speed_int = 0.0;
        } else {
            let err = (*m).pt.g_speed - w;
            let tmax = engine_max_torque(m, w);
            let u = (*m).pt.g_kp * err + (*m).pt.g_ki * (*s).pt.speed_int;
            let saturated = (u >= 1.0 && err > 0.0) || (u <= 0.0 && err < 0.0);
            if !saturated {
                (*s).pt.speed_int += err * dt;
            }
            let throttle = clamp(u, 0.0, 1.0);
            t_engine = throttle * tmax;
            fuelled = true;
            // Load ramps in with speed above idle so the engine is not stalled.
            let ramp = clamp((w - (*m).pt.e_idle) / ((*m).pt.g_speed - (*m).pt.e_idle), 0.0, 1.0);
            t_gen = (*m).pt.g_power / ((*m).pt.g_eff * (*m).pt.g_speed) * ramp;
        }
    }
    let friction = (*m).pt.e_friction * clamp(w / ENGINE_FRICTION_SPEED_RADPS, 0.0, 1.0);
    let p_gen = select(t_gen * w / (*m).pt.g_eff, t_gen * w * (*m).pt.g_eff, t_gen >= 0.0);
    (*s).pt.engine_speed = max(w + (t_engine - t_gen - friction) / (*m).pt.e_inertia * dt, 0.0);
    (*s).pt.p_gen = p_gen;
    let fuel = select(0.0, fuel_rate(m, t_engine, w), fuelled);
    return GensetOut(p_gen, fuel, fuelled, on && !was_on);
}

// Ratio of the engaged gear.
fn gear_ratio(m: ptr<function, Model>, gear: u32) -> f32 {
    return (*m).pt.gears[clamp(gear, 1u, 6u) - 1u];
}

// Combustion path: shift schedule on engine speed (the upshift speed rising
// linearly with throttle from the light-load to the full-load value), with a
// shortest time in gear (reference `shift`; its `gear_time` is
// gear_steps · dt here).
fn shift(m: ptr<function, Model>, s: ptr<function, State>, w_engine: f32, throttle: f32, dt: f32) {
    (*s).pt.gear_steps += 1u;
    if f32((*s).pt.gear_steps) * dt < (*m).pt.min_gear_time {
        return;
    }
    let up = (*m).pt.light_upshift + clamp(throttle, 0.0, 1.0) * ((*m).pt.upshift - (*m).pt.light_upshift);
    if w_engine > up && (*s).pt.gear < (*m).pt.n_gears {
        (*s).pt.gear += 1u;
        (*s).pt.gear_steps = 0u;
    } else if w_engine < (*m).pt.downshift && (*s).pt.gear > 1u {
        (*s).pt.gear -= 1u;
        (*s).pt.gear_steps = 0u;
    }
}
