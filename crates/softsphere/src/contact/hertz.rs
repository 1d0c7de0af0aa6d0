//! Elastic Hertz spring and the lecture's damped Hertzian spring with a constant dashpot.

use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

use super::{ClosedForm, EndRule, NormalHistory, NormalModel, ParamInfo};
use crate::error::{self, Result};
use crate::material::ContactPair;

pub(crate) const HERTZ_STIFFNESS: ParamInfo =
    ParamInfo { name: "stiffness", unit: "N/m^1.5", description: "Hertz stiffness k_Hz = (4/3) sqrt(R') E'", default: None };
pub(crate) const END: ParamInfo = ParamInfo {
    name: "end",
    unit: "-",
    description: "end of contact: \"overlap\" (force may turn attractive) or \"force\" (force clipped at zero)",
    default: Some("overlap"),
};

/// T v0 / delta_max of an elastic Hertz impact: 2 * integral_0^1 dx / sqrt(1 - x^(5/2)) = (4/5) sqrt(pi) G(2/5) / G(9/10)
/// = 2.94328...
pub fn hertz_duration_over_overlap() -> f64 {
    0.8 * PI.sqrt() * libm::tgamma(0.4) / libm::tgamma(0.9)
}

/// Maximum overlap of an elastic Hertz impact, m: (2/5) k delta^(5/2) = (1/2) m' v0^2.
pub fn hertz_max_overlap_for(stiffness: f64, effective_mass: f64, impact_velocity: f64) -> f64 {
    (1.25 * effective_mass * impact_velocity * impact_velocity / stiffness).powf(0.4)
}

/// Hertz time scale (m' / (k v0^(1/2)))^(2/5), s: the lecture's t* = t / this.
pub fn hertz_time_scale(stiffness: f64, effective_mass: f64, impact_velocity: f64) -> f64 {
    (effective_mass / (stiffness * impact_velocity.sqrt())).powf(0.4)
}

#[inline]
pub(crate) fn hertz_spring(stiffness: f64, overlap: f64) -> f64 {
    let d = overlap.max(0.0);
    stiffness * d * d.sqrt()
}

#[inline]
pub(crate) fn hertz_energy(stiffness: f64, overlap: f64) -> f64 {
    let d = overlap.max(0.0);
    0.4 * stiffness * d * d * d.sqrt()
}

/// Elastic Hertz spring `F = k_Hz delta^(3/2)`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Hertz {
    /// k_Hz, N/m^1.5.
    pub stiffness: f64,
}

impl Hertz {
    pub fn from_pair(pair: &ContactPair) -> Self {
        Hertz { stiffness: pair.hertz_stiffness() }
    }
}

impl NormalModel for Hertz {
    const NAME: &'static str = "hertz";
    const SUMMARY: &'static str = "elastic Hertz spring F = k_Hz delta^1.5";
    const PARAMETERS: &'static [ParamInfo] = &[HERTZ_STIFFNESS];

    fn validate(&self) -> Result<()> {
        error::positive("stiffness", self.stiffness, "N/m^1.5").map(|_| ())
    }
    fn end_rule(&self) -> EndRule {
        EndRule::Overlap
    }
    #[inline]
    fn raw_force(&self, overlap: f64, _rate: f64, _m: f64, _h: &NormalHistory) -> f64 {
        hertz_spring(self.stiffness, overlap)
    }
    fn elastic_energy(&self, overlap: f64, _h: &NormalHistory) -> f64 {
        hertz_energy(self.stiffness, overlap)
    }
    fn with_hertz_stiffness(&self, stiffness: f64) -> Option<Self> {
        Some(Self { stiffness })
    }
    fn time_scale(&self, m: f64, v0: f64) -> f64 {
        hertz_time_scale(self.stiffness, m, v0)
    }
    fn closed_form(&self, m: f64, v0: f64) -> Option<ClosedForm> {
        let max_overlap = hertz_max_overlap_for(self.stiffness, m, v0);
        Some(ClosedForm {
            restitution: 1.0,
            duration: hertz_duration_over_overlap() * max_overlap / v0,
            max_overlap,
            residual_overlap: 0.0,
            max_force: hertz_spring(self.stiffness, max_overlap),
        })
    }
}

/// Damped Hertzian spring `F = k_Hz delta^(3/2) + nu delta_dot` (constant dashpot nu; Taguchi 1992, Lee & Herrmann 1993).
/// Restitution depends on nu* = nu / (m'^(3/2) v0^(1/2) k_Hz)^(2/5) alone, so it rises with impact speed.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DampedHertz {
    /// k_Hz, N/m^1.5.
    pub stiffness: f64,
    /// nu, N s/m.
    pub damping: f64,
    #[serde(default)]
    pub end: EndRule,
}

impl DampedHertz {
    /// The lecture's nu* for bodies of effective mass m' (kg) meeting at `impact_velocity` (m/s).
    pub fn nu_star(&self, effective_mass: f64, impact_velocity: f64) -> f64 {
        self.damping / (effective_mass.powf(1.5) * impact_velocity.sqrt() * self.stiffness).powf(0.4)
    }

    /// The dashpot nu giving restitution `e` at the reference speed (solved numerically; exact for either end rule).
    pub fn from_restitution(stiffness: f64, restitution: f64, effective_mass: f64, impact_velocity: f64, end: EndRule) -> Result<Self> {
        error::positive("stiffness", stiffness, "N/m^1.5")?;
        error::positive("effective_mass", effective_mass, "kg")?;
        error::positive("impact_velocity", impact_velocity, "m/s")?;
        let scale = (effective_mass.powf(1.5) * impact_velocity.sqrt() * stiffness).powf(0.4);
        let nu_star = crate::calibrate::solve_dimensionless_damping(restitution, |x| DampedHertz { stiffness: 1.0, damping: x, end })?;
        Ok(DampedHertz { stiffness, damping: nu_star * scale, end })
    }
}

impl NormalModel for DampedHertz {
    const NAME: &'static str = "damped_hertz";
    const SUMMARY: &'static str = "damped Hertzian spring F = k_Hz delta^1.5 + nu delta_dot (lecture)";
    const PARAMETERS: &'static [ParamInfo] =
        &[HERTZ_STIFFNESS, ParamInfo { name: "damping", unit: "N s/m", description: "dashpot coefficient nu", default: None }, END];

    fn validate(&self) -> Result<()> {
        error::positive("stiffness", self.stiffness, "N/m^1.5")?;
        error::non_negative("damping", self.damping, "N s/m").map(|_| ())
    }
    fn end_rule(&self) -> EndRule {
        self.end
    }
    #[inline]
    fn raw_force(&self, overlap: f64, rate: f64, _m: f64, _h: &NormalHistory) -> f64 {
        hertz_spring(self.stiffness, overlap) + self.damping * rate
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
