//! Materials and the effective quantities of a contact pair (REFERENCE.md, "Geometry and effective quantities").

use serde::{Deserialize, Serialize};

use crate::error::{self, ParamError, Result};

/// An isotropic elastic solid.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Material {
    /// Young's modulus E, Pa.
    pub youngs_modulus: f64,
    /// Poisson's ratio nu, dimensionless, in (-1, 0.5).
    pub poisson_ratio: f64,
    /// Density rho, kg/m^3.
    pub density: f64,
    #[serde(default)]
    pub name: Option<String>,
}

impl Material {
    pub fn new(youngs_modulus: f64, poisson_ratio: f64, density: f64, name: Option<String>) -> Result<Self> {
        let m = Material { youngs_modulus, poisson_ratio, density, name };
        m.validate()?;
        Ok(m)
    }

    pub fn validate(&self) -> Result<()> {
        error::positive("youngs_modulus", self.youngs_modulus, "Pa")?;
        error::positive("density", self.density, "kg/m^3")?;
        let nu = self.poisson_ratio;
        if !(nu.is_finite() && nu > -1.0 && nu < 0.5) {
            return Err(ParamError::new("poisson_ratio", nu, "in (-1, 0.5)"));
        }
        Ok(())
    }

    /// E / (1 - nu^2), Pa: this body's share of the effective modulus.
    pub fn plane_strain_modulus(&self) -> f64 {
        self.youngs_modulus / (1.0 - self.poisson_ratio * self.poisson_ratio)
    }

    /// Looks a material up in [`BUILTIN_MATERIALS`] by name (case-insensitive, `_` and ` ` read as `-`).
    pub fn builtin(name: &str) -> Result<Self> {
        let key = name.trim().to_ascii_lowercase().replace(['_', ' '], "-");
        BUILTIN_MATERIALS
            .iter()
            .find(|b| b.name == key)
            .map(|b| b.material())
            .ok_or_else(|| {
                let names: Vec<&str> = BUILTIN_MATERIALS.iter().map(|b| b.name).collect();
                ParamError::new("material", name, format!("one of {}", names.join(", ")))
            })
    }
}

/// A row of the built-in material table, with where its numbers come from.
#[derive(Debug, Clone, Copy)]
pub struct BuiltinMaterial {
    pub name: &'static str,
    pub youngs_modulus: f64,
    pub poisson_ratio: f64,
    pub density: f64,
    pub source: &'static str,
}

impl BuiltinMaterial {
    pub fn material(&self) -> Material {
        Material {
            youngs_modulus: self.youngs_modulus,
            poisson_ratio: self.poisson_ratio,
            density: self.density,
            name: Some(self.name.to_string()),
        }
    }
}

const CHUNG_OOI: &str = "Chung & Ooi (2011), Granular Matter 13:643, Table 1";
const GOLDSMITH: &str = "Goldsmith (1960), Impact, Dover: handbook elastic constants";

/// The built-in materials. Values quoted by the lecture or by Chung & Ooi are taken exactly as published.
pub const BUILTIN_MATERIALS: &[BuiltinMaterial] = &[
    BuiltinMaterial { name: "soda-lime-glass", youngs_modulus: 71e9, poisson_ratio: 0.22, density: 2500.0,
        source: "Lecture 07 worked example after Foerster et al. (1994), Phys. Fluids 6:1108" },
    BuiltinMaterial { name: "glass", youngs_modulus: 48e9, poisson_ratio: 0.20, density: 2800.0, source: CHUNG_OOI },
    BuiltinMaterial { name: "limestone", youngs_modulus: 20e9, poisson_ratio: 0.25, density: 2500.0, source: CHUNG_OOI },
    BuiltinMaterial { name: "aluminium-alloy", youngs_modulus: 70e9, poisson_ratio: 0.30, density: 2699.0, source: CHUNG_OOI },
    BuiltinMaterial { name: "magnesium-alloy", youngs_modulus: 40e9, poisson_ratio: 0.35, density: 1800.0, source: CHUNG_OOI },
    BuiltinMaterial { name: "aluminium-oxide", youngs_modulus: 380e9, poisson_ratio: 0.23, density: 4000.0, source: CHUNG_OOI },
    BuiltinMaterial { name: "cast-iron", youngs_modulus: 100e9, poisson_ratio: 0.25, density: 7000.0, source: CHUNG_OOI },
    BuiltinMaterial { name: "steel", youngs_modulus: 210e9, poisson_ratio: 0.29, density: 7850.0, source: GOLDSMITH },
    BuiltinMaterial { name: "brass", youngs_modulus: 100e9, poisson_ratio: 0.34, density: 8500.0, source: GOLDSMITH },
    BuiltinMaterial { name: "lead", youngs_modulus: 16e9, poisson_ratio: 0.44, density: 11340.0, source: GOLDSMITH },
];

/// The effective quantities of two bodies in contact: m', R', E' (REFERENCE.md).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ContactPair {
    /// m' = (1/m_i + 1/m_j)^-1, kg (per unit depth for disks of unit thickness).
    pub effective_mass: f64,
    /// R' = (1/R_i + 1/R_j)^-1, m.
    pub effective_radius: f64,
    /// E' = ((1 - nu_i^2)/E_i + (1 - nu_j^2)/E_j)^-1, Pa.
    pub effective_modulus: f64,
}

