//! Tsuji et al. (1992) damped Hertz spring: `F = k_Hz delta^(3/2) + alpha sqrt(m' k_Hz) delta^(1/4) delta_dot`.
//! In units of delta_max and the Hertz time the law is `x'' + alpha x^(1/4) x' + x^(3/2) = 0`, so restitution depends on
//! alpha alone, not on speed.

use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

use super::hertz::{hertz_energy, hertz_spring, hertz_time_scale, END, HERTZ_STIFFNESS};
use super::{EndRule, NormalHistory, NormalModel, ParamInfo};
use crate::error::{self, Result};

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TsujiHertz {
    /// k_Hz, N/m^1.5.
    pub stiffness: f64,
    /// Dimensionless damping alpha.
    pub alpha: f64,
    #[serde(default)]
    pub end: EndRule,
}

impl TsujiHertz {
    /// Tsuji's alpha = sqrt(5) (-ln e) / sqrt(pi^2 + ln^2 e): exact under the overlap end rule (the integrator agrees
    /// to 1e-8), not under the force rule.
    pub fn alpha_tsuji_formula(restitution: f64) -> Result<f64> {
        let ln_e = error::restitution("restitution", restitution)?.ln();
        Ok(5f64.sqrt() * (-ln_e) / (PI * PI + ln_e * ln_e).sqrt())
    }

    /// alpha giving restitution `e` at every speed under the chosen end rule: Tsuji's closed form for the overlap
    /// rule, the law solved numerically for the force rule.
    pub fn from_restitution(stiffness: f64, restitution: f64, end: EndRule) -> Result<Self> {
        error::positive("stiffness", stiffness, "N/m^1.5")?;
        let alpha = match end {
            EndRule::Overlap => Self::alpha_tsuji_formula(restitution)?,
            EndRule::Force => crate::calibrate::solve_dimensionless_damping(restitution, |x| TsujiHertz { stiffness: 1.0, alpha: x, end })?,
        };
        Ok(TsujiHertz { stiffness, alpha, end })
    }
}

impl NormalModel for TsujiHertz {
    const NAME: &'static str = "tsuji_hertz";
    const SUMMARY: &'static str = "Tsuji damped Hertz F = k_Hz delta^1.5 + alpha sqrt(m' k_Hz) delta^0.25 delta_dot";
    const PARAMETERS: &'static [ParamInfo] = &[
        HERTZ_STIFFNESS,
        ParamInfo { name: "alpha", unit: "-", description: "dimensionless damping alpha", default: None },
        END,
    ];

    fn validate(&self) -> Result<()> {
        error::positive("stiffness", self.stiffness, "N/m^1.5")?;
        error::non_negative("alpha", self.alpha, "").map(|_| ())
    }
    fn end_rule(&self) -> EndRule {
        self.end
    }
    #[inline]
    fn raw_force(&self, overlap: f64, rate: f64, m: f64, _h: &NormalHistory) -> f64 {
        let d = overlap.max(0.0);
        hertz_spring(self.stiffness, d) + self.alpha * (m * self.stiffness).sqrt() * d.sqrt().sqrt() * rate
    }
    fn elastic_energy(&self, overlap: f64, _h: &NormalHistory) -> f64 {
        hertz_energy(self.stiffness, overlap)
    }
    fn with_hertz_stiffness(&self, stiffness: f64) -> Option<Self> {
        Some(Self { stiffness, ..*self })
    }
    fn time_scale(&self, m: f64, v0: f64) -> f64 {
        hertz_time_scale(self.stiffness, m, v0)
    }
}
