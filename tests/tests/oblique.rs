//! Oblique impact of a sphere on a wall (no gravity, no damping, no rolling
//! resistance) against rigid-body impulse theory.
//!
//! * Gross sliding (tan θ = v_t/v_n > (7/2)·μ·(1 + e)): the contact slides
//!   throughout, the tangential impulse is μ times the normal one, so
//!   Δv_t = −μ(1 + e)·v_n and ω = 5μ(1 + e)·v_n/(2R).
//! * Sticking: with ks/kn = 2/7 the tangential contact oscillator (effective
//!   mass m/3.5) has the same frequency as the normal one, so for
//!   tan θ < (7/2)·μ the ratio Ft/Fn stays ν·tan θ < μ (it drifts up only
//!   in the last steps, as Fn → 0, from the lever arm R − δ): the contact
//!   never slides, the tangential impulse stays below μ × the normal one,
//!   and the contact point's tangential velocity is reversed
//!   (v_t' = 3/7·v_t, ω'R = 10/7·v_t) instead of following the sliding law.
//! * The smallest incidence at which the contact slides at every step is
//!   found by bisection on tan θ; with the tangential spring it is not the
//!   rigid-body limit (7/2)·μ·(1 + e) but max(μ/ν, 7μ − μ/ν) for e = 1
//!   (see [`transition_to_gross_sliding`]).

use dem_contact::Vec3;
use dem_tests::*;

const MU: f64 = 0.3;
const VN: f64 = 0.5;
/// A stiff contact (largest overlap 0.16 % of R), so that the lever arm of the
/// friction force, R − δ (the contact point is on the wall), is close to the
/// rigid-body R: with E = 1e7 Pa (δ_max = 1.6 % of R) the spin comes out
/// 1.3 % low, the stick/slip transition for ν = 0.3 moves 1.8 % lower, and
/// the sticking contact reaches the Coulomb limit in its last steps.
const STIFF: f64 = 1e9;

/// What one impact did.
#[derive(Debug)]
struct Rebound {
    /// Tangential (x) velocity after the impact, m/s.
    vt: f64,
    /// Normal (z) velocity after the impact, m/s (positive: away from the wall).
    vn: f64,
    /// Spin about y after the impact, rad/s.
    spin: f64,
    /// Impulses of the contact on the sphere: tangential (−x), normal (+z), N·s.
    impulse_t: f64,
    impulse_n: f64,
    /// True if the shear force sat at the Coulomb limit in every step of contact.
    slid_every_step: bool,
    /// True if it did in some step.
    slid_some_step: bool,
    /// Largest |Fs| / (μ·Fn) over the contact.
    max_mobilisation: f64,
}

/// A sphere touching the floor at t = 0 (so the first step of contact has an
/// overlap of exactly v_n·dt) with velocity (v_t, 0, −v_n) and no spin.
fn oblique(tan_theta: f64, stiffness_ratio: f64, restitution: Option<f64>) -> Rebound {
    let mut mat = dem_contact::Material::frictional("stiff", DENSITY, STIFF, stiffness_ratio, MU);
    mat.restitution = restitution;
    let m = sphere_mass(RADIUS, DENSITY);
    let tc = contact_duration(STIFF * RADIUS, m, restitution.unwrap_or(1.0));
    let dt = tc / 400.0;
    let (mut world, mat) = cf_world(free_space(dt), mat);
    add_floor(&mut world, 0.0, mat);
    add_free(&mut world, Vec3::new(0.0, 0.0, RADIUS), RADIUS, mat, Vec3::new(tan_theta * VN, 0.0, -VN), Vec3::zeros());
    let mut impulse = Vec3::zeros();
    let (mut every, mut some, mut max_mob, mut steps_in_contact) = (true, false, 0.0f64, 0);
    for _ in 0..1200 {
        world.step();
        let Some(r) = world.wall_pairs().results().iter().find(|r| r.alive) else {
            continue;
        };
        steps_in_contact += 1;
        impulse += r.force_on_1 * dt;
        let limit = MU * r.normal_force_n.max(0.0);
        let at_limit = r.shear_force_n >= limit * (1.0 - 1e-9);
        every &= at_limit;
        some |= at_limit;
        max_mob = max_mob.max(r.shear_force_n / limit);
    }
    // Spring and dashpot together never exceed the Coulomb limit.
    assert!(max_mob <= 1.0 + 1e-9, "friction above the Coulomb limit: |Fs|/(μ Fn) = {max_mob}");
    assert!(steps_in_contact > 100, "contact resolved in {steps_in_contact} steps");
    assert!(world.wall_pairs().results().iter().all(|r| !r.alive), "still in contact");
    let s = world.spheres();
    Rebound {
        vt: s.velocity()[0].x,
        vn: s.velocity()[0].z,
        spin: s.angular_velocity()[0].y,
        impulse_t: -impulse.x,
        impulse_n: impulse.z,
        slid_every_step: every,
        slid_some_step: some,
        max_mobilisation: max_mob,
    }
}

