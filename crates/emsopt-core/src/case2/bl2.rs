//! BL2 as a strategy of a study: the baseline's hysteresis rule for the supercapacitor (the
//! controller crate's [`Bl2`]).

use crate::case2::simulate::simulate_dual;
use crate::case2::{Bl2, Bl2Settings};
use crate::strategy::Strategy;
use crate::study::{Context, Detail, Outcome, Run, Solve};

/// BL2 with its rule's settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bl2Strategy(pub Bl2Settings);

impl Solve for Bl2Strategy {
    fn strategy(&self) -> Strategy {
        Strategy::BL2
    }

    fn run(&self, ctx: &Context<'_>) -> crate::Result<Outcome> {
        let start = ctx.model.start;
        let mut c = Bl2::new(self.0);
        let run = simulate_dual(
            ctx.dual(),
            &mut c,
            start.soc_case2,
            start.u_c_v,
            ctx.history,
        )?;
        Ok(Outcome {
            run: Run::Dual(run),
            detail: Detail::None,
        })
    }
}
