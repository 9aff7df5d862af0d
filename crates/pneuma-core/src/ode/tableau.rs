//! Coefficient tables of the two integration methods.
//!
//! Only published numbers live here; the step formulas that use them are in
//! `rosenbrock.rs` and `dopri5.rs`. Every table is checked against its order
//! conditions in the tests at the bottom of this file.

/// A Rosenbrock method in the transformed form of Hairer & Wanner,
/// *Solving Ordinary Differential Equations II*, 2nd ed., Springer 1996,
/// sec. IV.7, eq. (7.4'):
///
/// ```text
/// (I/(γh) − J) u_i = f(t + α_i h, y0 + Σ_{j<i} a_ij u_j) + Σ_{j<i} (c_ij/h) u_j + γ_i h f_t
/// y1 = y0 + Σ m_i u_i,        error estimate = Σ e_i u_i
/// ```
///
/// The transformed variables u_i = Σ_j γ_ij k_j avoid one matrix-vector
/// product per stage: only one LU of (I/(γh) − J) per step and one
/// back-substitution per stage are needed.
#[derive(Debug)]
pub struct RosenbrockTableau<const S: usize> {
    /// Diagonal entry γ of the Γ matrix (all diagonal entries are equal).
    pub gamma: f64,
    /// Transformed stage coefficients a_ij (strictly lower triangular).
    pub a: [[f64; S]; S],
    /// Transformed coupling coefficients c_ij (strictly lower triangular).
    pub c: [[f64; S]; S],
    /// Nodes α_i: the stage i right-hand side is evaluated at t + α_i h.
    pub nodes: [f64; S],
    /// γ_i = Σ_j γ_ij: weight of the time derivative f_t in stage i.
    pub gamma_sum: [f64; S],
    /// Weights m_i of the solution in the transformed variables.
    pub m: [f64; S],
    /// Weights of the embedded error estimate (difference between the
    /// solution and the embedded solution), in the transformed variables.
    pub e: [f64; S],
    /// Dense output: y(θ) = (1−θ) y0 + θ (y1 + (1−θ)(q2 + θ q3)) with
    /// q2 = Σ dense[0][i] u_i and q3 = Σ dense[1][i] u_i.
    pub dense: [[f64; S]; 2],
    /// Classical order p of the solution.
    pub order: u32,
    /// Order of the embedded solution (error estimate ~ h^(embedded_order+1)).
    pub embedded_order: u32,
}

