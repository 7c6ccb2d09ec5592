//! Which vector instructions the simulator's per-step kernels use.
//!
//! The kernels are plain Rust loops over fixed-size columns; the compiler
//! vectorises them for whatever instruction set the function is compiled
//! for. The default build targets baseline x86-64 (SSE2, two doubles per
//! instruction), so the simulator also carries copies of its step compiled
//! for AVX2 (four) and AVX-512 (eight) and picks one at run time
//! ([`Kernel::best`]); nothing needs `-C target-cpu=native`.
//!
//! Every kernel computes the same sums in the same order: no fused
//! multiply-add is enabled and the compiler does not reassociate floating
//! point, so a wider kernel gives bit-for-bit the same accelerations as the
//! portable one (tested), only sooner.
//!
//! Wider is not always sooner: on AMD's Zen 4, which splits a 512-bit
//! operation into two 256-bit halves, the AVX2 copy steps 1.2-1.6x faster
//! than the AVX-512 one (`cargo bench --bench vehicle`). So a new
//! [`Simulator`](crate::Simulator) takes [`Kernel::fastest`], which times
//! each kernel on a short run once per process; since they all give the
//! same bits, which one wins changes only the speed.

use std::sync::OnceLock;
use std::time::Duration;

/// The instruction set of the simulator's per-step kernels.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Kernel {
    /// Whatever the crate was compiled for (SSE2 on default x86-64).
    Portable,
    /// 256-bit AVX2 vectors (x86-64 only).
    Avx2,
    /// 512-bit AVX-512F vectors (x86-64 only).
    Avx512,
}

impl Kernel {
    /// Every kernel, narrowest first.
    pub const ALL: [Kernel; 3] = [Kernel::Portable, Kernel::Avx2, Kernel::Avx512];

    /// The widest kernel this processor runs.
    pub fn best() -> Self {
        Self::ALL
            .into_iter()
            .rev()
            .find(|k| k.is_available())
            .unwrap_or(Kernel::Portable)
    }

    /// The kernel that steps fastest on this processor: each available one
    /// times the thesis vehicle with bilinear dampers over a short white
    /// track, as a whole run of the sensor boxes
    /// ([`Simulator::run_bogies`](crate::Simulator::run_bogies), what
    /// scenarios simulate; 500 steps, the best of five rounds, the kernels
    /// taking turns),
    /// once per process; later calls return the same kernel. About 5 ms.
    ///
    /// ```
    /// use railfdi_vehicle::Kernel;
    /// let k = Kernel::fastest();
    /// assert!(k.is_available());
    /// assert_eq!(k, Kernel::fastest());
    /// ```
    pub fn fastest() -> Self {
        static FASTEST: OnceLock<Kernel> = OnceLock::new();
        *FASTEST.get_or_init(|| {
            let available: Vec<Kernel> =
                Self::ALL.into_iter().filter(|k| k.is_available()).collect();
            if available.len() == 1 {
                return available[0];
            }
            crate::simulate::time_kernels(&available, 500, 5)
                .and_then(|times| {
                    times
                        .into_iter()
                        .min_by_key(|&(_, t): &(Kernel, Duration)| t)
                        .map(|(k, _)| k)
                })
                .unwrap_or_else(Self::best)
        })
    }

    /// Whether this processor runs the kernel.
    pub fn is_available(self) -> bool {
        match self {
            Kernel::Portable => true,
            #[cfg(target_arch = "x86_64")]
            Kernel::Avx2 => std::arch::is_x86_feature_detected!("avx2"),
            #[cfg(target_arch = "x86_64")]
            Kernel::Avx512 => std::arch::is_x86_feature_detected!("avx512f"),
            #[cfg(not(target_arch = "x86_64"))]
            Kernel::Avx2 | Kernel::Avx512 => false,
        }
    }

    /// Lower-case name, as in benchmark ids.
    pub fn name(self) -> &'static str {
        match self {
            Kernel::Portable => "portable",
            Kernel::Avx2 => "avx2",
            Kernel::Avx512 => "avx512",
        }
    }
}

impl std::fmt::Display for Kernel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_fastest_kernel_is_available_and_stays_the_same() {
        let k = Kernel::fastest();
        assert!(k.is_available());
        assert_eq!(k, Kernel::fastest());
        let available: Vec<Kernel> = Kernel::ALL
            .into_iter()
            .filter(|k| k.is_available())
            .collect();
        let times = crate::simulate::time_kernels(&available, 50, 2).expect("the thesis vehicle");
        assert_eq!(times.iter().map(|(k, _)| *k).collect::<Vec<_>>(), available);
        assert!(times.iter().all(|(_, t)| *t > Duration::ZERO));
    }

    #[test]
    fn the_best_kernel_is_available_and_portable_always_is() {
        assert!(Kernel::Portable.is_available());
        assert!(Kernel::best().is_available());
        for k in Kernel::ALL {
            if k.is_available() {
                assert!(
                    Kernel::ALL.iter().position(|&b| b == Kernel::best())
                        >= Kernel::ALL.iter().position(|&x| x == k)
                );
            }
        }
    }
}
