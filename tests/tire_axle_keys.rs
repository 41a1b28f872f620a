//! `tire.*` against `tire.front.*` / `tire.rear.*` in vehicle files and
//! sweep files (docs/model.md §4, docs/sweeps.md): a plain value sets both
//! axles, an axle value one; both for the same parameter in one file is an
//! error naming the file and the key.

use std::path::Path;

use diffsweep::reference::load_vehicle;
use diffsweep::sweep::parse;

#[test]
fn a_vehicle_file_sets_each_axle() {
    let text = "base = \"suv\"\n[tire]\nrelaxation_length_m = 0.6\n[tire.front]\ncornering_stiffness_n_per_rad = 80000.0\n[tire.rear]\nnominal_load_n = 4500.0\n";
    let p = load_vehicle("axles.toml", text, 0).unwrap_or_else(|e| panic!("{e}"));
    let (f, r) = (p.tire_axle(0), p.tire_axle(1));
    assert_eq!(f.cornering_stiffness_n_per_rad, 80000.0);
    assert_eq!(r.cornering_stiffness_n_per_rad, 90000.0);
    assert_eq!((f.nominal_load_n, r.nominal_load_n), (5000.0, 4500.0));
    assert_eq!((f.relaxation_length_m, r.relaxation_length_m), (0.6, 0.6));
    // Inline tables are the same tables.
    let inline = "[tire]\nfront = { exp_slip_shape = 12.0 }\n";
    let p = load_vehicle("inline.toml", inline, 0).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(
        (p.tire_axle(0).exp_slip_shape, p.tire_axle(1).exp_slip_shape),
        (12.0, 20.0)
    );
}

#[test]
fn a_vehicle_file_giving_both_forms_is_refused_at_the_key() {
    let text = "[tire]\ncornering_stiffness_n_per_rad = 85000.0\n\n[tire.front]\ncornering_stiffness_n_per_rad = 80000.0\n";
    let e = load_vehicle("both.toml", text, 0).unwrap_err().to_string();
    assert_conflict(
        &e,
        "both.toml:5:1",
        "`tire.front.cornering_stiffness_n_per_rad` contradicts `tire.cornering_stiffness_n_per_rad` given in the same file",
        "(line 2)",
    );
    // An unknown key of a nested table is named with its full path.
    let e = load_vehicle("typo.toml", "[tire.rear]\nrelaxation_lenght_m = 0.5\n", 0)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("typo.toml:2:1")
            && e.contains("`tire.rear.relaxation_lenght_m`")
            && e.contains("did you mean `tire.rear.relaxation_length_m`"),
        "{e}"
    );
}

/// The conflict error `e` points at `at` (file:line:column), says `what` and
/// names the first key's line `first_line`.
fn assert_conflict(e: &str, at: &str, what: &str, first_line: &str) {
    println!("{e}");
    assert!(e.contains(at), "{e}");
    assert!(e.contains(what) && e.contains(first_line), "{e}");
}

fn sweep(vary: &str) -> String {
    format!("name = \"t\"\nsamples = 2\n[maneuver]\nkind = \"step_steer\"\ninitial_speed_mps = 20.0\n[vary]\n{vary}")
}

#[test]
fn a_sweep_varies_each_axle() {
    let text = sweep("\"tire.front.cornering_stiffness_n_per_rad\" = { uniform = [70000.0, 80000.0] }\n\"tire.rear.relaxation_length_m\" = 0.3\n");
    parse("axles.toml", &text, Path::new(".")).unwrap_or_else(|e| panic!("{e}"));
}

#[test]
fn a_sweep_varying_both_forms_is_refused_at_the_key() {
    let text = sweep("\"tire.rear.relaxation_length_m\" = 0.3\n\"tire.relaxation_length_m\" = { uniform = [0.2, 0.6] }\n");
    let e = parse("both.toml", &text, Path::new("."))
        .unwrap_err()
        .to_string();
    assert_conflict(
        &e,
        "both.toml:8:1",
        "`tire.relaxation_length_m` contradicts `tire.rear.relaxation_length_m`",
        "(line 7)",
    );
}