/// Rodas4: 6 stages, order 4 with embedded order 3, L-stable and stiffly
/// accurate (the solution is the last internal stage plus one more solve),
/// with a third-order continuous extension.
///
/// Source of the numbers: E. Hairer & G. Wanner, *Solving ODEs II*,
/// 2nd ed., sec. VI.4 (construction of RODAS), and the coefficients of
/// subroutine `ROCOE` (METH = 1) in Hairer's code `rodas.f`
/// (<https://www.unige.ch/~hairer/software.html>), which are given there to
/// 16 digits; the dense-output coefficients are the `D21..D35` of `ROCOE`.
pub const RODAS4: RosenbrockTableau<6> = {
    const A21: f64 = 1.544;
    const A31: f64 = 0.946_678_528_081_582_6;
    const A32: f64 = 0.255_701_169_898_328_4;
    const A41: f64 = 3.314_825_187_068_521;
    const A42: f64 = 2.896_124_015_972_201;
    const A43: f64 = 0.998_641_913_997_781_7;
    const A51: f64 = 1.221_224_509_226_641;
    const A52: f64 = 6.019_134_481_288_629;
    const A53: f64 = 12.537_083_329_320_87;
    const A54: f64 = -0.687_886_036_105_895;
    const C21: f64 = -5.6688;
    const C31: f64 = -2.430_093_356_833_875;
    const C32: f64 = -0.206_359_915_709_191_5;
    const C41: f64 = -0.107_352_905_815_137_5;
    const C42: f64 = -9.594_562_251_023_355;
    const C43: f64 = -20.470_286_148_096_16;
    const C51: f64 = 7.496_443_313_967_647;
    const C52: f64 = -10.246_804_314_643_52;
    const C53: f64 = -33.999_903_528_199_05;
    const C54: f64 = 11.708_908_932_061_6;
    const C61: f64 = 8.083_246_795_921_522;
    const C62: f64 = -7.981_132_988_064_893;
    const C63: f64 = -31.521_594_328_743_71;
    const C64: f64 = 16.319_305_431_231_36;
    const C65: f64 = -6.058_818_238_834_054;
    RosenbrockTableau {
        gamma: 0.25,
        a: [
            [0.0; 6],
            [A21, 0.0, 0.0, 0.0, 0.0, 0.0],
            [A31, A32, 0.0, 0.0, 0.0, 0.0],
            [A41, A42, A43, 0.0, 0.0, 0.0],
            [A51, A52, A53, A54, 0.0, 0.0],
            // Stiffly accurate: stage 6 is evaluated at the embedded solution.
            [A51, A52, A53, A54, 1.0, 0.0],
        ],
        c: [
            [0.0; 6],
            [C21, 0.0, 0.0, 0.0, 0.0, 0.0],
            [C31, C32, 0.0, 0.0, 0.0, 0.0],
            [C41, C42, C43, 0.0, 0.0, 0.0],
            [C51, C52, C53, C54, 0.0, 0.0],
            [C61, C62, C63, C64, C65, 0.0],
        ],
        nodes: [0.0, 0.386, 0.21, 0.63, 1.0, 1.0],
        gamma_sum: [0.25, -0.1043, 0.1035, -0.036_200_000_000_000_23, 0.0, 0.0],
        m: [A51, A52, A53, A54, 1.0, 1.0],
        e: [0.0, 0.0, 0.0, 0.0, 0.0, 1.0],
        dense: [
            [
                10.126_235_083_445_86,
                -7.487_995_877_610_167,
                -34.800_918_615_557_47,
                -7.992_771_707_568_823,
                1.025_137_723_295_662,
                0.0,
            ],
            [
                -0.676_280_339_280_125_3,
                6.087_714_651_680_015,
                16.430_843_208_924_78,
                24.767_225_114_183_86,
                -6.594_389_125_716_872,
                0.0,
            ],
        ],
        order: 4,
        embedded_order: 3,
    }
};

/// An explicit Runge-Kutta pair with first-same-as-last property and a
/// continuous extension.
#[derive(Debug)]
pub struct ExplicitTableau<const S: usize> {
    /// Butcher matrix a_ij (strictly lower triangular).
    pub a: [[f64; S]; S],
    /// Nodes c_i.
    pub c: [f64; S],
    /// Weights b_i of the propagated solution.
    pub b: [f64; S],
    /// e_i = b_i − b̂_i: weights of the error estimate.
    pub e: [f64; S],
    /// Coefficients of the continuous extension, see [`DOPRI5`].
    pub dense: [f64; S],
    /// Order of the propagated solution.
    pub order: u32,
    /// Order of the embedded solution.
    pub embedded_order: u32,
}

