//! The blow-up checks: a contact deeper than allowed, a state that is not finite; the error
//! names the step, the body, what it touches and where it is.

use crate::error::{Error, Result};
use crate::world::{BodyId, World};
use crate::Vec3;

/// The first contact of a step deeper than allowed: the body named, what it touches, how deep.
#[derive(Clone, Copy, Debug)]
pub(super) struct Worst {
    pub(super) body: u32,
    pub(super) partner: Partner,
    pub(super) delta: f64,
    pub(super) radius: f64,
}

/// What a body touches.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ContactPartner {
    /// Another seed (its body index).
    Seed(u32),
    /// A wall (its index).
    Wall(u32),
}

/// The contact loops' name for what a body touches.
pub(super) use ContactPartner as Partner;

/// A seed crushed between parts that move against each other (`ContactOptions::crush_speed`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Crushed {
    /// Its body.
    pub body: BodyId,
    /// What it was pressed against when its overlap passed the limit.
    pub partner: ContactPartner,
    /// That overlap (m).
    pub overlap: f64,
    /// Its centre of mass (m).
    pub position: Vec3,
    /// The speed of its centre (m/s).
    pub speed: f64,
}

/// When the world's crush rule applies to the contact `w` (its body moves slower than
/// `crush_speed`): remove the body and say what was crushed.
pub(super) fn crush(world: &mut World, w: &Worst) -> Option<Crushed> {
    let i = w.body as usize;
    let speed = world.bodies.vel[i].norm();
    if speed >= world.options.crush_speed {
        return None;
    }
    let c = Crushed {
        body: BodyId(w.body),
        partner: w.partner,
        overlap: w.delta,
        position: world.bodies.pos[i],
        speed,
    };
    world.remove_seed(BodyId(w.body));
    Some(c)
}

/// The blow-up error of a contact deeper than allowed: the step, the body, where it is, how fast
/// it moves and what it is pressed against.
pub(super) fn too_deep(world: &World, w: &Worst) -> Error {
    let i = w.body as usize;
    let (x, v) = (world.bodies.pos[i], world.bodies.vel[i]);
    let partner = match w.partner {
        Partner::Seed(j) => format!("body {j}"),
        Partner::Wall(k) => format!("wall `{}`", world.walls.as_slice()[k as usize].name),
    };
    Error::Blowup {
        step: world.steps,
        body: i,
        cause: format!(
            "overlap {:.3e} m with {partner} exceeds {} of the sphere radius {:.3e} m; the body is at ({:.4}, {:.4}, {:.4}) m moving at {:.3} m/s (time step too large, velocity too high, or the seed squeezed between parts that move against each other)",
            w.delta,
            world.options.max_overlap_fraction,
            w.radius,
            x.x,
            x.y,
            x.z,
            v.norm()
        ),
    }
}

/// Stop with the step, the body and the cause when a body's state is not finite.
pub(super) fn check_finite(world: &World) -> Result<()> {
    let b = &world.bodies;
    // x * 0 is 0 for a finite x and NaN otherwise: one sum tells whether every body is finite
    let zero = |v: &Vec3| (v * 0.0).sum();
    let flags = world
        .alive_seeds()
        .map(|id| id.index())
        .map(|i| zero(&b.pos[i]) + zero(&b.vel[i]) + zero(&b.ang_mom[i]));
    if flags.sum::<f64>() == 0.0 {
        return Ok(());
    }
    for i in world.alive_seeds().map(|id| id.index()) {
        let ok = b.pos[i]
            .iter()
            .chain(b.vel[i].iter())
            .chain(b.ang_mom[i].iter())
            .all(|x| x.is_finite());
        if !ok {
            return Err(Error::Blowup {
                step: world.steps,
                body: i,
                cause: "position, velocity or angular momentum is not finite".into(),
            });
        }
    }
    Ok(())
}
