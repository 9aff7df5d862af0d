//! The linear algebra of a Rosenbrock step: LU of W = d I − J that uses the
//! structure of the Jacobian J.
//!
//! Two structures are common in simulation models and cost nothing to
//! detect from the values of J:
//!
//! - **Quadratures**: a component that no rate depends on (its column of J
//!   is zero), such as an accumulated air mass. Its column of W is d e_q,
//!   so W is block triangular: the other components are solved without it,
//!   then u_q = (r_q + Σ_k J_qk u_k) / d.
//! - **Uncoupled blocks**: the remaining components split into groups with
//!   no Jacobian entry between groups (two mechanically independent axes).
//!   W is then block diagonal and each block is factorised on its own:
//!   two 4×4 LUs cost an eighth of one 8×8.
//!
//! Within a block the factorisation is Gaussian elimination with partial
//! pivoting (the pivots a dense LU of the whole matrix would choose, since
//! the other blocks' rows are zero in the pivot column). A coupled J simply
//! gives one block: the dense path.
//!
//! Everything lives on the stack in fixed-size arrays; nothing allocates.

use nalgebra::{SMatrix, SVector};

/// Which components form which block, derived from the non-zeros of J.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Structure<const N: usize> {
    /// Component indices: the blocks one after another, then quadratures.
    order: [usize; N],
    /// End (exclusive, into `order`) of each block; `n_blocks` are used.
    block_end: [usize; N],
    n_blocks: usize,
    /// `order[n_core..]` are the quadrature components.
    n_core: usize,
    /// The non-zero pattern this was derived from (see `pattern`); all
    /// ones for [`Structure::dense`].
    cols: [u64; N],
    /// At most one block, `order` the identity: the block is the leading
    /// components and the quadratures follow (a dense J, a coupled model, one
    /// axis with its air mass last). The LU then runs with fixed bounds and
    /// no permutation of the components.
    leading: bool,
}

impl<const N: usize> Default for StructuredLu<N> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const N: usize> Structure<N> {
    /// One dense block of all components (no structure used).
    pub fn dense() -> Self {
        let mut block_end = [0; N];
        if N > 0 {
            block_end[0] = N;
        }
        Self {
            order: std::array::from_fn(|i| i),
            block_end,
            n_blocks: usize::from(N > 0),
            n_core: N,
            cols: [u64::MAX; N],
            leading: true,
        }
    }

    /// The structure of the Jacobian `jac` (exact zeros only).
    pub fn detect(jac: &SMatrix<f64, N, N>) -> Self {
        if N > 64 {
            return Self::dense();
        }
        Self::from_pattern(&Self::pattern(jac))
    }

    /// [`Structure::detect`] for `jac`, reusing `self` when `jac` has the
    /// same non-zeros as the Jacobian `self` was detected from (the usual
    /// case from one step to the next: comparing the pattern is much
    /// cheaper than deriving the blocks).
    pub fn redetect(&mut self, jac: &SMatrix<f64, N, N>) {
        if N > 64 {
            return;
        }
        let cols = Self::pattern(jac);
        if cols != self.cols {
            *self = Self::from_pattern(&cols);
        }
    }

    /// The structure of a Jacobian whose column j has non-zeros in the
    /// rows of the set bits of `cols[j]` (bits from N on are ignored): a
    /// zero column is a quadrature.
    pub fn from_columns(cols: &[u64; N]) -> Self {
        if N > 64 {
            return Self::dense();
        }
        let all = if N == 64 { u64::MAX } else { (1u64 << N) - 1 };
        Self::from_pattern(&cols.map(|c| c & all))
    }

    /// Bit i of entry j: J[i][j] != 0.
    #[inline]
    fn pattern(jac: &SMatrix<f64, N, N>) -> [u64; N] {
        let mut cols = [0u64; N];
        for (j, c) in cols.iter_mut().enumerate() {
            for (i, &v) in jac.column(j).iter().enumerate() {
                *c |= u64::from(v != 0.0) << i;
            }
        }
        cols
    }

