//! The one SIMD dispatch of the numerical kernels (the DDPG agent's f32 matrix products and
//! activations, the Kriging likelihood's f64 Cholesky, solves and exponentials, the GP's
//! kernel rows and inverse).
//!
//! Each kernel exists in up to three builds: AVX-512, AVX2 + FMA, and the baseline target. The
//! build is chosen once per process, by CPU feature detection, or by the [`KERNEL_ENV`]
//! variable (`avx512`, `avx2`, `portable`) to run or time the path another machine takes; a
//! path the CPU lacks is never taken (the next one down is). The builds round differently in
//! the last bits (FMA rounds once, the builds group sums differently), but on one machine and
//! one path every call takes the same build, so results are reproducible there.

use std::sync::OnceLock;

/// Which build of the kernels runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Path {
    /// AVX-512F (16 f32 / 8 f64 lanes, fused multiply-adds).
    Avx512,
    /// AVX2 with FMA (8 f32 / 4 f64 lanes).
    Avx2Fma,
    /// The baseline target (SSE2 on x86-64), no fused multiply-adds.
    Portable,
}

/// This environment variable picks a path (`avx512`, `avx2`, `portable`) instead of the
/// fastest one the CPU has.
pub const KERNEL_ENV: &str = "SPOTLANG_KERNEL";

impl Path {
    /// The name [`KERNEL_ENV`] takes and the tools print.
    pub fn name(self) -> &'static str {
        match self {
            Path::Avx512 => "avx512",
            Path::Avx2Fma => "avx2",
            Path::Portable => "portable",
        }
    }

    /// The path a [`KERNEL_ENV`] value names, if any.
    pub fn from_name(s: &str) -> Option<Path> {
        match s.trim().to_ascii_lowercase().as_str() {
            "avx512" => Some(Path::Avx512),
            "avx2" => Some(Path::Avx2Fma),
            "portable" => Some(Path::Portable),
            _ => None,
        }
    }

    /// f32 lanes per vector register of this build (SSE2's 4 for the portable one).
    pub fn f32_lanes(self) -> usize {
        match self {
            Path::Avx512 => 16,
            Path::Avx2Fma => 8,
            Path::Portable => 4,
        }
    }

    /// Whether this build uses fused multiply-adds.
    pub fn fused(self) -> bool {
        self != Path::Portable
    }

    /// Whether this CPU can run this build.
    pub fn supported(self) -> bool {
        match self {
            #[cfg(target_arch = "x86_64")]
            Path::Avx512 => std::arch::is_x86_feature_detected!("avx512f"),
            #[cfg(target_arch = "x86_64")]
            Path::Avx2Fma => {
                std::arch::is_x86_feature_detected!("avx2")
                    && std::arch::is_x86_feature_detected!("fma")
            }
            Path::Portable => true,
            #[allow(unreachable_patterns)]
            _ => false,
        }
    }
}

/// The fastest path this CPU supports, or the one `asked` names if the CPU has it (else the
/// fastest supported below it).
pub fn choose(asked: Option<Path>) -> Path {
    let order = [Path::Avx512, Path::Avx2Fma, Path::Portable];
    let start = asked
        .and_then(|a| order.iter().position(|&p| p == a))
        .unwrap_or(0);
    order[start..]
        .iter()
        .copied()
        .find(|p| p.supported())
        .unwrap_or(Path::Portable)
}

/// The path in use (decided once per process).
#[inline]
pub fn path() -> Path {
    static P: OnceLock<Path> = OnceLock::new();
    *P.get_or_init(|| {
        choose(
            std::env::var(KERNEL_ENV)
                .ok()
                .as_deref()
                .and_then(Path::from_name),
        )
    })
}

/// The value of [`KERNEL_ENV`] when it is set but names no path (to warn about).
pub fn unknown_request() -> Option<String> {
    let v = std::env::var(KERNEL_ENV).ok()?;
    Path::from_name(&v).is_none().then_some(v)
}

/// The vector instruction-set features of this CPU that the kernels care about.
pub fn features() -> Vec<&'static str> {
    let mut out = Vec::new();
    #[cfg(target_arch = "x86_64")]
    {
        macro_rules! probe {
            ($($f:tt),*) => {$(
                if std::arch::is_x86_feature_detected!($f) {
                    out.push($f);
                }
            )*};
        }
        probe!("sse2", "avx", "avx2", "fma", "avx512f", "avx512vl");
    }
    out
}

/// The CPU's model name (Linux `/proc/cpuinfo`), if known.
pub fn cpu_model() -> Option<String> {
    let info = std::fs::read_to_string("/proc/cpuinfo").ok()?;
    info.lines()
        .find(|l| l.starts_with("model name"))
        .and_then(|l| l.split_once(':'))
        .map(|(_, v)| v.trim().to_string())
}

/// One line on the path: `avx2 (CPU: …; features: …)`, plus a note when [`KERNEL_ENV`]
/// chose it or asked for something the CPU lacks.
pub fn describe() -> String {
    let p = path();
    let best = choose(None);
    let mut s = format!(
        "{} (CPU: {}; features: {})",
        p.name(),
        cpu_model().unwrap_or_else(|| "unknown".into()),
        features().join(" ")
    );
    if let Some(v) = unknown_request() {
        s.push_str(&format!("; {KERNEL_ENV}={v:?} names no path, ignored"));
    } else if p != best {
        s.push_str(&format!(
            "; chosen by {KERNEL_ENV}, this CPU's fastest is {}",
            best.name()
        ));
    } else if let Ok(v) = std::env::var(KERNEL_ENV)
        && Path::from_name(&v) != Some(p)
    {
        s.push_str(&format!(
            "; {KERNEL_ENV}={v} is not supported here, the fastest supported below it is taken"
        ));
    }
    s
}

/// `spotlang --version`'s long text: the version and the kernel path.
pub fn long_version() -> &'static str {
    static S: OnceLock<String> = OnceLock::new();
    S.get_or_init(|| format!("{}\nkernel path: {}", env!("CARGO_PKG_VERSION"), describe()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_unknown_names_are_none() {
        for p in [Path::Avx512, Path::Avx2Fma, Path::Portable] {
            assert_eq!(Path::from_name(p.name()), Some(p));
        }
        assert_eq!(Path::from_name(" AVX2 "), Some(Path::Avx2Fma));
        assert_eq!(Path::from_name("sse9"), None);
    }

    #[test]
    fn a_chosen_path_is_always_supported_and_never_above_the_request() {
        assert!(choose(None).supported());
        assert_eq!(choose(Some(Path::Portable)), Path::Portable);
        let rank = |p: Path| {
            [Path::Avx512, Path::Avx2Fma, Path::Portable]
                .iter()
                .position(|&q| q == p)
        };
        for asked in [Path::Avx512, Path::Avx2Fma, Path::Portable] {
            let got = choose(Some(asked));
            assert!(got.supported());
            assert!(rank(got) >= rank(asked), "{asked:?} gave {got:?}");
        }
    }
}
