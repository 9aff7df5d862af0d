//! Error paths: every failure returns an error carrying t and y, never a
//! panic or a NaN result.

use std::ops::ControlFlow;

use nalgebra::{SMatrix, SVector};

use super::*;

type V1 = SVector<f64, 1>;
type M1 = SMatrix<f64, 1, 1>;

const METHODS: [Method; 2] = [Method::Rodas4, Method::Dopri5];

fn run1<S: OdeSystem<1>>(
    method: Method,
    sys: &S,
    y0: f64,
    t_end: f64,
    opts: &SolverOptions<1>,
) -> Result<Stats, SolverError> {
    integrate(method, sys, 0.0, V1::new(y0), t_end, opts, |s| {
        assert!(s.y1()[0].is_finite(), "accepted steps are finite");
        ControlFlow::Continue(())
    })
}

/// y' = y², y(0) = 1: y = 1/(1 − t) blows up at t = 1.
struct BlowUp;

impl OdeSystem<1> for BlowUp {
    fn rhs(&self, _t: f64, y: &V1) -> V1 {
        V1::new(y[0] * y[0])
    }
    fn jacobian(&self, _t: f64, y: &V1) -> M1 {
        M1::new(2.0 * y[0])
    }
}

#[test]
fn blow_up_returns_an_error_near_the_singularity() {
    for method in METHODS {
        let e = run1(
            method,
            &BlowUp,
            1.0,
            2.0,
            &SolverOptions::uniform(1e-6, 1e-9),
        )
        .unwrap_err();
        let t = e.t().unwrap();
        println!("{method}: {e}");
        assert!((0.99..1.01).contains(&t), "{method}: t = {t}, {e}");
        assert!(e.state().unwrap()[0] > 1e3);
        assert!(
            matches!(
                e,
                SolverError::StepSizeTooSmall { .. } | SolverError::NonFiniteState { .. }
            ),
            "{e:?}"
        );
    }
}

/// y' = −1 from y = 1 on the domain y > 0, reached at t = 1.
struct LeavesDomain;

impl OdeSystem<1> for LeavesDomain {
    fn rhs(&self, _t: f64, _y: &V1) -> V1 {
        V1::new(-1.0)
    }
    fn jacobian(&self, _t: f64, _y: &V1) -> M1 {
        M1::zeros()
    }
    fn in_domain(&self, y: &V1) -> bool {
        y[0] > 0.0
    }
}

#[test]
fn leaving_the_domain_is_reported_as_out_of_domain() {
    for method in METHODS {
        let e = run1(
            method,
            &LeavesDomain,
            1.0,
            2.0,
            &SolverOptions::uniform(1e-6, 1e-9),
        )
        .unwrap_err();
        println!("{method}: {e}");
        assert!(matches!(e, SolverError::OutOfDomain { .. }), "{e:?}");
        assert!((e.t().unwrap() - 1.0).abs() < 1e-6, "{e}");
        assert!(e.state().unwrap()[0] > 0.0);
    }
    // Starting outside the domain fails at once.
    let e = run1(
        Method::Rodas4,
        &LeavesDomain,
        -1.0,
        2.0,
        &SolverOptions::uniform(1e-6, 1e-9),
    )
    .unwrap_err();
    assert!(
        matches!(e, SolverError::OutOfDomain { t: 0.0, .. }),
        "{e:?}"
    );
}

/// y' = −√y / 2 ... written as −1 for y ≥ 0 and NaN below: f is undefined
/// for y < 0 and y reaches 0 at t = 1.
struct NanBelowZero;

impl OdeSystem<1> for NanBelowZero {
    fn rhs(&self, _t: f64, y: &V1) -> V1 {
        V1::new(if y[0] >= 0.0 { -1.0 } else { f64::NAN })
    }
    fn jacobian(&self, _t: f64, _y: &V1) -> M1 {
        M1::zeros()
    }
}

#[test]
fn nan_right_hand_side_is_avoided_or_reported() {
    for method in METHODS {
        let e = run1(
            method,
            &NanBelowZero,
            1.0,
            2.0,
            &SolverOptions::uniform(1e-6, 1e-9),
        )
        .unwrap_err();
        println!("{method}: {e}");
        assert!(matches!(e, SolverError::NonFiniteState { .. }), "{e:?}");
        assert!((e.t().unwrap() - 1.0).abs() < 1e-6, "{e}");
    }
    // A NaN initial state is rejected up front.
    let e = run1(
        Method::Dopri5,
        &NanBelowZero,
        f64::NAN,
        2.0,
        &SolverOptions::uniform(1e-6, 1e-9),
    )
    .unwrap_err();
    assert!(
        matches!(e, SolverError::NonFiniteState { t: 0.0, .. }),
        "{e:?}"
    );
}

/// A Jacobian full of NaN must not panic the LU: the step becomes
/// non-finite and is reported.
struct NanJacobian;

impl OdeSystem<1> for NanJacobian {
    fn rhs(&self, _t: f64, y: &V1) -> V1 {
        -y
    }
    fn jacobian(&self, _t: f64, _y: &V1) -> M1 {
        M1::new(f64::NAN)
    }
}

#[test]
fn nan_jacobian_is_reported() {
    let e = run1(
        Method::Rodas4,
        &NanJacobian,
        1.0,
        1.0,
        &SolverOptions::uniform(1e-6, 1e-9),
    )
    .unwrap_err();
    assert!(matches!(e, SolverError::NonFiniteState { .. }), "{e:?}");
}

/// y' = 4y with h0 = 1: W = I/(γh) − J = 4 − 4 = 0 on the first trial.
struct SingularFirstTrial;

impl OdeSystem<1> for SingularFirstTrial {
    fn rhs(&self, _t: f64, y: &V1) -> V1 {
        y * 4.0
    }
    fn jacobian(&self, _t: f64, _y: &V1) -> M1 {
        M1::new(4.0)
    }
}

#[test]
fn singular_matrix_is_retried_with_smaller_step() {
    let opts = SolverOptions::uniform(1e-8, 1e-10).with_h0(1.0);
    let mut y_end = 0.0;
    let st = integrate(
        Method::Rodas4,
        &SingularFirstTrial,
        0.0,
        V1::new(1.0),
        1.0,
        &opts,
        |s| {
            y_end = s.y1()[0];
            ControlFlow::Continue(())
        },
    )
    .unwrap();
    assert!(st.rejected >= 1, "{st:?}");
    assert!((y_end / 4f64.exp() - 1.0).abs() < 1e-7, "{y_end}");
}

#[test]
fn step_budget_is_enforced() {
    let opts = SolverOptions::uniform(1e-10, 1e-12).with_max_steps(20);
    for method in METHODS {
        let e = run1(method, &BlowUp, 1.0, 0.9, &opts).unwrap_err();
        assert!(
            matches!(e, SolverError::TooManySteps { steps: 20, .. }),
            "{e:?}"
        );
        assert!(
            e.to_string().starts_with("more than 20 trial steps needed"),
            "{e}"
        );
    }
}

#[test]
fn h_max_is_respected() {
    let opts = SolverOptions::uniform(1e-3, 1e-6).with_h_max(0.01);
    let mut hmax = 0.0f64;
    integrate(
        Method::Rodas4,
        &LeavesDomain,
        0.0,
        V1::new(1.0),
        0.5,
        &opts,
        |s| {
            hmax = hmax.max(s.h());
            ControlFlow::Continue(())
        },
    )
    .unwrap();
    assert!(hmax <= 0.01 * (1.0 + 1e-12), "{hmax}");
}
