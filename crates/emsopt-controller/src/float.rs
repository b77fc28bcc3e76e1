//! Floating-point functions `core` lacks on stable Rust.

/// `√x`, correctly rounded (IEEE 754), so every implementation gives the same bits.
///
/// On x86-64 it is the compiler's own square root (SSE2's, in the target's encoding), which
/// the optimiser may schedule and vectorise; `libm::sqrt` there is an opaque inline `sqrtsd`
/// whose legacy SSE encoding, in code built for AVX, costs a state transition at every
/// call. Elsewhere it is `libm::sqrt`.
#[inline(always)]
pub fn sqrt(x: f64) -> f64 {
    #[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
    {
        use core::arch::x86_64::{_mm_cvtsd_f64, _mm_set_sd, _mm_sqrt_pd};
        // SAFETY: the three intrinsics need SSE2, which the `cfg` above proves the whole
        // build has; they touch no memory.
        #[allow(unsafe_code, reason = "SSE2 intrinsics are unsafe functions")]
        unsafe {
            _mm_cvtsd_f64(_mm_sqrt_pd(_mm_set_sd(x)))
        }
    }
    #[cfg(not(all(target_arch = "x86_64", target_feature = "sse2")))]
    {
        libm::sqrt(x)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The same bits as `libm::sqrt` (both correctly rounded): over subnormals to the
    /// largest finite number in steps of 37 %, and at zeros, squares, infinity and NaN.
    #[test]
    fn sqrt_is_libm_sqrt() {
        let mut x = 1.0e-310_f64;
        while x.is_finite() {
            assert_eq!(sqrt(x).to_bits(), libm::sqrt(x).to_bits(), "{x:e}");
            x *= 1.37;
        }
        for p in [
            0.0,
            -0.0,
            1.0,
            4.0,
            0.25,
            2.0,
            f64::MAX,
            f64::MIN_POSITIVE,
            f64::INFINITY,
        ] {
            assert_eq!(sqrt(p).to_bits(), libm::sqrt(p).to_bits(), "{p:e}");
        }
        assert_eq!(sqrt(4.0), 2.0);
        assert!(sqrt(-1.0).is_nan() && sqrt(f64::NAN).is_nan());
    }
}
