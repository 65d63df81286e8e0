//! The materials of a world, the interaction of every pair of them and the contact law's pair
//! coefficients.
//!
//! Invariants: names are unique; for n materials, `interactions` and `coeffs` are n x n
//! row-major tables (index `a * n + b`), symmetric, and `coeffs` is recomputed from the
//! materials and interactions whenever either changes (a pair with no interaction gets
//! frictionless elastic coefficients, and `check_interaction` refuses to use it).

use std::ops::Index;

use crate::contact::law::{AttractiveForce, PairCoefficients};
use crate::error::{Error, Result};
use crate::material::{Interaction, Material};

/// A material of a world: its index in the world's [`MaterialTable`], in the order added.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct MaterialId(pub u32);

impl MaterialId {
    /// The index of the material in the table.
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

/// Materials, interactions and pair coefficients.
#[derive(Clone, Debug)]
pub struct MaterialTable {
    /// The materials in the order added.
    materials: Vec<Material>,
    /// The interaction of each ordered pair (n x n).
    interactions: Vec<Option<Interaction>>,
    /// The contact law's coefficients of each ordered pair (n x n).
    pub(crate) coeffs: Vec<PairCoefficients>,
    /// What the law does with an attractive damped normal force (enters the damping).
    attractive: AttractiveForce,
}

impl MaterialTable {
    /// An empty table whose coefficients follow the `attractive` rule.
    pub fn new(attractive: AttractiveForce) -> Self {
        MaterialTable {
            materials: vec![],
            interactions: vec![],
            coeffs: vec![],
            attractive,
        }
    }

    /// Add a material; returns its id. Names must be unique.
    pub fn add(&mut self, m: Material) -> Result<MaterialId> {
        m.validate(&format!("materials.{}", m.name))?;
        if self.find(&m.name).is_some() {
            return Err(Error::invalid(format!(
                "material `{}` defined twice",
                m.name
            )));
        }
        self.materials.push(m);
        let n = self.materials.len();
        let mut table = vec![None; n * n];
        for i in 0..n - 1 {
            for j in 0..n - 1 {
                table[i * n + j] = self.interactions[i * (n - 1) + j].clone();
            }
        }
        self.interactions = table;
        self.refresh_coefficients();
        Ok(MaterialId(n as u32 - 1))
    }

    /// A material by name.
    pub fn find(&self, name: &str) -> Option<MaterialId> {
        self.materials
            .iter()
            .position(|m| m.name == name)
            .map(|k| MaterialId(k as u32))
    }

    /// Set the interaction of two materials (both orders).
    pub fn set_interaction(&mut self, it: Interaction) -> Result<()> {
        it.validate(&format!("interactions.{}-{}", it.a, it.b))?;
        let find = |n: &str| {
            self.find(n)
                .map(MaterialId::index)
                .ok_or_else(|| Error::invalid(format!("interaction names unknown material `{n}`")))
        };
        let (a, b) = (find(&it.a)?, find(&it.b)?);
        let n = self.materials.len();
        self.interactions[a * n + b] = Some(it.clone());
        self.interactions[b * n + a] = Some(it);
        self.refresh_coefficients();
        Ok(())
    }

    /// Recompute every pair's coefficients (Eq 4-5 equivalent properties, see
    /// `PairCoefficients::new`).
    fn refresh_coefficients(&mut self) {
        let n = self.materials.len();
        let nothing = Interaction {
            a: String::new(),
            b: String::new(),
            restitution: 1.0,
            static_friction: 0.0,
            rolling_friction: 0.0,
            cohesion: 0.0,
        };
        self.coeffs = (0..n * n)
            .map(|k| {
                let it = self.interactions[k].as_ref().unwrap_or(&nothing);
                PairCoefficients::new(
                    &self.materials[k / n],
                    &self.materials[k % n],
                    it,
                    self.attractive,
                )
            })
            .collect();
    }

    /// Number of materials.
    pub fn len(&self) -> usize {
        self.materials.len()
    }

    /// Whether there is no material.
    pub fn is_empty(&self) -> bool {
        self.materials.is_empty()
    }

    /// The materials in the order added.
    pub fn iter(&self) -> std::slice::Iter<'_, Material> {
        self.materials.iter()
    }

    /// The index of the ordered pair (a, b) in the coefficient table.
    pub(crate) fn pair_index(&self, a: usize, b: usize) -> u32 {
        (a * self.materials.len() + b) as u32
    }

    /// Coefficients of a material pair.
    pub fn coefficients(&self, a: usize, b: usize) -> &PairCoefficients {
        &self.coeffs[self.pair_index(a, b) as usize]
    }

    /// Check that a pair of materials in use has an interaction.
    pub(crate) fn check_interaction(&self, a: usize, b: usize) -> Result<()> {
        if self.interactions[self.pair_index(a, b) as usize].is_none() {
            return Err(Error::invalid(format!(
                "no interaction between `{}` and `{}`",
                self.materials[a].name, self.materials[b].name
            )));
        }
        Ok(())
    }
}

impl Index<usize> for MaterialTable {
    type Output = Material;

    fn index(&self, k: usize) -> &Material {
        &self.materials[k]
    }
}

impl Index<MaterialId> for MaterialTable {
    type Output = Material;

    fn index(&self, id: MaterialId) -> &Material {
        &self.materials[id.index()]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The coefficient table is symmetric and follows Eq 4 for peanut on steel; a material added
    /// later keeps the interactions set before it.
    #[test]
    fn pair_coefficients_follow_the_materials() {
        let mut t = MaterialTable::new(AttractiveForce::Clamp);
        let p = t.add(Material::peanut()).unwrap();
        let s = t.add(Material::steel()).unwrap();
        t.set_interaction(Interaction::peanut_steel()).unwrap();
        t.add(Material::from_youngs("glass", 2500.0, 7.0e10, 0.22))
            .unwrap();
        let (a, b) = (p.index(), s.index());
        assert_eq!(t.coefficients(a, b), t.coefficients(b, a));
        // 1/E* = (1 - 0.4^2)/16.8 MPa + (1 - 0.3^2)/182 GPa = 5.0005e-8 /Pa (Eq 4)
        let e_eff = t.coefficients(a, b).youngs_eff;
        assert!((e_eff * 5.0005e-8 - 1.0).abs() < 1e-12, "{e_eff}");
        assert_eq!(t.coefficients(a, b).static_friction, 0.53);
        assert!(t.check_interaction(a, b).is_ok());
        let e = t.check_interaction(a, a).unwrap_err().to_string();
        assert!(e.contains("`peanut` and `peanut`"), "{e}");
        assert!(t.add(Material::peanut()).is_err());
    }
}
