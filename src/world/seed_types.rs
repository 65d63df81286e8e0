//! The seed-type set: each kind of seed (its clump, material and pair-search tree) and the flat
//! tables of every type's surface spheres that the contact loop indexes.

use rapier3d_f64::geometry::SharedShape;
use rapier3d_f64::parry::math::{Pose, Vector as PVec};

use crate::clump::ClumpModel;
use crate::contact::tree::SphereTree;
use crate::error::{Error, Result};
use crate::Vec3;

/// A kind of seed: its clump and material, with the flat tables the contact loop uses.
#[derive(Clone, Debug)]
pub struct SeedType {
    /// Name.
    pub name: String,
    /// The clump model (all spheres).
    pub clump: ClumpModel,
    /// Material index.
    pub material: usize,
    /// Offset of this type's surface spheres in the set's flat sphere table.
    pub first_sphere: usize,
    /// Number of surface spheres.
    pub sphere_count: usize,
    /// Bounding-sphere tree of the surface spheres in the body frame.
    pub tree: SphereTree,
    /// Bounding radius about the centre of mass (m).
    pub bounding_radius: f64,
    /// Smallest principal inertia (kg m^2).
    pub min_inertia: f64,
    /// Half extents of the body-frame box holding every sphere (m).
    pub half_extents: Vec3,
    /// The Rapier compound shape of the surface balls, shared by every seed of the type.
    pub shape: SharedShape,
}

/// Every seed type of a world, and their surface spheres in one flat table (body frame).
#[derive(Clone, Debug, Default)]
pub struct SeedTypes {
    types: Vec<SeedType>,
    /// Surface-sphere centres of all seed types, body frame (flat; a type's run starts at its
    /// `first_sphere`).
    pub sphere_centers: Vec<Vec3>,
    /// Surface-sphere radii (flat, as `sphere_centers`).
    pub sphere_radii: Vec<f64>,
}

impl SeedTypes {
    /// Add a type made of material `material` (an index of the material table); returns its
    /// index. The clump needs spheres, a positive mass and positive inertia.
    pub fn add(&mut self, name: &str, clump: ClumpModel, material: usize) -> Result<usize> {
        if clump.spheres.is_empty()
            || !(clump.mass > 0.0)
            || clump.principal_inertia.iter().any(|&i| !(i > 0.0))
        {
            return Err(Error::invalid(format!(
                "seed type `{name}`: clump needs spheres, positive mass and inertia"
            )));
        }
        let surf: Vec<_> = clump.surface_spheres().copied().collect();
        let centers: Vec<Vec3> = surf.iter().map(|s| Vec3::from(s.center)).collect();
        let radii: Vec<f64> = surf.iter().map(|s| s.radius).collect();
        let balls: Vec<(Pose, SharedShape)> = surf
            .iter()
            .map(|s| {
                (
                    Pose::from_translation(PVec::new(s.center[0], s.center[1], s.center[2])),
                    SharedShape::ball(s.radius),
                )
            })
            .collect();
        let t = SeedType {
            name: name.into(),
            material,
            first_sphere: self.sphere_centers.len(),
            sphere_count: centers.len(),
            tree: SphereTree::new(&centers, &radii),
            bounding_radius: clump.bounding_radius(),
            half_extents: Vec3::from(clump.half_extents()),
            min_inertia: clump
                .principal_inertia
                .iter()
                .cloned()
                .fold(f64::INFINITY, f64::min),
            shape: SharedShape::compound(balls),
            clump,
        };
        self.sphere_centers.extend(centers);
        self.sphere_radii.extend(radii);
        self.types.push(t);
        Ok(self.types.len() - 1)
    }

    /// The type at `index`, if any.
    pub fn get(&self, index: usize) -> Option<&SeedType> {
        self.types.get(index)
    }

    /// The index of the type named `name`.
    pub fn find(&self, name: &str) -> Option<usize> {
        self.types.iter().position(|t| t.name == name)
    }

    /// Number of types.
    pub fn len(&self) -> usize {
        self.types.len()
    }

    /// Whether there is no type.
    pub fn is_empty(&self) -> bool {
        self.types.is_empty()
    }

    /// The types in index order.
    pub fn iter(&self) -> std::slice::Iter<'_, SeedType> {
        self.types.iter()
    }

    /// The types as a slice (index = type index).
    pub fn as_slice(&self) -> &[SeedType] {
        &self.types
    }

    /// Surface spheres of type `index` at pose (`pos`, `rot`): (centre, radius), world frame.
    pub fn spheres_at(
        &self,
        index: usize,
        pos: Vec3,
        rot: nalgebra::Matrix3<f64>,
    ) -> impl Iterator<Item = (Vec3, f64)> + '_ {
        let t = &self.types[index];
        (t.first_sphere..t.first_sphere + t.sphere_count)
            .map(move |k| (pos + rot * self.sphere_centers[k], self.sphere_radii[k]))
    }
}

impl std::ops::Index<usize> for SeedTypes {
    type Output = SeedType;
    fn index(&self, index: usize) -> &SeedType {
        &self.types[index]
    }
}

impl<'a> IntoIterator for &'a SeedTypes {
    type Item = &'a SeedType;
    type IntoIter = std::slice::Iter<'a, SeedType>;
    fn into_iter(self) -> Self::IntoIter {
        self.types.iter()
    }
}
