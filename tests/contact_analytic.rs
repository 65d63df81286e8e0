//! The contact law against numbers worked out here, with the tolerances stated in each test:
//! the linear cohesion force through a world, the elastic-plastic rolling law against the
//! closed form of Ai et al. (2011), and oblique impacts in the sticking (Mindlin) regime below
//! gross sliding against the model's equations integrated finely and against the conservation
//! of angular momentum about the contact point; the direction of the constant-directional
//! rolling torque (own spin or relative spin) and the deceleration it gives a ball rolling or
//! spinning on a plate.

use clumpdem::clump::ClumpModel;
use clumpdem::contact::law::{
    contact_force, ContactInput, LeverArm, RollingModel, RollingOptions, SpinDirection,
};
use clumpdem::experiments::impact::{run_impact, ImpactConfig};
use clumpdem::material::{AttractiveForce, Interaction, Material, PairCoefficients};
use clumpdem::sim::compute_forces;
use clumpdem::world::{ContactOptions, Motion, WallShape, World};
use clumpdem::Vec3;
use nalgebra::UnitQuaternion;

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// E* = 1 / ((1 - nu1^2)/E1 + (1 - nu2^2)/E2), with E = 2 G (1 + nu).
fn youngs_eff(a: &Material, b: &Material) -> f64 {
    let e = |m: &Material| 2.0 * m.shear_modulus * (1.0 + m.poisson_ratio);
    let c = |m: &Material| (1.0 - m.poisson_ratio.powi(2)) / e(m);
    1.0 / (c(a) + c(b))
}

/// Hertz: F = 4/3 E* sqrt(R*) delta^(3/2).
fn hertz(youngs_eff: f64, r_eff: f64, delta: f64) -> f64 {
    4.0 / 3.0 * youngs_eff * r_eff.sqrt() * delta.powf(1.5)
}

/// The linear cohesion of EDEM, F = k pi delta R* (k the cohesion energy density, pi delta R*
/// the contact area), pulls against the Hertz force: the net normal force on a pair of
/// spheres and on a sphere on a plate, at rest, equals Hertz minus it (1e-12), attractive at
/// a small overlap.
#[test]
fn cohesion_force_is_hertz_minus_k_pi_delta_r() {
    let r = 2.0e-3;
    for (k, delta, delta_wall) in [
        (2.0e5, 1.0e-5, 2.0e-5),
        (2.0e5, 1.0e-6, 5.0e-7),
        (0.0, 1e-5, 1e-5),
    ] {
        let options = ContactOptions {
            rolling: RollingOptions {
                model: RollingModel::None,
                ..RollingOptions::default()
            },
            ..ContactOptions::default()
        };
        let mut w = World::new(1e-6, 1e-4, options).unwrap();
        w.gravity = Vec3::zeros();
        let (peanut, steel) = (Material::peanut(), Material::steel());
        w.add_material(peanut.clone()).unwrap();
        w.add_material(steel.clone()).unwrap();
        let it = |b: &str, cohesion: f64| Interaction {
            a: "peanut".into(),
            b: b.into(),
            restitution: 0.5,
            static_friction: 0.5,
            rolling_friction: 0.0,
            cohesion,
        };
        w.set_interaction(it("peanut", k)).unwrap();
        w.set_interaction(it("steel", 2.0 * k)).unwrap();
        w.add_wall(
            "plate",
            WallShape::Plane {
                point: Vec3::zeros(),
                normal: Vec3::z(),
                half_extents: None,
            },
            "steel",
            Motion::fixed(),
        )
        .unwrap();
        let t = w
            .add_seed_type("ball", ClumpModel::single_sphere(r, 1390.0), "peanut")
            .unwrap();
        let q = UnitQuaternion::identity();
        let z = Vec3::zeros();
        let a = w
            .add_seed(t, Vec3::new(0.0, 0.0, 0.05), q, z, z)
            .unwrap()
            .index();
        let b = w
            .add_seed(t, Vec3::new(2.0 * r - delta, 0.0, 0.05), q, z, z)
            .unwrap()
            .index();
        let c = w
            .add_seed(t, Vec3::new(0.05, 0.0, r - delta_wall), q, z, z)
            .unwrap()
            .index();
        w.update_lists();
        compute_forces(&mut w).unwrap();
        let f = &w.bodies.force;
        // pair: R* = r/2, the normal from b to a is -x
        let r_pair = 0.5 * r;
        // the overlaps as the positions hold them
        let (delta, delta_wall) = (2.0 * r - (2.0 * r - delta), r - (r - delta_wall));
        let pair = hertz(youngs_eff(&peanut, &peanut), r_pair, delta)
            - k * std::f64::consts::PI * delta * r_pair;
        assert!(rel(-f[a].x, pair) < 1e-12, "k {k}: {} vs {pair}", -f[a].x);
        assert!(rel(f[b].x, pair) < 1e-12, "k {k}: {} vs {pair}", f[b].x);
        assert!(f[a].y == 0.0 && f[a].z == 0.0, "{:?}", f[a]);
        // sphere on the plate: R* = r, cohesion 2k
        let wall = hertz(youngs_eff(&peanut, &steel), r, delta_wall)
            - 2.0 * k * std::f64::consts::PI * delta_wall * r;
        assert!(rel(f[c].z, wall) < 1e-12, "k {k}: {} vs {wall}", f[c].z);
        if k > 0.0 && delta < 2e-6 {
            assert!(pair < 0.0 && wall < 0.0, "attractive at a small overlap");
        }
    }
}

