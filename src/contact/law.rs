//! The contact law as pure functions: Hertz-Mindlin (no slip) with damping (the paper's Eq 4-7),
//! Coulomb friction, and rolling resistance (Eq 10 constant directional torque; Ai et al. 2011
//! elastic-plastic spring-dashpot, "type C").
//!
//! Conventions: `n` is the unit normal pointing from body b to body a; the overlap `delta > 0`;
//! `v_rel` is the velocity of a's contact point minus b's; forces and torques are those on a
//! (b receives the opposite force).

use crate::Vec3;
use serde::{Deserialize, Serialize};

/// sqrt(5/6), the factor of the damping terms (Eq 5, 7).
const SQRT_5_6: f64 = 0.912_870_929_175_276_8;

/// Hertz normal force F_n = 4/3 E* sqrt(R*) delta^(3/2) (Eq 4).
pub fn hertz_normal_force(youngs_eff: f64, r_eff: f64, delta: f64) -> f64 {
    4.0 / 3.0 * youngs_eff * (r_eff * delta).sqrt() * delta
}

/// Normal stiffness S_n = 2 E* sqrt(R* delta) (Hertz-Mindlin).
pub fn normal_stiffness(youngs_eff: f64, r_eff: f64, delta: f64) -> f64 {
    2.0 * youngs_eff * (r_eff * delta).sqrt()
}

/// Tangential stiffness S_t = 8 G* sqrt(R* delta) (Mindlin).
pub fn tangential_stiffness(shear_eff: f64, r_eff: f64, delta: f64) -> f64 {
    8.0 * shear_eff * (r_eff * delta).sqrt()
}

/// Damping ratio beta' = -ln e / sqrt(ln^2 e + pi^2) >= 0 (Eq 5, the sign folded in).
pub fn damping_ratio(restitution: f64) -> f64 {
    if restitution >= 1.0 {
        return 0.0;
    }
    let l = restitution.ln();
    -l / (l * l + std::f64::consts::PI.powi(2)).sqrt()
}

/// Damping coefficient c = 2 sqrt(5/6) beta' sqrt(S m*) of Eq 5 (normal) and Eq 7 (tangential).
pub fn damping_coefficient(damping: f64, stiffness: f64, m_eff: f64) -> f64 {
    2.0 * SQRT_5_6 * damping * (stiffness * m_eff).sqrt()
}

/// Total normal force magnitude along n: Hertz plus damping (Eq 4 + Eq 5), `v_n = v_rel . n`
/// (negative while approaching). Clamped at zero when `clamp` is set.
pub fn normal_force(
    youngs_eff: f64,
    r_eff: f64,
    m_eff: f64,
    damping: f64,
    delta: f64,
    v_n: f64,
    clamp: bool,
) -> f64 {
    let s_n = normal_stiffness(youngs_eff, r_eff, delta);
    let f = hertz_normal_force(youngs_eff, r_eff, delta)
        - damping_coefficient(damping, s_n, m_eff) * v_n;
    if clamp {
        f.max(0.0)
    } else {
        f
    }
}

/// Restitution that the damped Hertz law gives for damping ratio `beta'` (clamped or not).
///
/// Non-dimensional form (x = delta/L, t in L/v0 with L = (m* v0^2 / k)^(2/5), k = 4/3 E* sqrt(R*)):
/// x'' = -(x^(3/2) + sqrt(5) beta' x^(1/4) x'), x(0) = 0, x'(0) = 1. The result depends on beta'
/// alone, so one integration (RK4) answers for every speed and size.
pub fn restitution_of_damping(damping: f64, clamp: bool) -> f64 {
    let c = 5f64.sqrt() * damping;
    let accel = |x: f64, v: f64| {
        let xp = x.max(0.0);
        let f = xp * xp.sqrt() + c * xp.powf(0.25) * v;
        -(if clamp { f.max(0.0) } else { f })
    };
    let h = 2.0e-4;
    let (mut x, mut v) = (0.0f64, 1.0f64);
    for _ in 0..200_000 {
        let (k1x, k1v) = (v, accel(x, v));
        let (k2x, k2v) = (
            v + 0.5 * h * k1v,
            accel(x + 0.5 * h * k1x, v + 0.5 * h * k1v),
        );
        let (k3x, k3v) = (
            v + 0.5 * h * k2v,
            accel(x + 0.5 * h * k2x, v + 0.5 * h * k2v),
        );
        let (k4x, k4v) = (v + h * k3v, accel(x + h * k3x, v + h * k3v));
        let xn = x + h / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x);
        let vn = v + h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
        if xn <= 0.0 && vn < 0.0 {
            // linear interpolation of the exit velocity to x = 0
            return -(v + (vn - v) * (x / (x - xn)));
        }
        if clamp && vn < 0.0 && accel(xn, vn) == 0.0 {
            // force has vanished: the bodies separate at constant speed from here on
            return -vn;
        }
        x = xn;
        v = vn;
    }
    -v
}

