//! The GPU backend's shared layouts and shaders, checked without a device:
//! - every WGSL file parses and validates with naga (each failure names its file);
//! - every shared struct has, in the compiled WGSL, the member names, order,
//!   offsets and sizes of its Rust `#[repr(C)]` twin (read back via naga);
//! - the check itself catches a shifted member and a `vec3`;
//! - the checked-in `shaders/shared/layout.wgsl` is what Rust generates;
//! - constants, workgroup size, metric coverage and the loop count that the
//!   loop-budget arithmetic assumes.
//!
//! `DIFFSWEEP_BLESS=1 cargo test --release --test gpu_layout` rewrites the
//! checked-in layout file after a change to a model struct of the reference
//! (`model_structs!`), a shader constant or host/src/gpu/layout.rs.

use std::collections::BTreeMap;
use std::path::PathBuf;

use diffsweep::gpu::{self, layout, shaders};
use diffsweep::reference::METRICS;

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn module() -> naga::Module {
    let c = shaders::composed();
    match shaders::parse_and_validate(&c) {
        Ok((m, _)) => m,
        Err(e) => panic!("the composed shader does not validate:\n{e}"),
    }
}

#[test]
fn every_shader_file_validates_with_naga() {
    let failures = shaders::validate_all();
    let report: Vec<String> = failures
        .iter()
        .map(|(file, e)| format!("--- {file} ---\n{e}"))
        .collect();
    assert!(
        failures.is_empty(),
        "{} shader file(s) failed naga validation:\n{}",
        failures.len(),
        report.join("\n")
    );
}

#[test]
fn a_broken_shader_is_reported_with_its_file_and_line() {
    // The reporting path itself: a type error placed in a known file and line.
    let mut files: Vec<shaders::ShaderFile> = shaders::SHADER_FILES.to_vec();
    let road = files
        .iter()
        .position(|f| f.path == "shaders/road.wgsl")
        .expect("road.wgsl is a shader file");
    let broken: &'static str = Box::leak(
        format!(
            "{}\nfn broken() -> f32 {{\n    return 1u;\n}}\n",
            files[road].source
        )
        .into_boxed_str(),
    );
    let broken_line = files[road].source.lines().count() + 3;
    files[road].source = broken;
    let c = shaders::Composed::from_files(&files[..=road]);
    let err = shaders::parse_and_validate(&c).expect_err("a u32 returned as f32 must not validate");
    let want = format!("shaders/road.wgsl:{broken_line}");
    assert!(
        err.contains(&want),
        "error does not point at {want}:\n{err}"
    );
}

#[test]
fn shared_struct_offsets_match_rust() {
    let m = module();
    let problems = shaders::check_layout(&m);
    assert!(
        problems.is_empty(),
        "WGSL and Rust layouts differ:\n{}",
        problems.join("\n")
    );
    // And the check looked at every struct and member.
    let members: usize = layout::structs().iter().map(|s| s.members.len()).sum();
    assert!(layout::structs().len() >= 8 && members > 100, "{members}");
}

/// Rebuild the layout WGSL with one struct's text edited, and run the check.
fn check_edited(edit: impl Fn(&str) -> String) -> Vec<String> {
    let edited = edit(&layout::wgsl_layout());
    let module = naga::front::wgsl::parse_str(&edited).expect("edited layout parses");
    shaders::check_layout(&module)
}

/// Assert that one of `problems` mentions `needle`; `what` says what went unseen.
fn assert_reported(problems: &[String], needle: &str, what: &str) {
    assert!(
        problems.iter().any(|p| p.contains(needle)),
        "{what} went unseen: {problems:?}"
    );
}

#[test]
fn layout_check_catches_a_swapped_member() {
    let problems = check_edited(|w| {
        // Swap the names of Model's first two members.
        let (head, model) = w.split_at(w.find("struct Model {").expect("struct Model"));
        let model = model
            .replacen("    mass: f32,", "    @@: f32,", 1)
            .replacen("    yaw_inertia: f32,", "    mass: f32,", 1)
            .replacen("    @@: f32,", "    yaw_inertia: f32,", 1);
        format!("{head}{model}")
    });
    assert_reported(&problems, "Model.mass", "a swapped member");
}