    /// The structure from the column bit masks of the non-zeros of J.
    fn from_pattern(cols: &[u64; N]) -> Self {
        // Quadratures: zero columns.
        let mut quad = 0u64;
        for (j, &c) in cols.iter().enumerate() {
            quad |= u64::from(c == 0) << j;
        }
        // Symmetric adjacency among the other components.
        let mut adj = [0u64; N];
        for (j, &c) in cols.iter().enumerate() {
            if quad >> j & 1 == 1 {
                continue;
            }
            let c = c & !quad;
            adj[j] |= c;
            let mut m = c;
            while m != 0 {
                let i = m.trailing_zeros() as usize;
                adj[i] |= 1 << j;
                m &= m - 1;
            }
        }
        let mut s = Self {
            order: [0; N],
            block_end: [0; N],
            n_blocks: 0,
            n_core: 0,
            cols: *cols,
            leading: false,
        };
        let all = if N == 64 { u64::MAX } else { (1u64 << N) - 1 };
        let mut left = all & !quad;
        let mut n = 0;
        // Blocks in the order of their smallest component, each in
        // increasing index order.
        while left != 0 {
            let r = left.trailing_zeros() as usize;
            let mut block = 1u64 << r;
            let mut frontier = block;
            while frontier != 0 {
                let i = frontier.trailing_zeros() as usize;
                frontier &= frontier - 1;
                let new = adj[i] & left & !block;
                block |= new;
                frontier |= new;
            }
            left &= !block;
            let mut m = block;
            while m != 0 {
                s.order[n] = m.trailing_zeros() as usize;
                n += 1;
                m &= m - 1;
            }
            s.block_end[s.n_blocks] = n;
            s.n_blocks += 1;
        }
        s.n_core = n;
        let mut m = quad;
        while m != 0 {
            s.order[n] = m.trailing_zeros() as usize;
            n += 1;
            m &= m - 1;
        }
        debug_assert_eq!(n, N);
        s.leading = s.n_blocks <= 1 && s.order.iter().enumerate().all(|(i, &o)| i == o);
        s
    }

    /// Whether W⁻¹ is formed outright for this structure: one leading
    /// block of at most [`DIRECT_MAX`] components and one quadrature last.
    #[inline]
    pub(crate) fn is_direct(&self) -> bool {
        self.leading && self.n_core + 1 == N && self.n_core <= DIRECT_MAX
    }

    /// Number of blocks and of quadrature components.
    pub fn shape(&self) -> (usize, usize) {
        (self.n_blocks, N - self.n_core)
    }
}

/// LU factors of W = d I − J in the permuted order of a [`Structure`].
#[derive(Clone, Copy, Debug)]
pub struct StructuredLu<const N: usize> {
    structure: Structure<N>,
    /// 1 / d, for the quadratures.
    inv_d: f64,
    /// Block-diagonal LU factors (unit lower L below the diagonal, U on and
    /// above), in `structure.order` coordinates.
    lu: [[f64; N]; N],
    /// Row interchanges of partial pivoting: at step k, rows k and piv[k].
    piv: [usize; N],
    /// All interchanges of a leading block at once: row i of the factors
    /// is row perm[i] of W (leading structures only).
    perm: [usize; N],
    /// 1 / U_kk: the back substitution multiplies (a division is a long
    /// serial latency in a chain of eight).
    inv_diag: [f64; N],
    /// Rows of J of the quadratures against the core components, in
    /// permuted coordinates: `quad_rows[q - n_core][k]`.
    quad_rows: [[f64; N]; N],
    /// W⁻¹ itself, when the structure is one small leading block and one
    /// quadrature last (an axis of the model: 4 or 5 states and its air
    /// mass): a solve is then a product with no chain of substitutions.
    /// Valid when `direct`.
    inv: [[f64; N]; N],
    /// `inv` holds W⁻¹ (the other factors and `structure` are then unused).
    direct: bool,
}

/// Largest leading block inverted outright (see [`StructuredLu::direct`]):
/// Gauss-Jordan costs c³ against LU's c³/3, paid back by the solves once
/// each of a step's six or eight solves is a product instead of a chain of
/// 2c dependent substitutions.
const DIRECT_MAX: usize = 5;

impl<const N: usize> StructuredLu<N> {
    /// Factorises d I − `jac` with `structure` (which must be that of `jac`
    /// or coarser); None if W is singular.
    pub fn factor(jac: &SMatrix<f64, N, N>, d: f64, structure: &Structure<N>) -> Option<Self> {
        let mut lu = Self::new();
        lu.refactor(jac, d, structure).then_some(lu)
    }

    /// Storage for [`StructuredLu::refactor`] (not a factorisation yet).
    pub fn new() -> Self {
        Self {
            structure: Structure::dense(),
            inv_d: 0.0,
            lu: [[0.0; N]; N],
            piv: [0; N],
            perm: std::array::from_fn(|i| i),
            inv_diag: [0.0; N],
            quad_rows: [[0.0; N]; N],
            inv: [[0.0; N]; N],
            direct: false,
        }
    }

