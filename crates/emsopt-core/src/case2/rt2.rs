//! RT2 as a strategy of a study: the causal λ-control of both stores (the controller
//! crate's [`Rt2`]).

use crate::case2::simulate::simulate_dual;
use crate::case2::{DualNet, Rt2, Rt2Gains};
use crate::minimiser::DualSearchGrid;
use crate::strategy::Strategy;
use crate::study::{Context, CostateEstimate, Detail, Outcome, Run, Solve};

/// RT2 with its gains and search grid.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rt2Strategy {
    /// The battery loop's gains on s1 and the supercapacitor loop's on s2.
    pub gains: Rt2Gains,
    /// The 2-D step-wise search grid.
    pub grid: DualSearchGrid,
}

impl Rt2Strategy {
    /// The law with its set points the state of `start` (the net at the first step): the
    /// one constructor of RT2 that the study, the C ABI, the FMU and Python call.
    pub fn controller(&self, start: &DualNet) -> Rt2 {
        Rt2::new(self.gains, start, 0.0, self.grid)
    }
}

impl Solve for Rt2Strategy {
    fn strategy(&self) -> Strategy {
        Strategy::RT2
    }

    fn run(&self, ctx: &Context<'_>) -> crate::Result<Outcome> {
        let (net, start) = (ctx.dual(), ctx.model.start);
        let mut c = self.controller(&net.point(0, start.soc_case2, start.u_c_v));
        let run = simulate_dual(net, &mut c, start.soc_case2, start.u_c_v, ctx.history)?;
        let s1 = c.law.battery.estimate(run.soc_end);
        Ok(Outcome {
            run: Run::Dual(run),
            detail: Detail::LambdaControl(CostateEstimate {
                lambda1_j: -s1 * c.law.scale1,
                s1,
            }),
        })
    }
}
