// Road: friction per wheel from its ground position (uniform, split,
// transition, patches), side friction scales and the height profile.
// Mirrors reference/src/road.rs (kernel name `road`).

// Surface coefficients and friction scale at a ground point.
struct SurfaceAt {
    s: SurfaceCoef,
    scale: f32,
}

// Road height q (m) and its slope dq/dX.
struct Height {
    q: f32,
    dq: f32,
}

// Surface coefficients and friction scale at ground point (x, y) of the road
// `(*m).road` (the reference's `RoadModel::surface_at`). `left` says which
// side scale applies for non-split roads (the wheel's side). The model, not
// the road, is passed: naga 30's SPIR-V writer fails on a pointer to a struct
// member passed to a function.
fn surface_at(m: ptr<function, Model>, x: f32, y: f32, left: bool) -> SurfaceAt {
    switch (*m).road.kind {
        case ROAD_SPLIT: {
            let on_left = y > (*m).road.split_y;
            var s = (*m).road.surf[1];
            if on_left {
                s = (*m).road.surf[0];
            }
            return SurfaceAt(s, select((*m).road.mu_scale_right, (*m).road.mu_scale_left, on_left));
        }
        case ROAD_TRANSITION: {
            var s = (*m).road.surf[1];
            if x < (*m).road.transition_x {
                s = (*m).road.surf[0];
            }
            return SurfaceAt(s, select((*m).road.mu_scale_right, (*m).road.mu_scale_left, left));
        }
        case ROAD_PATCHES: {
            // The first patch that contains the point wins: scan backwards.
            var s = (*m).road.surf[0];
            for (var k = i32((*m).road.n_patches) - 1; k >= 0; k--) {
                let rc = (*m).road.patch_rect[k];
                if x >= rc[0] && x <= rc[1] && y >= rc[2] && y <= rc[3] {
                    s = (*m).road.patch_surf[k];
                }
            }
            return SurfaceAt(s, select((*m).road.mu_scale_right, (*m).road.mu_scale_left, left));
        }
        default: {
            return SurfaceAt((*m).road.surf[0], select((*m).road.mu_scale_right, (*m).road.mu_scale_left, left));
        }
    }
}

// Road height q (m) and its slope dq/dX at global X under the wheels of
// `side` (0 left, 1 right): the sine, plus that side's roughness.
fn height_at(m: ptr<function, Model>, x: f32, side: u32) -> Height {
    let ph = (*m).road.wave_number * x;
    var q = (*m).road.wave_amplitude * sin(ph);
    var dq = (*m).road.wave_amplitude * (*m).road.wave_number * cos(ph);
    if (*m).road.rough != 0u {
        for (var k = 0u; k < ROUGH_BANDS; k++) {
            let a = (*m).road.rough_amplitude[side][k];
            let n = (*m).road.rough_wave_number[side][k];
            let pb = n * x + (*m).road.rough_phase[side][k];
            q += a * sin(pb);
            dq += a * n * cos(pb);
        }
    }
    return Height(q, dq);
}
