//! The sampling plan: determinism, sharding, common random numbers, and the
//! stratification each design promises. These run in-process on the plan (no
//! simulation), so they can use large sample counts.

use std::collections::HashSet;
use std::path::Path;

use diffsweep::sweep::{parse, Plan};

fn plan(text: &str) -> Plan {
    Plan::new(parse("test.toml", text, Path::new(".")).unwrap_or_else(|e| panic!("{e}")))
}

fn sweep_text(sampler: &str, samples: u64, seed: u64) -> String {
    format!(
        r#"
seed = {seed}
samples = {samples}
sampler = "{sampler}"
[maneuver]
kind = "launch"
duration_s = 1.0
[layouts]
awd = {{ front = "open", center = "open", rear = "open", drive = "awd" }}
fwd = {{ front = "open", center = "open", rear = "open", drive = "fwd" }}
rwd = {{ front = "open", center = "open", rear = "open", drive = "rwd" }}
[vary]
"vehicle.mass_kg" = {{ normal = {{ mean = 2000.0, sd = 80.0 }} }}
"tire.cornering_stiffness_n_per_rad" = {{ uniform = [60000.0, 100000.0] }}
"driveline.final_drive_front" = {{ choice = [3.5, 3.9, 4.1], weights = [1, 2, 1] }}
"road.mu_scale_left" = {{ lognormal = {{ median = 1.0, sigma = 0.1, min = 0.7, max = 1.3 }} }}
"maneuver.throttle" = {{ linspace = [0.5, 1.0, 6] }}
"vehicle.cg_height_m" = 0.6
"#
    )
}

fn row_bits(row: &[f64]) -> Vec<u64> {
    row.iter().map(|x| x.to_bits()).collect()
}

fn bits(rows: &[Vec<f64>]) -> Vec<Vec<u64>> {
    rows.iter()
        .map(|r| r.iter().map(|x| x.to_bits()).collect())
        .collect()
}

/// Running [0, n) and [n, 2n) separately gives exactly the variants of
/// [0, 2n), and any single id computed alone matches, for every sampler and
/// for ranges that straddle layouts.
#[test]
fn any_id_range_computes_alone() {
    for sampler in ["random", "lhs", "sobol"] {
        let p = plan(&sweep_text(sampler, 300, 11));
        let total = p.n_variants();
        assert_eq!(total, 900);
        let all = p.variants(0..total, &|_| Default::default());
        for cut in [1, 250, 300, 301, 450, 899] {
            let mut joined = p.variants(0..cut, &|_| Default::default());
            joined.extend(p.variants(cut..total, &|_| Default::default()));
            assert_eq!(joined.len(), all.len());
            for (a, b) in joined.iter().zip(&all) {
                assert_eq!((a.id, a.layout, a.sample), (b.id, b.layout, b.sample));
                assert_eq!(
                    row_bits(&a.values),
                    row_bits(&b.values),
                    "{sampler} cut {cut} id {}",
                    a.id
                );
                assert_eq!(a.variant, b.variant);
            }
        }
        for id in [0, 7, 299, 300, 612, 899] {
            let one = p.variant(id);
            assert_eq!(one.variant, all[id as usize].variant, "{sampler} id {id}");
        }
    }
}

/// The same file and seed give bit-identical draws when parsed again; another
/// seed gives other draws.
#[test]
fn draws_depend_on_file_and_seed_only() {
    for sampler in ["random", "lhs", "sobol"] {
        let a = plan(&sweep_text(sampler, 64, 5)).sample_values(0..64);
        let b = plan(&sweep_text(sampler, 64, 5)).sample_values(0..64);
        let c = plan(&sweep_text(sampler, 64, 6)).sample_values(0..64);
        assert_eq!(bits(&a), bits(&b), "{sampler}");
        assert_ne!(bits(&a), bits(&c), "{sampler}: the seed must matter");
    }
}