#[test]
fn layout_check_catches_a_vec3_and_its_padding() {
    let problems = check_edited(|w| {
        // State's vx, vy and yaw_rate (each with its trailing doc comment)
        // become one vec3.
        let mut lines: Vec<String> = w.lines().map(str::to_string).collect();
        let at = lines
            .iter()
            .position(|l| l.starts_with("    vx: f32,"))
            .expect("State.vx");
        assert!(lines[at + 1].starts_with("    vy: f32,"));
        assert!(lines[at + 2].starts_with("    yaw_rate: f32,"));
        lines.splice(at..at + 3, ["    vx: vec3<f32>,".to_string()]);
        lines.join("\n")
    });
    assert_reported(&problems, "vec3", "a vec3");
    assert_reported(&problems, "offset", "the shifted members");
}

#[test]
fn checked_in_layout_file_is_current() {
    let path = repo().join(shaders::LAYOUT_PATH);
    let generated = layout::wgsl_layout();
    if std::env::var_os("DIFFSWEEP_BLESS").is_some() {
        std::fs::write(&path, &generated).expect("write the layout file");
        return;
    }
    let on_disk = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        on_disk == generated,
        "{} is stale: regenerate it with DIFFSWEEP_BLESS=1 cargo test --release --test gpu_layout",
        path.display()
    );
}

#[test]
fn constants_in_wgsl_equal_the_rust_values() {
    let m = module();
    let mut found = BTreeMap::new();
    for (_, c) in m.constants.iter() {
        if let Some(name) = &c.name {
            let literal = |lit: naga::Literal| match lit {
                naga::Literal::U32(v) => format!("{v}u"),
                naga::Literal::F32(v) => format!("{v:?}"),
                other => format!("{other:?}"),
            };
            match &m.global_expressions[c.init] {
                naga::Expression::Literal(lit) => {
                    found.insert(name.clone(), literal(*lit));
                }
                // The tables (`array<f32, N>(…)`): their elements, comma-separated.
                naga::Expression::Compose { components, .. } => {
                    let items: Vec<String> = components
                        .iter()
                        .map(|h| match m.global_expressions[*h] {
                            naga::Expression::Literal(lit) => literal(lit),
                            ref other => format!("{other:?}"),
                        })
                        .collect();
                    found.insert(name.clone(), items.join(", "));
                }
                _ => {}
            }
        }
    }
    for (name, ty, value) in layout::constants() {
        let got = found
            .get(&name)
            .unwrap_or_else(|| panic!("constant {name} missing from the WGSL"));
        let floats = |t: &str| -> Vec<Option<f32>> {
            t.split(',').map(|x| x.trim().parse::<f32>().ok()).collect()
        };
        let same = match ty {
            "f32" => got.parse::<f32>().ok() == value.parse::<f32>().ok(),
            t if t.starts_with("array<f32") => {
                let inner = value
                    .split_once('(')
                    .and_then(|(_, rest)| rest.strip_suffix(')'))
                    .unwrap_or_default();
                floats(got) == floats(inner) && floats(got).iter().all(Option::is_some)
            }
            // The per-metric code tables (`array<u32, N>(…)`): the same items.
            t if t.starts_with("array<u32") => {
                value
                    .split_once('(')
                    .and_then(|(_, rest)| rest.strip_suffix(')'))
                    == Some(got)
            }
            // A metric's row (`MetricRow(index, reduction, step scale)`): the
            // same numbers.
            "MetricRow" => {
                let numbers = |t: &str| -> Vec<Option<f64>> {
                    t.split(',')
                        .map(|x| x.trim().trim_end_matches('u').parse::<f64>().ok())
                        .collect()
                };
                let inner = value
                    .split_once('(')
                    .and_then(|(_, rest)| rest.strip_suffix(')'))
                    .unwrap_or_default();
                numbers(got) == numbers(inner) && numbers(got).iter().all(Option::is_some)
            }
            _ => *got == value,
        };
        assert!(same, "{name}: WGSL {got}, Rust {value}");
    }
}

#[test]
fn workgroup_size_comes_from_the_rust_constant() {
    let m = module();
    assert_eq!(
        shaders::workgroup_size(&m),
        Some([layout::WORKGROUP_SIZE, 1, 1])
    );
}

