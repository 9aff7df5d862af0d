//! pneuma against the independent reference on the nine L9 designs and on
//! every model option (tests/data/reference/cases, see its README).
//!
//! Each case is a config file in the keys of `pneuma simulate`; the truth
//! beside it (`<case>.csv`, `<case>_metrics.json`) comes from
//! tests/reference/model_ref.py, a numpy/scipy port of MODEL.md written
//! without the Rust code, solved with scipy's Radau at rtol 1e-10 and
//! cross-checked against Radau and LSODA at rtol 1e-11 (the figures are in
//! each metrics file under `cross_check`).
//!
//! Two comparisons per case:
//! - at pneuma's default tolerance (rtol 1e-6): what a user gets; the
//!   differences are pneuma's integration error;
//! - at rtol 1e-10: both integrators near their limits, so what remains is a
//!   disagreement in the equations themselves, if any.
//!
//! Run with `--nocapture` to print the measured figures.

use nalgebra::SVector;
use pneuma_core::config::params_from_file;
use pneuma_core::model::{PneumaticModel, N_LAG, N_STATIC};
use pneuma_core::ode::OdeSystem;
use pneuma_core::{simulate_sampled, Metrics, Params};
use std::path::{Path, PathBuf};

const CASES: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../tests/data/reference/cases/"
);