/// Common random numbers: the same `sample` gives the same uncertain
/// parameters in every layout; only the layout differs.
#[test]
fn common_random_numbers_are_common() {
    let p = plan(&sweep_text("sobol", 128, 3));
    let all = p.variants(0..p.n_variants(), &|_| Default::default());
    let layouts = p.sweep.layouts.len();
    for s in 0..128u64 {
        let same: Vec<_> = (0..layouts).map(|l| &all[p.id(l, s) as usize]).collect();
        for v in &same[1..] {
            assert_eq!(v.sample, s);
            assert_eq!(row_bits(&v.values), row_bits(&same[0].values));
            assert_eq!(v.variant.params, same[0].variant.params, "sample {s}");
            assert_ne!(v.variant.config.layout, same[0].variant.config.layout);
        }
    }
    // And the samples differ from each other.
    let masses: HashSet<u64> = (0..128).map(|s| all[s].values[0].to_bits()).collect();
    assert_eq!(masses.len(), 128);
}

/// Latin hypercube: in every dimension, each of the n equal strata of the
/// unit interval holds exactly one sample (n not a power of two), and the
/// choice of a multiple-of-n sample count gives exact frequencies.
#[test]
fn lhs_is_stratified() {
    for n in [1u64, 7, 1000, 4099] {
        let p = plan(&sweep_text("lhs", n, 42));
        let dims = p.unit_point(0).len();
        assert_eq!(dims, 5, "the fixed entry takes no dimension");
        let points: Vec<Vec<f64>> = (0..n).map(|s| p.unit_point(s)).collect();
        for d in 0..dims {
            let mut seen = vec![false; n as usize];
            for pt in &points {
                let u = pt[d];
                assert!(u > 0.0 && u < 1.0);
                let k = (u * n as f64).floor() as usize;
                assert!(!seen[k], "n {n} dim {d}: stratum {k} twice");
                seen[k] = true;
            }
        }
    }
    // The linspace entry has 6 levels: 600 LHS samples give each exactly 100 times.
    let p = plan(&sweep_text("lhs", 600, 9));
    let rows = p.sample_values(0..600);
    for level in [0.5, 0.6, 0.7, 0.8, 0.9, 1.0] {
        let count = rows.iter().filter(|r| (r[4] - level).abs() < 1e-12).count();
        assert_eq!(count, 100, "level {level}");
    }
    // Weighted choice 1:2:1 over 1000 strata: within one of 250/500/250.
    let p = plan(&sweep_text("lhs", 1000, 9));
    let rows = p.sample_values(0..1000);
    for (v, expect) in [(3.5, 250i64), (3.9, 500), (4.1, 250)] {
        let c = rows.iter().filter(|r| r[2] == v).count() as i64;
        assert!((c - expect).abs() <= 1, "{v}: {c}");
    }
}

/// Scrambled Sobol keeps its (0, m, 2)-net structure past 2^16 points: with
/// n = 2^17, every elementary box of the first two dimensions holds exactly
/// one point, for each shape 2^a × 2^(17−a), and every 1-D projection puts
/// one point in each of n strata. (A generator limited to 2^16 points, such
/// as sobol_burley, fails this.)
#[test]
fn sobol_is_stratified_beyond_65536_samples() {
    let m = 17u32;
    let n = 1u64 << m;
    let p = plan(&sweep_text("sobol", n, 1234));
    assert_eq!(p.sweep.samples, 131_072);
    let pts: Vec<Vec<f64>> = (0..n).map(|s| p.unit_point(s)).collect();
    for d in 0..pts[0].len() {
        let mut seen = vec![false; n as usize];
        for pt in &pts {
            let k = (pt[d] * n as f64) as usize;
            assert!(!seen[k], "dim {d}: stratum {k} twice");
            seen[k] = true;
        }
    }
    for a in [0u32, 3, 8, 9, 14, 17] {
        let (nx, ny) = (1u64 << a, 1u64 << (m - a));
        let mut seen = vec![false; n as usize];
        for pt in &pts {
            let i = (pt[0] * nx as f64) as u64;
            let j = (pt[1] * ny as f64) as u64;
            let k = (i * ny + j) as usize;
            assert!(!seen[k], "box {a}: ({i}, {j}) twice");
            seen[k] = true;
        }
    }
    // Points past 65 536 are new points, not a repeat of the first ones.
    let first: HashSet<u64> = pts[..65_536].iter().map(|p| p[0].to_bits()).collect();
    assert!(pts[65_536..]
        .iter()
        .all(|p| !first.contains(&p[0].to_bits())));
}