#[test]
fn every_metric_of_the_table_is_computed_by_metrics_wgsl() {
    let src = shaders::SHADER_FILES
        .iter()
        .find(|f| f.path == "shaders/metrics.wgsl")
        .expect("metrics.wgsl")
        .source;
    for def in METRICS {
        let row = layout::metric_row_const(def.name);
        assert!(
            src.contains(&format!("metrics_reduce(a, {row},")),
            "metric {} ({row}) is not reduced in shaders/metrics.wgsl",
            def.name
        );
    }
}

fn count_loops(block: &naga::Block) -> usize {
    let mut n = 0;
    for s in block.iter() {
        n += match s {
            naga::Statement::Loop {
                body, continuing, ..
            } => 1 + count_loops(body) + count_loops(continuing),
            naga::Statement::Block(b) => count_loops(b),
            naga::Statement::If { accept, reject, .. } => count_loops(accept) + count_loops(reject),
            naga::Statement::Switch { cases, .. } => {
                cases.iter().map(|c| count_loops(&c.body)).sum()
            }
            _ => 0,
        };
    }
    n
}

/// The loop-budget arithmetic (`gpu::loop_iterations_per_step`) assumes a
/// fixed set of loops. A loop added to a shader must update it: this test
/// fails until the table below and the arithmetic agree with the WGSL again.
#[test]
fn loops_in_the_shaders_are_the_ones_the_budget_counts() {
    let m = module();
    let mut loops = BTreeMap::new();
    for (_, f) in m.functions.iter() {
        let n = count_loops(&f.body);
        if n > 0 {
            loops.insert(f.name.clone().unwrap_or_default(), n);
        }
    }
    for e in &m.entry_points {
        loops.insert(e.name.clone(), count_loops(&e.function.body));
    }
    let expected: BTreeMap<String, usize> = [
        // the wheel loops of the step's stages (step.wgsl), Newton outer and
        // inner, the torque passes
        ("normal_loads", 1),
        ("slips", 1),
        ("tires", 1),
        ("traction_control", 1),
        ("newton_iterations", 1),
        ("reevaluate_tires", 1),
        ("torque_passes", 1),
        ("wheel_update", 1),
        ("quarter_cars", 1),
        // the active-set iteration of the friction solve (one attempt)
        ("active_set", 1),
        // the wheel loop of the peaks
        ("metrics_sample", 1),
        // the finish over the metric table (once per variant, at most once
        // per dispatch: LOOP_ITERATIONS_PER_DISPATCH)
        ("metrics_finish", 1),
        // the patch scan
        ("surface_at", 1),
        // the quarter cars' wheel loop (in place of normal_loads' on rigid
        // corners) and the roughness bands under each wheel
        ("ride_loads", 1),
        ("height_at", 1),
        // the step loop and the NaN fill at divergence
        ("main", 2),
    ]
    .into_iter()
    .map(|(k, v)| (k.to_string(), v))
    .collect();
    assert_eq!(
        loops, expected,
        "the shaders' loops changed: update gpu::loop_iterations_per_step and this table"
    );
    // All open: 7 wheel loops + Newton (outer and inner) + patches + the
    // roughness bands (8 + 1 per wheel) + the step loop.
    assert_eq!(
        gpu::loop_iterations_per_step(0, 0, false),
        1 + 7 * 5 + 4 + 4 * 9 + 1
    );
    assert_eq!(
        gpu::loop_iterations_per_step(8, 8, false),
        1 + 7 * 5 + 4 * 9 + 4 * 9 + 9 + 8 * 5
    );
    // With couplings: + torque passes (6 + 1) + friction solves (first,
    // traction control, one per Newton iteration, one per torque pass), each
    // of two active-set attempts of 8 + 1 iterations.
    assert_eq!(
        gpu::loop_iterations_per_step(0, 0, true),
        1 + 7 * 5 + 4 + 4 * 9 + 1 + 7 + 8 * 2 * 9
    );
    assert_eq!(
        gpu::loop_iterations_per_step(8, 8, true),
        157 + 7 + 16 * 2 * 9
    );
    for (coupled, cap) in [
        (false, gpu::MAX_STEPS_PER_DISPATCH),
        (true, gpu::MAX_STEPS_PER_DISPATCH_COUPLED),
    ] {
        let worst = gpu::loop_iterations_per_step(gpu::MAX_NEWTON, layout_max_patches(), coupled);
        let used = cap * worst + gpu::LOOP_ITERATIONS_PER_DISPATCH;
        assert!(
            used <= gpu::LOOP_BUDGET / 2,
            "{used} loop iterations per dispatch"
        );
    }
    const { assert!(gpu::MAX_STEPS_PER_DISPATCH >= 100) };
    const { assert!(gpu::MAX_STEPS_PER_DISPATCH_COUPLED >= 64) };
}