/// The case files (sorted), each with its truth files present.
fn cases() -> Vec<PathBuf> {
    let mut out: Vec<PathBuf> = std::fs::read_dir(CASES)
        .expect("cases folder")
        .map(|e| e.expect("entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    out.sort();
    for p in &out {
        assert!(p.with_extension("csv").exists(), "no truth for {p:?}");
    }
    out
}

fn name(case: &Path) -> String {
    case.file_stem().unwrap().to_string_lossy().into_owned()
}

fn truth_metrics(case: &Path) -> serde_json::Value {
    let path = case.with_file_name(format!("{}_metrics.json", name(case)));
    serde_json::from_str(&std::fs::read_to_string(path).expect("metrics json")).expect("json")
}

/// The truth trajectory: column name -> samples.
fn truth_csv(case: &Path) -> Vec<(String, Vec<f64>)> {
    let text = std::fs::read_to_string(case.with_extension("csv")).expect("truth csv");
    let mut lines = text.lines();
    let mut cols: Vec<(String, Vec<f64>)> = lines
        .next()
        .expect("header")
        .split(',')
        .map(|h| (h.to_string(), Vec::new()))
        .collect();
    for line in lines {
        for (cell, col) in line.split(',').zip(cols.iter_mut()) {
            col.1.push(cell.parse().expect("number"));
        }
    }
    cols
}

/// Largest differences between pneuma and the truth of one case.
#[derive(Debug, Default, Clone, Copy)]
struct Agreement {
    /// Positions x, x_a, x_b over the samples (m).
    x: f64,
    /// Velocities v_a, v_b over the samples (m/s).
    v: f64,
    /// The four chamber pressures over the samples (Pa).
    p: f64,
    /// Settling, rise time and their raw values (s).
    time: f64,
    /// Overshoot (percentage points).
    overshoot: f64,
    /// y_final and its axis parts (m).
    y_final: f64,
    /// Peak chamber pressures (Pa).
    peak_p: f64,
    /// Air drawn from each supply (kg).
    air: f64,
}

impl Agreement {
    fn worst(self, o: Agreement) -> Agreement {
        Agreement {
            x: self.x.max(o.x),
            v: self.v.max(o.v),
            p: self.p.max(o.p),
            time: self.time.max(o.time),
            overshoot: self.overshoot.max(o.overshoot),
            y_final: self.y_final.max(o.y_final),
            peak_p: self.peak_p.max(o.peak_p),
            air: self.air.max(o.air),
        }
    }

    fn within(&self, tol: &Agreement) -> Vec<&'static str> {
        let pairs = [
            ("x", self.x, tol.x),
            ("v", self.v, tol.v),
            ("p", self.p, tol.p),
            ("time", self.time, tol.time),
            ("overshoot", self.overshoot, tol.overshoot),
            ("y_final", self.y_final, tol.y_final),
            ("peak_p", self.peak_p, tol.peak_p),
            ("air", self.air, tol.air),
        ];
        pairs
            .iter()
            .filter(|(_, got, tol)| got.is_nan() || got > tol)
            .map(|(n, _, _)| *n)
            .collect()
    }
}

fn trajectory_agreement(case: &Path, params: &Params) -> (Metrics, Agreement) {
    let truth = truth_csv(case);
    let (run, tr) = simulate_sampled(params, 0.01).expect("simulation");
    let column = |n: &str| &truth.iter().find(|c| c.0 == n).expect(n).1;
    assert_eq!(
        tr.t.len(),
        column("t").len(),
        "{case:?}: same sampling grid"
    );
    let worst = |ours: &[&Vec<f64>], names: &[&str]| {
        let mut w: f64 = 0.0;
        for (o, n) in ours.iter().zip(names) {
            for (a, b) in o.iter().zip(column(n)) {
                w = w.max((a - b).abs());
            }
        }
        w
    };
    assert!(worst(&[&tr.t], &["t"]) < 1e-12, "{case:?}: sample times");
    let a = Agreement {
        x: worst(&[&tr.x, &tr.x_a, &tr.x_b], &["x", "x_a", "x_b"]),
        v: worst(&[&tr.v_a, &tr.v_b], &["v_a", "v_b"]),
        p: worst(
            &[&tr.p_a1, &tr.p_a2, &tr.p_b1, &tr.p_b2],
            &["p_a1", "p_a2", "p_b1", "p_b2"],
        ),
        ..Agreement::default()
    };
    (run.metrics, a)
}

/// Metric differences; the flags must be equal.
fn metric_agreement(case: &Path, m: &Metrics) -> Agreement {
    let r = truth_metrics(case);
    let who = name(case);
    for (ours, key) in [
        (m.moved, "moved"),
        (m.moved_a, "moved_a"),
        (m.moved_b, "moved_b"),
        (m.settled, "settled"),
    ] {
        assert_eq!(ours, r[key].as_bool().unwrap(), "{who}: flag {key}");
    }
    let diff = |ours: Option<f64>, key: &str| match (ours, r[key].as_f64()) {
        (Some(a), Some(b)) => (a - b).abs(),
        (None, None) => 0.0,
        other => panic!("{who} {key}: pneuma and truth {other:?}"),
    };
    let max = |v: &[f64]| v.iter().fold(0.0_f64, |a, b| a.max(*b));
    Agreement {
        time: max(&[
            diff(m.settling_time, "settling_time"),
            diff(m.settling_time_raw, "settling_time_raw"),
            diff(m.rise_time, "rise_time"),
            diff(m.rise_time_raw, "rise_time_raw"),
        ]),
        overshoot: max(&[
            diff(m.overshoot_pct, "overshoot_pct"),
            diff(m.overshoot_pct_raw, "overshoot_pct_raw"),
        ]),
        y_final: max(&[
            diff(Some(m.y_final), "y_final"),
            diff(Some(m.y_final_a), "x_a_final"),
            diff(Some(m.y_final_b), "x_b_final"),
        ]),
        peak_p: max(&[
            diff(Some(m.peak_p_a1), "peak_p_a1"),
            diff(Some(m.peak_p_a2), "peak_p_a2"),
            diff(Some(m.peak_p_b1), "peak_p_b1"),
            diff(Some(m.peak_p_b2), "peak_p_b2"),
        ]),
        air: max(&[
            diff(Some(m.air_kg_a), "air_a"),
            diff(Some(m.air_kg_b), "air_b"),
        ]),
        ..Agreement::default()
    }
}

/// Tolerances (rtol, atol_position) of one comparison and the agreement
/// measured with them, per case.
struct Comparison {
    /// None: the case's own settings (pneuma's defaults).
    tolerances: Option<(f64, f64)>,
    measured: &'static [(&'static str, Agreement)],
}