    /// [`StructuredLu::factor`] into `self`, whose storage is reused (the
    /// factors are a few kB: building them in place saves copying them
    /// around once per step). False if W is singular; `self` is then no
    /// valid factorisation.
    pub fn refactor(&mut self, jac: &SMatrix<f64, N, N>, d: f64, structure: &Structure<N>) -> bool {
        let s = structure;
        if s.is_direct() {
            // `structure` is not read by the direct solve: not copied.
            return self.invert_leading(jac, d);
        }
        self.direct = false;
        if s.leading {
            // The same elimination with the bounds known at compile time
            // for the common sizes (N, N − 1, N − 2 leading components).
            let ok = match s.n_core {
                c if c == N => self.factor_block(jac, d, |i| i, 0, N),
                c if c + 1 == N => self.factor_block(jac, d, |i| i, 0, N - 1),
                c if c + 2 == N => self.factor_block(jac, d, |i| i, 0, N - 2),
                c => self.factor_block(jac, d, |i| i, 0, c),
            };
            if !ok {
                return false;
            }
            self.perm = std::array::from_fn(|i| i);
            for k in 0..s.n_core {
                self.perm.swap(k, self.piv[k]);
            }
        } else {
            let mut start = 0;
            for b in 0..s.n_blocks {
                let end = s.block_end[b];
                if !self.factor_block(jac, d, |i| s.order[i], start, end) {
                    return false;
                }
                start = end;
            }
        }
        for q in s.n_core..N {
            let gi = s.order[q];
            for k in 0..s.n_core {
                self.quad_rows[q - s.n_core][k] = jac[(gi, s.order[k])];
            }
        }
        self.structure = *s;
        self.inv_d = 1.0 / d;
        true
    }

    /// W⁻¹ outright for one leading block of N − 1 components and the
    /// quadrature N − 1: Gauss-Jordan elimination with partial pivoting of
    /// the block (false on an exact zero pivot: W singular, as the LU
    /// reports it), then the quadrature's row by substitution,
    /// u_q = (r_q + Σ_k J_qk u_k) / d with u = W⁻¹ r folded into the row.
    ///
    /// The loops have constant bounds and the row interchanges are
    /// selections, so the compiler keeps both matrices in registers (a swap
    /// through memory with a row chosen at run time made every later load
    /// wait on a store). The columns of the block left of the pivot are
    /// never read again and are not updated; every entry that is read gets
    /// the operations of the lanes' `invert_lanes`, in the same order.
    // Index loops: the textbook form of the elimination.
    #[allow(clippy::needless_range_loop)]
    #[inline(always)]
    fn invert_leading(&mut self, jac: &SMatrix<f64, N, N>, d: f64) -> bool {
        let c = N - 1;
        let mut a = [[0.0; N]; N];
        let mut inv = [[0.0; N]; N];
        for r in 0..c {
            for k in 0..c {
                let w = -jac[(r, k)];
                a[r][k] = if r == k { w + d } else { w };
            }
            inv[r][r] = 1.0;
        }
        // One call per pivot, K known at compile time: every index is a
        // constant once the calls are inlined.
        let regular = gauss_jordan_step::<N, 0>(&mut a, &mut inv)
            && (c < 2 || gauss_jordan_step::<N, 1>(&mut a, &mut inv))
            && (c < 3 || gauss_jordan_step::<N, 2>(&mut a, &mut inv))
            && (c < 4 || gauss_jordan_step::<N, 3>(&mut a, &mut inv))
            && (c < 5 || gauss_jordan_step::<N, 4>(&mut a, &mut inv));
        debug_assert!(c <= 5, "DIRECT_MAX is 5");
        if !regular {
            self.direct = false;
            return false;
        }
        let inv_d = 1.0 / d;
        for j in 0..c {
            let mut v = 0.0;
            for k in 0..c {
                v += jac[(c, k)] * inv[k][j];
            }
            inv[c][j] = v * inv_d;
        }
        inv[c][c] = inv_d;
        self.inv = inv;
        self.inv_d = inv_d;
        self.direct = true;
        true
    }

