//! The LU of W = d I − J across the lanes when every lane's J has one
//! coupled block and quadratures (the joint model: 8 or 10 components and
//! the two air masses), which is too large to invert outright: the
//! operations of `StructuredLu::refactor` and `StructuredLu::solve_mut`
//! lane by lane, with the pivots chosen per lane (the rows of a lane that
//! pivots interchanged in that lane alone, the solves' interchanges
//! gathered at once per lane) and the scalar code's skipped zero products
//! replaced by a selection of the untouched value, so that every lane gets
//! the scalar bits. (A selection per lane for the interchanges compiles to
//! masked stores, which stalled the loads after them: slower.)

use super::simd::Simd;
use crate::ode::linear::Structure;
use nalgebra::SMatrix;

/// Where the components of a one-block structure go: the block's
/// components in increasing order, then the quadratures in increasing
/// order (the order `Structure` gives them). Structures of different
/// non-zero patterns have the same layout when the same components are
/// quadratures: their factorisations are the same operations.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct BlockLayout<const N: usize> {
    /// Component of each row of the factors.
    order: [usize; N],
    /// Components in the block (the rest are quadratures).
    core: usize,
    /// `order` is the identity: the scalar solve gathers the interchanges
    /// at once and does not skip zeros.
    leading: bool,
}

impl<const N: usize> BlockLayout<N> {
    /// The layout of `structure`, which a lane derived from its Jacobian
    /// `jac`; None unless it is one block (and quadratures) detected from
    /// exactly the non-zeros of `jac` (a structure given by the system may
    /// be coarser: its quadratures are then not known here).
    pub(super) fn of(structure: &Structure<N>, jac: &SMatrix<f64, N, N>) -> Option<Self> {
        if N > 64 || structure.shape().0 != 1 {
            return None;
        }
        let mut cols = [0u64; N];
        for (j, c) in cols.iter_mut().enumerate() {
            for (i, &v) in jac.column(j).iter().enumerate() {
                *c |= u64::from(v != 0.0) << i;
            }
        }
        if Structure::from_columns(&cols) != *structure {
            return None;
        }
        let mut order = [0; N];
        let block = (0..N).filter(|&j| cols[j] != 0);
        let quads = (0..N).filter(|&j| cols[j] == 0);
        for (o, j) in order.iter_mut().zip(block.chain(quads)) {
            *o = j;
        }
        let core = N - structure.shape().1;
        let leading = order.iter().enumerate().all(|(i, &o)| i == o);
        Some(BlockLayout {
            order,
            core,
            leading,
        })
    }
}

/// A lane's last structure and its layout (found again only when the
/// structure changes).
#[derive(Clone, Copy)]
pub(super) struct LayoutCache<const N: usize> {
    of: Option<(Structure<N>, Option<BlockLayout<N>>)>,
}

impl<const N: usize> LayoutCache<N> {
    pub(super) fn new() -> Self {
        LayoutCache { of: None }
    }

    /// The layout of `structure` (detected from `jac`), see
    /// [`BlockLayout::of`].
    #[inline(always)]
    pub(super) fn layout(
        &mut self,
        structure: &Structure<N>,
        jac: &SMatrix<f64, N, N>,
    ) -> Option<BlockLayout<N>> {
        match self.of {
            Some((s, layout)) if s == *structure => layout,
            _ => {
                let layout = BlockLayout::of(structure, jac);
                self.of = Some((*structure, layout));
                layout
            }
        }
    }
}

/// The factors of every lane, `[row][column][lane]` in layout order.
pub(super) struct BlockLu<const N: usize, const L: usize> {
    lu: [[[f64; L]; N]; N],
    /// Some lane interchanged rows.
    swaps: bool,
    /// All interchanges of each lane: row i of its factors is row
    /// `perm[lane][i]` of W (in layout order).
    perm: [[usize; N]; L],
    inv_diag: [[f64; L]; N],
    /// Rows of J of the quadratures against the block, `[q − core][k]`.
    quad_rows: [[[f64; L]; N]; N],
    inv_d: [f64; L],
}

impl<const N: usize, const L: usize> BlockLu<N, L> {
    pub(super) fn new() -> Self {
        BlockLu {
            lu: [[[0.0; L]; N]; N],
            swaps: false,
            perm: [std::array::from_fn(|i| i); L],
            inv_diag: [[0.0; L]; N],
            quad_rows: [[[0.0; L]; N]; N],
            inv_d: [0.0; L],
        }
    }

    /// Factorises d I − J of every lane (`jac` `[row][column][lane]`) with
    /// `layout`, as `StructuredLu::factor_block` does: false in a lane with
    /// an exact zero pivot (W singular; its factors are then not used).
    // Index loops: the textbook form of the elimination, lane by lane.
    #[allow(clippy::needless_range_loop)]
    #[inline(always)]
    pub(super) fn factor(
        &mut self,
        s: Simd<L>,
        layout: &BlockLayout<N>,
        jac: &[[[f64; L]; N]; N],
        d: &[f64; L],
    ) -> [bool; L] {
        // The common block sizes with bounds known at compile time.
        match layout.core {
            c if c + 2 == N => self.factor_block(s, layout, jac, d, N - 2),
            c if c + 1 == N => self.factor_block(s, layout, jac, d, N - 1),
            c => self.factor_block(s, layout, jac, d, c),
        }
    }