#[test]
fn gross_sliding_matches_impulse_theory() {
    for restitution in [None, Some(0.8)] {
        let e = restitution.unwrap_or(1.0);
        let limit = 3.5 * MU * (1.0 + e);
        let tan_theta = 3.0 * limit;
        let r = oblique(tan_theta, 0.3, restitution);
        let vt0 = tan_theta * VN;
        let dvt = r.vt - vt0;
        let dvt_theory = -MU * (1.0 + e) * VN;
        let spin_theory = 5.0 * MU * (1.0 + e) * VN / (2.0 * RADIUS);
        println!(
            "e = {e}, tan θ = {tan_theta:.3}: Δv_t {dvt:.6} (theory {dvt_theory:.6}, rel. err. {:.2e}), \
             ω {:.4} rad/s (theory {spin_theory:.4}, rel. err. {:.2e}), v_n' / v_n = {:.5}, \
             P_t / (μ P_n) = {:.5}, slid at every step: {}",
            rel_err(dvt, dvt_theory),
            r.spin,
            rel_err(r.spin, spin_theory),
            r.vn / VN,
            r.impulse_t / (MU * r.impulse_n),
            r.slid_every_step
        );
        assert!(r.slid_every_step, "gross sliding must slide throughout: {r:?}");
        assert!(rel_err(r.vn / VN, e) < 0.01, "normal restitution {}", r.vn / VN);
        assert!(rel_err(dvt, dvt_theory) < 0.02, "Δv_t {dvt} vs {dvt_theory}");
        assert!(rel_err(r.spin, spin_theory) < 0.02, "ω {} vs {spin_theory}", r.spin);
    }
}

#[test]
fn sticking_below_the_limit_never_reaches_coulomb() {
    let nu = 2.0 / 7.0;
    let limit = 3.5 * MU * 2.0; // e = 1
    let tan_theta = 0.25 * limit; // = 1.75 μ: Fs/Fn = ν tan θ = μ/2
    let r = oblique(tan_theta, nu, None);
    let vt0 = tan_theta * VN;
    let slip_after = r.vt - r.spin * RADIUS;
    println!(
        "stick, tan θ = {tan_theta:.4}: max |Fs|/(μ Fn) = {:.6} (theory ν tan θ / μ = {:.6}); \
         P_t/(μ P_n) = {:.6}; v_t'/v_t = {:.6} (spring theory 3/7 = {:.6}, sliding theory {:.6}, rigid stick 5/7); \
         ω'R/v_t = {:.6} (spring theory 10/7 = {:.6}); slip after/before = {:.6}",
        r.max_mobilisation,
        nu * tan_theta / MU,
        r.impulse_t / (MU * r.impulse_n),
        r.vt / vt0,
        3.0 / 7.0,
        (vt0 - 2.0 * MU * VN) / vt0,
        r.spin * RADIUS / vt0,
        10.0 / 7.0,
        slip_after / vt0
    );
    assert!(!r.slid_some_step, "the contact slid: {r:?}");
    // Fs/Fn = ν tan θ = μ/2 except in the last steps, where the lever arm
    // R − δ of the tangential oscillator puts it slightly out of phase with
    // the normal one while Fn → 0.
    assert!(r.max_mobilisation < 1.0, "mobilisation {}", r.max_mobilisation);
    assert!(rel_err(r.impulse_t / (MU * r.impulse_n), nu * tan_theta / MU) < 0.01);
    assert!(r.impulse_t < MU * r.impulse_n, "tangential impulse reached the friction limit");
    assert!(rel_err(r.vt / vt0, 3.0 / 7.0) < 0.02);
    assert!(rel_err(r.spin * RADIUS / vt0, 10.0 / 7.0) < 0.02);
    assert!(rel_err(slip_after / vt0, -1.0) < 0.02, "tangential velocity of the contact point is reversed");
    // Not the sliding answer.
    let sliding_vt = vt0 - MU * 2.0 * VN;
    assert!((r.vt - sliding_vt).abs() > 0.5 * vt0);
}