    /// LU with partial pivoting of the block [start, end) of W = d I − J in
    /// the permuted coordinates `order`; false if it is singular.
    // Index loops: the textbook form of the elimination.
    #[allow(clippy::needless_range_loop)]
    #[inline(always)]
    fn factor_block(
        &mut self,
        jac: &SMatrix<f64, N, N>,
        d: f64,
        order: impl Fn(usize) -> usize,
        start: usize,
        end: usize,
    ) -> bool {
        let lu = &mut self.lu;
        for r in start..end {
            let gi = order(r);
            for c in start..end {
                let w = -jac[(gi, order(c))];
                lu[r][c] = if r == c { w + d } else { w };
            }
        }
        // Gaussian elimination with partial pivoting on [start, end).
        for k in start..end {
            let mut p = k;
            let mut best = lu[k][k].abs();
            for (r, row) in lu.iter().enumerate().take(end).skip(k + 1) {
                let v = row[k].abs();
                if v > best {
                    best = v;
                    p = r;
                }
            }
            self.piv[k] = p;
            // Exact zero only: a NaN pivot goes on, and the non-finite
            // step is reported as such by the driver.
            if best == 0.0 {
                return false;
            }
            if p != k {
                lu.swap(p, k);
            }
            let inv = 1.0 / lu[k][k];
            self.inv_diag[k] = inv;
            let (top, bottom) = lu.split_at_mut(k + 1);
            let pivot_row = &top[k];
            for row in bottom.iter_mut().take(end - k - 1) {
                let m = row[k] * inv;
                row[k] = m;
                if m != 0.0 {
                    for c in k + 1..end {
                        row[c] -= m * pivot_row[c];
                    }
                }
            }
        }
        true
    }

    /// Solves W u = r in place.
    #[inline]
    pub fn solve_mut(&self, r: &mut SVector<f64, N>) {
        if self.direct {
            *r = apply_inverse(&self.inv, r);
            return;
        }
        let s = &self.structure;
        let mut x = [0.0; N];
        if s.leading {
            // The interchanges as one gather (no chain of swaps), then the
            // substitutions with fixed bounds.
            for (xi, &p) in x.iter_mut().zip(&self.perm) {
                *xi = r[p];
            }
            match s.n_core {
                c if c == N => self.solve_leading(&mut x, N),
                c if c + 1 == N => self.solve_leading(&mut x, N - 1),
                c if c + 2 == N => self.solve_leading(&mut x, N - 2),
                c => self.solve_leading(&mut x, c),
            }
        } else {
            for (xi, &gi) in x.iter_mut().zip(&s.order) {
                *xi = r[gi];
            }
            let mut start = 0;
            for b in 0..s.n_blocks {
                let end = s.block_end[b];
                self.solve_block(&mut x, start, end);
                start = end;
            }
        }
        for q in s.n_core..N {
            let row = &self.quad_rows[q - s.n_core];
            let mut v = x[q];
            for k in 0..s.n_core {
                v += row[k] * x[k];
            }
            x[q] = v * self.inv_d;
        }
        if s.leading {
            r.as_mut_slice().copy_from_slice(&x);
        } else {
            for (xi, &gi) in x.iter().zip(&s.order) {
                r[gi] = *xi;
            }
        }
    }

    /// Forward and back substitution of the leading block [0, end) on `x`,
    /// already permuted by `perm`. The same operations as
    /// [`Self::solve_block`] except that zeros are not skipped (a
    /// branch-free chain; the values are the same unless a factor is
    /// infinite).
    // Index loops: the textbook form of the elimination.
    #[allow(clippy::needless_range_loop)]
    #[inline(always)]
    fn solve_leading(&self, x: &mut [f64; N], end: usize) {
        for k in 0..end {
            let xk = x[k];
            for i in k + 1..end {
                x[i] -= self.lu[i][k] * xk;
            }
        }
        for k in (0..end).rev() {
            let row = &self.lu[k];
            let mut v = x[k];
            for c in k + 1..end {
                v -= row[c] * x[c];
            }
            x[k] = v * self.inv_diag[k];
        }
    }

    /// Forward and back substitution of the block [start, end) on `x`
    /// (permuted coordinates).
    // Index loops: the textbook form of the elimination.
    #[allow(clippy::needless_range_loop)]
    #[inline(always)]
    fn solve_block(&self, x: &mut [f64; N], start: usize, end: usize) {
        // The row interchanges (whole rows were swapped, L included),
        // then the unit lower factor.
        for k in start..end {
            let p = self.piv[k];
            if p != k {
                x.swap(p, k);
            }
        }
        for k in start..end {
            let xk = x[k];
            if xk != 0.0 {
                for i in k + 1..end {
                    x[i] -= self.lu[i][k] * xk;
                }
            }
        }
        // Backward: the upper factor.
        for k in (start..end).rev() {
            let row = &self.lu[k];
            let mut v = x[k];
            for c in k + 1..end {
                v -= row[c] * x[c];
            }
            x[k] = v * self.inv_diag[k];
        }
    }
}

