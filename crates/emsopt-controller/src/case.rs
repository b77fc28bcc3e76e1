//! The two case studies: which electric structure the energy management drives. The
//! spec's words name them: single storage (13) and dual storage (14)(15); every type of a
//! case says which (`SingleNet`, `DualFlows`, …), and its module is `case1` or `case2`.

/// A case study of the paper: the power net's storage structure.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Case {
    /// Case study 1, single storage: the battery alone buffers the alternator and the loads; one control,
    /// the alternator current.
    Single,
    /// Case study 2, dual storage: the battery plus a supercapacitor behind a one-way DC/DC converter that
    /// feeds the eSC; two controls, the alternator and the DC/DC currents.
    Dual,
}

impl Case {
    /// Both cases, in the paper's order.
    pub const ALL: [Case; 2] = [Case::Single, Case::Dual];

    /// The paper's number of the case study (1 or 2), as the outputs and the C ABI give it.
    pub const fn number(self) -> u8 {
        match self {
            Case::Single => 1,
            Case::Dual => 2,
        }
    }

    /// The case study numbered `n` (1 or 2), `None` for any other number.
    pub const fn from_number(n: i64) -> Option<Case> {
        match n {
            1 => Some(Case::Single),
            2 => Some(Case::Dual),
            _ => None,
        }
    }

    /// Whether the net has the supercapacitor and the DC/DC converter.
    pub const fn has_supercap(self) -> bool {
        matches!(self, Case::Dual)
    }
}

impl core::fmt::Display for Case {
    /// `case study 1` or `case study 2`.
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(f, "case study {}", self.number())
    }
}

/// As the number 1 or 2, as in the outputs' `case` field.
#[cfg(feature = "serde")]
impl serde::Serialize for Case {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_u8(self.number())
    }
}

#[cfg(feature = "serde")]
impl<'de> serde::Deserialize<'de> for Case {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let n = i64::deserialize(d)?;
        Case::from_number(n).ok_or_else(|| {
            serde::de::Error::invalid_value(
                serde::de::Unexpected::Signed(n),
                &"1 (battery only) or 2 (battery and supercapacitor)",
            )
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_round_trip_and_others_are_refused() {
        for c in Case::ALL {
            assert_eq!(Case::from_number(c.number().into()), Some(c));
        }
        for n in [0, 3, -1, 12] {
            assert_eq!(Case::from_number(n), None);
        }
        assert!(Case::Dual.has_supercap() && !Case::Single.has_supercap());
    }
}
