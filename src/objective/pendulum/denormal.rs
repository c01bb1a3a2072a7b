//! Flush-to-zero for the duration of a training run, as TensorFlow does for its kernels.
//!
//! TensorFlow runs its CPU kernels with the FTZ and DAZ flags set (`ScopedFlushDenormal`), so
//! the Keras agent never computes with subnormal floats. Without them, Adam's first moments of
//! dead relu units decay (×0.9 per step) into the subnormal range after some hundreds of steps,
//! and every operation on them costs ~100× more: a 50-episode run got 3–4× slower per episode
//! than its first episodes. The guard sets the flags on the current thread and restores the
//! previous state when dropped, so the caller's thread (an engine worker) is left as it was.

/// While alive, subnormal inputs and results are treated as zero on this thread (x86-64;
/// elsewhere a no-op).
pub struct FlushDenormals {
    #[cfg(target_arch = "x86_64")]
    saved: u32,
}

#[cfg(target_arch = "x86_64")]
const FTZ_DAZ: u32 = (1 << 15) | (1 << 6);

impl FlushDenormals {
    #[allow(deprecated)] // _mm_getcsr/_mm_setcsr: still the direct way to reach MXCSR
    pub fn new() -> FlushDenormals {
        #[cfg(target_arch = "x86_64")]
        {
            use std::arch::x86_64::{_mm_getcsr, _mm_setcsr};
            // SAFETY: SSE is part of x86-64; setting FTZ/DAZ only changes how subnormals are
            // rounded, which the agent's code is written to tolerate.
            let saved = unsafe { _mm_getcsr() };
            // SAFETY: as above; only the FTZ and DAZ bits change, and `drop` restores them.
            unsafe { _mm_setcsr(saved | FTZ_DAZ) };
            FlushDenormals { saved }
        }
        #[cfg(not(target_arch = "x86_64"))]
        FlushDenormals {}
    }
}

impl Default for FlushDenormals {
    fn default() -> FlushDenormals {
        FlushDenormals::new()
    }
}

impl Drop for FlushDenormals {
    #[allow(deprecated)]
    fn drop(&mut self) {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: restores the MXCSR value read in `new` on this same thread (the guard is
        // not `Send`-shared: it is created and dropped inside one call).
        unsafe {
            std::arch::x86_64::_mm_setcsr(self.saved);
        };
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flushes_inside_and_restores_after() {
        let tiny = std::hint::black_box(f32::MIN_POSITIVE);
        let half = std::hint::black_box(0.5f32);
        assert!((tiny * half) > 0.0, "subnormal result by default");
        {
            let _g = FlushDenormals::new();
            assert_eq!(std::hint::black_box(tiny * half), 0.0);
        }
        assert!((tiny * half) > 0.0, "state restored");
    }
}