/// Damping ratio that makes the clamped law give exactly `restitution` (bisection on
/// `restitution_of_damping`); for the unclamped law this equals `damping_ratio`.
pub fn damping_for_restitution_clamped(restitution: f64) -> f64 {
    if restitution >= 1.0 {
        return 0.0;
    }
    let (mut lo, mut hi) = (0.0f64, 2.0 * damping_ratio(restitution) + 0.5);
    for _ in 0..50 {
        let mid = 0.5 * (lo + hi);
        if restitution_of_damping(mid, true) > restitution {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// Rotate a tangential history vector into the plane normal to `n`, keeping its length.
pub fn rotate_into_plane(history: Vec3, n: &Vec3) -> Vec3 {
    let len = history.norm();
    if len == 0.0 {
        return history;
    }
    let projected = history - n * n.dot(&history);
    let plen = projected.norm();
    if plen > 0.0 {
        projected * (len / plen)
    } else {
        Vec3::zeros()
    }
}

/// Tangential force (Eq 6 + Eq 7) with Coulomb limit `mu |F_n|`; updates the elastic
/// tangential displacement `history` (already rotated into the plane) by `v_t dt`.
pub fn tangential_force(
    shear_eff: f64,
    r_eff: f64,
    m_eff: f64,
    damping: f64,
    friction: f64,
    delta: f64,
    f_n: f64,
    v_t: &Vec3,
    dt: f64,
    history: &mut Vec3,
) -> Vec3 {
    *history += v_t * dt;
    let s_t = tangential_stiffness(shear_eff, r_eff, delta);
    let trial = -(*history * s_t) - v_t * damping_coefficient(damping, s_t, m_eff);
    let limit = friction * f_n.abs();
    let t2 = trial.norm_squared();
    if t2 > limit * limit {
        let f = trial * (limit / t2.sqrt());
        *history = if s_t > 0.0 { -f / s_t } else { Vec3::zeros() };
        f
    } else {
        trial
    }
}

/// How the rolling-resistance torque is formed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RollingModel {
    /// No rolling resistance.
    None,
    /// Constant directional torque, Eq 10: T_r = -mu_r R_r |F_n| w / |w|.
    ConstantTorque,
    /// Elastic-plastic spring-dashpot (Ai, Chen, Rotter & Ooi 2011, model type C).
    ElasticPlastic,
}

/// The lever arm R_r of the rolling torque.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LeverArm {
    /// The contact's equivalent sphere radius R* (LIGGGHTS).
    SphereRadius,
    /// The distance from the body's centre of mass to the contact point (EDEM's R_i).
    CentreOfMass,
}

/// Which angular velocity sets the direction of the rolling torque.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SpinDirection {
    /// The relative angular velocity w_a - w_b, as Eq 10 writes (LIGGGHTS); equal and opposite torques.
    Relative,
    /// Each body's own unit spin w_i (EDEM's documented standard model).
    OwnSpin,
}

/// Constant-directional-torque magnitude limit mu_r R_r |F_n| (Eq 10).
pub fn rolling_torque_limit(rolling_friction: f64, lever: f64, f_n: f64) -> f64 {
    rolling_friction * lever * f_n.abs()
}

/// Eq 10 torque opposing the spin `w` with magnitude `limit` (zero when w = 0). The
/// regularisation that keeps it from reversing a rotation within one step is applied per body
/// by the integrator (`integrate::kick_with_rolling`), which sees all of a body's contacts.
pub fn constant_torque(limit: f64, w: &Vec3) -> Vec3 {
    let wn = w.norm();
    if wn == 0.0 || limit == 0.0 {
        return Vec3::zeros();
    }
    -w * (limit / wn)
}

