//! Rolling resistance: a sphere rolling without slipping on a plane, with the
//! rolling spring at its plastic limit M = η·R·Fn (Fn = m·g), decelerates at
//! a = M / (R·(m + I/R²)) = (5/7)·η·g.

use dem_contact::Vec3;
use dem_tests::*;

const ETA: f64 = 0.1;
const V0: f64 = 0.1;

#[test]
fn rolling_sphere_decelerates_at_five_sevenths_eta_g() {
    let mut mat = material(0.3, 0.5);
    mat.rolling_friction = ETA;
    // Soft enough that the rolling spring needs ~100 steps to reach its limit.
    mat.rolling_stiffness = 0.002;
    // Dashpots damp the normal and tangential contact oscillations.
    mat.restitution = Some(0.3);
    let g = 9.81;
    let m = sphere_mass(RADIUS, DENSITY);
    let kn = YOUNG * RADIUS;
    let dt = 0.2 * mat.p_wave_time_s(RADIUS);
    let (mut world, mat) = cf_world(settings(gravity(), 0.0, dt), mat);
    add_floor(&mut world, 0.0, mat);
    // At the static overlap m·g/kn, rolling without slip along +x.
    let z0 = RADIUS - m * g / kn;
    add_free(
        &mut world,
        Vec3::new(0.0, 0.0, z0),
        RADIUS,
        mat,
        Vec3::new(V0, 0.0, 0.0),
        Vec3::new(0.0, V0 / RADIUS, 0.0),
    );
    let expected = 5.0 / 7.0 * ETA * g;
    let stop_time = V0 / expected;
    let (mut t, mut v, mut plastic_from) = (Vec::new(), Vec::new(), None);
    let (mut slips, mut max_mobilised) = (Vec::new(), 0.0f64);
    while world.time_s() < 0.8 * stop_time {
        world.step();
        let k = world.wall_pairs().results().iter().position(|r| r.alive).expect("in contact");
        let r = &world.wall_pairs().results()[k];
        let rolling_moment = world.wall_pairs().states()[k].as_ref().expect("a contact holds state").rolling_moment;
        let limit = ETA * RADIUS * r.normal_force_n.abs();
        let at_limit = rolling_moment.norm() >= limit * (1.0 - 1e-9);
        if at_limit && plastic_from.is_none() {
            plastic_from = Some(world.time_s());
        }
        if plastic_from.is_some() {
            assert!(at_limit, "rolling spring left its plastic limit at t = {}", world.time_s());
            // Velocities are at half steps.
            t.push(world.time_s() - 0.5 * dt);
            v.push(world.spheres().velocity()[0].x);
            let s = world.spheres();
            slips.push((s.velocity()[0].x - s.angular_velocity()[0].y * (RADIUS - r.overlap_m)) / s.velocity()[0].x);
            max_mobilised = max_mobilised.max(r.shear_force_n / (0.5 * r.normal_force_n));
        }
    }
    let plastic_from = plastic_from.expect("the rolling moment reached its limit");
    // Skip the first 10 % of the plastic phase (tangential transient).
    let skip = t.len() / 10;
    let (slope, _) = linear_fit(&t[skip..], &v[skip..]);
    let max_slip = slips[skip..].iter().fold(0.0f64, |a, s| a.max(s.abs()));
    let err = rel_err(-slope, expected);
    println!(
        "plastic from t = {plastic_from:.4e} s (stop at {stop_time:.4} s); deceleration {:.6} m/s², \
         (5/7) η g = {expected:.6} m/s² (rel. err. {err:.2e}); largest slip / v = {max_slip:.2e}, largest Fs/(μ Fn) = {max_mobilised:.3}; \
         fitted over {} steps",
        -slope,
        t.len() - skip
    );
    assert!(plastic_from < 0.1 * stop_time);
    assert!(max_mobilised < 1.0, "the sphere slides");
    assert!(max_slip < 1e-3, "the sphere does not roll");
    assert!(err < 0.02, "deceleration {} vs {expected}", -slope);
}
