// Tire forces: seed 002's simplified magic formula (eq. (11)) or the UAB
// exponential slip law (30), combined by the friction ellipse; per axle, a
// cornering stiffness and a peak friction that depend on load and surface
// and a lateral relaxation length (Pacejka 2012 ch. 4 and 7).
// Mirrors reference/src/tire.rs (kernel name `tire_forces`).

// A value and its derivative (the reference's `(T, T)` pairs).
struct ForceSlope {
    f: f32,
    df: f32,
}

// Pure-slip inputs of one tire (reference `TireIn`).
struct TireIn {
    kappa: f32,
    alpha: f32,
    fz: f32,
    mu: f32,
    b: f32,
    c: f32,
    e: f32,
    cy: f32,
    ey: f32,
    c_alpha: f32,
    exp_shape: f32,
}

// TireAxleModel (one axle's tire law) is generated into the layout from the
// reference's declaration.

// Cornering stiffness of one tire at load F_z on a surface (N/rad):
// K_y = λ_Ky c₁ F_z0 sin(2 atan(F_z/(c₂ F_z0))), as sin(2 atan x) = 2x/(1 + x²).
fn cornering_stiffness(a: TireAxleModel, sc: SurfaceCoef, fz: f32) -> f32 {
    let x = fz * a.ky_load_inv;
    return sc.ky_scale * a.ky_peak * (x + x) / (1.0 + x * x);
}

// Peak friction coefficient at load F_z: μ = D s (1 + p_D2 dfz), floored at
// MU_LOAD_FLOOR D s.
fn peak_friction(a: TireAxleModel, sc: SurfaceCoef, scale: f32, fz: f32) -> f32 {
    let dfz = fz * a.fz0_inv - 1.0;
    let factor = max(1.0 + a.mu_load * dfz, MU_LOAD_FLOOR);
    return sc.d * scale * factor;
}

// The pure-slip inputs of one tire of an axle on a surface at load F_z.
fn tire_input(a: TireAxleModel, sc: SurfaceCoef, scale: f32, fz: f32, kappa: f32, alpha: f32) -> TireIn {
    return TireIn(kappa, alpha, fz, peak_friction(a, sc, scale, fz), sc.b, sc.c, sc.e, sc.cy, sc.ey, cornering_stiffness(a, sc, fz), a.exp_shape);
}

// The slip angle the tire feels after one step of its lateral relaxation:
// α' = α − (α − α'₀) e^(−dt v/σ), exact for a constant α and speed.
fn relaxed_slip_angle(a: TireAxleModel, alpha: f32, alpha_prev: f32, speed: f32, dt: f32) -> f32 {
    let x = min(dt * speed * a.relax_rate, RELAX_EXP_LIMIT);
    return alpha - (alpha - alpha_prev) * exp(-x);
}

// TireOut (the combined-slip forces of one tire) is generated into the
// layout from the reference's declaration.

// Magic-formula shape y = sin(C·atan(Bx − E(Bx − atan Bx))) and dy/dx.
fn magic_formula(x: f32, b: f32, c: f32, e: f32) -> ForceSlope {
    let bx = b * x;
    let atan_bx = atan_f32(bx);
    let phi = bx - e * (bx - atan_bx);
    let ang = c * atan_f32(phi);
    let y = sin(ang);
    // d phi/dx = B − E(B − B/(1 + (Bx)²))
    let dphi = b - e * (b - b / (1.0 + bx * bx));
    let dy = cos(ang) * c / (1.0 + phi * phi) * dphi;
    return ForceSlope(y, dy);
}

// Pure longitudinal force F_x0(κ) and its slope ∂F_x0/∂κ (N).
fn long_force(i: TireIn, exponential: bool) -> ForceSlope {
    let mu_fz = i.mu * i.fz;
    if exponential {
        let ek = exp(-(i.exp_shape * abs(i.kappa)));
        return ForceSlope(mu_fz * (1.0 - ek) * sign(i.kappa), mu_fz * i.exp_shape * ek);
    }
    let yx = magic_formula(i.kappa, i.b, i.c, i.e);
    return ForceSlope(mu_fz * yx.f, mu_fz * yx.df);
}

// Pure lateral force F_y0(α) (N), slope k_y at zero slip in both laws.
fn lat_force(i: TireIn, exponential: bool) -> f32 {
    let mu_fz = i.mu * i.fz;
    if exponential {
        // F_y = μF_z·tanh(k_y α / (μ F_z)): linear law (20) saturated at μ F_z.
        let cap = max(mu_fz, MU_FZ_FLOOR_N);
        let x = i.c_alpha * i.alpha / cap;
        let x2 = clamp(x + x, -TANH_ARG_LIMIT, TANH_ARG_LIMIT);
        return mu_fz * (1.0 - 2.0 / (exp(x2) + 1.0));
    }
    // Slope C_y·D·B_y·F_z = K_y  ⇒  B_y = K_y / (C_y μ F_z).
    let fz_safe = max(i.fz, FZ_FLOOR_N);
    let mu_safe = max(i.mu, MU_FLOOR);
    let by = i.c_alpha / (i.cy * mu_safe * fz_safe);
    let yy = magic_formula(i.alpha, by, i.cy, i.ey);
    return mu_fz * yy.f;
}

// 1/√(1 + x²) = cos(atan x).
fn inv_hyp(x: f32) -> f32 {
    return 1.0 / sqrt(1.0 + x * x);
}

// Combined-slip weighting factors of Pacejka's magic formula with C = 1:
// G_xα = cos(atan(B_xα α)), B_xα = 13 cos(atan(10 κ)) weights the longitudinal
// force; G_yκ = cos(atan(B_yκ κ)), B_yκ = 10.6 cos(atan(7.8 α)) the lateral one.
fn combined_weights(kappa: f32, alpha: f32) -> vec2<f32> {
    let bxa = R_BX1 * inv_hyp(R_BX2 * kappa);
    let byk = R_BY1 * inv_hyp(R_BY2 * alpha);
    return vec2<f32>(inv_hyp(bxa * alpha), inv_hyp(byk * kappa));
}

// Combined-slip tire forces (kernel `tire_forces`).
fn tire_forces(i: TireIn, exponential: bool) -> TireOut {
    let lf = long_force(i, exponential);
    let fy0 = lat_force(i, exponential);
    return combine(lf.f, fy0, lf.df, i.mu * i.fz, i.kappa, i.alpha);
}

// Combined slip: Pacejka's weighting of the pure-slip forces, then the
// friction ellipse scales both so that the resultant never exceeds μ_p F_z.
fn combine(fx0: f32, fy0: f32, dfx0: f32, mu_fz: f32, kappa: f32, alpha: f32) -> TireOut {
    let gw = combined_weights(kappa, alpha);
    let gx = gw.x;
    let gy = gw.y;
    let fxw = fx0 * gx;
    let fyw = fy0 * gy;
    let cap = max(mu_fz, MU_FZ_FLOOR_N);
    let s = sqrt(fxw * fxw + fyw * fyw) / cap;
    let scale = 1.0 / max(s, 1.0);
    return TireOut(fy0, fxw * scale, fyw * scale, dfx0 * gx * scale, select(0.0, min(s, 1.0), mu_fz > MU_FZ_FLOOR_N));
}