/// Rolling stiffness k_r = 2.25 S_n mu_r^2 R_r^2 (Ai et al. 2011, Eq 20; Iwashita & Oda).
pub fn rolling_stiffness(s_n: f64, rolling_friction: f64, lever: f64) -> f64 {
    2.25 * s_n * rolling_friction * rolling_friction * lever * lever
}

/// Elastic-plastic spring-dashpot rolling torque (Ai et al. 2011, type C): the spring torque
/// `history` grows by -k_r w_r dt (w_r the rolling part of the relative spin, normal to `n`),
/// is capped at mu_r R_r |F_n|; viscous damping -C_r w_r with C_r = 2 eta_r sqrt(I_r k_r)
/// acts only while the spring is below the cap (f = 0 in Ai's notation).
#[allow(clippy::too_many_arguments)]
pub fn elastic_plastic_torque(
    k_r: f64,
    limit: f64,
    viscous_ratio: f64,
    inertia_eff: f64,
    w_rel: &Vec3,
    n: &Vec3,
    dt: f64,
    history: &mut Vec3,
) -> Vec3 {
    let w_r = w_rel - n * n.dot(w_rel);
    *history = rotate_into_plane(*history, n) - w_r * (k_r * dt);
    let h = history.norm();
    if h >= limit {
        if h > 0.0 {
            *history *= limit / h;
        }
        *history
    } else {
        *history - w_r * (2.0 * viscous_ratio * (inertia_eff * k_r).sqrt())
    }
}

/// The rolling-resistance options of a simulation (recorded with every run).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RollingOptions {
    /// The model.
    pub model: RollingModel,
    /// Lever arm of Eq 10.
    pub lever: LeverArm,
    /// Direction of Eq 10's torque.
    pub direction: SpinDirection,
    /// Viscous damping ratio eta_r of the elastic-plastic model (Ai et al. suggest 0.3).
    pub viscous_ratio: f64,
}

impl Default for RollingOptions {
    fn default() -> Self {
        RollingOptions {
            model: RollingModel::ConstantTorque,
            lever: LeverArm::SphereRadius,
            direction: SpinDirection::Relative,
            viscous_ratio: 0.3,
        }
    }
}

/// Everything the law needs about one touching sphere pair (or sphere-wall pair), in plain numbers.
#[derive(Clone, Copy, Debug)]
pub struct ContactInput {
    /// Unit normal from b to a.
    pub n: Vec3,
    /// Overlap (m), > 0.
    pub delta: f64,
    /// Equivalent radius R* of the two spheres (m); a wall counts as infinite.
    pub r_eff: f64,
    /// Equivalent mass m* of the two whole bodies (kg); a wall counts as infinite.
    pub m_eff: f64,
    /// Velocity of a's contact point minus b's (m/s).
    pub v_rel: Vec3,
    /// Angular velocity of body a (rad/s).
    pub w_a: Vec3,
    /// Angular velocity of body b (zero for a fixed wall; the wall's for a moving one).
    pub w_b: Vec3,
    /// Contact point minus a's centre of mass (m).
    pub arm_a: Vec3,
    /// Contact point minus b's centre of mass (m); unused for walls.
    pub arm_b: Vec3,
    /// Smallest principal inertia of a (kg m^2), for the rolling regularisation.
    pub inertia_a: f64,
    /// Smallest principal inertia of b; `f64::INFINITY` for a wall.
    pub inertia_b: f64,
    /// Mass of a (kg), for the elastic-plastic rolling damping.
    pub mass_a: f64,
    /// Mass of b (kg); `f64::INFINITY` for a wall.
    pub mass_b: f64,
    /// Time step (s).
    pub dt: f64,
}

/// Force and torques of one contact.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ContactOutput {
    /// Force on a (N); b receives -force.
    pub force: Vec3,
    /// Torque on a about its centre of mass (N m).
    pub torque_a: Vec3,
    /// Torque on b about its centre of mass (N m).
    pub torque_b: Vec3,
    /// Constant-directional rolling torque on a (Eq 10), kept apart for the static hold.
    pub rolling_a: Vec3,
    /// Constant-directional rolling torque on b.
    pub rolling_b: Vec3,
    /// Eq 10's magnitude mu_r R_r |F_n| at this contact (N m): a's share of the holding budget.
    pub rolling_limit_a: f64,
    /// The same for b.
    pub rolling_limit_b: f64,
    /// Normal force magnitude (N).
    pub normal_force: f64,
}