    // Index loops: the textbook form of the elimination, lane by lane.
    #[allow(clippy::needless_range_loop)]
    #[inline(always)]
    fn factor_block(
        &mut self,
        s: Simd<L>,
        layout: &BlockLayout<N>,
        jac: &[[[f64; L]; N]; N],
        d: &[f64; L],
        c: usize,
    ) -> [bool; L] {
        let o = &layout.order;
        let lu = &mut self.lu;
        for r in 0..c {
            for k in 0..c {
                let w = s.neg(jac[o[r]][o[k]]);
                lu[r][k] = if r == k { s.add(w, *d) } else { w };
            }
        }
        let mut regular = [true; L];
        self.swaps = false;
        for k in 0..c {
            let mut p = [k; L];
            let mut best = [0.0; L];
            for l in 0..L {
                best[l] = lu[k][k][l].abs();
            }
            for r in k + 1..c {
                for l in 0..L {
                    let v = lu[r][k][l].abs();
                    if v > best[l] {
                        best[l] = v;
                        p[l] = r;
                    }
                }
            }
            for l in 0..L {
                regular[l] &= best[l] != 0.0;
            }
            // Whole rows interchanged (the multipliers left of k too); as
            // a rule no lane has one (W is dominated by d I).
            let swaps = p.iter().any(|&p| p != k);
            if swaps && !self.swaps {
                self.swaps = true;
                self.perm = [std::array::from_fn(|i| i); L];
            }
            if swaps {
                for (perm, &p) in self.perm.iter_mut().zip(&p) {
                    perm.swap(k, p);
                }
            }
            for (l, &r) in p.iter().enumerate().filter(|&(_, &r)| r != k) {
                for j in 0..c {
                    let t = lu[k][j][l];
                    lu[k][j][l] = lu[r][j][l];
                    lu[r][j][l] = t;
                }
            }
            let inv = s.div([1.0; L], lu[k][k]);
            self.inv_diag[k] = inv;
            let pivot_row = lu[k];
            for r in k + 1..c {
                let m = s.mul(lu[r][k], inv);
                lu[r][k] = m;
                for j in k + 1..c {
                    let v = lu[r][j];
                    let e = s.sub(v, s.mul(m, pivot_row[j]));
                    // The scalar code skips a zero multiplier.
                    lu[r][j] = s.select_eq(m, [0.0; L], v, e);
                }
            }
        }
        for q in c..N {
            for k in 0..c {
                self.quad_rows[q - c][k] = jac[o[q]][o[k]];
            }
        }
        self.inv_d = s.div([1.0; L], *d);
        regular
    }

    /// W u = r in every lane, as `StructuredLu::solve_mut` solves it.
    // Index loops: the textbook form of the substitutions, lane by lane.
    #[allow(clippy::needless_range_loop)]
    #[inline(always)]
    pub(super) fn solve(
        &self,
        s: Simd<L>,
        layout: &BlockLayout<N>,
        r: &[[f64; L]; N],
    ) -> [[f64; L]; N] {
        match layout.core {
            c if c + 2 == N => self.solve_block(s, layout, r, N - 2),
            c if c + 1 == N => self.solve_block(s, layout, r, N - 1),
            c => self.solve_block(s, layout, r, c),
        }
    }

    // Index loops: the textbook form of the substitutions, lane by lane.
    #[allow(clippy::needless_range_loop)]
    #[inline(always)]
    fn solve_block(
        &self,
        s: Simd<L>,
        layout: &BlockLayout<N>,
        r: &[[f64; L]; N],
        c: usize,
    ) -> [[f64; L]; N] {
        let o = &layout.order;
        let mut x = [[0.0; L]; N];
        for i in 0..N {
            x[i] = r[o[i]];
        }
        // The interchanges gathered at once (the scalar block solve makes
        // them one by one: the same permutation).
        if self.swaps {
            for (l, perm) in self.perm.iter().enumerate() {
                for i in 0..c {
                    x[i][l] = r[o[perm[i]]][l];
                }
            }
        }
        for k in 0..c {
            let xk = x[k];
            for i in k + 1..c {
                let v = x[i];
                let e = s.sub(v, s.mul(self.lu[i][k], xk));
                // The scalar block solve skips a zero x_k; the leading one
                // does not.
                x[i] = if layout.leading {
                    e
                } else {
                    s.select_eq(xk, [0.0; L], v, e)
                };
            }
        }
        for k in (0..c).rev() {
            let mut v = x[k];
            for j in k + 1..c {
                v = s.sub(v, s.mul(self.lu[k][j], x[j]));
            }
            x[k] = s.mul(v, self.inv_diag[k]);
        }
        for q in c..N {
            let row = &self.quad_rows[q - c];
            let mut v = x[q];
            for k in 0..c {
                v = s.add(v, s.mul(row[k], x[k]));
            }
            x[q] = s.mul(v, self.inv_d);
        }
        let mut u = [[0.0; L]; N];
        for i in 0..N {
            u[o[i]] = x[i];
        }
        u
    }
}
