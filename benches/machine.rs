//! What a benchmark ran on: CPU model, vector features, the kernel path taken, and that path's
//! fused-multiply-add peak from a measured clock (shared by the `ddpg` and `kriging` benches).
//!
//! The clock is measured, not read from the CPU's nominal frequency: a chain of 64 dependent
//! register-register integer additions per loop turn (one cycle each on x86-64 cores) runs
//! for ≥ 50 ms of this thread's CPU time, so cycles / CPU second is the clock the core ran at,
//! and time the shared machine spent on other work is not counted; a chain of 3-cycle
//! multiplications is printed beside it as a check. (A chain of `add r, imm` would not do:
//! Intel's Golden Cove-class cores fold those at rename, and it read 20 GHz here.) The FMA units per core come
//! from a second calibration loop: 12 (AVX2) or 24 (AVX-512) independent chains of vector
//! FMAs, whose rate in FMAs per measured cycle rounds to the number of units (1 or 2). The
//! path's peak is then units × lanes × 2 FLOP × clock; the portable path (no FMA) gets SSE's 4
//! f32 lanes and the AVX2 units. Single precision; f64 peaks are half.

#![allow(dead_code)]

use spotlang::simd::{self, Path};

/// CPU time of this thread in seconds (Linux `schedstat`); `None` elsewhere.
pub fn thread_cpu() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    let ns: f64 = s.split_whitespace().next()?.parse().ok()?;
    Some(ns / 1e9)
}

/// Seconds `f` takes, by thread CPU time where known (else wall).
fn seconds(f: impl FnOnce()) -> f64 {
    let c0 = thread_cpu();
    let t = std::time::Instant::now();
    f();
    let wall = t.elapsed().as_secs_f64();
    match (c0, thread_cpu()) {
        (Some(a), Some(b)) if b > a => b - a,
        _ => wall,
    }
}

/// Runs `f(iters)` with growing `iters` until it takes ≥ 50 ms, then returns iterations per
/// second, best of 5 such runs (the best is the one least disturbed by other work).
fn rate(f: impl Fn(u64)) -> f64 {
    let mut iters = 1u64 << 14;
    loop {
        let s = seconds(|| f(iters));
        if s >= 0.05 || iters > 1 << 34 {
            break;
        }
        iters *= 2;
    }
    (0..5)
        .map(|_| iters as f64 / seconds(|| f(iters)))
        .fold(0.0, f64::max)
}

/// 64 dependent register-register additions per turn (`add r, imm` chains are no good: recent
/// Intel cores fold them at rename, several per cycle).
#[cfg(target_arch = "x86_64")]
fn add_chain(iters: u64) {
    // SAFETY: register-only arithmetic on scratch registers.
    unsafe {
        std::arch::asm!(
            "2:",
            ".rept 64",
            "add {x}, {y}",
            ".endr",
            "dec {n}",
            "jnz 2b",
            x = inout(reg) 0u64 => _,
            y = in(reg) 1u64,
            n = inout(reg) iters => _,
            options(nomem, nostack),
        );
    }
}

