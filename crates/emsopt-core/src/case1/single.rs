//! Case study 1, the single-storage structure (spec (13)): every load on the battery bus,
//! `I_bat = I_aux + I_eSC − I_alt`.
//!
//! [`Single::point`] prepares one step at the measured SOC; the plant at that step
//! ([`SingleNet`]: flows of a control or the limit it breaks, the admissible interval) is
//! [`crate::case1`]'s (the controller crate's), so the library and the controller in the
//! car evaluate the same code.

use crate::battery::Battery;
use crate::case1::SingleNet;
use crate::drive::Drive;
use crate::kernel::TorqueFactors;
use emsopt_controller::step::torque_factor;

/// The single-storage plant over a drive, optionally with the search's torque factors
/// (from a [`TorqueFactorCache`] or computed as it goes).
#[derive(Clone, Copy, Debug)]
pub struct Single<'a> {
    /// The drive.
    pub drive: &'a Drive,
    /// The battery.
    pub battery: &'a Battery,
    factors: FactorSource<'a>,
}

#[derive(Clone, Copy, Debug)]
enum FactorSource<'a> {
    Map,
    Cache(&'a TorqueFactorCache),
    Computed(usize),
}

#[doc(hidden)]
/// What the step-wise search can know before the run: for every step and every candidate
/// `I_j` of an `n`-point grid over `[0, I_alt,max]`, the factor
/// `a_j = ρ·I_j / (η(ω_alt, I_j)·ω_alt)` that turns the bus voltage into engine torque,
/// `T_ice = T_ps + ρ·P_drag/ω_alt + a_j·U_bat`. It depends on the drive only, not on the
/// battery or the SOC, so one cache serves every pass of a shooting and every battery
/// size of a sweep on the same drive.
#[derive(Clone, Debug, PartialEq)]
pub struct TorqueFactorCache {
    points: usize,
    a: Vec<f64>,
}

#[doc(hidden)]
/// Largest search cache [`TorqueFactorCache::within_budget`] builds, bytes: beyond (a trip
/// of more than about 83 000 steps at 101 candidates, 23 h at 1 s), the torque factors are
/// computed as each search goes: the same bits, for more time per search.
pub const SEARCH_CACHE_BUDGET_BYTES: usize = 64 << 20;

impl TorqueFactorCache {
    #[doc(hidden)]
    /// The cache of a `points` search over `drive` when it fits
    /// [`SEARCH_CACHE_BUDGET_BYTES`], else `None` ([`Single::searching`] then computes the
    /// factors as it goes).
    pub fn within_budget(drive: &Drive, points: usize) -> Option<Self> {
        drive
            .len()
            .checked_mul(points.max(2) * std::mem::size_of::<f64>())
            .is_some_and(|b| b <= SEARCH_CACHE_BUDGET_BYTES)
            .then(|| TorqueFactorCache::new(drive, points))
    }

    /// Builds the cache of `points` candidates per step.
    pub fn new(drive: &Drive, points: usize) -> Self {
        let n = points.max(2);
        let mut c = TorqueFactorCache {
            points: n,
            a: vec![0.0; n * drive.len()],
        };
        c.refresh(drive);
        c
    }

    /// Candidates per step.
    pub fn points(&self) -> usize {
        self.points
    }

    /// Recomputes the cache for `drive` in place (same number of steps and candidates as
    /// when built), without allocating: for a drive whose steps changed.
    pub fn refresh(&mut self, drive: &Drive) {
        let n = self.points;
        for (k, out) in self.a.chunks_mut(n).enumerate().take(drive.len()) {
            let v = drive.view(k);
            let s = v.step;
            let set = crate::minimiser::Linspace::new(0.0, s.i_alt_max, n);
            for (j, a) in out.iter_mut().enumerate() {
                let i = set.get(j);
                *a = torque_factor(&v.eta, v.rho, s.omega_alt, i);
            }
        }
    }
}

impl<'a> Single<'a> {
    /// The plant without a search cache.
    pub fn new(drive: &'a Drive, battery: &'a Battery) -> Self {
        Single {
            drive,
            battery,
            factors: FactorSource::Map,
        }
    }