/// Smallest tan θ at which the contact slides at every step, by bisection.
fn sliding_threshold(nu: f64, lo: f64, hi: f64) -> f64 {
    let (mut lo, mut hi) = (lo, hi);
    assert!(!oblique(lo, nu, None).slid_every_step, "ν = {nu}: slides throughout at tan θ = {lo}");
    assert!(oblique(hi, nu, None).slid_every_step, "ν = {nu}: does not slide throughout at tan θ = {hi}");
    while hi - lo > 1e-4 * hi {
        let mid = 0.5 * (lo + hi);
        if oblique(mid, nu, None).slid_every_step {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    0.5 * (lo + hi)
}

/// With a tangential spring of stiffness ks = ν·kn the contact slides at every
/// instant of an elastic impact (e = 1) when the plastic slip rate
/// v_s − μ·Ḟn/ks stays ≥ 0. While it slides, v_s = v_t − 3.5·μ·v_n·(1 − cos ωt)
/// and μ·Ḟn/ks = (μ/ν)·v_n·cos ωt, so the condition, linear in cos ωt ∈ [−1, 1],
/// is tan θ ≥ max(μ/ν, 7μ − μ/ν). Rigid-body theory (ν → ∞) gives the
/// limit 7μ = (7/2)·μ·(1 + e); a compliant contact slides throughout from
/// a smaller angle, and from there on follows the gross-sliding law.
#[test]
fn transition_to_gross_sliding() {
    let rigid_limit = 3.5 * MU * 2.0;
    for nu in [2.0 / 7.0, 0.3, 0.5] {
        let compliant_limit = (MU / nu).max(7.0 * MU - MU / nu);
        let measured = sliding_threshold(nu, 0.3 * rigid_limit, 1.1 * rigid_limit);
        println!(
            "ν = {nu:.4}: slides at every step from tan θ = {measured:.5}; compliant-contact limit \
             max(μ/ν, 7μ − μ/ν) = {compliant_limit:.5} (rel. diff. {:.2e}); rigid-body limit 3.5 μ (1+e) = \
             {rigid_limit:.5} (ratio measured/rigid {:.4})",
            rel_err(measured, compliant_limit),
            measured / rigid_limit
        );
        assert!(
            rel_err(measured, compliant_limit) < 0.01,
            "ν = {nu}: transition at {measured}, theory {compliant_limit}"
        );
        // From the threshold on, the gross-sliding law holds.
        let r = oblique(1.02 * measured, nu, None);
        assert!(rel_err(r.impulse_t, MU * r.impulse_n) < 1e-3);
    }
}

/// At the rigid-body limit tan θ = (7/2)·μ·(1 + e) the sphere leaves rolling:
/// the slip velocity of the contact point is zero, v_t' = ω'R = 5/7·v_t.
#[test]
fn rolling_departure_at_the_rigid_body_limit() {
    let tan_theta = 3.5 * MU * 2.0;
    let r = oblique(tan_theta, 0.3, None);
    let vt0 = tan_theta * VN;
    println!(
        "tan θ = {tan_theta}: v_t'/v_t = {:.5}, ω'R/v_t = {:.5} (theory 5/7 = {:.5})",
        r.vt / vt0,
        r.spin * RADIUS / vt0,
        5.0 / 7.0
    );
    assert!(rel_err(r.vt / vt0, 5.0 / 7.0) < 0.01);
    assert!(rel_err(r.spin * RADIUS / vt0, 5.0 / 7.0) < 0.01);
}