/// Ai, Chen, Rotter & Ooi (2011), model C, for a sphere rolling on a plate at a constant
/// rate w under a constant normal force F_n: the spring torque grows as k_r theta with
/// k_r = 2.25 S_n mu_r^2 R^2 (S_n = 2 E* sqrt(R delta)), plus the viscous torque
/// 2 eta_r sqrt(I k_r) w while below the limit, until it saturates at mu_r R F_n after the
/// loading angle theta_m = mu_r R F_n / k_r = (8/27) delta / (mu_r R); rolling back, it unloads
/// along the same stiffness to the opposite limit after 2 theta_m. Every step to 1e-9.
#[test]
fn elastic_plastic_rolling_follows_ai_et_al() {
    let (r, delta, mu_r, eta) = (2.0e-3, 1.0e-5, 0.3, 0.3);
    let peanut = Material::peanut();
    let steel = Material::steel();
    let it = Interaction {
        a: "peanut".into(),
        b: "steel".into(),
        restitution: 0.5,
        static_friction: 0.5,
        rolling_friction: mu_r,
        cohesion: 0.0,
    };
    let coeffs = PairCoefficients::new(&peanut, &steel, &it, AttractiveForce::Clamp);
    let rolling = RollingOptions {
        model: RollingModel::ElasticPlastic,
        lever: LeverArm::SphereRadius,
        direction: SpinDirection::Relative,
        viscous_ratio: eta,
    };
    let ball = ClumpModel::single_sphere(r, peanut.density);
    let (m, i0) = (ball.mass, ball.principal_inertia[0]);
    let n = Vec3::z();
    let arm = -n * (r - 0.5 * delta);
    let (w, dt) = (2.0, 1.0e-6);
    let input = |spin: f64| ContactInput {
        n,
        delta,
        r_eff: r,
        m_eff: m,
        // rolling without slip: the contact point is at rest
        v_rel: Vec3::zeros(),
        w_a: Vec3::new(0.0, spin, 0.0),
        w_b: Vec3::zeros(),
        arm_a: arm,
        arm_b: Vec3::zeros(),
        inertia_a: i0,
        inertia_b: f64::INFINITY,
        mass_a: m,
        mass_b: f64::INFINITY,
        dt,
    };
    // Ai et al.'s numbers, from the materials
    let e_star = youngs_eff(&peanut, &steel);
    let f_n = hertz(e_star, r, delta);
    let s_n = 2.0 * e_star * (r * delta).sqrt();
    let k_r = 2.25 * s_n * mu_r * mu_r * r * r;
    let limit = mu_r * r * f_n;
    let theta_m = limit / k_r;
    assert!(rel(theta_m, 8.0 / 27.0 * delta / (mu_r * r)) < 1e-12);
    let i_r = i0 + m * arm.norm_squared();
    let c_r = 2.0 * eta * (i_r * k_r).sqrt();
    let (mut shear, mut roll) = (Vec3::zeros(), Vec3::zeros());
    let steps_to_limit = (theta_m / (w * dt)).ceil() as usize;
    assert!(steps_to_limit > 100, "{steps_to_limit}");
    let mut spring = 0.0f64; // the spring torque about y, as Ai et al. write it
    let mut saturated = vec![];
    let back_from = 2 * steps_to_limit;
    for step in 1..=5 * steps_to_limit {
        // roll forward, then back after twice the loading length
        let spin = if step <= back_from { w } else { -w };
        let out = contact_force(&coeffs, &rolling, &input(spin), &mut shear, &mut roll);
        spring -= spin * (k_r * dt);
        let capped = spring.abs() >= limit;
        spring = spring.clamp(-limit, limit);
        let want = if capped { spring } else { spring - c_r * spin };
        let got = out.torque_a.y;
        assert!(
            (got - want).abs() <= 1e-9 * limit,
            "step {step}: torque {got} vs {want} (limit {limit})"
        );
        assert!(out.torque_a.x == 0.0 && out.torque_a.z == 0.0);
        if capped && saturated.last().is_none_or(|&(_, s)| s != spin) {
            saturated.push((step, spin));
        }
        if step == back_from {
            assert!(rel(got, -limit) < 1e-12, "held at mu_r R F_n: {got}");
        }
    }
    // saturated after theta_m of rolling, and again, at the opposite limit, after 2 theta_m of
    // rolling back (to the step)
    let back = back_from as f64 + 2.0 * theta_m / (w * dt);
    assert_eq!(saturated.len(), 2, "{saturated:?}");
    let first = theta_m / (w * dt);
    assert!(
        (saturated[0].0 as f64 - first).abs() <= 1.0 && saturated[0].1 == w,
        "{saturated:?} vs step {first}"
    );
    assert!(
        (saturated[1].0 as f64 - back).abs() <= 1.0 && saturated[1].1 == -w,
        "{saturated:?} vs step {back}"
    );
}