    #[doc(hidden)]
    /// The plant with the torque factors of a `points` search: from `cache` (built by
    /// [`TorqueFactorCache::within_budget`]), else computed as each search goes.
    pub fn searching(
        drive: &'a Drive,
        battery: &'a Battery,
        cache: Option<&'a TorqueFactorCache>,
        points: usize,
    ) -> Self {
        let plain = Single::new(drive, battery);
        match cache {
            Some(c) => plain.with_cache(c),
            None => plain.with_computed_factors(points),
        }
    }

    #[doc(hidden)]
    /// The same plant using `cache` (built for this drive) in the step-wise search.
    pub fn with_cache(self, cache: &'a TorqueFactorCache) -> Self {
        let fits = cache.a.len() == cache.points * self.drive.len();
        Single {
            factors: if fits {
                FactorSource::Cache(cache)
            } else {
                FactorSource::Map
            },
            ..self
        }
    }

    #[doc(hidden)]
    /// The same plant with the torque factors of a `points`-candidate search computed as
    /// it goes: the bits of [`Single::with_cache`] without the cache, for drives searched
    /// once per step (a measured drive).
    pub fn with_computed_factors(self, points: usize) -> Self {
        Single {
            factors: FactorSource::Computed(points.max(2)),
            ..self
        }
    }

    #[doc(hidden)]
    /// Whether the plant carries a search cache of `points` candidates.
    pub fn has_cache(&self, points: usize) -> bool {
        matches!(self.factors, FactorSource::Cache(c) if c.points == points.max(2))
    }

    #[doc(hidden)]
    /// Whether the plant gives the torque factors of a `points`-candidate search, from a
    /// cache or computed (the same bits either way).
    pub fn has_factors(&self, points: usize) -> bool {
        match self.factors {
            FactorSource::Cache(c) => c.points == points.max(2),
            FactorSource::Computed(n) => n == points.max(2),
            FactorSource::Map => false,
        }
    }

    /// Number of steps.
    pub fn len(&self) -> usize {
        self.drive.len()
    }

    /// True when there is no step.
    pub fn is_empty(&self) -> bool {
        self.drive.is_empty()
    }

    /// Step `k` at SOC `soc`, the battery unpolarised.
    #[inline]
    pub fn point(&self, k: usize, soc: f64) -> SingleNet<'a> {
        self.point_at(k, soc, [0.0; crate::battery::BRANCHES])
    }

    /// Step `k` from state `(soc, u_p)`: SOC (fraction) and the voltages across the battery's
    /// polarisation branches (V; ignored without polarisation).
    #[inline]
    pub fn point_at(
        &self,
        k: usize,
        soc: f64,
        u_p: crate::battery::PolarisationState,
    ) -> SingleNet<'a> {
        let p = SingleNet::new(
            k,
            self.drive.view(k),
            soc,
            self.drive.battery_at(self.battery, k, soc, u_p),
            self.battery.limits(),
        );
        match self.factors {
            FactorSource::Map => p,
            FactorSource::Cache(c) => p.with_factors(TorqueFactors::cached(
                &c.a[k * c.points..(k + 1) * c.points],
            )),
            FactorSource::Computed(n) => p.with_factors(TorqueFactors::computed(n)),
        }
    }

    /// What a strategy may choose from at step `k` on `p` (its net at the step's state)
    /// where the engine may stop ([`crate::case1::stop_choice`]), a crank at the next step
    /// checked on this step's loads from the state staying off leaves: what the simulation
    /// offers the controller and what DP1 weighs.
    pub fn stop_choice(
        &self,
        k: usize,
        p: &SingleNet<'a>,
        ss: &crate::drive::StartStop,
        st: emsopt_controller::start_stop::Standstill,
        stopped: bool,
    ) -> emsopt_controller::start_stop::StopChoice<crate::case1::SingleFlows> {
        let crank = p.evaluate_off(ss, true).ok();
        crate::case1::stop_choice(
            p,
            ss,
            st,
            stopped,
            |f| self.point_at(k, f.soc_next, f.u_p_next),
            crank,
        )
    }
}