/// Pivot `K` of the Gauss-Jordan inversion of the leading block
/// [0, N − 1) of `a` (see [`StructuredLu::invert_leading`]), applied to
/// `a` and `inv`: the first row of largest |a_rK| (r ≥ K) interchanged
/// with row K by selection, row K scaled by its pivot's reciprocal, the
/// other rows eliminated. False on an exact zero pivot. Columns of `a`
/// left of K are dead and not updated.
// Index loops: the textbook form of the elimination.
#[allow(clippy::needless_range_loop)]
#[inline(always)]
fn gauss_jordan_step<const N: usize, const K: usize>(
    a: &mut [[f64; N]; N],
    inv: &mut [[f64; N]; N],
) -> bool {
    let c = N - 1;
    if K >= c {
        return true;
    }
    let mut p = K;
    let mut best = a[K][K].abs();
    for r in K + 1..c {
        let v = a[r][K].abs();
        if v > best {
            best = v;
            p = r;
        }
    }
    // Exact zero only: a NaN pivot goes on, and the non-finite step is
    // reported as such by the driver.
    if best == 0.0 {
        return false;
    }
    for r in K + 1..c {
        let swap = p == r;
        for j in K..c {
            let (x, y) = (a[K][j], a[r][j]);
            a[K][j] = if swap { y } else { x };
            a[r][j] = if swap { x } else { y };
        }
        for j in 0..c {
            let (x, y) = (inv[K][j], inv[r][j]);
            inv[K][j] = if swap { y } else { x };
            inv[r][j] = if swap { x } else { y };
        }
    }
    let scale = 1.0 / a[K][K];
    for j in K + 1..c {
        a[K][j] *= scale;
    }
    for j in 0..c {
        inv[K][j] *= scale;
    }
    let (pa, pi) = (a[K], inv[K]);
    // No zero skipped: the lanes run the same operations branch-free.
    for r in 0..c {
        if r != K {
            let m = a[r][K];
            for j in K + 1..c {
                a[r][j] -= m * pa[j];
            }
            for j in 0..c {
                inv[r][j] -= m * pi[j];
            }
        }
    }
    true
}

/// W⁻¹ r for the inverse of [`StructuredLu::invert_leading`]: the block's
/// rows skip the quadrature's zero column; each sum runs in column order
/// (the lanes repeat exactly these operations).
// Index loops: the textbook form of the product.
#[allow(clippy::needless_range_loop)]
#[inline(always)]
pub(crate) fn apply_inverse<const N: usize>(
    inv: &[[f64; N]; N],
    r: &SVector<f64, N>,
) -> SVector<f64, N> {
    let c = N - 1;
    let mut u = SVector::<f64, N>::zeros();
    for i in 0..c {
        let mut v = inv[i][0] * r[0];
        for j in 1..c {
            v += inv[i][j] * r[j];
        }
        u[i] = v;
    }
    let mut v = inv[c][0] * r[0];
    for j in 1..N {
        v += inv[c][j] * r[j];
    }
    u[c] = v;
    u
}

#[cfg(test)]
mod tests {
    use super::*;

    type M6 = SMatrix<f64, 6, 6>;

    /// Two uncoupled 2×2 blocks interleaved (0,2) and (1,4), component 3
    /// coupled into block (0,2), component 5 a quadrature of 0 and 1.
    fn structured() -> M6 {
        let mut j = M6::zeros();
        j[(0, 0)] = -3.0;
        j[(0, 2)] = 2.0;
        j[(2, 0)] = 1.5;
        j[(2, 2)] = -7.0;
        j[(1, 1)] = 0.5;
        j[(1, 4)] = -4.0;
        j[(4, 1)] = 9.0;
        j[(3, 0)] = 1.0;
        j[(0, 3)] = -2.0;
        j[(5, 0)] = 0.3;
        j[(5, 1)] = -0.7;
        j
    }

    #[test]
    fn detects_blocks_and_quadratures() {
        let s = Structure::detect(&structured());
        assert_eq!(s.shape(), (2, 1));
        assert_eq!(&s.order[..], &[0, 2, 3, 1, 4, 5]);
        let dense = Structure::<6>::detect(&M6::repeat(1.0));
        assert_eq!(dense.shape(), (1, 0));
        assert_eq!(Structure::<6>::detect(&M6::zeros()).shape(), (0, 6));
    }

