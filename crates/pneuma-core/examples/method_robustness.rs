//! Accuracy of the Rosenbrock methods across perturbed designs (the paper
//! profile with supply pressure, gains, masses, friction, target and split
//! scaled by deterministic pseudo-random factors in [0.7, 1.3]), against a
//! Rodas4 run at rtol 1e-12 (cross-checked against Rodas5P at 1e-12):
//! `cargo run --release --example method_robustness [designs [v]]` (`v`:
//! also the errors of each design).
//! Prints, per method and rtol, the largest settling-time and |x| errors
//! over the designs, the total steps, and how many designs meet the
//! default's accuracy requirement (settling time within 1e-5 s, x within
//! 1e-6 m) and how many meet it with a 5x margin.

use pneuma_core::ode::Method;
use pneuma_core::{simulate_sampled, Params, Profile};

/// Deterministic pseudo-random numbers in [0, 1) (64-bit LCG, Knuth's MMIX
/// constants).
struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

fn design(rng: &mut Lcg) -> Params {
    let mut p = Params {
        profile: Profile::Paper,
        ..Params::default()
    };
    let mut f = || 0.7 + 0.6 * rng.next();
    for c in [&mut p.cylinder_a, &mut p.cylinder_b] {
        c.supply_pressure *= f();
        c.gain *= f();
        c.piston_mass *= f();
        c.friction.coulomb *= f();
        c.friction.stribeck *= f();
        c.friction.viscous *= f();
    }
    p.load_mass *= f();
    p.setpoint.target *= f();
    p.setpoint.split = (p.setpoint.split * f()).min(1.0);
    p
}

/// (settling time, sampled x, x_a, x_b, accepted steps).
fn run(p: &Params, method: Method, rtol: f64) -> (Option<f64>, Vec<f64>, usize) {
    let mut q = p.clone();
    q.simulation.method = method;
    q.simulation.rtol = rtol;
    let (r, tr) = simulate_sampled(&q, 0.01).unwrap();
    let xs = [tr.x, tr.x_a, tr.x_b].concat();
    (r.metrics.settling_time_raw, xs, r.stats.steps)
}

fn main() {
    let n: usize = std::env::args().nth(1).map_or(30, |s| s.parse().unwrap());
    let mut rng = Lcg(20261213);
    let designs: Vec<Params> = (0..n).map(|_| design(&mut rng)).collect();
    let truth: Vec<_> = designs
        .iter()
        .map(|p| run(p, Method::Rodas4, 1e-12))
        .collect();
    let (mut dts_ref, mut dx_ref) = (0.0f64, 0.0f64);
    let verbose = std::env::args().nth(2).is_some();
    for (k, (p, (ts, xs, _))) in designs.iter().zip(&truth).enumerate() {
        let (ts5, xs5, _) = run(p, Method::Rodas5p, 1e-12);
        if verbose {
            let err = |m, r| {
                let (t, x, _): (Option<f64>, Vec<f64>, usize) = run(p, m, r);
                let dx = xs
                    .iter()
                    .zip(&x)
                    .map(|(a, b)| (a - b).abs())
                    .fold(0.0, f64::max);
                format!(
                    "{:.1e}/{dx:.1e}",
                    (t.unwrap_or(0.0) - ts.unwrap_or(0.0)).abs()
                )
            };
            println!(
                "design {k}: ts {ts:?}; dts/dx truth5p {} rodas4@1e-6 {} rodas4p2@2e-6 {} rodas5p@5e-8 {}",
                err(Method::Rodas5p, 1e-12),
                err(Method::Rodas4, 1e-6),
                err(Method::Rodas4p2, 2e-6),
                err(Method::Rodas5p, 5e-8)
            );
        }
        if let (Some(a), Some(b)) = (ts, ts5) {
            dts_ref = dts_ref.max((a - b).abs());
        }
        let d = xs.iter().zip(&xs5).map(|(a, b)| (a - b).abs());
        dx_ref = dx_ref.max(d.fold(0.0, f64::max));
    }
    println!("{n} designs; truth Rodas4 vs Rodas5P at 1e-12: |dts| {dts_ref:.1e} s, max|dx| {dx_ref:.1e} m");
    println!("| method | rtol | steps (sum) | max |dts| (s) | median |dts| | max|dx| (m) | median max|dx| | meet | meet 5x | unsettled mismatch |");
    println!("|---|---|---|---|---|---|---|---|---|---|");
    let cases = [
        (Method::Rodas4, 1e-6),
        (Method::Rodas4, 3e-6),
        (Method::Rodas4p2, 1e-6),
        (Method::Rodas4p2, 2e-6),
        (Method::Rodas4p2, 3e-6),
        (Method::Rodas5p, 1e-7),
        (Method::Rodas5p, 5e-8),
    ];
    for (method, rtol) in cases {
        let (mut steps, mut dts, mut dx, mut mismatch) = (0, Vec::new(), Vec::new(), 0);
        let (mut meet, mut meet5) = (0, 0);
        for (p, (ts, xs, _)) in designs.iter().zip(&truth) {
            let (t, x, s) = run(p, method, rtol);
            steps += s;
            let e_ts = match (ts, t) {
                (Some(a), Some(b)) => (a - b).abs(),
                (None, None) => 0.0,
                _ => f64::INFINITY,
            };
            if e_ts.is_finite() {
                dts.push(e_ts);
            } else {
                mismatch += 1;
            }
            let e_x = xs
                .iter()
                .zip(&x)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            dx.push(e_x);
            meet += usize::from(e_ts <= 1e-5 && e_x <= 1e-6);
            meet5 += usize::from(e_ts <= 2e-6 && e_x <= 2e-7);
        }
        dts.sort_by(f64::total_cmp);
        dx.sort_by(f64::total_cmp);
        let last = |v: &Vec<f64>| v.last().copied().unwrap_or(f64::NAN);
        let mid = |v: &Vec<f64>| v.get(v.len() / 2).copied().unwrap_or(f64::NAN);
        println!(
            "| {method} | {rtol:e} | {steps} | {:.2e} | {:.2e} | {:.2e} | {:.2e} | {meet} | {meet5} | {mismatch} |",
            last(&dts),
            mid(&dts),
            last(&dx),
            mid(&dx)
        );
    }
}
