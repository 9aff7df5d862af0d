//! A sweep with its runs batched on SIMD lanes writes the same runs.csv,
//! byte for byte, as one run at a time: at 1 and 2 threads, with axis
//! reuse on and off.

use pneuma_doe::study::Study;
use std::path::Path;

mod common;
use common::{runs_csv, STUDIES};

#[test]
fn runs_csv_is_the_same_with_lanes_on_and_off_at_1_and_2_threads() {
    let path = Path::new(STUDIES).join("grid-729.toml");
    let study = Study::from_file(&path).expect("grid-729");
    let scalar = runs_csv(&study, 1, false, false);
    assert_eq!(scalar.iter().filter(|&&b| b == b'\n').count(), 730);
    for threads in [1, 2] {
        for reuse in [false, true] {
            assert!(
                runs_csv(&study, threads, reuse, true) == scalar,
                "lanes, {threads} threads, reuse {reuse}"
            );
        }
    }
}

#[test]
fn a_study_with_noise_conditions_and_failures_is_the_same_on_lanes() {
    // The robust L9 with its noise conditions (four simulations a run), on
    // a step budget that makes some of them fail.
    let text = std::fs::read_to_string(Path::new(STUDIES).join("robust.toml")).expect("robust");
    let text = text.replace("[base]", "[base]\nsimulation.max_steps = 300");
    let study = Study::from_toml(&text, Path::new(STUDIES)).expect("robust with a budget");
    let scalar = runs_csv(&study, 1, true, false);
    let failed = String::from_utf8_lossy(&scalar).matches("failed").count();
    assert!(failed > 0, "no run failed");
    assert!(runs_csv(&study, 2, true, true) == scalar);
}

#[test]
fn a_coupled_study_is_the_same_with_the_joint_system_on_lanes() {
    // The physical profile: every run a joint system (on the lanes where
    // sweeps put coupled runs), with spool lag on some runs for the
    // 12-state form.
    let text = std::fs::read_to_string(Path::new(STUDIES).join("l9-physical.toml")).expect("l9");
    let study = Study::from_toml(&text, Path::new(STUDIES)).expect("l9-physical");
    let scalar = runs_csv(&study, 1, false, false);
    assert_eq!(scalar.iter().filter(|&&b| b == b'\n').count(), 10);
    for threads in [1, 2] {
        assert!(
            runs_csv(&study, threads, true, true) == scalar,
            "{threads} threads"
        );
    }
    let lag = text.replace("[base]", "[base]\ncylinder_a.valve.time_constant = 0.004");
    let study = Study::from_toml(&lag, Path::new(STUDIES)).expect("l9-physical with lag");
    let scalar = runs_csv(&study, 1, false, false);
    assert!(runs_csv(&study, 2, false, true) == scalar, "spool lag");
}