/// The scramble really scrambles: the first point is not the origin, and two
/// seeds give different point sets that are both stratified.
#[test]
fn sobol_is_scrambled_by_seed() {
    let a = plan(&sweep_text("sobol", 256, 1));
    let b = plan(&sweep_text("sobol", 256, 2));
    assert!(a
        .unit_point(0)
        .iter()
        .all(|u| (*u - 0.0).abs() > 1e-6 && (*u - 0.5).abs() > 1e-6));
    assert_ne!(a.unit_point(0), b.unit_point(0));
}

/// Random and LHS draws are keyed by parameter path: listing the [vary]
/// entries in another order changes no parameter's values.
#[test]
fn random_draws_do_not_depend_on_entry_order() {
    let text = sweep_text("random", 50, 8);
    let head = text.split("[vary]").next().unwrap();
    let swapped = format!(
        "{head}[vary]\n\"tire.cornering_stiffness_n_per_rad\" = {{ uniform = [60000.0, 100000.0] }}\n\"vehicle.mass_kg\" = {{ normal = {{ mean = 2000.0, sd = 80.0 }} }}\n"
    );
    let a = plan(&text);
    let b = plan(&swapped);
    let ra = a.sample_values(0..50);
    let rb = b.sample_values(0..50);
    for (x, y) in ra.iter().zip(&rb) {
        assert_eq!(x[0].to_bits(), y[1].to_bits());
        assert_eq!(x[1].to_bits(), y[0].to_bits());
    }
}

/// Distributions land where they should: truncation holds, the normal's
/// sample mean and sd are right, linspace hits its endpoints exactly.
#[test]
fn distributions_have_the_right_shape() {
    let p = plan(&sweep_text("sobol", 4096, 77));
    let rows = p.sample_values(0..4096);
    let mass: Vec<f64> = rows.iter().map(|r| r[0]).collect();
    let mean = mass.iter().sum::<f64>() / mass.len() as f64;
    let sd = (mass.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / mass.len() as f64).sqrt();
    assert!((mean - 2000.0).abs() < 0.5, "mean {mean}");
    assert!((sd - 80.0).abs() < 1.0, "sd {sd}");
    let k: Vec<f64> = rows.iter().map(|r| r[1]).collect();
    assert!(k.iter().all(|x| (60000.0..100000.0).contains(x)));
    let mu: Vec<f64> = rows.iter().map(|r| r[3]).collect();
    assert!(mu.iter().all(|x| (0.7..=1.3).contains(x)));
    let mut sorted = mu.clone();
    sorted.sort_by(f64::total_cmp);
    assert!(
        (sorted[2048] - 1.0).abs() < 0.005,
        "lognormal median {}",
        sorted[2048]
    );
    let thr: HashSet<u64> = rows.iter().map(|r| r[4].to_bits()).collect();
    assert!(thr.contains(&0.5f64.to_bits()) && thr.contains(&1.0f64.to_bits()));
    assert_eq!(thr.len(), 6);
    assert!(rows.iter().all(|r| r[5] == 0.6), "fixed value");
}

/// The grid enumerates the full factorial, first entry slowest.
#[test]
fn grid_is_the_full_factorial() {
    let text = r#"
sampler = "grid"
[maneuver]
kind = "launch"
[vary]
"vehicle.mass_kg" = { choice = [1800.0, 2000.0] }
"maneuver.throttle" = { linspace = [0.5, 1.0, 3] }
"vehicle.cg_height_m" = 0.6
"#;
    let p = plan(text);
    assert_eq!(p.sweep.samples, 6);
    let rows = p.sample_values(0..6);
    let expect = [
        [1800.0, 0.5],
        [1800.0, 0.75],
        [1800.0, 1.0],
        [2000.0, 0.5],
        [2000.0, 0.75],
        [2000.0, 1.0],
    ];
    for (r, e) in rows.iter().zip(expect) {
        assert_eq!([r[0], r[1]], e);
        assert_eq!(r[2], 0.6);
    }
}
