//! The interface between an integrator and the system it integrates.
//!
//! Integrators know nothing else about the model: a right-hand side, its
//! analytic Jacobian, and (for non-autonomous systems) the time derivative.

use super::linear::Structure;
use super::Simd;
use nalgebra::{SMatrix, SVector};
use std::any::Any;

/// An initial-value problem y' = f(t, y) of fixed dimension `N`.
pub trait OdeSystem<const N: usize> {
    /// f(t, y).
    fn rhs(&self, t: f64, y: &SVector<f64, N>) -> SVector<f64, N>;

    /// The Jacobian df/dy at (t, y).
    fn jacobian(&self, t: f64, y: &SVector<f64, N>) -> SMatrix<f64, N, N>;

    /// f(t, y) and df/dy(t, y) together. Implement it when the two share
    /// work (the default evaluates them separately); the results must equal
    /// those of [`OdeSystem::rhs`] and [`OdeSystem::jacobian`].
    fn rhs_and_jacobian(
        &self,
        t: f64,
        y: &SVector<f64, N>,
    ) -> (SVector<f64, N>, SMatrix<f64, N, N>) {
        (self.rhs(t, y), self.jacobian(t, y))
    }

    /// df/dt at (t, y); zero for autonomous systems (the default).
    fn time_derivative(&self, _t: f64, _y: &SVector<f64, N>) -> SVector<f64, N> {
        SVector::zeros()
    }

    /// Whether `y` lies in the domain where the model is defined (positive
    /// volumes, pressures...). A trial step that leaves it is rejected.
    fn in_domain(&self, _y: &SVector<f64, N>) -> bool {
        true
    }

    /// A block structure valid for the Jacobian at every state (the one of
    /// [`Structure::detect`] or coarser), when the system knows one: the
    /// solver then never inspects the Jacobian's pattern. `None` (the
    /// default) makes it detect the structure from each Jacobian.
    fn fixed_structure(&self) -> Option<Structure<N>> {
        None
    }

    /// The system evaluates many problems at once in SIMD
    /// ([`OdeSystem::rhs_lanes`] and [`OdeSystem::rhs_and_jacobian_lanes`]
    /// overridden): [`integrate_lanes`](super::integrate_lanes) then forms
    /// its stages' right-hand sides with `rhs_lanes` on 4 or 8 lanes. False
    /// (the default): the lanes call the scalar functions lane by lane.
    const LANE_RATES: bool = false;

    /// f of `systems[l]` at (t[l], lane l of `y`) for every lane at once,
    /// `[component][lane]`. Each lane must get the bits of
    /// [`OdeSystem::rhs`] (the default calls it lane by lane). `cache`
    /// keeps what the system derives from `systems` between calls (see
    /// [`LaneCache::get`]). A lane whose result the caller ignores may hold
    /// any state, and any system of the others.
    #[inline(always)]
    fn rhs_lanes<const L: usize>(
        simd: Simd<L>,
        systems: &[&Self; L],
        cache: &mut LaneCache,
        t: &[f64; L],
        y: &[[f64; L]; N],
    ) -> [[f64; L]; N]
    where
        Self: Sized,
    {
        let _ = (simd, cache);
        let mut out = [[0.0; L]; N];
        for (l, s) in systems.iter().enumerate() {
            let f = s.rhs(t[l], &SVector::from_fn(|c, _| y[c][l]));
            for (o, v) in out.iter_mut().zip(f.iter()) {
                o[l] = *v;
            }
        }
        out
    }

    /// f and ∂f/∂y (`[row][column][lane]`) of every lane at once, as
    /// [`OdeSystem::rhs_lanes`] for [`OdeSystem::rhs_and_jacobian`]. The
    /// lanes' step starts do not call it yet: handing its results to each
    /// lane's method measured slower than the scalar calls (see
    /// `ode::lanes::simd_rates`).
    #[inline(always)]
    #[allow(clippy::type_complexity)]
    fn rhs_and_jacobian_lanes<const L: usize>(
        simd: Simd<L>,
        systems: &[&Self; L],
        cache: &mut LaneCache,
        t: &[f64; L],
        y: &[[f64; L]; N],
    ) -> ([[f64; L]; N], [[[f64; L]; N]; N])
    where
        Self: Sized,
    {
        let _ = (simd, cache);
        let mut f_out = [[0.0; L]; N];
        let mut j_out = [[[0.0; L]; N]; N];
        for (l, s) in systems.iter().enumerate() {
            let (f, j) = s.rhs_and_jacobian(t[l], &SVector::from_fn(|c, _| y[c][l]));
            for r in 0..N {
                f_out[r][l] = f[r];
                for c in 0..N {
                    j_out[r][c][l] = j[(r, c)];
                }
            }
        }
        (f_out, j_out)
    }
}

/// What a system's lane entry points derive from the systems on the lanes
/// (their constants, gathered across the lanes), kept between calls while
/// the same systems occupy the same lanes: the lanes call the entry points
/// about six times per step and refill a lane only when its problem ends.
/// One per integration; it allocates once, at its first use.
#[derive(Default)]
pub struct LaneCache {
    /// The addresses of the systems the value was built for, lane by lane.
    key: [usize; 8],
    value: Option<Box<dyn Any>>,
}

impl std::fmt::Debug for LaneCache {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LaneCache")
            .field("key", &self.key)
            .finish_non_exhaustive()
    }
}

impl LaneCache {
    /// The value `build` makes of `systems`, built again only when another
    /// system occupies some lane (or another type is asked for). At most 8
    /// lanes.
    #[inline(always)]
    pub fn get<S, T: 'static, const L: usize>(
        &mut self,
        systems: &[&S; L],
        build: impl FnOnce() -> T,
    ) -> &T {
        assert!(L <= self.key.len(), "at most 8 lanes");
        let mut key = [0; 8];
        for (k, s) in key.iter_mut().zip(systems) {
            *k = *s as *const S as usize;
        }
        // No early exit (a call of memcmp): the keys are a few words.
        let diff = key.iter().zip(&self.key).fold(0, |d, (a, b)| d | (a ^ b));
        let fresh = diff == 0 && self.value.as_ref().is_some_and(|v| v.is::<T>());
        if !fresh {
            let value = build();
            match self.value.as_mut().and_then(|v| v.downcast_mut::<T>()) {
                Some(slot) => *slot = value,
                None => self.value = Some(Box::new(value)),
            }
            self.key = key;
        }
        self.value
            .as_ref()
            .and_then(|v| v.downcast_ref::<T>())
            .expect("stored just above")
    }
}
