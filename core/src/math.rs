//! Small numeric helpers shared by the kernel: the vector type, `libm`-backed
//! scalar functions and uniform variates drawn from any [`rand_core::Rng`].

use rand_core::Rng;

/// A point or vector in 3D space (lengths in units of `l_min`).
pub type Vec3 = nalgebra::Vector3<f64>;

/// Builds a [`Vec3`] from its components.
#[inline]
pub fn vec3(x: f64, y: f64, z: f64) -> Vec3 {
    Vec3::new(x, y, z)
}

/// Squared Euclidean length.
#[inline]
pub fn norm2(v: &Vec3) -> f64 {
    v.dot(v)
}

/// Euclidean length (through `libm`, so results are identical on every platform).
#[inline]
pub fn norm(v: &Vec3) -> f64 {
    libm::sqrt(norm2(v))
}

/// Squared distance between two points.
#[inline]
pub fn dist2(a: &Vec3, b: &Vec3) -> f64 {
    norm2(&(a - b))
}

/// A uniform variate in `[0, 1)` with 53 random bits.
#[inline]
pub fn uniform<R: Rng + ?Sized>(rng: &mut R) -> f64 {
    (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// A uniform integer in `[0, n)` without modulo bias (Lemire's multiply-and-reject).
///
/// # Panics
/// Panics if `n == 0`.
#[inline]
pub fn uniform_index<R: Rng + ?Sized>(rng: &mut R, n: usize) -> usize {
    assert!(n > 0, "uniform_index over an empty range");
    let n = n as u64;
    let mut m = (rng.next_u64() as u128) * (n as u128);
    let mut low = m as u64;
    if low < n {
        let threshold = n.wrapping_neg() % n;
        while low < threshold {
            m = (rng.next_u64() as u128) * (n as u128);
            low = m as u64;
        }
    }
    (m >> 64) as usize
}

/// Asks the caches to start loading the line that holds `r`, without
/// waiting for it. Only a hint: it reads and changes nothing, so results
/// are the same bits with or without it. SSE's `prefetcht0` on x86 (through
/// `safe_arch`, which keeps this crate free of `unsafe`), nothing elsewhere.
#[inline(always)]
pub fn prefetch<T>(r: &T) {
    #[cfg(all(any(target_arch = "x86", target_arch = "x86_64"), target_feature = "sse"))]
    safe_arch::prefetch_t0(r);
    #[cfg(not(all(any(target_arch = "x86", target_arch = "x86_64"), target_feature = "sse")))]
    let _ = r;
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand_core::SeedableRng;
    use rand_xoshiro::Xoshiro256PlusPlus;

    #[test]
    fn uniform_is_in_unit_interval_and_unbiased() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
        let n = 200_000;
        let mut sum = 0.0;
        for _ in 0..n {
            let u = uniform(&mut rng);
            assert!((0.0..1.0).contains(&u));
            sum += u;
        }
        let mean = sum / n as f64;
        // standard error of the mean of U(0,1) is sqrt(1/12/n) = 6.5e-4
        assert!((mean - 0.5).abs() < 4.0 * 6.5e-4, "mean {mean}");
    }

    #[test]
    fn uniform_index_covers_range_evenly() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(2);
        let k = 7;
        let mut counts = [0usize; 7];
        let n = 70_000;
        for _ in 0..n {
            counts[uniform_index(&mut rng, k)] += 1;
        }
        let expected = n as f64 / k as f64;
        let chi2: f64 = counts.iter().map(|&c| (c as f64 - expected).powi(2) / expected).sum();
        // 6 degrees of freedom: P(chi2 > 22.5) ~ 1e-3
        assert!(chi2 < 22.5, "chi2 {chi2} counts {counts:?}");
    }
}