/// (1/a + 1/b)^-1: the effective value of two bodies' masses, radii or moduli.
pub(crate) fn harmonic(a: f64, b: f64) -> f64 {
    1.0 / (1.0 / a + 1.0 / b)
}

/// k_Hz = (4/3) sqrt(R') E', N/m^1.5, from the effective radius (m) and modulus (Pa).
pub(crate) fn hertz_stiffness(effective_radius: f64, effective_modulus: f64) -> f64 {
    4.0 / 3.0 * effective_radius.sqrt() * effective_modulus
}

fn sphere_mass(material: &Material, radius: f64) -> f64 {
    material.density * 4.0 / 3.0 * std::f64::consts::PI * radius.powi(3)
}

impl ContactPair {
    /// Two spheres; the second defaults to a copy of the first.
    pub fn spheres(material: &Material, radius: f64, material_2: Option<&Material>, radius_2: Option<f64>) -> Result<Self> {
        material.validate()?;
        error::positive("radius", radius, "m")?;
        let m2 = material_2.unwrap_or(material);
        m2.validate()?;
        let r2 = error::positive("radius_2", radius_2.unwrap_or(radius), "m")?;
        Ok(ContactPair {
            effective_mass: harmonic(sphere_mass(material, radius), sphere_mass(m2, r2)),
            effective_radius: harmonic(radius, r2),
            effective_modulus: harmonic(material.plane_strain_modulus(), m2.plane_strain_modulus()),
        })
    }

    /// A sphere against a flat wall: infinite mass and radius; a rigid wall (`wall = None`) adds no compliance.
    pub fn sphere_wall(material: &Material, radius: f64, wall: Option<&Material>) -> Result<Self> {
        material.validate()?;
        error::positive("radius", radius, "m")?;
        let e_eff = match wall {
            Some(w) => {
                w.validate()?;
                harmonic(material.plane_strain_modulus(), w.plane_strain_modulus())
            }
            None => material.plane_strain_modulus(),
        };
        Ok(ContactPair { effective_mass: sphere_mass(material, radius), effective_radius: radius, effective_modulus: e_eff })
    }

    /// Two disks of the given thickness (m; 1 m gives quantities per unit depth, the usual 2D convention).
    /// `effective_modulus` and `hertz_stiffness` are those of spheres of the same radii: 2D line contact has no
    /// Hertz power law of its own, so 2D studies use the linear models.
    pub fn disks(material: &Material, radius: f64, material_2: Option<&Material>, radius_2: Option<f64>, thickness: f64) -> Result<Self> {
        error::positive("thickness", thickness, "m")?;
        let mut pair = Self::spheres(material, radius, material_2, radius_2)?;
        let m2 = material_2.unwrap_or(material);
        let r2 = radius_2.unwrap_or(radius);
        let disk = |m: &Material, r: f64| m.density * std::f64::consts::PI * r * r * thickness;
        pair.effective_mass = harmonic(disk(material, radius), disk(m2, r2));
        Ok(pair)
    }

    /// From effective quantities directly.
    pub fn from_effective(effective_mass: f64, effective_radius: f64, effective_modulus: f64) -> Result<Self> {
        Ok(ContactPair {
            effective_mass: error::positive("effective_mass", effective_mass, "kg")?,
            effective_radius: error::positive("effective_radius", effective_radius, "m")?,
            effective_modulus: error::positive("effective_modulus", effective_modulus, "Pa")?,
        })
    }

    /// k_Hz = (4/3) sqrt(R') E', N/m^1.5.
    pub fn hertz_stiffness(&self) -> f64 {
        hertz_stiffness(self.effective_radius, self.effective_modulus)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn equal_spheres_have_half_mass_half_radius() {
        let glass = Material::builtin("soda-lime glass").unwrap();
        let p = ContactPair::spheres(&glass, 1.59e-3, None, None).unwrap();
        let m = 2500.0 * 4.0 / 3.0 * std::f64::consts::PI * 1.59e-3f64.powi(3);
        assert!((p.effective_mass - m / 2.0).abs() < 1e-12 * m);
        assert!((p.effective_radius - 0.795e-3).abs() < 1e-15);
        assert!((p.effective_modulus - 71e9 / (2.0 * (1.0 - 0.22 * 0.22))).abs() < 1.0);
    }

    #[test]
    fn rigid_wall_keeps_sphere_mass_and_radius() {
        let al = Material::builtin("aluminium_alloy").unwrap();
        let p = ContactPair::sphere_wall(&al, 0.1, None).unwrap();
        assert_eq!(p.effective_radius, 0.1);
        assert!((p.effective_modulus - 70e9 / 0.91).abs() < 1.0);
    }

    #[test]
    fn bad_material_is_named() {
        assert!(Material::new(-1.0, 0.3, 1000.0, None).unwrap_err().to_string().contains("youngs_modulus"));
        assert!(Material::new(1e9, 0.6, 1000.0, None).unwrap_err().to_string().contains("poisson_ratio"));
        assert!(Material::builtin("unobtainium").unwrap_err().to_string().contains("soda-lime-glass"));
    }
}
