//! Coefficient tables of the integration methods.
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
    /// Dense output: y(θ) = (1−θ) y0 + θ (y1 + (1−θ)(q1 + θ (q2 + θ q3)))
    /// with q_k = Σ_i dense[k−1][i] u_i, a polynomial of degree ≤ 4 in θ
    /// (q3 = 0 for Rodas4, whose interpolant is cubic).
    pub dense: [[f64; S]; 3],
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
            [0.0; 6],
        ],
        order: 4,
        embedded_order: 3,
    }
};

/// Rodas4P2: 6 stages, order 4 with embedded order 3, L-stable and stiffly
/// accurate like Rodas4 (same cost per step), with coefficients chosen to
/// reduce the order reduction on stiff (Prothero-Robinson type) problems and
/// a third-order dense output.
///
/// Source: G. Steinebach, *Improvement of Rosenbrock-Wanner method RODASP*,
/// in: Progress in Differential-Algebraic Equations II, Springer 2020,
/// pp. 165–184; coefficients (15 digits, transformed form, `rodas.f` sign
/// convention) as published in `Rodas4P2Tableau` of OrdinaryDiffEq.jl
/// (`rosenbrock_tableaus.jl`). Nodes and γ_i of stages 5–6 are 1 and 0.
// The published digits are kept, even beyond f64 precision.
#[allow(clippy::excessive_precision)]
pub const RODAS4P2: RosenbrockTableau<6> = {
    const A51: f64 = 7.089_566_927_282_776;
    const A52: f64 = 4.573_591_406_461_604;
    const A53: f64 = -8.423_496_976_860_259;
    const A54: f64 = -0.959_280_113_459_775;
    RosenbrockTableau {
        gamma: 0.25,
        a: [
            [0.0; 6],
            [3.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            [
                0.906_377_755_268_814,
                -0.189_707_390_391_685,
                0.0,
                0.0,
                0.0,
                0.0,
            ],
            [
                3.758_617_027_739_064,
                1.161_741_776_019_525,
                -0.849_258_085_312_803,
                0.0,
                0.0,
                0.0,
            ],
            [A51, A52, A53, A54, 0.0, 0.0],
            [A51, A52, A53, A54, 1.0, 0.0],
        ],
        c: [
            [0.0; 6],
            [-12.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            [
                -6.354_581_592_719_008,
                0.338_972_550_544_623,
                0.0,
                0.0,
                0.0,
                0.0,
            ],
            [
                -8.575_016_317_114_033,
                -7.606_483_992_117_508,
                12.224_997_650_124_82,
                0.0,
                0.0,
                0.0,
            ],
            [
                -5.888_975_457_523_102,
                -8.157_396_617_841_821,
                24.805_546_872_612_922,
                12.790_401_512_796_979,
                0.0,
                0.0,
            ],
            [
                -4.408_651_676_063_871,
                -6.692_003_137_674_639,
                24.625_568_527_593_117,
                16.627_521_966_636_085,
                -5.714_285_714_285_718,
                0.0,
            ],
        ],
        nodes: [
            0.0,
            0.75,
            0.321_448_134_013_046,
            0.519_745_732_277_726,
            1.0,
            1.0,
        ],
        gamma_sum: [
            0.25,
            -0.5,
            -0.189_532_918_363_016,
            0.085_612_108_792_769,
            0.0,
            0.0,
        ],
        m: [A51, A52, A53, A54, 1.0, 1.0],
        e: [0.0, 0.0, 0.0, 0.0, 0.0, 1.0],
        dense: [
            [
                -5.323_528_268_423_303,
                -10.042_123_754_867_493,
                17.175_254_928_256_965,
                -5.079_931_171_878_093,
                -0.016_185_991_706_112,
                0.0,
            ],
            [
                6.984_505_741_529_879,
                6.914_061_169_603_662,
                -0.849_178_943_070_653,
                18.104_410_789_349_338,
                -3.516_963_011_559_032,
                0.0,
            ],
            [0.0; 6],
        ],
        order: 4,
        embedded_order: 3,
    }
};

/// Rodas5P: 8 stages, order 5 with embedded order 4, L-stable and stiffly
/// accurate (stages 7 and 8 are evaluated at the previous stage's solution,
/// y1 = the eighth stage's argument + u_8, and the error estimate is u_8),
/// with a fourth-order continuous extension of degree 4 in θ.
///
/// Source: G. Steinebach, *Construction of Rosenbrock–Wanner method Rodas5P
/// and numerical benchmarks within the Julia Differential Equations
/// package*, BIT Numer. Math. 63, 27 (2023),
/// <https://doi.org/10.1007/s10543-023-00967-x>; the coefficients (in the
/// transformed form of Hairer & Wanner used here, with the same sign
/// convention as Hairer's `rodas.f`) are those published with it in
/// `Rodas5PTableau` of OrdinaryDiffEq.jl (`rosenbrock_tableaus.jl`, names
/// a_ij, C_ij, c_i, d_i, h_2j..h_4j there). Nodes and γ_i of stages 6–8 are
/// 1 and 0. Checked against the order conditions below.
// The published digits are kept, even beyond f64 precision.
#[allow(clippy::excessive_precision)]
pub const RODAS5P: RosenbrockTableau<8> = {
    const A21: f64 = 3.0;
    const A31: f64 = 2.849_394_379_747_939;
    const A32: f64 = 0.458_422_422_044_639_23;
    const A41: f64 = -6.954_028_509_809_101;
    const A42: f64 = 2.489_845_061_869_568;
    const A43: f64 = -10.358_996_098_473_584;
    const A51: f64 = 2.802_998_627_562_896_4;
    const A52: f64 = 0.507_246_473_622_820_6;
    const A53: f64 = -0.398_831_254_177_052_4;
    const A54: f64 = -0.047_211_872_304_046_41;
    const A61: f64 = -7.502_846_399_306_121;
    const A62: f64 = 2.561_846_144_803_919;
    const A63: f64 = -11.627_539_656_261_098;
    const A64: f64 = -0.182_687_676_599_422_56;
    const A65: f64 = 0.030_198_172_008_377_946;
    const A6: [f64; 8] = [A61, A62, A63, A64, A65, 0.0, 0.0, 0.0];
    const A7: [f64; 8] = [A61, A62, A63, A64, A65, 1.0, 0.0, 0.0];
    const A8: [f64; 8] = [A61, A62, A63, A64, A65, 1.0, 1.0, 0.0];
    RosenbrockTableau {
        gamma: 0.211_937_563_194_290_14,
        a: [
            [0.0; 8],
            [A21, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            [A31, A32, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            [A41, A42, A43, 0.0, 0.0, 0.0, 0.0, 0.0],
            [A51, A52, A53, A54, 0.0, 0.0, 0.0, 0.0],
            A6,
            A7,
            A8,
        ],
        c: [
            [0.0; 8],
            [-14.155_112_264_123_755, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            [
                -17.972_960_358_859_52,
                -2.859_693_295_451_294,
                0.0,
                0.0,
                0.0,
                0.0,
                0.0,
                0.0,
            ],
            [
                147.121_502_757_117_16,
                -1.412_214_027_182_13,
                71.689_402_513_023_58,
                0.0,
                0.0,
                0.0,
                0.0,
                0.0,
            ],
            [
                165.435_170_248_716_76,
                -0.459_282_345_649_112_6,
                42.909_383_369_586_03,
                -5.961_986_721_573_306,
                0.0,
                0.0,
                0.0,
                0.0,
            ],
            [
                24.854_864_614_690_072,
                -3.000_922_700_283_218_6,
                47.493_111_002_076_8,
                5.581_419_782_155_812_5,
                -0.661_069_182_524_947_1,
                0.0,
                0.0,
                0.0,
            ],
            [
                30.912_732_140_285_99,
                -3.120_824_334_993_797_4,
                77.799_546_460_708_92,
                34.286_460_282_947_83,
                -19.097_331_116_725_623,
                -28.087_943_162_872_662,
                0.0,
                0.0,
            ],
            [
                37.802_771_233_905_63,
                -3.257_196_902_907_227_6,
                112.269_188_494_963_27,
                66.934_723_124_404_7,
                -40.066_189_370_910_02,
                -54.667_802_628_779_68,
                -9.488_616_523_096_27,
                0.0,
            ],
        ],
        nodes: [
            0.0,
            0.635_812_689_582_870_4,
            0.409_579_839_339_753_5,
            0.976_930_672_506_071_6,
            0.428_840_360_955_866_4,
            1.0,
            1.0,
            1.0,
        ],
        gamma_sum: [
            0.211_937_563_194_290_14,
            -0.423_875_126_388_580_27,
            -0.338_462_712_623_592_4,
            1.804_645_287_288_273_4,
            2.325_825_639_765_069,
            0.0,
            0.0,
            0.0,
        ],
        m: [A61, A62, A63, A64, A65, 1.0, 1.0, 1.0],
        e: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0],
        dense: [
            [
                25.948_786_856_663_858,
                -2.557_972_484_584_623_5,
                10.433_815_404_888_879,
                -2.367_925_102_268_520_4,
                0.524_948_541_321_073,
                1.124_108_831_045_040_4,
                0.427_287_619_443_187_4,
                -0.172_022_210_701_554_93,
            ],
            [
                -9.915_688_506_951_71,
                -0.968_994_459_411_515_4,
                3.043_803_724_297_845_3,
                -24.495_224_566_215_796,
                20.176_138_334_709_044,
                15.980_663_614_246_51,
                -6.789_040_303_419_874,
                -6.710_236_069_923_372,
            ],
            [
                11.419_903_575_922_262,
                2.887_964_514_613_699_4,
                72.921_379_959_960_29,
                80.125_118_346_226_43,
                -52.072_871_366_152_654,
                -59.789_936_252_667_29,
                -0.155_826_842_827_519_13,
                4.883_087_185_713_722,
            ],
        ],
        order: 5,
        embedded_order: 4,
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

    /// [`untransform`] for any number of stages.
    fn untransform_n<const S: usize>(
        t: &RosenbrockTableau<S>,
        weights: &[f64; S],
    ) -> (SMatrix<f64, S, S>, SMatrix<f64, S, S>, SVector<f64, S>) {
        let a = SMatrix::<f64, S, S>::from_fn(|i, j| t.a[i][j]);
        let c = SMatrix::<f64, S, S>::from_fn(|i, j| t.c[i][j]);
        let gamma = (SMatrix::<f64, S, S>::identity() / t.gamma - c)
            .try_inverse()
            .expect("Γ is triangular, invertible");
        let b = (SVector::<f64, S>::from_column_slice(weights).transpose() * gamma).transpose();
        (a * gamma, gamma, b)
    }

    /// A rooted tree as the indices of its subtrees (in the list built by
    /// [`trees`]), with its order |t| and density γ(t).
    struct Tree {
        children: Vec<usize>,
        order: usize,
        density: f64,
    }

    /// All rooted trees with at most `max` vertices, ordered by order (1, 1,
    /// 2, 4, 9, 20 trees of orders 1..6): a tree of order n is a root with a
    /// multiset of smaller trees whose orders sum to n − 1.
    fn trees(max: usize) -> Vec<Tree> {
        fn multisets(
            ts: &[Tree],
            from: usize,
            left: usize,
            cur: &mut Vec<usize>,
            out: &mut Vec<Vec<usize>>,
        ) {
            if left == 0 {
                out.push(cur.clone());
            }
            for k in from..ts.len() {
                if ts[k].order <= left {
                    cur.push(k);
                    multisets(ts, k, left - ts[k].order, cur, out);
                    cur.pop();
                }
            }
        }
        let mut ts = vec![Tree {
            children: vec![],
            order: 1,
            density: 1.0,
        }];
        for n in 2..=max {
            let mut sets = Vec::new();
            multisets(&ts, 0, n - 1, &mut Vec::new(), &mut sets);
            for children in sets {
                let density = n as f64 * children.iter().map(|&k| ts[k].density).product::<f64>();
                ts.push(Tree {
                    children,
                    order: n,
                    density,
                });
            }
        }
        ts
    }

    /// Residuals Σ_i b_i Ψ_i(t) − θ^|t| / γ(t) of the order conditions of a
    /// Rosenbrock method with exact Jacobian for all trees t in `ts`
    /// (θ = 1 for the solution, θ ∈ (0, 1) for a dense output with weights
    /// b(θ)). The B-series of the stages k_i = h f(y0 + Σ α_ij k_j) +
    /// h J Σ γ_ij k_j gives Ψ_i(•) = 1, Ψ_i([t1]) = Σ_j (α_ij + γ_ij) Ψ_j(t1)
    /// (the Jacobian term only reaches trees whose root has one child) and
    /// Ψ_i([t1, …, tm]) = Π_k Σ_j α_ij Ψ_j(t_k) for m ≥ 2 (Hairer & Wanner
    /// II, sec. IV.7, Table 7.1 lists these conditions up to order 4).
    fn tree_residuals<const S: usize>(
        ts: &[Tree],
        alpha: &SMatrix<f64, S, S>,
        gamma: &SMatrix<f64, S, S>,
        b: &SVector<f64, S>,
        theta: f64,
    ) -> Vec<f64> {
        let beta = alpha + gamma;
        let mut psi: Vec<SVector<f64, S>> = Vec::new();
        for t in ts {
            let p = match t.children.as_slice() {
                [] => SVector::repeat(1.0),
                [c] => beta * psi[*c],
                cs => cs.iter().fold(SVector::<f64, S>::repeat(1.0), |acc, &c| {
                    acc.component_mul(&(alpha * psi[c]))
                }),
            };
            psi.push(p);
        }
        ts.iter()
            .zip(&psi)
            .map(|(t, p)| b.dot(p) - theta.powi(t.order as i32) / t.density)
            .collect()
    }

    /// Checks a stiffly accurate Rosenbrock table: row sums against nodes and
    /// γ_i, the solution of order `p` (all trees of order ≤ p, but not all of
    /// order p + 1), the embedded solution of order exactly p − 1, and the
    /// dense output of order `p_dense` at several θ.
    fn check_rosenbrock<const S: usize>(t: &RosenbrockTableau<S>, p: usize, p_dense: usize) {
        let ts = trees(p + 1);
        let upto = |q: usize| ts.iter().take_while(|tr| tr.order <= q).count();
        let (alpha, gamma, b) = untransform_n(t, &t.m);
        for i in 0..S {
            let ai: f64 = alpha.row(i).sum();
            let gi: f64 = gamma.row(i).sum();
            assert!(close(ai, t.nodes[i], 1e-14), "alpha row {i}: {ai}");
            assert!(close(gi, t.gamma_sum[i], 1e-13), "gamma row {i}: {gi}");
        }
        let res = tree_residuals(&ts, &alpha, &gamma, &b, 1.0);
        for (k, r) in res.iter().take(upto(p)).enumerate() {
            assert!(
                r.abs() < 1e-13,
                "order condition of tree {k}: residual {r:e}"
            );
        }
        assert!(
            res[upto(p)..].iter().any(|r| r.abs() > 1e-6),
            "order > {p}?"
        );
        let mhat: [f64; S] = std::array::from_fn(|i| t.m[i] - t.e[i]);
        let (_, _, bhat) = untransform_n(t, &mhat);
        let res = tree_residuals(&ts, &alpha, &gamma, &bhat, 1.0);
        for (k, r) in res.iter().take(upto(p - 1)).enumerate() {
            assert!(r.abs() < 1e-13, "embedded, tree {k}: residual {r:e}");
        }
        assert!(res[upto(p - 1)..upto(p)].iter().any(|r| r.abs() > 1e-6));
        // Dense output in the transformed variables: y(θ) − y0 =
        // Σ_i [θ m_i + θ (1−θ)(d1_i + θ d2_i + θ² d3_i)] u_i.
        for theta in [0.1, 0.3, 0.5, 0.7, 0.9] {
            let w: [f64; S] = std::array::from_fn(|i| {
                let d = &t.dense;
                theta * t.m[i]
                    + theta * (1.0 - theta) * (d[0][i] + theta * (d[1][i] + theta * d[2][i]))
            });
            let (_, _, bt) = untransform_n(t, &w);
            let res = tree_residuals(&ts, &alpha, &gamma, &bt, theta);
            for (k, r) in res.iter().take(upto(p_dense)).enumerate() {
                assert!(
                    r.abs() < 1e-12,
                    "dense θ = {theta}, tree {k}: residual {r:e}"
                );
            }
        }
    }

    /// R(z) = 1 + z bᵀ (I − z B)^(-1) 1 with B = α + Γ.
    fn stability_function<const S: usize>(t: &RosenbrockTableau<S>, z: f64) -> f64 {
        let (alpha, gamma, b) = untransform_n(t, &t.m);
        let lhs = SMatrix::<f64, S, S>::identity() - (alpha + gamma) * z;
        // B is lower triangular.
        let x = lhs
            .solve_lower_triangular(&SVector::repeat(1.0))
            .expect("diagonal 1 − γz ≠ 0 for z ≤ 0");
        1.0 + z * b.dot(&x)
    }

    #[test]
    fn rooted_trees_are_counted_right() {
        let ts = trees(6);
        let per_order: Vec<usize> = (1..=6)
            .map(|n| ts.iter().filter(|t| t.order == n).count())
            .collect();
        assert_eq!(per_order, [1, 1, 2, 4, 9, 20]);
        // The tall tree of order 4 has density 4! = 24, the bushy one 4.
        let d4: Vec<f64> = ts
            .iter()
            .filter(|t| t.order == 4)
            .map(|t| t.density)
            .collect();
        assert!(d4.contains(&24.0) && d4.contains(&4.0));
    }

    #[test]
    fn rodas4_order_conditions_by_trees() {
        // Same conditions as above, from the generic tree enumeration; the
        // dense output is of order 3.
        check_rosenbrock(&RODAS4, 4, 3);
    }

    #[test]
    fn rodas4p2_order_conditions_by_trees() {
        check_rosenbrock(&RODAS4P2, 4, 3);
    }

    #[test]
    fn rodas4p2_is_l_stable() {
        for z in [-1e6, -1e9, -1e12] {
            let r = stability_function(&RODAS4P2, z);
            assert!(r.abs() < 20.0 / z.abs(), "R({z:e}) = {r:e}");
        }
        for k in 0..400 {
            let z = -(k as f64) * 0.25;
            let r = stability_function(&RODAS4P2, z);
            assert!(r.abs() <= 1.0 + 1e-12, "R({z}) = {r}");
        }
    }

    #[test]
    fn rodas5p_order_conditions_by_trees() {
        // Order 5 (17 trees), embedded order 4, dense output of order 4.
        check_rosenbrock(&RODAS5P, 5, 4);
    }

    #[test]
    fn rodas5p_is_l_stable_at_infinity() {
        // R(z) = O(1/z) (R(-1e6) ≈ -1.3e-5), so R(∞) = 0.
        for z in [-1e6, -1e9, -1e12] {
            let r = stability_function(&RODAS5P, z);
            assert!(r.abs() < 20.0 / z.abs(), "R({z:e}) = {r:e}");
        }
        for k in 0..400 {
            let z = -(k as f64) * 0.25;
            let r = stability_function(&RODAS5P, z);
            assert!(r.abs() <= 1.0 + 1e-12, "R({z}) = {r}");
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
