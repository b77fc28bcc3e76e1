//! BL1 as a strategy of a study: the baseline, no model (the controller crate's [`Bl1`] and
//! [`Bl1Voltage`]).

use crate::case1::simulate::simulate_single;
use crate::case1::{Bl1, Bl1Voltage};
use crate::strategy::Strategy;
use crate::study::{Context, Detail, Outcome, Run, Solve};

/// BL1 with its rule.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bl1Strategy {
    /// The bus voltage the regulator holds, V ([`Bl1Voltage`], the paper's BL1); `None`: the
    /// alternator supplies the loads as they come, the battery idle ([`Bl1`]).
    pub setpoint_v: Option<f64>,
}

impl Solve for Bl1Strategy {
    fn strategy(&self) -> Strategy {
        Strategy::BL1
    }

    fn run(&self, ctx: &Context<'_>) -> crate::Result<Outcome> {
        let (net, soc0) = (ctx.single(), ctx.model.start.soc_case1);
        let run = match self.setpoint_v {
            None => simulate_single(net, &mut Bl1, soc0, ctx.history)?,
            Some(setpoint_v) => {
                simulate_single(net, &mut Bl1Voltage { setpoint_v }, soc0, ctx.history)?
            }
        };
        Ok(Outcome {
            run: Run::Single(run),
            detail: Detail::None,
        })
    }
}