/// Each quantity's bound is 4x the figure measured for that case (a changed
/// step sequence, e.g. another libm's last bit flipping a step rejection,
/// moves an integration error by a factor of up to about 2) plus a floor at
/// the truth's own error (its Radau rtol 1e-10 against 1e-11 cross-check:
/// about 1e-13 m, 1e-4 Pa, 1e-12 s) so that a measured 0 is no zero bound.
fn bound(measured: &Agreement) -> Agreement {
    let f = |m: f64, floor: f64| 4.0 * m + floor;
    Agreement {
        x: f(measured.x, 1e-13),
        v: f(measured.v, 1e-12),
        p: f(measured.p, 1e-4),
        time: f(measured.time, 1e-12),
        overshoot: f(measured.overshoot, 1e-10),
        y_final: f(measured.y_final, 1e-13),
        peak_p: f(measured.peak_p, 1e-4),
        air: f(measured.air, 1e-16),
    }
}

/// Every case, printed in the tables' own form (copy the lines into the
/// tables below after a deliberate change of accuracy), and checked
/// against its bound.
fn compare_all(c: &Comparison) {
    let mut overall = Agreement::default();
    let mut failures = Vec::new();
    let found = cases();
    let n_cases = found.len();
    for case in found {
        let mut params = params_from_file(&case).expect("case config");
        if let Some((rtol, atol)) = c.tolerances {
            params.simulation.rtol = rtol;
            params.simulation.atol_position = atol;
        }
        let (m, traj) = trajectory_agreement(&case, &params);
        let a = traj.worst(metric_agreement(&case, &m));
        let who = name(&case);
        eprintln!(
            "    (\"{who}\", m({:.1e}, {:.1e}, {:.1e}, {:.1e}, {:.1e}, {:.1e}, {:.1e}, {:.1e})),",
            a.x, a.v, a.p, a.time, a.overshoot, a.y_final, a.peak_p, a.air
        );
        overall = overall.worst(a);
        let Some((_, measured)) = c.measured.iter().find(|(n, _)| *n == who) else {
            failures.push(format!("{who}: no measured row"));
            continue;
        };
        let bad = a.within(&bound(measured));
        if !bad.is_empty() {
            failures.push(format!("{who}: {bad:?} now {a:?}, measured {measured:?}"));
        }
    }
    eprintln!("worst over all cases: {overall:?}");
    assert_eq!(n_cases, c.measured.len(), "one measured row per case");
    assert!(
        failures.is_empty(),
        "beyond 4x the measured agreement: {failures:#?}"
    );
}

/// pneuma at its defaults (rtol 1e-6, atol 1e-9 m): a user's accuracy.
/// The differences are pneuma's integration error.
#[test]
fn every_case_at_the_default_tolerance_matches_the_reference() {
    compare_all(&Comparison {
        tolerances: None,
        measured: MEASURED_AT_DEFAULTS,
    });
}

/// pneuma at rtol 1e-11 and atol 1e-12 m, where both integrators are near
/// their limits: what is left is any disagreement in the equations. (With
/// the default atol of 1e-9 m, pneuma's x stays about 3e-9 m from the truth
/// at any rtol down to 1e-12: the absolute tolerance then sets the error.)
#[test]
fn every_case_at_a_tight_tolerance_matches_the_reference_to_its_error() {
    compare_all(&Comparison {
        tolerances: Some((1e-11, 1e-12)),
        measured: MEASURED_TIGHT,
    });
}

/// A measured agreement: x (m), v (m/s), p (Pa), times (s), overshoot
/// (percentage points), y_final (m), peak p (Pa), air (kg).
#[allow(clippy::too_many_arguments)]
const fn m(
    x: f64,
    v: f64,
    p: f64,
    time: f64,
    overshoot: f64,
    y_final: f64,
    peak_p: f64,
    air: f64,
) -> Agreement {
    Agreement {
        x,
        v,
        p,
        time,
        overshoot,
        y_final,
        peak_p,
        air,
    }
}