/// Dormand & Prince 5(4), "DOPRI5": J. R. Dormand & P. J. Prince, *A family
/// of embedded Runge-Kutta formulae*, J. Comput. Appl. Math. 6 (1980) 19–26;
/// the seventh stage is evaluated at the new solution (FSAL).
///
/// The dense-output coefficients d_i are Shampine's (L. F. Shampine,
/// *Some practical Runge-Kutta formulas*, Math. Comp. 46 (1986)), in the form
/// used by Hairer's `dopri5.f` (Hairer, Nørsett & Wanner, *Solving ODEs I*,
/// 2nd ed., sec. II.6): with Δ = y1 − y0, r3 = h f0 − Δ,
/// r4 = Δ − h f1 − r3, r5 = h Σ d_i k_i,
/// y(θ) = y0 + θ(Δ + (1−θ)(r3 + θ(r4 + (1−θ) r5))), which is of order 4.
pub const DOPRI5: ExplicitTableau<7> = ExplicitTableau {
    a: [
        [0.0; 7],
        [1.0 / 5.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0, 0.0, 0.0],
        [
            19372.0 / 6561.0,
            -25360.0 / 2187.0,
            64448.0 / 6561.0,
            -212.0 / 729.0,
            0.0,
            0.0,
            0.0,
        ],
        [
            9017.0 / 3168.0,
            -355.0 / 33.0,
            46732.0 / 5247.0,
            49.0 / 176.0,
            -5103.0 / 18656.0,
            0.0,
            0.0,
        ],
        [
            35.0 / 384.0,
            0.0,
            500.0 / 1113.0,
            125.0 / 192.0,
            -2187.0 / 6784.0,
            11.0 / 84.0,
            0.0,
        ],
    ],
    c: [0.0, 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0, 1.0],
    b: [
        35.0 / 384.0,
        0.0,
        500.0 / 1113.0,
        125.0 / 192.0,
        -2187.0 / 6784.0,
        11.0 / 84.0,
        0.0,
    ],
    e: [
        71.0 / 57600.0,
        0.0,
        -71.0 / 16695.0,
        71.0 / 1920.0,
        -17253.0 / 339200.0,
        22.0 / 525.0,
        -1.0 / 40.0,
    ],
    dense: [
        -12715105075.0 / 11282082432.0,
        0.0,
        87487479700.0 / 32700410799.0,
        -10690763975.0 / 1880347072.0,
        701980252875.0 / 199316789632.0,
        -1453857185.0 / 822651844.0,
        69997945.0 / 29380423.0,
    ],
    order: 5,
    embedded_order: 4,
};

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{SMatrix, SVector};

    type M6 = SMatrix<f64, 6, 6>;
    type V6 = SVector<f64, 6>;

    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol * (1.0 + b.abs())
    }

    /// The untransformed Rosenbrock coefficients (α_ij, γ_ij, b_i) of a
    /// transformed table: Γ = (I/γ − C)^(-1), α = A Γ, bᵀ = mᵀ Γ
    /// (Hairer & Wanner II, sec. IV.7, after (7.4')).
    fn untransform(t: &RosenbrockTableau<6>, weights: &[f64; 6]) -> (M6, M6, V6) {
        let a = M6::from_fn(|i, j| t.a[i][j]);
        let c = M6::from_fn(|i, j| t.c[i][j]);
        let gamma_inv = M6::identity() / t.gamma - c;
        let gamma = gamma_inv
            .try_inverse()
            .expect("Γ is triangular, invertible");
        let alpha = a * gamma;
        let b = (V6::from_column_slice(weights).transpose() * gamma).transpose();
        (alpha, gamma, b)
    }

    /// Order conditions of Rosenbrock methods up to order 4 with exact
    /// Jacobian, Hairer & Wanner II, Table IV.7.1. β_ij = α_ij + γ_ij,
    /// α_i = Σ_j α_ij, β'_i = Σ_{j<i} β_ij.
    fn rosenbrock_residuals(alpha: &M6, gamma: &M6, b: &V6, g: f64) -> Vec<f64> {
        let mut beta = alpha + gamma;
        for i in 0..6 {
            beta[(i, i)] = 0.0; // strictly lower part only
        }
        let ai = alpha * V6::repeat(1.0);
        let bp = beta * V6::repeat(1.0);
        let sum = |v: V6| b.dot(&v);
        vec![
            sum(V6::repeat(1.0)) - 1.0,
            sum(bp) - (0.5 - g),
            sum(ai.component_mul(&ai)) - 1.0 / 3.0,
            sum(beta * bp) - (1.0 / 6.0 - g + g * g),
            sum(ai.component_mul(&ai).component_mul(&ai)) - 0.25,
            sum(ai.component_mul(&(alpha * bp))) - (1.0 / 8.0 - g / 3.0),
            sum(beta * ai.component_mul(&ai)) - (1.0 / 12.0 - g / 3.0),
            sum(beta * (beta * bp)) - (1.0 / 24.0 - g / 2.0 + 1.5 * g * g - g * g * g),
        ]
    }

    #[test]
    fn rodas4_consistency_and_order_conditions() {
        let t = &RODAS4;
        let (alpha, gamma, b) = untransform(t, &t.m);
        for i in 0..6 {
            // Row sums of α are the nodes, row sums of Γ the f_t weights.
            let ai: f64 = (0..6).map(|j| alpha[(i, j)]).sum();
            let gi: f64 = (0..6).map(|j| gamma[(i, j)]).sum();
            assert!(close(ai, t.nodes[i], 1e-14), "alpha row {i}: {ai}");
            assert!(close(gi, t.gamma_sum[i], 1e-13), "gamma row {i}: {gi}");
        }
        let res = rosenbrock_residuals(&alpha, &gamma, &b, t.gamma);
        for (k, r) in res.iter().enumerate() {
            assert!(
                r.abs() < 1e-13,
                "Rodas4 order condition {} residual {r:e}",
                k + 1
            );
        }
        // Embedded solution y0 + Σ (m − e)_i u_i: order 3 (first 4 conditions).
        let mhat: [f64; 6] = std::array::from_fn(|i| t.m[i] - t.e[i]);
        let (_, _, bhat) = untransform(t, &mhat);
        let res = rosenbrock_residuals(&alpha, &gamma, &bhat, t.gamma);
        for (k, r) in res.iter().take(4).enumerate() {
            assert!(
                r.abs() < 1e-13,
                "embedded condition {} residual {r:e}",
                k + 1
            );
        }
        // ... and not order 4, otherwise the error estimate would be useless.
        assert!(res[4..].iter().any(|r| r.abs() > 1e-6));
    }

    #[test]
    fn rodas4_is_l_stable_at_infinity() {
        // R(z) = 1 + z bᵀ (I − z B)^(-1) 1 with B = β + diag(γ) = α + Γ.
        let t = &RODAS4;
        let (alpha, gamma, b) = untransform(t, &t.m);
        let bmat = alpha + gamma;
        for z in [-1e6, -1e9, -1e12] {
            let lhs = M6::identity() - bmat * z;
            let x = lhs.lu().solve(&V6::repeat(1.0)).unwrap();
            let r = 1.0 + z * b.dot(&x);
            assert!(r.abs() < 1e-5, "R({z:e}) = {r:e}");
        }
        // A(0)-stability spot check on the negative real axis.
        for k in 0..200 {
            let z = -(k as f64) * 0.5;
            let x = (M6::identity() - bmat * z)
                .lu()
                .solve(&V6::repeat(1.0))
                .unwrap();
            assert!((1.0 + z * b.dot(&x)).abs() <= 1.0 + 1e-12);
        }
    }

    #[test]
    fn dopri5_order_conditions_up_to_5() {
        let t = &DOPRI5;
        type V7 = SVector<f64, 7>;
        type M7 = SMatrix<f64, 7, 7>;
        let a = M7::from_fn(|i, j| t.a[i][j]);
        let c = V7::from_column_slice(&t.c);
        let one = V7::repeat(1.0);
        assert!(((a * one) - c).amax() < 1e-15, "row sums must equal c");
        // FSAL: last row of A equals b.
        for j in 0..7 {
            assert_eq!(t.a[6][j], t.b[j]);
        }
        let bhat = V7::from_fn(|i, _| t.b[i] - t.e[i]);
        let b = V7::from_column_slice(&t.b);
        let c2 = c.component_mul(&c);
        let c3 = c2.component_mul(&c);
        let ac = a * c;
        let ac2 = a * c2;
        // The 17 conditions of order ≤ 5 (Butcher trees), value 1/γ(t).
        let conds = |w: &V7| -> Vec<f64> {
            let s = |v: V7| w.dot(&v);
            vec![
                s(one) - 1.0,
                s(c) - 1.0 / 2.0,
                s(c2) - 1.0 / 3.0,
                s(ac) - 1.0 / 6.0,
                s(c3) - 1.0 / 4.0,
                s(c.component_mul(&ac)) - 1.0 / 8.0,
                s(ac2) - 1.0 / 12.0,
                s(a * ac) - 1.0 / 24.0,
                s(c3.component_mul(&c)) - 1.0 / 5.0,
                s(c2.component_mul(&ac)) - 1.0 / 10.0,
                s(c.component_mul(&ac2)) - 1.0 / 15.0,
                s(c.component_mul(&(a * ac))) - 1.0 / 30.0,
                s(ac.component_mul(&ac)) - 1.0 / 20.0,
                s(a * c3) - 1.0 / 20.0,
                s(a * c.component_mul(&ac)) - 1.0 / 40.0,
                s(a * ac2) - 1.0 / 60.0,
                s(a * (a * ac)) - 1.0 / 120.0,
            ]
        };
        for (k, r) in conds(&b).iter().enumerate() {
            assert!(r.abs() < 1e-14, "DOPRI5 condition {k}: {r:e}");
        }
        // Embedded: order 4 (first 8 conditions) but not 5.
        let rh = conds(&bhat);
        for (k, r) in rh.iter().take(8).enumerate() {
            assert!(r.abs() < 1e-14, "embedded condition {k}: {r:e}");
        }
        assert!(rh[8..].iter().any(|r| r.abs() > 1e-6));
    }
}