/// What the law does when the damped normal force of a separating contact turns attractive.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AttractiveForce {
    /// Clamp the total normal force at zero (no pull). The damping is mapped so that the
    /// restitution obtained equals the restitution entered.
    #[default]
    Clamp,
    /// Allow the pull (as LIGGGHTS and EDEM do); the damping uses Eq 5 as printed.
    Allow,
}

/// Equivalent properties of a material pair, ready for the contact law.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PairCoefficients {
    /// Equivalent Young's modulus E* (Pa): 1/E* = (1-nu1^2)/E1 + (1-nu2^2)/E2.
    pub youngs_eff: f64,
    /// Equivalent shear modulus G* (Pa): 1/G* = 2(2-nu1)(1+nu1)/E1 + 2(2-nu2)(1+nu2)/E2.
    pub shear_eff: f64,
    /// Damping ratio beta' = -ln e / sqrt(ln^2 e + pi^2) (>= 0), possibly mapped (see `AttractiveForce`).
    pub damping: f64,
    /// Coulomb friction coefficient.
    pub static_friction: f64,
    /// Rolling friction coefficient.
    pub rolling_friction: f64,
    /// Cohesion energy density (J/m^3).
    pub cohesion: f64,
    /// Whether the total normal force is clamped at zero.
    pub clamp_attractive: bool,
}

/// Reduced value x_a x_b / (x_a + x_b), with an infinite partner giving x_a.
pub fn reduced(a: f64, b: f64) -> f64 {
    if b.is_infinite() {
        a
    } else {
        a * b / (a + b)
    }
}

