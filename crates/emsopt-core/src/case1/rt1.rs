//! RT1 as a strategy of a study: the causal λ-control (the controller crate's [`Rt1`]).

use crate::battery::Battery;
use crate::case1::simulate::simulate_single;
use crate::case1::Rt1;
use crate::hamiltonian::lambda_from_s;
use crate::lambda_control::PiGains;
use crate::minimiser::SearchGrid;
use crate::strategy::Strategy;
use crate::study::{Context, CostateEstimate, Detail, Outcome, Run, Solve};

/// RT1 with its gains and search grid.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rt1Strategy {
    /// The PI gains on the equivalence factor s1.
    pub gains: PiGains,
    /// The step-wise search grid.
    pub grid: SearchGrid,
}

impl Rt1Strategy {
    /// The law with its set point `soc0` (fraction) on `battery`: the one constructor of
    /// RT1 that the study, the C ABI, the FMU and Python call.
    pub fn controller(&self, battery: &Battery, soc0: f64) -> Rt1 {
        Rt1::new(
            self.gains,
            soc0,
            battery.at(soc0).u_oc,
            battery.capacity_as,
            self.grid,
        )
    }
}

impl Solve for Rt1Strategy {
    fn strategy(&self) -> Strategy {
        Strategy::RT1
    }

    fn run(&self, ctx: &Context<'_>) -> crate::Result<Outcome> {
        let (battery, soc0) = (ctx.model.battery, ctx.model.start.soc_case1);
        let mut c = self.controller(battery, soc0);
        let run = simulate_single(ctx.single(), &mut c, soc0, ctx.history)?;
        let s1 = c.law.control.estimate(run.soc_end);
        Ok(Outcome {
            run: Run::Single(run),
            detail: Detail::LambdaControl(CostateEstimate {
                lambda1_j: lambda_from_s(s1, battery.at(soc0).u_oc, battery.capacity_as),
                s1,
            }),
        })
    }
}
