//! The strategies emsopt runs, as a type: a method ([`Method`]) applied to a case study
//! ([`Case`]). Their step-wise deciders are [`crate::case1`]'s and [`crate::case2`]'s
//! (the controller crate's, re-exported); OPTI and DP are in each case's folder
//! ([`crate::case1::opti`], [`crate::case1::dp`], [`crate::case2::opti`], [`crate::case2::dp`]).

pub use emsopt_controller::case::Case;

/// How a strategy decides, whatever the case.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Method {
    /// The baseline: a rule without a model (BL1: the voltage regulator; BL2: its hysteresis
    /// rule for the supercapacitor).
    Baseline,
    /// The offline optimum of Pontryagin's principle, co-states by shooting (OPTI).
    Optimal,
    /// The causal λ-control: co-states estimated by PI loops on the states (RT).
    LambdaControl,
    /// Dynamic programming over the state grid, the global reference (DP).
    DynamicProgramming,
}

/// One of the eight strategies: BL1, OPTI1, RT1, DP1 (battery only), BL2, OPTI2, RT2, DP2
/// (battery and supercapacitor).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Strategy {
    /// How it decides.
    pub method: Method,
    /// On which net.
    pub case: Case,
}

impl Strategy {
    /// BL1.
    pub const BL1: Strategy = Strategy::new(Method::Baseline, Case::Single);
    /// OPTI1.
    pub const OPTI1: Strategy = Strategy::new(Method::Optimal, Case::Single);
    /// RT1.
    pub const RT1: Strategy = Strategy::new(Method::LambdaControl, Case::Single);
    /// DP1.
    pub const DP1: Strategy = Strategy::new(Method::DynamicProgramming, Case::Single);
    /// BL2.
    pub const BL2: Strategy = Strategy::new(Method::Baseline, Case::Dual);
    /// OPTI2.
    pub const OPTI2: Strategy = Strategy::new(Method::Optimal, Case::Dual);
    /// RT2.
    pub const RT2: Strategy = Strategy::new(Method::LambdaControl, Case::Dual);
    /// DP2.
    pub const DP2: Strategy = Strategy::new(Method::DynamicProgramming, Case::Dual);

    /// Every strategy, case 1's first.
    pub const ALL: [Strategy; 8] = [
        Strategy::BL1,
        Strategy::OPTI1,
        Strategy::RT1,
        Strategy::DP1,
        Strategy::BL2,
        Strategy::OPTI2,
        Strategy::RT2,
        Strategy::DP2,
    ];

    /// `method` on `case`.
    pub const fn new(method: Method, case: Case) -> Self {
        Strategy { method, case }
    }

    /// The paper's name: BL1, OPTI2, ….
    pub const fn name(self) -> &'static str {
        match (self.method, self.case) {
            (Method::Baseline, Case::Single) => "BL1",
            (Method::Optimal, Case::Single) => "OPTI1",
            (Method::LambdaControl, Case::Single) => "RT1",
            (Method::DynamicProgramming, Case::Single) => "DP1",
            (Method::Baseline, Case::Dual) => "BL2",
            (Method::Optimal, Case::Dual) => "OPTI2",
            (Method::LambdaControl, Case::Dual) => "RT2",
            (Method::DynamicProgramming, Case::Dual) => "DP2",
        }
    }

    /// The strategy named `name`, in any letter case (`rt1` is RT1).
    pub fn from_name(name: &str) -> Option<Strategy> {
        Strategy::ALL
            .into_iter()
            .find(|s| s.name().eq_ignore_ascii_case(name.trim()))
    }

    /// The names of all strategies, comma-separated, for error messages.
    pub fn known() -> String {
        Strategy::ALL.map(Strategy::name).join(", ")
    }
}

impl std::fmt::Display for Strategy {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// A name that is not a strategy's.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct UnknownStrategy(pub String);

impl std::fmt::Display for UnknownStrategy {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        // A strategy's name is a few letters: a long one is shown cut.
        let shown: String = self.0.chars().take(40).collect();
        let cut = if shown.len() < self.0.len() {
            "…"
        } else {
            ""
        };
        write!(
            f,
            "unknown strategy '{shown}{cut}'; known: {}",
            Strategy::known()
        )
    }
}

impl std::error::Error for UnknownStrategy {}

impl std::str::FromStr for Strategy {
    type Err = UnknownStrategy;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Strategy::from_name(s).ok_or_else(|| UnknownStrategy(s.to_string()))
    }
}

/// By its name, as in `strategies.run = ["BL1", "OPTI1"]`.
impl serde::Serialize for Strategy {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}

impl<'de> serde::Deserialize<'de> for Strategy {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let name = String::deserialize(d)?;
        name.parse().map_err(serde::de::Error::custom)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_unique_and_parse_back_in_any_letter_case() {
        for s in Strategy::ALL {
            assert_eq!(Strategy::from_name(s.name()), Some(s));
            assert_eq!(Strategy::from_name(&s.name().to_lowercase()), Some(s));
            assert!(s.name().ends_with(char::from(b'0' + s.case.number())));
        }
        let mut names = Strategy::ALL.map(Strategy::name).to_vec();
        names.sort();
        names.dedup();
        assert_eq!(names.len(), 8);
        let e = "RT3".parse::<Strategy>().unwrap_err().to_string();
        assert!(e.contains("'RT3'") && e.contains("OPTI2"), "{e}");
    }

    #[test]
    fn serde_uses_the_name_and_refuses_others() {
        #[derive(serde::Deserialize, serde::Serialize)]
        struct Run {
            run: Vec<Strategy>,
        }
        let r: Run = toml::from_str("run = [\"bl1\", \"DP2\"]").unwrap();
        assert_eq!(r.run, [Strategy::BL1, Strategy::DP2]);
        assert_eq!(
            toml::to_string(&r).unwrap().trim(),
            "run = [\"BL1\", \"DP2\"]"
        );
        let e = toml::from_str::<Run>("run = [\"XX\"]")
            .err()
            .unwrap()
            .to_string();
        assert!(e.contains("unknown strategy 'XX'"), "{e}");
    }
}
