//! Sampled designs for sweeps: Latin hypercube and Sobol points over continuous scenario
//! keys, reproducible to the bit from a seed. A design is turned into an explicit points
//! list, so shards, resume, fingerprints and merge treat it as any other.
//!
//! ```toml
//! [design]
//! sampler = "latin_hypercube"          # or "sobol"
//! count = 1000
//! seed = 7
//! [design.ranges]                      # [low, high] of each key
//! "battery.capacity_ah" = [40.0, 100.0]
//! "supercap.capacitance_f" = [250.0, 1000.0]
//! ```
//!
//! The random numbers come from SplitMix64 (Steele, Lea, Flood, "Fast splittable
//! pseudorandom number generators", OOPSLA 2014), written here in five lines so that a
//! design never changes with a dependency's version: a crate's generator may change its
//! stream between releases. The Sobol points come from the `sobol` crate (Joe and Kuo's
//! D6 direction numbers, up to 1000 dimensions), randomised by a digital shift per
//! dimension drawn from the seed.

use crate::error::{Error, Result};
use serde::Deserialize;

/// Most keys a design may sample.
pub const MAX_KEYS: usize = 1000;

/// Most values (points × keys) a design may make: each becomes a point's parameter, about
/// 100 bytes held while the sweep runs.
pub const MAX_VALUES: usize = 4_000_000;

/// `[design]` of a sweep file.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Design {
    /// Which sampler.
    pub sampler: Sampler,
    /// Number of points.
    pub count: usize,
    /// Seed of the random numbers (the permutations and offsets of the Latin hypercube, the
    /// digital shift of the Sobol points).
    pub seed: u64,
    /// `[low, high]` per scenario key, in the order written.
    pub ranges: toml::Table,
}

/// The samplers.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum Sampler {
    /// Each key's range cut into `count` equal strata, one point in each, at a uniform
    /// offset inside it, the strata permuted independently per key.
    LatinHypercube,
    /// A Sobol low-discrepancy sequence, digitally shifted by the seed.
    Sobol,
}

/// SplitMix64: the generator of every random number of a design.
#[derive(Clone, Copy, Debug)]
pub struct SplitMix64(u64);

impl SplitMix64 {
    /// The generator seeded with `seed`.
    pub fn new(seed: u64) -> Self {
        SplitMix64(seed)
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// A uniform number in [0, 1) from the top 53 bits.
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// A uniform integer in `0..n` (n ≥ 1), by Lemire's multiply-shift with rejection.
    pub fn below(&mut self, n: u64) -> u64 {
        let threshold = n.wrapping_neg() % n;
        loop {
            let m = u128::from(self.next_u64()) * u128::from(n);
            if (m as u64) >= threshold {
                return (m >> 64) as u64;
            }
        }
    }
}

fn bad(label: &str, problem: String) -> Error {
    Error::Scenario {
        path: label.to_string(),
        problem,
    }
}

impl Design {
    /// The keys and their `[low, high]`, checked.
    fn checked_ranges(&self, label: &str) -> Result<Vec<(String, f64, f64)>> {
        if self.ranges.is_empty() {
            return Err(bad(label, "[design.ranges] is empty: give at least one key, e.g. \"battery.capacity_ah\" = [40.0, 100.0]".into()));
        }
        if self.ranges.len() > MAX_KEYS {
            return Err(bad(
                label,
                format!(
                    "[design.ranges] has {} keys, at most {MAX_KEYS}",
                    self.ranges.len()
                ),
            ));
        }
        self.ranges
            .iter()
            .map(|(k, v)| {
                let pair = v.as_array().and_then(|a| match a.as_slice() {
                    [lo, hi] => Some((number(lo)?, number(hi)?)),
                    _ => None,
                });
                match pair {
                    Some((lo, hi)) if lo.is_finite() && hi.is_finite() && lo < hi => {
                        Ok((k.clone(), lo, hi))
                    }
                    _ => Err(bad(
                        label,
                        format!(
                            "design.ranges.\"{k}\" = {}: must be [low, high], two finite numbers with low < high",
                            crate::bounded::clip(&v.to_string())
                        ),
                    )),
                }
            })
            .collect()
    }

