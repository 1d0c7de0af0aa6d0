//! Viscoelastic Hertz spring (Kuwabara & Kono 1987; Brilliantov et al. 1996):
//! `F = k_Hz (delta^(3/2) + (3/2) A delta^(1/2) delta_dot)`.

use serde::{Deserialize, Serialize};

use super::hertz::{hertz_energy, hertz_spring, hertz_time_scale, END, HERTZ_STIFFNESS};
use super::{EndRule, NormalHistory, NormalModel, ParamInfo};
use crate::error::{self, Result};

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ViscoelasticHertz {
    /// k_Hz, N/m^1.5.
    pub stiffness: f64,
    /// Dissipative constant A, s (a material time: bulk and shear viscosities over moduli).
    pub dissipation: f64,
    #[serde(default)]
    pub end: EndRule,
}

impl ViscoelasticHertz {
    /// The dissipation A giving restitution `e` at the reference speed (solved numerically, either end rule).
    /// The dimensionless damping of this law is A / (m' / (k_Hz v0^(1/2)))^(2/5), so e falls as speed rises.
    pub fn from_restitution(stiffness: f64, restitution: f64, effective_mass: f64, impact_velocity: f64, end: EndRule) -> Result<Self> {
        error::positive("stiffness", stiffness, "N/m^1.5")?;
        error::positive("effective_mass", effective_mass, "kg")?;
        error::positive("impact_velocity", impact_velocity, "m/s")?;
        let t_scale = hertz_time_scale(stiffness, effective_mass, impact_velocity);
        let a_star = crate::calibrate::solve_dimensionless_damping(restitution, |x| ViscoelasticHertz { stiffness: 1.0, dissipation: x, end })?;
        Ok(ViscoelasticHertz { stiffness, dissipation: a_star * t_scale, end })
    }
}

impl NormalModel for ViscoelasticHertz {
    const NAME: &'static str = "viscoelastic_hertz";
    const SUMMARY: &'static str = "Kuwabara-Kono / Brilliantov F = k_Hz (delta^1.5 + 1.5 A delta^0.5 delta_dot)";
    const PARAMETERS: &'static [ParamInfo] = &[
        HERTZ_STIFFNESS,
        ParamInfo { name: "dissipation", unit: "s", description: "dissipative constant A", default: None },
        END,
    ];

    fn validate(&self) -> Result<()> {
        error::positive("stiffness", self.stiffness, "N/m^1.5")?;
        error::non_negative("dissipation", self.dissipation, "s").map(|_| ())
    }
    fn end_rule(&self) -> EndRule {
        self.end
    }
    #[inline]
    fn raw_force(&self, overlap: f64, rate: f64, _m: f64, _h: &NormalHistory) -> f64 {
        let d = overlap.max(0.0);
        hertz_spring(self.stiffness, d) + 1.5 * self.stiffness * self.dissipation * d.sqrt() * rate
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