    #[test]
    fn solves_like_a_dense_lu() {
        let j = structured();
        for d in [1e-3, 0.7, 50.0] {
            let mut w = -j;
            for i in 0..6 {
                w[(i, i)] += d;
            }
            let r = SVector::<f64, 6>::from_fn(|i, _| (i as f64 + 1.0) * 0.37 - 1.0);
            let expect = w.lu().solve(&r).unwrap();
            for s in [Structure::detect(&j), Structure::dense()] {
                let lu = StructuredLu::factor(&j, d, &s).unwrap();
                let mut u = r;
                lu.solve_mut(&mut u);
                assert!(
                    (u - expect).norm() <= 1e-12 * expect.norm(),
                    "{d}: {u} {expect}"
                );
                assert!((w * u - r).norm() <= 1e-12 * r.norm());
            }
        }
    }

    /// One dense 4×4 block of very different scales (a position, a
    /// velocity, two pressures) and a quadrature last: the direct inverse.
    fn axis_like() -> SMatrix<f64, 5, 5> {
        let mut j = SMatrix::<f64, 5, 5>::from_fn(|i, k| {
            let sc = [1.0, 1e2, 1e6, 1e6, 1.0];
            let scale = sc[i] / sc[k];
            scale * ((i * 7 + k * 3) % 5) as f64 * if (i + k) % 2 == 0 { 1.0 } else { -0.6 }
        });
        for k in 0..5 {
            j[(k, 4)] = 0.0;
        }
        j[(4, 2)] = 3e-9;
        j[(4, 1)] = -1e-4;
        j
    }

    #[test]
    fn direct_inverse_solves_like_a_dense_lu() {
        let j = axis_like();
        let s = Structure::detect(&j);
        assert_eq!(s.shape(), (1, 1));
        for d in [1e-3, 0.7, 50.0, 3e4] {
            let mut w = -j;
            for i in 0..5 {
                w[(i, i)] += d;
            }
            let lu = StructuredLu::factor(&j, d, &s).unwrap();
            assert!(lu.direct);
            let r = SVector::<f64, 5>::new(1e-3, 0.2, 3e5, -2e5, 1e-6);
            let mut u = r;
            lu.solve_mut(&mut u);
            // Against an independent dense LU, in the units of the states
            // (positions, velocities, pressures / 1e6, air), normwise: the
            // scale on which the error test weighs the stages.
            let expect = w.lu().solve(&r).unwrap();
            let sc = [1.0, 1e-2, 1e-6, 1e-6, 1.0];
            let size = (0..5)
                .map(|i| (sc[i] * expect[i]).abs())
                .fold(0.0, f64::max);
            let mut by_lu = r;
            StructuredLu::factor(&j, d, &Structure::dense())
                .unwrap()
                .solve_mut(&mut by_lu);
            let err = |v: &SVector<f64, 5>| {
                (0..5)
                    .map(|i| (sc[i] * (v[i] - expect[i])).abs())
                    .fold(0.0, f64::max)
                    / size
            };
            eprintln!("d = {d}: direct {:.2e}, LU {:.2e}", err(&u), err(&by_lu));
            // Measured worst: 9.1e-12 (d = 3e4; the LU 6.2e-12 there).
            assert!(err(&u) <= 4e-11, "{d}: {u} {expect}");
        }
    }

    #[test]
    fn direct_inverse_reports_a_singular_w() {
        // W = d I − J is zero in its third row and column.
        let mut j = axis_like();
        for k in 0..4 {
            j[(2, k)] = 0.0;
            j[(k, 2)] = 0.0;
        }
        j[(2, 2)] = 2.0;
        j[(0, 1)] = 1.0;
        let s = Structure::from_columns(&[u64::MAX, u64::MAX, u64::MAX, u64::MAX, 0]);
        assert!(StructuredLu::factor(&j, 2.0, &s).is_none());
        assert!(StructuredLu::factor(&j, 2.5, &s).is_some());
    }

    #[test]
    fn singular_is_none() {
        // d I − J with J = d I in one block.
        let j = SMatrix::<f64, 3, 3>::from_diagonal_element(2.0);
        assert!(StructuredLu::factor(&j, 2.0, &Structure::detect(&j)).is_none());
        assert!(StructuredLu::factor(&j, 2.0, &Structure::dense()).is_none());
    }
}