/// A sphere hitting a rigid wall at `theta` from the normal with the elastic Hertz-Mindlin law
/// and Coulomb friction `mu`: the model's own equations (Hertz normal force, Mindlin spring
/// S_t = 8 G* sqrt(R delta) on the contact point's tangential slip, capped at mu F_n with the
/// spring reset to the cap, the torque of the tangential force on the lever R - delta/2),
/// integrated by RK4 with 200 000 steps per contact. Returns the tangential restitution of the
/// centre and the rebound spin.
fn reference_oblique(cfg: &ImpactConfig) -> (f64, f64) {
    let r = cfg.radius;
    let m = cfg.density * 4.0 / 3.0 * std::f64::consts::PI * r.powi(3);
    let inertia = 0.4 * m * r * r;
    let sphere = Material::from_youngs("s", cfg.density, cfg.youngs, cfg.poisson);
    let wall = Material::from_youngs("w", 1.0, cfg.wall_youngs, cfg.wall_poisson);
    let e_star = youngs_eff(&sphere, &wall);
    let g = |m: &Material| m.shear_modulus;
    let g_star =
        1.0 / ((2.0 - sphere.poisson_ratio) / g(&sphere) + (2.0 - wall.poisson_ratio) / g(&wall));
    let th = cfg.angle_deg.to_radians();
    let (v_n, v_t) = (cfg.speed * th.cos(), cfg.speed * th.sin());
    let d_max = (15.0 * m * v_n * v_n / (16.0 * e_star * r.sqrt())).powf(0.4);
    let t_c = 2.943_275_184 * d_max / v_n;
    let h = t_c / 200_000.0;
    // state: overlap, its rate, centre tangential velocity, spin, spring
    let deriv = |s: [f64; 5], spring_force: f64| -> [f64; 5] {
        let (d, dd, u, w, _) = (s[0], s[1], s[2], s[3], s[4]);
        let f_n = hertz(e_star, r, d.max(0.0));
        let lever = r - 0.5 * d;
        [
            dd,
            -f_n / m,
            spring_force / m,
            -lever * spring_force / inertia,
            u - w * lever,
        ]
    };
    let force = |s: &[f64; 5]| -> f64 {
        let d = s[0].max(0.0);
        -8.0 * g_star * (r * d).sqrt() * s[4]
    };
    let mut s = [0.0, v_n, v_t, 0.0, 0.0];
    loop {
        let step = |s: [f64; 5], k: [f64; 5], f: f64| -> [f64; 5] {
            std::array::from_fn(|i| s[i] + f * k[i])
        };
        let k1 = deriv(s, force(&s));
        let s2 = step(s, k1, 0.5 * h);
        let k2 = deriv(s2, force(&s2));
        let s3 = step(s, k2, 0.5 * h);
        let k3 = deriv(s3, force(&s3));
        let s4 = step(s, k3, h);
        let k4 = deriv(s4, force(&s4));
        let next: [f64; 5] =
            std::array::from_fn(|i| s[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]));
        s = next;
        // Coulomb: the spring holds at most mu F_n
        let d = s[0].max(0.0);
        let cap = cfg.friction * hertz(e_star, r, d);
        let s_t = 8.0 * g_star * (r * d).sqrt();
        if s_t * s[4].abs() > cap {
            s[4] = s[4].signum() * if s_t > 0.0 { cap / s_t } else { 0.0 };
        }
        if s[0] <= 0.0 && s[1] < 0.0 {
            break;
        }
    }
    (s[2] / v_t, s[3].abs())
}