/// 64 dependent 64-bit multiplications per turn (3 cycles each on Intel cores since Nehalem
/// and on AMD Zen): a cross-check of the clock.
#[cfg(target_arch = "x86_64")]
fn imul_chain(iters: u64) {
    // SAFETY: register-only arithmetic on scratch registers.
    unsafe {
        std::arch::asm!(
            "2:",
            ".rept 64",
            "imul {x}, {y}",
            ".endr",
            "dec {n}",
            "jnz 2b",
            x = inout(reg) 3u64 => _,
            y = in(reg) 1u64,
            n = inout(reg) iters => _,
            options(nomem, nostack),
        );
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn fma_avx2(iters: u64) {
    // SAFETY: register-only arithmetic; every register it writes is declared clobbered; all
    // operands start at zero (no denormals).
    unsafe {
        std::arch::asm!(
            "vxorps ymm0, ymm0, ymm0", "vxorps ymm1, ymm1, ymm1", "vxorps ymm2, ymm2, ymm2",
            "vxorps ymm3, ymm3, ymm3", "vxorps ymm4, ymm4, ymm4", "vxorps ymm5, ymm5, ymm5",
            "vxorps ymm6, ymm6, ymm6", "vxorps ymm7, ymm7, ymm7", "vxorps ymm8, ymm8, ymm8",
            "vxorps ymm9, ymm9, ymm9", "vxorps ymm10, ymm10, ymm10", "vxorps ymm11, ymm11, ymm11",
            "vxorps ymm12, ymm12, ymm12", "vxorps ymm13, ymm13, ymm13",
            "2:",
            ".rept 8",
            "vfmadd231ps ymm0, ymm12, ymm13", "vfmadd231ps ymm1, ymm12, ymm13",
            "vfmadd231ps ymm2, ymm12, ymm13", "vfmadd231ps ymm3, ymm12, ymm13",
            "vfmadd231ps ymm4, ymm12, ymm13", "vfmadd231ps ymm5, ymm12, ymm13",
            "vfmadd231ps ymm6, ymm12, ymm13", "vfmadd231ps ymm7, ymm12, ymm13",
            "vfmadd231ps ymm8, ymm12, ymm13", "vfmadd231ps ymm9, ymm12, ymm13",
            "vfmadd231ps ymm10, ymm12, ymm13", "vfmadd231ps ymm11, ymm12, ymm13",
            ".endr",
            "dec {n}",
            "jnz 2b",
            "vzeroupper",
            n = inout(reg) iters => _,
            out("ymm0") _, out("ymm1") _, out("ymm2") _, out("ymm3") _, out("ymm4") _,
            out("ymm5") _, out("ymm6") _, out("ymm7") _, out("ymm8") _, out("ymm9") _,
            out("ymm10") _, out("ymm11") _, out("ymm12") _, out("ymm13") _,
            options(nomem, nostack),
        );
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
fn fma_avx512(iters: u64) {
    // SAFETY: as `fma_avx2`, on zmm registers.
    unsafe {
        std::arch::asm!(
            "vpxord zmm0, zmm0, zmm0", "vpxord zmm1, zmm1, zmm1", "vpxord zmm2, zmm2, zmm2",
            "vpxord zmm3, zmm3, zmm3", "vpxord zmm4, zmm4, zmm4", "vpxord zmm5, zmm5, zmm5",
            "vpxord zmm6, zmm6, zmm6", "vpxord zmm7, zmm7, zmm7", "vpxord zmm8, zmm8, zmm8",
            "vpxord zmm9, zmm9, zmm9", "vpxord zmm10, zmm10, zmm10", "vpxord zmm11, zmm11, zmm11",
            "vpxord zmm12, zmm12, zmm12", "vpxord zmm13, zmm13, zmm13", "vpxord zmm14, zmm14, zmm14",
            "vpxord zmm15, zmm15, zmm15", "vpxord zmm16, zmm16, zmm16", "vpxord zmm17, zmm17, zmm17",
            "vpxord zmm18, zmm18, zmm18", "vpxord zmm19, zmm19, zmm19", "vpxord zmm20, zmm20, zmm20",
            "vpxord zmm21, zmm21, zmm21", "vpxord zmm22, zmm22, zmm22", "vpxord zmm23, zmm23, zmm23",
            "vpxord zmm30, zmm30, zmm30", "vpxord zmm31, zmm31, zmm31",
            "2:",
            ".rept 4",
            "vfmadd231ps zmm0, zmm30, zmm31", "vfmadd231ps zmm1, zmm30, zmm31",
            "vfmadd231ps zmm2, zmm30, zmm31", "vfmadd231ps zmm3, zmm30, zmm31",
            "vfmadd231ps zmm4, zmm30, zmm31", "vfmadd231ps zmm5, zmm30, zmm31",
            "vfmadd231ps zmm6, zmm30, zmm31", "vfmadd231ps zmm7, zmm30, zmm31",
            "vfmadd231ps zmm8, zmm30, zmm31", "vfmadd231ps zmm9, zmm30, zmm31",
            "vfmadd231ps zmm10, zmm30, zmm31", "vfmadd231ps zmm11, zmm30, zmm31",
            "vfmadd231ps zmm12, zmm30, zmm31", "vfmadd231ps zmm13, zmm30, zmm31",
            "vfmadd231ps zmm14, zmm30, zmm31", "vfmadd231ps zmm15, zmm30, zmm31",
            "vfmadd231ps zmm16, zmm30, zmm31", "vfmadd231ps zmm17, zmm30, zmm31",
            "vfmadd231ps zmm18, zmm30, zmm31", "vfmadd231ps zmm19, zmm30, zmm31",
            "vfmadd231ps zmm20, zmm30, zmm31", "vfmadd231ps zmm21, zmm30, zmm31",
            "vfmadd231ps zmm22, zmm30, zmm31", "vfmadd231ps zmm23, zmm30, zmm31",
            ".endr",
            "dec {n}",
            "jnz 2b",
            "vzeroupper",
            n = inout(reg) iters => _,
            out("zmm0") _, out("zmm1") _, out("zmm2") _, out("zmm3") _, out("zmm4") _,
            out("zmm5") _, out("zmm6") _, out("zmm7") _, out("zmm8") _, out("zmm9") _,
            out("zmm10") _, out("zmm11") _, out("zmm12") _, out("zmm13") _, out("zmm14") _,
            out("zmm15") _, out("zmm16") _, out("zmm17") _, out("zmm18") _, out("zmm19") _,
            out("zmm20") _, out("zmm21") _, out("zmm22") _, out("zmm23") _, out("zmm30") _,
            out("zmm31") _,
            options(nomem, nostack),
        );
    }
}

/// The machine and the path's peak.
pub struct Machine {
    pub path: Path,
    /// Measured core clock, Hz (add chain), and its cross-check (multiply chain).
    pub clock: f64,
    pub clock_imul: f64,
    /// Vector FMAs per cycle measured on the path's registers (AVX2's for the portable path).
    pub fma_per_cycle: f64,
    /// FMA units the measured rate rounds to.
    pub units: u32,
    /// Single-precision peak of the path, FLOP/s.
    pub peak_f32: f64,
}

impl Machine {
    /// Measures the clock and the FMA units (≈ 0.5 s).
    pub fn measure() -> Machine {
        let path = simd::path();
        #[cfg(target_arch = "x86_64")]
        let (clock, clock_imul, fma_per_cycle) = {
            let clock = 64.0 * rate(add_chain);
            let clock_imul = 3.0 * 64.0 * rate(imul_chain);
            let fmas = match path {
                // SAFETY: the path is taken only where the CPU has these features.
                Path::Avx512 => 96.0 * rate(|n| unsafe { fma_avx512(n) }),
                // SAFETY: the path is taken only where the CPU has AVX2 and FMA.
                Path::Avx2Fma => 96.0 * rate(|n| unsafe { fma_avx2(n) }),
                Path::Portable if Path::Avx2Fma.supported() => {
                    // SAFETY: checked just above.
                    96.0 * rate(|n| unsafe { fma_avx2(n) })
                }
                Path::Portable => 2.0 * clock,
            };
            (clock, clock_imul, fmas / clock)
        };
        #[cfg(not(target_arch = "x86_64"))]
        let (clock, clock_imul, fma_per_cycle) = (f64::NAN, f64::NAN, f64::NAN);
        let units = (fma_per_cycle.round() as u32).clamp(1, 2);
        let peak_f32 = f64::from(units) * path.f32_lanes() as f64 * 2.0 * clock;
        Machine {
            path,
            clock,
            clock_imul,
            fma_per_cycle,
            units,
            peak_f32,
        }
    }

    /// The header every benchmark prints.
    pub fn print(&self) {
        println!(
            "CPU: {}",
            simd::cpu_model().unwrap_or_else(|| "unknown".into())
        );
        println!("features: {}", simd::features().join(" "));
        println!("kernel path: {}", simd::describe());
        println!(
            "clock {:.2} GHz (measured: a dependent register-add chain over thread CPU time; a 3-cycle imul chain gives {:.2}); {:.2} vector FMA/cycle measured → {} FMA unit(s)",
            self.clock / 1e9,
            self.clock_imul / 1e9,
            self.fma_per_cycle,
            self.units
        );
        println!(
            "peak of the {} path: {} units × {} f32 lanes × 2 FLOP × {:.2} GHz = {:.1} GFLOP/s f32 ({:.1} f64){}",
            self.path.name(),
            self.units,
            self.path.f32_lanes(),
            self.clock / 1e9,
            self.peak_f32 / 1e9,
            self.peak_f32 / 2e9,
            if self.path.fused() {
                ""
            } else {
                " (no FMA on this path: mul + add counted as if fused)"
            }
        );
        if let Ok(l) = std::fs::read_to_string("/proc/loadavg") {
            println!(
                "load average at start: {}",
                l.split_whitespace().take(3).collect::<Vec<_>>().join(" ")
            );
        }
    }

    /// `gflops` as a percentage of the path's f32 peak.
    pub fn pct_f32(&self, gflops: f64) -> f64 {
        100.0 * gflops * 1e9 / self.peak_f32
    }

    /// `gflops` as a percentage of the path's f64 peak.
    pub fn pct_f64(&self, gflops: f64) -> f64 {
        200.0 * gflops * 1e9 / self.peak_f32
    }
}