/// The full contact law for one contact: Hertz-Mindlin with damping (Eq 4-7), Coulomb limit,
/// torques of the contact force (Eq 9, with the full lever arm of a clump), and rolling
/// resistance (Eq 10 or the elastic-plastic model). Updates the contact history.
pub fn contact_force(
    p: &PairCoefficients,
    rolling: &RollingOptions,
    c: &ContactInput,
    shear: &mut Vec3,
    roll: &mut Vec3,
) -> ContactOutput {
    let v_n = c.v_rel.dot(&c.n);
    let v_t = c.v_rel - c.n * v_n;
    let f_n = normal_force(
        p.youngs_eff,
        c.r_eff,
        c.m_eff,
        p.damping,
        c.delta,
        v_n,
        p.clamp_attractive,
    );
    *shear = rotate_into_plane(*shear, &c.n);
    let f_t = tangential_force(
        p.shear_eff,
        c.r_eff,
        c.m_eff,
        p.damping,
        p.static_friction,
        c.delta,
        f_n,
        &v_t,
        c.dt,
        shear,
    );
    // linear cohesion (EDEM): an attraction k pi delta R* after the repulsive clamp; friction
    // and rolling resistance keep using the repulsive part
    let f_cohesion = p.cohesion * std::f64::consts::PI * c.delta * c.r_eff;
    let force = c.n * (f_n - f_cohesion) + f_t;
    let mut torque_a = c.arm_a.cross(&force);
    let mut torque_b = -c.arm_b.cross(&force);
    let wall = c.inertia_b.is_infinite();
    let lever_b = if wall { f64::INFINITY } else { c.arm_b.norm() };
    let lever = match rolling.lever {
        LeverArm::SphereRadius => c.r_eff,
        LeverArm::CentreOfMass => reduced(c.arm_a.norm(), lever_b),
    };
    let mu_r = p.rolling_friction;
    let mut out = ContactOutput {
        normal_force: f_n,
        ..ContactOutput::default()
    };
    match rolling.model {
        RollingModel::None => {}
        RollingModel::ConstantTorque => match rolling.direction {
            SpinDirection::Relative => {
                let limit = rolling_torque_limit(mu_r, lever, f_n);
                let w = c.w_a - c.w_b;
                let t = constant_torque(limit, &w);
                out.rolling_a = t;
                out.rolling_b = -t;
                out.rolling_limit_a = limit;
                out.rolling_limit_b = if wall { 0.0 } else { limit };
            }
            SpinDirection::OwnSpin => {
                let limit = |arm: f64| {
                    let l = match rolling.lever {
                        LeverArm::SphereRadius => c.r_eff,
                        LeverArm::CentreOfMass => arm,
                    };
                    rolling_torque_limit(mu_r, l, f_n)
                };
                out.rolling_limit_a = limit(c.arm_a.norm());
                out.rolling_a = constant_torque(out.rolling_limit_a, &c.w_a);
                if !wall {
                    out.rolling_limit_b = limit(lever_b);
                    out.rolling_b = constant_torque(out.rolling_limit_b, &c.w_b);
                }
            }
        },
        RollingModel::ElasticPlastic => {
            let s_n = normal_stiffness(p.youngs_eff, c.r_eff, c.delta);
            let k_r = rolling_stiffness(s_n, mu_r, lever);
            let ia = c.inertia_a + c.mass_a * c.arm_a.norm_squared();
            let ib = if wall {
                f64::INFINITY
            } else {
                c.inertia_b + c.mass_b * c.arm_b.norm_squared()
            };
            let t = elastic_plastic_torque(
                k_r,
                rolling_torque_limit(mu_r, lever, f_n),
                rolling.viscous_ratio,
                reduced(ia, ib),
                &(c.w_a - c.w_b),
                &c.n,
                c.dt,
                roll,
            );
            torque_a += t;
            torque_b -= t;
        }
    }
    out.force = force;
    out.torque_a = torque_a;
    out.torque_b = torque_b;
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hertz_force_and_stiffness_agree() {
        // dF/ddelta = 2 E* sqrt(R* delta) = S_n
        let (e, r, d) = (1.0e7, 2.0e-3, 1.0e-5);
        let h = 1e-10;
        let num = (hertz_normal_force(e, r, d + h) - hertz_normal_force(e, r, d - h)) / (2.0 * h);
        assert!((num / normal_stiffness(e, r, d) - 1.0).abs() < 1e-6);
    }

    #[test]
    fn unclamped_restitution_matches_formula_beta() {
        for e in [0.3, 0.6, 0.9] {
            let got = restitution_of_damping(damping_ratio(e), false);
            // the Tsuji-type law with this beta gives e to within ~1 % (not exactly)
            assert!((got - e).abs() / e < 0.02, "e={e} got={got}");
        }
    }

    #[test]
    fn clamped_mapping_gives_input_restitution() {
        for e in [0.3, 0.5, 0.6, 0.8, 0.95] {
            let d = damping_for_restitution_clamped(e);
            let got = restitution_of_damping(d, true);
            assert!((got - e).abs() < 1e-6, "e={e} got={got}");
        }
    }

    #[test]
    fn coulomb_limit_caps_tangential_force() {
        let n = Vec3::z();
        let mut hist = Vec3::zeros();
        let v_t = Vec3::new(1.0, 0.0, 0.0);
        let f = tangential_force(1e7, 1e-3, 1e-3, 0.2, 0.5, 1e-5, 2.0, &v_t, 1e-3, &mut hist);
        assert!((f.norm() - 1.0).abs() < 1e-12 && f.x < 0.0);
        assert!(hist.dot(&n).abs() < 1e-15);
        // spring consistent with the capped force
        let s_t = tangential_stiffness(1e7, 1e-3, 1e-5);
        assert!(((hist * s_t).norm() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn constant_torque_opposes_spin_with_full_magnitude() {
        let w = Vec3::new(0.0, 2.0, 0.0);
        let t = constant_torque(1e-4, &w);
        assert!((t.y + 1e-4).abs() < 1e-18 && t.x == 0.0);
        assert_eq!(constant_torque(1e-4, &Vec3::zeros()), Vec3::zeros());
    }

    #[test]
    fn elastic_plastic_spring_saturates() {
        let n = Vec3::z();
        let w = Vec3::new(1.0, 0.0, 0.0);
        let mut h = Vec3::zeros();
        for _ in 0..1000 {
            elastic_plastic_torque(1.0, 0.01, 0.3, 1e-6, &w, &n, 1e-3, &mut h);
        }
        assert!((h.norm() - 0.01).abs() < 1e-15 && h.x < 0.0);
    }
}
