//! Runtime CPU-feature dispatch: one body compiled for AVX-512, AVX2+FMA and baseline x86-64.
//!
//! The workspace is built for baseline x86-64 (SSE2), so hot loops (the GMM's E-step, the DP's
//! min-plus step) are written once as `#[inline(always)]` bodies and compiled again inside
//! functions with wider vector units enabled, picked at run time ([`multiversion!`](crate::multiversion)).
#![warn(missing_docs)]

/// Which instruction set the multiversioned functions run with on this CPU.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Level {
    /// AVX-512 F, DQ and VL.
    Avx512,
    /// AVX2 and FMA.
    Avx2,
    /// The compile target's own features.
    Baseline,
}

/// The instruction set detected on this CPU.
#[inline]
pub fn level() -> Level {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx512f")
            && std::arch::is_x86_feature_detected!("avx512dq")
            && std::arch::is_x86_feature_detected!("avx512vl")
        {
            return Level::Avx512;
        }
        if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma") {
            return Level::Avx2;
        }
    }
    Level::Baseline
}

/// Defines `fn name(args) -> ret` (or with no return type) whose body is compiled three times (AVX-512, AVX2+FMA,
/// baseline) and dispatched on [`level`]. Helpers it calls must be `#[inline(always)]`.
#[macro_export]
macro_rules! multiversion {
    ($(#[$meta:meta])* $vis:vis fn $name:ident($($arg:ident : $ty:ty),* $(,)?) $(-> $ret:ty)? $body:block) => {
        $(#[$meta])*
        $vis fn $name($($arg: $ty),*) $(-> $ret)? {
            #[inline(always)]
            fn inner($($arg: $ty),*) $(-> $ret)? $body
            #[cfg(target_arch = "x86_64")]
            {
                #[target_feature(enable = "avx512f,avx512dq,avx512vl,avx2,fma")]
                unsafe fn avx512($($arg: $ty),*) $(-> $ret)? {
                    inner($($arg),*)
                }
                #[target_feature(enable = "avx2,fma")]
                unsafe fn avx2($($arg: $ty),*) $(-> $ret)? {
                    inner($($arg),*)
                }
                match $crate::level() {
                    // SAFETY: `level` detected these features on this CPU.
                    $crate::Level::Avx512 => return unsafe { avx512($($arg),*) },
                    $crate::Level::Avx2 => return unsafe { avx2($($arg),*) },
                    $crate::Level::Baseline => {}
                }
            }
            inner($($arg),*)
        }
    };
}
