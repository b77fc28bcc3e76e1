//! Which build of the hot loops runs: on x86-64 the DP sweeps and the closed-loop
//! simulations are compiled twice, for the baseline (SSE2) and for AVX2, and the AVX2 build
//! runs where the processor has it (detected once, at run time).
//!
//! Both builds give the same bits: Rust's floating-point operations are IEEE 754's,
//! correctly rounded in any encoding or vector width, and never contracted into fused
//! multiply-adds or reassociated; only the instructions differ. A test runs every strategy
//! under each build and compares the results bit for bit.

use crate::case1::{SingleController, SingleDecision, SingleFlows, SingleNet};
use crate::case2::{DualController, DualDecision, DualFlows, DualNet};
use crate::flows::Infeasible;
use std::sync::atomic::{AtomicBool, Ordering};

static BASELINE_ONLY: AtomicBool = AtomicBool::new(false);

/// Whether the AVX2 build runs: the processor has AVX2 and [`set_baseline_only`] has not
/// turned it off.
#[inline]
pub fn avx2() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        !BASELINE_ONLY.load(Ordering::Relaxed) && std::is_x86_feature_detected!("avx2")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// Runs the baseline build only (`true`) or the best the processor has (`false`, the
/// default), from now on, in every thread: for comparing the two builds.
pub fn set_baseline_only(baseline: bool) {
    BASELINE_ONLY.store(baseline, Ordering::Relaxed);
}

/// Which build a user asks for (`EMSOPT_CPU` on the command line, `emsopt.set_cpu` in
/// Python): one parser and one message for both.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Choice {
    /// `"auto"`: the best this processor runs (the default).
    Auto,
    /// `"baseline"`: the SSE2 build of the hot loops only.
    Baseline,
}

impl Choice {
    /// Reads `"auto"` or `"baseline"`; anything else is an error that says what to give.
    pub fn parse(s: &str) -> Result<Choice, String> {
        match s {
            "auto" => Ok(Choice::Auto),
            "baseline" => Ok(Choice::Baseline),
            other => Err(format!(
                "{other:?}: use \"baseline\" (the SSE2 build of the hot loops only) or \"auto\" (the best this processor runs, the default)"
            )),
        }
    }

    /// Makes this the build that runs from now on, in every thread.
    pub fn apply(self) {
        set_baseline_only(self == Choice::Baseline);
    }
}

/// Defines `fn $name<generics>(args) -> R` calling `$body(args)` (an `#[inline(always)]`
/// function, so that all it inlines is built into each copy): the AVX2 copy where [`avx2`]
/// says so, else the baseline one. The generics go in brackets, `fn f['a, C: Trait](…)`.
macro_rules! multiversion {
    (
        $(#[$m:meta])*
        $vis:vis fn $name:ident[$($gen:tt)*]($($arg:ident: $ty:ty),* $(,)?) -> $ret:ty = $body:path;
    ) => {
        $(#[$m])*
        #[inline]
        $vis fn $name<$($gen)*>($($arg: $ty),*) -> $ret {
            #[cfg(target_arch = "x86_64")]
            {
                #[target_feature(enable = "avx2")]
                #[allow(unsafe_code, reason = "a #[target_feature] function is unsafe to call")]
                unsafe fn avx2<$($gen)*>($($arg: $ty),*) -> $ret {
                    $body($($arg),*)
                }
                if $crate::cpu::avx2() {
                    // SAFETY: `avx2()` has just checked that this processor runs AVX2.
                    #[allow(unsafe_code, reason = "the AVX2 build's entry, after the check")]
                    return unsafe { avx2($($arg),*) };
                }
            }
            $body($($arg),*)
        }
    };
}
pub(crate) use multiversion;

multiversion! {
    /// [`crate::case1::closed_loop_step`] in the build the processor runs best (this
    /// module's): the step with the controller's search inlined, built for AVX2 where it
    /// runs. What the simulations, the C ABI and the FMU step with.
    pub fn single_closed_loop_step[C: SingleController + ?Sized](
        ctrl: &mut C,
        p: &SingleNet,
    ) -> Result<(SingleDecision, SingleFlows), Infeasible> = crate::case1::closed_loop_step;
}

multiversion! {
    /// [`crate::case2::closed_loop_step`] in the build the processor runs best (this
    /// module's), as [`single_closed_loop_step`].
    pub fn dual_closed_loop_step[C: DualController + ?Sized](
        ctrl: &mut C,
        p: &DualNet,
    ) -> Result<(DualDecision, DualFlows), Infeasible> = crate::case2::closed_loop_step;
}