    /// The design's keys (in the order of `ranges`) and its points' values, point-major
    /// (one value per key a point), or an error naming the setting.
    pub fn values(&self, label: &str, max_points: usize) -> Result<(Vec<String>, Vec<f64>)> {
        if self.count == 0 || self.count > max_points {
            return Err(bad(
                label,
                format!(
                    "design.count = {}: must be between 1 and {max_points}",
                    self.count
                ),
            ));
        }
        let ranges = self.checked_ranges(label)?;
        if self.count.saturating_mul(ranges.len()) > MAX_VALUES {
            return Err(bad(
                label,
                format!(
                    "design.count = {} × {} keys = {} values, at most {MAX_VALUES}: fewer points or keys, or split the design into sweeps",
                    self.count,
                    ranges.len(),
                    self.count.saturating_mul(ranges.len())
                ),
            ));
        }
        let mut unit = match self.sampler {
            Sampler::LatinHypercube => latin_hypercube(self.count, ranges.len(), self.seed),
            Sampler::Sobol => sobol(self.count, ranges.len(), self.seed)
                .map_err(|m| bad(label, format!("design: {m}")))?,
        };
        for point in unit.chunks_mut(ranges.len()) {
            for ((_, lo, hi), x) in ranges.iter().zip(point) {
                *x = lo + (hi - lo) * *x;
            }
        }
        Ok((ranges.into_iter().map(|(k, _, _)| k).collect(), unit))
    }
}

fn number(v: &toml::Value) -> Option<f64> {
    v.as_float().or_else(|| v.as_integer().map(|i| i as f64))
}

/// `n` points of a Latin hypercube in `[0, 1)^d`, point-major (`d` values a point): per
/// dimension in turn, a Fisher–Yates shuffle of the strata `0..n`, then one offset per
/// point, `x = (stratum + offset)/n`. Every dimension has exactly one point in each
/// stratum.
pub fn latin_hypercube(n: usize, d: usize, seed: u64) -> Vec<f64> {
    let mut rng = SplitMix64::new(seed);
    let mut out = vec![0.0; n * d];
    let mut strata: Vec<usize> = Vec::with_capacity(n);
    for j in 0..d {
        strata.clear();
        strata.extend(0..n);
        for i in (1..n).rev() {
            let k = rng.below(i as u64 + 1) as usize;
            strata.swap(i, k);
        }
        for (i, &s) in strata.iter().enumerate() {
            out[i * d + j] = (s as f64 + rng.next_f64()) / n as f64;
        }
    }
    out
}

/// `n` Sobol points in `[0, 1)^d`, point-major, each dimension XOR-shifted by 64 random
/// bits from `seed` (a digital shift keeps the sequence's stratification). Sobol's own first
/// point, the origin, is the shift itself.
pub fn sobol(n: usize, d: usize, seed: u64) -> std::result::Result<Vec<f64>, String> {
    let params = sobol::params::JoeKuoD6::standard();
    if d == 0 || d >= params.max_dims {
        return Err(format!(
            "Sobol points need 1 to {} keys, got {d}",
            params.max_dims - 1
        ));
    }
    let mut rng = SplitMix64::new(seed);
    let shift: Vec<u64> = (0..d).map(|_| rng.next_u64()).collect();
    let seq = sobol::Sobol::<u64>::new(d, &params);
    let mut out = Vec::with_capacity(n * d);
    for p in seq.take(n) {
        for (x, s) in p.iter().zip(&shift) {
            out.push(((x ^ s) >> 11) as f64 * (1.0 / (1u64 << 53) as f64));
        }
    }
    if out.len() != n * d {
        return Err(format!("the Sobol sequence gives fewer than {n} points"));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splitmix64_gives_its_published_stream() {
        // Seed 0: the first output is the widely quoted 0xe220a8397b1dcdaf; the next two
        // from an independent implementation of the same three lines.
        let mut r = SplitMix64::new(0);
        for w in [
            0xe220_a839_7b1d_cdafu64,
            0x6e78_9e6a_a1b9_65f4,
            0x06c4_5d18_8009_454f,
        ] {
            assert_eq!(r.next_u64(), w);
        }
    }

    #[test]
    fn a_latin_hypercube_has_one_point_in_every_stratum_of_every_key() {
        let (n, d) = (97, 3);
        let x = latin_hypercube(n, d, 42);
        for j in 0..d {
            let mut hit = vec![false; n];
            for i in 0..n {
                let v = x[i * d + j];
                assert!((0.0..1.0).contains(&v));
                let s = (v * n as f64) as usize;
                assert!(!hit[s], "stratum {s} of key {j} twice");
                hit[s] = true;
            }
        }
        assert_eq!(x, latin_hypercube(n, d, 42), "the same seed, the same bits");
        assert_ne!(x, latin_hypercube(n, d, 43));
    }

    #[test]
    fn a_design_too_large_is_refused_before_it_is_made() {
        let mut ranges = toml::Table::new();
        for k in 0..5 {
            ranges.insert(
                format!("k{k}"),
                toml::Value::Array(vec![0.0.into(), 1.0.into()]),
            );
        }
        let d = Design {
            sampler: Sampler::Sobol,
            count: 1_000_000,
            seed: 0,
            ranges,
        };
        let e = d.values("big.toml", 1_000_000).unwrap_err().to_string();
        assert!(e.contains("5000000 values"), "{e}");
        assert!(Design {
            count: 0,
            ..d.clone()
        }
        .values("t", 10)
        .is_err());
    }

    #[test]
    fn shifted_sobol_points_stay_stratified() {
        // The first 2^k points of a (digitally shifted) Sobol sequence put one point in each
        // of the 2^k equal intervals of every single dimension.
        let (n, d) = (64, 4);
        let x = sobol(n, d, 9).unwrap();
        for j in 0..d {
            let mut hit = vec![false; n];
            for i in 0..n {
                let s = (x[i * d + j] * n as f64) as usize;
                assert!(!hit[s], "interval {s} of dimension {j} twice");
                hit[s] = true;
            }
        }
        assert_eq!(x, sobol(n, d, 9).unwrap());
        assert_ne!(x, sobol(n, d, 10).unwrap());
    }
}