/// Oblique impacts below gross sliding (Maw, Barber & Fawcett 1976; Thornton et al. 2011):
/// with mu = 0.1 and e = 1 the rigid-body theory puts the sliding limit at
/// tan theta = 3.5 mu (1 + e), 35 deg; below it the tangential compliance decides the rebound
/// (the contact point's slip reverses during the impact), so the gross-sliding formula does
/// not hold (at 5 deg the contact point leaves almost as fast as it came, at 20 deg it leaves
/// backwards). At 5 ... 30 deg the engine's tangential restitution and rebound spin equal the
/// finely integrated equations (0.2 %; they agree to about 1e-5), and the two obey the conservation of angular momentum
/// about the contact point, w R = 2.5 (1 - e_t) v_t (0.5 %: the lever is R - delta/2).
#[test]
fn oblique_sticking_regime_matches_the_mindlin_equations() {
    let (mu, v) = (0.1, 3.9);
    for theta in [5.0f64, 10.0, 20.0, 30.0] {
        let cfg = ImpactConfig {
            restitution: 1.0,
            friction: mu,
            angle_deg: theta,
            speed: v,
            steps_per_contact: 2000.0,
            ..ImpactConfig::default()
        };
        let r = run_impact(&cfg).unwrap();
        let (et, w) = (
            r.tangential_restitution.unwrap(),
            r.rebound_angular_velocity.unwrap(),
        );
        let (ref_et, ref_w) = reference_oblique(&cfg);
        assert!(
            rel(et, ref_et) < 0.002,
            "theta {theta}: e_t {et} vs {ref_et}"
        );
        assert!(rel(w, ref_w) < 0.002, "theta {theta}: spin {w} vs {ref_w}");
        let v_t = v * theta.to_radians().sin();
        let w_l = 2.5 * (1.0 - et) * v_t / cfg.radius;
        assert!(rel(w, w_l) < 0.005, "theta {theta}: spin {w} vs {w_l}");
        assert!(et > 0.0 && et < 1.0, "theta {theta}: e_t {et}");
        if theta <= 20.0 {
            // far from the gross-sliding rebound 1 - mu (1 + e) cot(theta)
            let sliding = 1.0 - mu * 2.0 / theta.to_radians().tan();
            assert!(
                et - sliding > 0.1,
                "theta {theta}: {et} as if sliding ({sliding})"
            );
        }
    }
}