fn layout_max_patches() -> u32 {
    diffsweep::reference::MAX_PATCHES as u32
}

#[test]
fn structs_have_no_vec3_and_no_padding() {
    for s in layout::structs() {
        let mut end = 0;
        for m in &s.members {
            assert!(!m.wgsl.contains("vec3"), "{}.{}", s.name, m.name);
            assert_eq!(m.offset, end, "{}.{} follows padding", s.name, m.name);
            end += m.size;
        }
        assert_eq!(end, s.size, "{} has tail padding", s.name);
    }
}

/// The float literals of a WGSL text, comments left out (a number is a
/// float literal when it has a `.` or an exponent).
fn float_literals(src: &str) -> Vec<String> {
    let mut found = Vec::new();
    for line in src.lines() {
        let code = line.split("//").next().unwrap_or_default();
        let b = code.as_bytes();
        let mut i = 0;
        while i < b.len() {
            let starts = b[i].is_ascii_digit()
                && (i == 0
                    || !(b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_' || b[i - 1] == b'.'));
            if !starts {
                i += 1;
                continue;
            }
            let mut j = i;
            while j < b.len()
                && (b[j].is_ascii_alphanumeric()
                    || b[j] == b'.'
                    || b[j] == b'_'
                    || ((b[j] == b'-' || b[j] == b'+') && (b[j - 1] == b'e')))
            {
                j += 1;
            }
            let tok = &code[i..j];
            if !tok.starts_with("0x") && (tok.contains('.') || tok.contains('e')) {
                found.push(tok.to_string());
            }
            i = j;
        }
    }
    found
}

/// Every number the shaders compute with is a constant of the reference,
/// emitted into the layout under its name: a float literal other than 0, 1,
/// 0.5 and 2 is an error unless it is listed here with its reason.
#[test]
fn shaders_use_no_unnamed_float_literal() {
    let allowed: &[(&str, &[&str])] = &[
        // atan_f32: Cephes' range reduction and polynomial (no reference twin:
        // the reference calls its libm).
        (
            "shaders/shared/real.wgsl",
            &[
                "2.414213562373095",
                "1.5707963267948966",
                "0.4142135623730950",
                "0.7853981633974483",
                "8.05374449538e-2",
                "1.38776856032e-1",
                "1.99777106478e-1",
                "3.33329491539e-1",
            ],
        ),
        // V²/4R and the quadratic formula's 4ac.
        ("shaders/powertrain.wgsl", &["4.0"]),
        // The metric accumulator (its own rewrite names these): the spin-out
        // speed and the unit conversions of the reference's `finish`.
        ("shaders/metrics.wgsl", &["3.0", "1000.0", "100.0", "3.6"]),
    ];
    let trivial = ["0.0", "1.0", "0.5", "2.0"];
    let mut problems = Vec::new();
    for f in shaders::SHADER_FILES {
        let ok: &[&str] = allowed
            .iter()
            .find(|(p, _)| *p == f.path)
            .map(|(_, l)| *l)
            .unwrap_or(&[]);
        for lit in float_literals(f.source) {
            if !trivial.contains(&lit.as_str()) && !ok.contains(&lit.as_str()) {
                problems.push(format!("{}: {lit}", f.path));
            }
        }
    }
    assert!(
        problems.is_empty(),
        "float literals without a reference constant (emit one in layout::constants):\n{}",
        problems.join("\n")
    );
    // The scanner itself finds what it must.
    assert_eq!(
        float_literals("let a = max(x, 1e-6) * 0.75 + b2.0; // 9.0\nlet c = 3u + 7.8;"),
        ["1e-6", "0.75", "7.8"]
    );
}
