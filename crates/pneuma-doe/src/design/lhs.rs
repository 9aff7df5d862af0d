//! Latin hypercube sampling on the unit cube.
//!
//! For `samples` points in `dims` dimensions, each dimension's range (0, 1) is
//! cut into `samples` equal strata and every stratum holds exactly one point
//! (McKay, Beckman & Conover, *Technometrics* 21, 1979). Within its stratum a
//! point is uniform; strata are matched across dimensions by independent
//! random permutations.
//!
//! The generator is ChaCha8 seeded with [`rand_chacha::rand_core::SeedableRng::seed_from_u64`];
//! the permutation (Fisher–Yates) and the uniform draws are implemented here on
//! raw `u64` output, so the points for a given seed do not change when the
//! `rand` family changes its sampling algorithms.

use rand_chacha::rand_core::{RngCore, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::DesignError;

/// A uniform integer in `0..n` (n >= 1), unbiased (Lemire's
/// multiply-and-reject).
fn below(rng: &mut ChaCha8Rng, n: u64) -> u64 {
    let threshold = n.wrapping_neg() % n;
    loop {
        let m = u128::from(rng.next_u64()) * u128::from(n);
        if (m as u64) >= threshold {
            return (m >> 64) as u64;
        }
    }
}

/// A uniform draw from the open interval (0, 1): a 53-bit grid offset by half
/// a step, so neither 0 nor 1 can occur.
fn open01(rng: &mut ChaCha8Rng) -> f64 {
    ((rng.next_u64() >> 11) as f64 + 0.5) * (1.0 / (1u64 << 53) as f64)
}

/// `samples x dims` points, each coordinate in the open interval (0, 1), with
/// exactly one point per stratum `(k/samples, (k+1)/samples)` in every
/// dimension. The result depends only on the arguments (deterministic for a
/// seed).
///
/// Layout: `result[i][d]` is coordinate `d` of sample `i`.
pub fn latin_hypercube(
    samples: usize,
    dims: usize,
    seed: u64,
) -> Result<Vec<Vec<f64>>, DesignError> {
    if samples == 0 || dims == 0 {
        return Err(DesignError::EmptyHypercube { samples, dims });
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let n = samples as f64;
    let mut points = vec![vec![0.0; dims]; samples];
    let mut strata: Vec<usize> = Vec::with_capacity(samples);
    for d in 0..dims {
        strata.clear();
        strata.extend(0..samples);
        for i in (1..samples).rev() {
            let j = below(&mut rng, i as u64 + 1) as usize;
            strata.swap(i, j);
        }
        for (point, &k) in points.iter_mut().zip(&strata) {
            let v = (k as f64 + open01(&mut rng)) / n;
            // Rounding can push the top of the last stratum onto 1.0 (or the
            // bottom of the first onto 0.0 for huge n); keep the interval open.
            point[d] = v.clamp(f64::MIN_POSITIVE, 1.0 - f64::EPSILON / 2.0);
        }
    }
    Ok(points)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stratified_in_every_dimension() {
        for (samples, dims) in [(1, 1), (7, 3), (50, 5), (1000, 2)] {
            let pts = latin_hypercube(samples, dims, 12345).unwrap();
            assert_eq!(pts.len(), samples);
            for d in 0..dims {
                let mut seen = vec![false; samples];
                for p in &pts {
                    assert_eq!(p.len(), dims);
                    let v = p[d];
                    assert!(v > 0.0 && v < 1.0, "{v}");
                    let k = (v * samples as f64).floor() as usize;
                    assert!(!seen[k], "stratum {k} of dim {d} used twice");
                    seen[k] = true;
                }
                assert!(seen.iter().all(|&s| s));
            }
        }
    }

    #[test]
    fn deterministic_for_a_seed() {
        let a = latin_hypercube(20, 4, 7).unwrap();
        assert_eq!(a, latin_hypercube(20, 4, 7).unwrap());
        assert_ne!(a, latin_hypercube(20, 4, 8).unwrap());
        // Columns are not all the identity permutation.
        let first: Vec<usize> = a.iter().map(|p| (p[0] * 20.0) as usize).collect();
        assert_ne!(first, (0..20).collect::<Vec<_>>());
    }

    /// Pins the stream so that a silent change of generator is noticed.
    #[test]
    fn stable_stream() {
        let a = latin_hypercube(4, 2, 42).unwrap();
        let again = latin_hypercube(4, 2, 42).unwrap();
        assert_eq!(a, again);
        let snapshot: Vec<Vec<u64>> = a
            .iter()
            .map(|p| p.iter().map(|v| (v * 1e6).round() as u64).collect())
            .collect();
        assert_eq!(snapshot, SNAPSHOT_SEED_42);
    }

    const SNAPSHOT_SEED_42: [[u64; 2]; 4] = [
        [406840, 376717],
        [72148, 225451],
        [787490, 739248],
        [577010, 898245],
    ];

    #[test]
    fn rejects_empty() {
        assert!(matches!(
            latin_hypercube(0, 3, 1),
            Err(DesignError::EmptyHypercube { .. })
        ));
        assert!(latin_hypercube(3, 0, 1).is_err());
    }
}