/// The right-hand side of every option case at 40 random states each
/// (tests/data/reference/cases/rhs_cases.json: end stops penetrated, also
/// while leaving fast enough for push_only to cut the pull; pistons near
/// their command, inside and around the dead band; spool openings), against
/// the reference's. Both evaluate the same closed-form expressions in double
/// precision, so only round-off separates them: measured 1.0e-15 relative
/// (floor 1e-6 in each component's unit). The bound, 1e-14, is 10x that,
/// room for a reordering of the same formula; any difference in the model
/// itself (an exponent, a clamp, a lag term) moves components far more.
#[test]
fn option_cases_rhs_matches_the_reference_at_random_states() {
    let text = std::fs::read_to_string(format!("{CASES}rhs_cases.json")).expect("rhs json");
    let samples: serde_json::Value = serde_json::from_str(&text).expect("json");
    let mut n = 0;
    let mut worst: f64 = 0.0;
    for s in samples.as_array().expect("list") {
        let case = s["case"].as_str().expect("case");
        let params = params_from_file(Path::new(&format!("{CASES}{case}.toml"))).expect("config");
        let y: Vec<f64> = s["y"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        let want: Vec<f64> = s["dydt"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        let got: Vec<f64> = match y.len() {
            N_STATIC => {
                let m = PneumaticModel::<N_STATIC>::new(&params).expect("a static-spool case");
                m.rhs(0.0, &SVector::from_column_slice(&y))
                    .iter()
                    .copied()
                    .collect()
            }
            N_LAG => {
                let m = PneumaticModel::<N_LAG>::new(&params).expect("a spool-lag case");
                m.rhs(0.0, &SVector::from_column_slice(&y))
                    .iter()
                    .copied()
                    .collect()
            }
            other => panic!("{case}: {other} states"),
        };
        assert_eq!(params.has_spool_lag(), y.len() == N_LAG, "{case}");
        for i in 0..y.len() {
            let rel = (got[i] - want[i]).abs() / want[i].abs().max(1e-6);
            worst = worst.max(rel);
            assert!(
                rel <= 1e-14,
                "{case} component {i}: {} vs {} at {y:?}",
                got[i],
                want[i]
            );
        }
        n += 1;
    }
    eprintln!("rhs: {n} states, worst relative difference {worst:.2e}");
    assert_eq!(n, 8 * 40);
}

/// Measured 2026-12-15 (`cargo test --release -p pneuma-core --test
/// reference_cases -- --nocapture`), pneuma's defaults.
#[rustfmt::skip]
const MEASURED_AT_DEFAULTS: &[(&str, Agreement)] = &[
    ("combined", m(9.5e-9, 3.6e-7, 9.7e-1, 6.6e-9, 9.8e-9, 9.4e-9, 5.5e-2, 2.1e-11)),
    ("coupled", m(6.4e-9, 5.4e-7, 1.0e0, 1.1e-8, 1.5e-8, 2.9e-9, 2.1e-2, 1.5e-11)),
    ("dead-band", m(2.2e-7, 1.2e-5, 2.6e0, 8.6e-7, 1.9e-6, 2.2e-7, 2.0e-1, 1.0e-9)),
    ("end-stop-pull", m(6.5e-9, 1.2e-6, 1.6e1, 1.0e-9, 1.8e-7, 4.9e-10, 9.5e-2, 4.8e-11)),
    ("l9-run1", m(4.5e-13, 1.5e-10, 4.9e-1, 5.1e-9, 0.0e0, 4.3e-13, 2.6e-4, 7.1e-16)),
    ("l9-run2", m(9.5e-13, 1.5e-10, 4.9e-1, 7.6e-9, 0.0e0, 7.7e-13, 1.0e-3, 2.0e-15)),
    ("l9-run3", m(1.4e-12, 1.5e-10, 4.9e-1, 1.1e-8, 0.0e0, 1.1e-12, 1.9e-3, 1.7e-15)),
    ("l9-run4", m(3.2e-8, 1.9e-6, 3.2e-1, 5.4e-8, 0.0e0, 2.2e-9, 2.3e-2, 6.6e-11)),
    ("l9-run5", m(4.0e-8, 2.9e-6, 7.7e-1, 6.8e-8, 2.4e-8, 2.9e-9, 4.2e-2, 9.9e-13)),
    ("l9-run6", m(4.9e-8, 3.0e-6, 6.3e-1, 8.6e-8, 4.1e-7, 2.4e-9, 2.3e-1, 1.7e-10)),
    ("l9-run7", m(3.7e-6, 2.1e-4, 5.5e1, 6.8e-6, 2.4e-6, 9.1e-10, 6.0e-2, 3.5e-10)),
    ("l9-run8", m(1.5e-7, 9.9e-6, 1.7e0, 2.7e-7, 0.0e0, 1.8e-8, 1.4e-2, 9.6e-10)),
    ("l9-run9", m(1.8e-8, 1.1e-6, 1.8e-1, 2.8e-8, 0.0e0, 4.6e-10, 5.4e-2, 8.9e-11)),
    ("physical-moving", m(9.0e-9, 5.3e-7, 1.2e0, 9.4e-9, 6.0e-9, 8.5e-10, 9.7e-2, 2.3e-11)),
    ("push-only", m(6.5e-9, 1.1e-6, 1.4e1, 5.8e-10, 1.8e-7, 6.5e-10, 9.5e-2, 4.0e-10)),
    ("spool-lag", m(1.0e-8, 3.3e-7, 6.9e-1, 1.5e-8, 4.2e-8, 1.0e-8, 1.2e-1, 3.6e-11)),
    ("stribeck-exponent", m(9.3e-9, 2.4e-7, 7.1e-1, 2.0e-8, 3.6e-9, 4.7e-9, 4.5e-2, 2.1e-11)),
];

/// Measured 2026-12-15, rtol 1e-11, atol_position 1e-12 m.
#[rustfmt::skip]
const MEASURED_TIGHT: &[(&str, Agreement)] = &[
    ("combined", m(1.8e-13, 1.6e-11, 3.2e-5, 7.5e-14, 9.1e-12, 7.8e-14, 5.2e-4, 1.1e-16)),
    ("coupled", m(6.8e-13, 1.5e-11, 2.0e-5, 6.9e-13, 1.2e-12, 7.7e-14, 5.6e-5, 2.1e-15)),
    ("dead-band", m(4.9e-12, 2.9e-10, 6.6e-5, 2.2e-11, 4.8e-11, 4.8e-12, 1.1e-3, 2.5e-14)),
    ("end-stop-pull", m(8.6e-13, 2.8e-11, 2.0e-3, 7.9e-13, 7.6e-11, 6.0e-14, 3.6e-3, 9.1e-16)),
    ("l9-run1", m(3.5e-16, 1.6e-13, 7.6e-6, 2.8e-12, 0.0e0, 2.9e-16, 4.2e-7, 6.7e-18)),
    ("l9-run2", m(5.5e-16, 1.7e-13, 1.7e-5, 2.7e-12, 0.0e0, 2.7e-16, 9.7e-7, 6.5e-18)),
    ("l9-run3", m(7.1e-16, 1.6e-13, 1.5e-5, 1.9e-12, 0.0e0, 2.3e-16, 7.3e-7, 6.5e-18)),
    ("l9-run4", m(1.8e-12, 8.9e-11, 3.0e-5, 2.5e-12, 0.0e0, 1.3e-13, 2.9e-5, 4.0e-15)),
    ("l9-run5", m(1.4e-12, 4.2e-11, 1.2e-3, 6.0e-13, 2.8e-11, 6.6e-13, 9.1e-5, 7.4e-15)),
    ("l9-run6", m(1.3e-12, 4.2e-11, 2.8e-5, 5.4e-13, 3.8e-12, 3.7e-13, 1.5e-4, 7.6e-16)),
    ("l9-run7", m(5.0e-11, 2.8e-9, 8.2e-4, 9.7e-11, 1.4e-10, 6.6e-14, 5.2e-4, 1.5e-15)),
    ("l9-run8", m(7.4e-12, 4.7e-10, 7.8e-5, 1.3e-11, 0.0e0, 7.9e-13, 3.8e-5, 4.1e-14)),
    ("l9-run9", m(1.6e-11, 7.7e-10, 1.2e-4, 2.7e-11, 0.0e0, 7.0e-13, 3.6e-4, 6.2e-14)),
    ("physical-moving", m(4.8e-13, 3.2e-11, 5.6e-5, 1.8e-12, 2.1e-12, 2.7e-13, 2.4e-4, 4.0e-15)),
    ("push-only", m(9.2e-13, 4.0e-11, 7.5e-4, 6.3e-13, 2.5e-12, 3.5e-14, 3.4e-3, 2.1e-14)),
    ("spool-lag", m(1.6e-12, 6.2e-11, 6.7e-5, 1.6e-12, 3.2e-13, 2.0e-13, 1.7e-3, 3.9e-15)),
    ("stribeck-exponent", m(1.9e-12, 1.1e-10, 9.4e-5, 2.0e-12, 2.4e-13, 1.4e-13, 5.1e-3, 8.8e-15)),
];