/// Eq 10's direction at one contact, against the formula -mu_r R* F_n w/|w| (1e-12: the same
/// closed form): with `OwnSpin` each body's torque opposes its own spin, with `Relative` it
/// opposes w_a - w_b, equal and opposite. Two co-rotating seeds (no relative rolling) feel it
/// only under `OwnSpin`; counter-rotating seeds feel the same torques under both; a seed
/// spinning on a fixed plate (about any axis, here tilted off the normal) feels -mu_r R F_n w/|w|
/// under both, and the fixed plate no holding budget.
#[test]
fn rolling_torque_opposes_own_spin_or_relative_spin() {
    let (r, delta, mu_r) = (2.0e-3, 1.0e-5, 0.3);
    let peanut = Material::peanut();
    let steel = Material::steel();
    let it = |b: &str| Interaction {
        a: "peanut".into(),
        b: b.into(),
        restitution: 0.5,
        static_friction: 0.5,
        rolling_friction: mu_r,
        cohesion: 0.0,
    };
    let seed_seed = PairCoefficients::new(&peanut, &peanut, &it("peanut"), AttractiveForce::Clamp);
    let seed_plate = PairCoefficients::new(&peanut, &steel, &it("steel"), AttractiveForce::Clamp);
    let ball = ClumpModel::single_sphere(r, peanut.density);
    let (m, i0) = (ball.mass, ball.principal_inertia[0]);
    let n = Vec3::x();
    let input = |w_a: Vec3, w_b: Vec3, wall: bool| ContactInput {
        n,
        delta,
        r_eff: if wall { r } else { 0.5 * r },
        m_eff: if wall { m } else { 0.5 * m },
        v_rel: Vec3::zeros(),
        w_a,
        w_b,
        arm_a: -n * (r - 0.5 * delta),
        arm_b: if wall {
            Vec3::zeros()
        } else {
            n * (r - 0.5 * delta)
        },
        inertia_a: i0,
        inertia_b: if wall { f64::INFINITY } else { i0 },
        mass_a: m,
        mass_b: if wall { f64::INFINITY } else { m },
        dt: 1e-6,
    };
    let run = |direction: SpinDirection, c: &ContactInput, p: &PairCoefficients| {
        let rolling = RollingOptions {
            model: RollingModel::ConstantTorque,
            lever: LeverArm::SphereRadius,
            direction,
            viscous_ratio: 0.3,
        };
        let (mut shear, mut roll) = (Vec3::zeros(), Vec3::zeros());
        contact_force(p, &rolling, c, &mut shear, &mut roll)
    };
    let close = |a: Vec3, b: Vec3, scale: f64| (a - b).norm() <= 1e-12 * scale;
    // two seeds: R* = r/2
    let limit = mu_r * 0.5 * r * hertz(youngs_eff(&peanut, &peanut), 0.5 * r, delta);
    let spin = Vec3::new(0.0, 5.0, 0.0);
    let co = input(spin, spin, false);
    let own = run(SpinDirection::OwnSpin, &co, &seed_seed);
    let want = -spin.normalize() * limit;
    assert!(
        close(own.rolling_a, want, limit) && close(own.rolling_b, want, limit),
        "{own:?}"
    );
    let relative = run(SpinDirection::Relative, &co, &seed_seed);
    assert_eq!(
        (relative.rolling_a, relative.rolling_b),
        (Vec3::zeros(), Vec3::zeros())
    );
    let counter = input(spin, -spin, false);
    for d in [SpinDirection::OwnSpin, SpinDirection::Relative] {
        let o = run(d, &counter, &seed_seed);
        assert!(
            close(o.rolling_a, want, limit) && close(o.rolling_b, -want, limit),
            "{d:?}: {o:?}"
        );
    }
    // a seed on a plate: R* = r
    let limit = mu_r * r * hertz(youngs_eff(&peanut, &steel), r, delta);
    let tilted = Vec3::new(2.0, -1.0, 2.0);
    for d in [SpinDirection::OwnSpin, SpinDirection::Relative] {
        let o = run(d, &input(tilted, Vec3::zeros(), true), &seed_plate);
        assert!(
            close(o.rolling_a, -tilted / 3.0 * limit, limit),
            "{d:?}: {o:?}"
        );
        assert_eq!(o.rolling_limit_b, 0.0, "{d:?}: the plate holds nothing");
    }
}

