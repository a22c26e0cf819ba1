//! Runtime ISA dispatch: which instruction set the lockstep loop runs with ([`Isa`]), what this
//! CPU has, and [`on_isa`], which compiles a group's loop once per lane type and calls the best
//! one the CPU supports.
//!
//! On x86-64 the loop is compiled for the three lane types of `crate::model::lane::simd_x86`
//! (AVX-512, AVX2, baseline SSE2) and the best the CPU supports is chosen at run time: one
//! binary, no `-C target-cpu=native`; elsewhere it uses the portable array type `Wide`. The
//! lanes compute exactly the scalar operations, so every ISA gives the same bits.

/// Runs `$body`, an expression of type `$ret` in the lane type `$L` and the arguments
/// `$arg` (of types `$t`, which may borrow for `$lt`), compiled for the lane type of `$isa` (the
/// best this CPU has of it): on x86-64 in a function compiled with that ISA's features (AVX-512,
/// AVX2) or the baseline (SSE2), elsewhere with `Wide`.
macro_rules! on_isa {
    ($isa:expr, <$lt:lifetime>($($arg:ident: $t:ty),*) -> $ret:ty, $L:ident => $body:expr) => {{
        /// # Safety
        /// The CPU must have AVX-512F, AVX2 and AVX (`has_avx512`).
        #[cfg(target_arch = "x86_64")]
        #[target_feature(enable = "avx512f,avx2,avx")]
        unsafe fn avx512<$lt>($($arg: $t),*) -> $ret {
            type $L = $crate::model::lane::simd_x86::Avx512;
            $body
        }
        /// # Safety
        /// The CPU must have AVX2 and AVX (`has_avx2`).
        #[cfg(target_arch = "x86_64")]
        #[target_feature(enable = "avx2,avx")]
        unsafe fn avx2<$lt>($($arg: $t),*) -> $ret {
            type $L = $crate::model::lane::simd_x86::Avx2;
            $body
        }
        fn portable<$lt>($($arg: $t),*) -> $ret {
            #[cfg(target_arch = "x86_64")]
            type $L = $crate::model::lane::simd_x86::Sse2;
            #[cfg(not(target_arch = "x86_64"))]
            type $L = $crate::model::Wide<{ $crate::kernel::pack::LANES }>;
            $body
        }
        match $isa {
            // SAFETY: every feature the entry point is compiled with is present: checked here.
            #[cfg(target_arch = "x86_64")]
            $crate::kernel::dispatch::Isa::Avx512 if $crate::kernel::dispatch::has_avx512() => unsafe {
                avx512($($arg),*)
            },
            // SAFETY: as above.
            #[cfg(target_arch = "x86_64")]
            $crate::kernel::dispatch::Isa::Avx2 if $crate::kernel::dispatch::has_avx2() => unsafe { avx2($($arg),*) },
            _ => portable($($arg),*),
        }
    }};
}
pub(crate) use on_isa;

/// The instruction set the lockstep loop runs with.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Isa {
    Avx512,
    Avx2,
    Portable,
}

impl Isa {
    /// The best this CPU supports: every feature the ISA's entry point is compiled with.
    pub fn detect() -> Isa {
        #[cfg(target_arch = "x86_64")]
        {
            if has_avx512() {
                return Isa::Avx512;
            }
            if has_avx2() {
                return Isa::Avx2;
            }
        }
        Isa::Portable
    }
    pub fn as_str(self) -> &'static str {
        match self {
            Isa::Avx512 => "avx512",
            Isa::Avx2 => "avx2",
            Isa::Portable => "portable",
        }
    }
}

/// The features the AVX-512 entry points of [`on_isa`] are compiled with.
#[cfg(target_arch = "x86_64")]
pub(crate) fn has_avx512() -> bool {
    std::is_x86_feature_detected!("avx512f") && has_avx2()
}

/// The features the AVX2 entry points of [`on_isa`] are compiled with.
#[cfg(target_arch = "x86_64")]
pub(crate) fn has_avx2() -> bool {
    std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("avx")
}