/// A steel ball (5 mm radius, stiff enough that its overlap under its own weight, about 2e-8 m,
/// does not shift the lever arms) released rolling without slip at 0.2 m/s on a steel plate
/// with the constant-directional torque mu_r R F_n (mu_r 0.2): the torque and the friction
/// force that keeps it rolling give dv/dt = -mu_r R m g R / (I + m R^2) = -(5/7) mu_r g for a
/// solid sphere (I = 2/5 m R^2). Measured between 10 and 60 ms (after the normal contact has
/// settled), with each direction rule (on a fixed plate both see the ball's own spin): 0.1 %
/// (they agree to about 1e-4; the margin is for the tangential spring's small oscillation
/// riding on the velocity). The same ball spinning about the plate normal (a drilling spin,
/// no rolling and no slip) loses spin at dw/dt = -mu_r R m g / I = -(5/2) mu_r g / R, also
/// to 0.1 %.
#[test]
fn ball_on_a_steel_plate_decelerates_at_five_sevenths_mu_r_g() {
    let (r, mu_r, v0) = (5.0e-3, 0.2, 0.2);
    let g = 9.81;
    for direction in [SpinDirection::OwnSpin, SpinDirection::Relative] {
        for drilling in [false, true] {
            let options = ContactOptions {
                rolling: RollingOptions {
                    model: RollingModel::ConstantTorque,
                    lever: LeverArm::SphereRadius,
                    direction,
                    viscous_ratio: 0.3,
                },
                ..ContactOptions::default()
            };
            let mut w = World::new(1e-6, 1e-4, options).unwrap();
            let steel = Material::steel();
            w.add_material(steel.clone()).unwrap();
            w.set_interaction(Interaction {
                a: "steel".into(),
                b: "steel".into(),
                restitution: 0.5,
                static_friction: 0.5,
                rolling_friction: mu_r,
                cohesion: 0.0,
            })
            .unwrap();
            w.add_wall(
                "plate",
                WallShape::Plane {
                    point: Vec3::zeros(),
                    normal: Vec3::z(),
                    half_extents: None,
                },
                "steel",
                Motion::fixed(),
            )
            .unwrap();
            let ball = ClumpModel::single_sphere(r, steel.density);
            // the static Hertz overlap under the ball's weight, so it starts at rest normally
            let f = ball.mass * g;
            let delta = (3.0 * f / (4.0 * youngs_eff(&steel, &steel) * r.sqrt())).powf(2.0 / 3.0);
            let t = w.add_seed_type("ball", ball, "steel").unwrap();
            let (vel, omega) = if drilling {
                (Vec3::zeros(), Vec3::new(0.0, 0.0, 80.0))
            } else {
                (
                    Vec3::new(v0, 0.0, 0.0),
                    Vec3::new(0.0, v0 / (r - delta), 0.0),
                )
            };
            let id = w
                .add_seed(
                    t,
                    Vec3::new(0.0, 0.0, r - delta),
                    UnitQuaternion::identity(),
                    vel,
                    omega,
                )
                .unwrap()
                .index();
            let mut read = |until: f64| {
                while w.time < until - 0.5 * w.dt {
                    clumpdem::sim::step(&mut w, &mut []).unwrap();
                }
                (w.bodies.vel[id].x, w.bodies.omega[id].z)
            };
            let (t1, t2) = (0.01, 0.06);
            let (a, b) = (read(t1), read(t2));
            let label = format!("{direction:?}, drilling {drilling}");
            if drilling {
                let rate = (a.1 - b.1) / (t2 - t1);
                let want = 2.5 * mu_r * g / r;
                assert!(rel(rate, want) < 1e-3, "{label}: {rate} vs {want} rad/s2");
            } else {
                let rate = (a.0 - b.0) / (t2 - t1);
                let want = 5.0 / 7.0 * mu_r * g;
                assert!(rel(rate, want) < 1e-3, "{label}: {rate} vs {want} m/s2");
            }
        }
    }
}
