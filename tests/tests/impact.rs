//! Head-on impacts of a linear spring–dashpot contact against the analytic
//! damped-oscillator answer: contact duration t_c = π/sqrt(k/m* − (c/2m*)²)
//! and restitution coefficient e (the dashpot is set from e).

use dem_contact::law::CohesiveFrictional;
use dem_contact::Vec3;
use dem_core::World;
use dem_tests::*;

type W = World<CohesiveFrictional>;

/// Overlap of the impact, from the positions alone, m.
fn overlap(w: &W, against_wall: bool) -> f64 {
    if against_wall {
        RADIUS - w.spheres().position()[0].z
    } else {
        2.0 * RADIUS - (w.spheres().position()[1] - w.spheres().position()[0]).norm()
    }
}

/// Approach velocity, m/s.
fn approach(w: &W, against_wall: bool) -> f64 {
    if against_wall {
        -w.spheres().velocity()[0].z
    } else {
        w.spheres().velocity()[0].x - w.spheres().velocity()[1].x
    }
}

/// Measured (contact duration, restitution) and the analytic duration of one impact.
struct Impact {
    duration_s: f64,
    restitution: f64,
    analytic_duration_s: f64,
}

/// Approach speed of each body, m/s.
const V0: f64 = 0.5;
/// Time steps per analytic contact duration.
const STEPS_PER_CONTACT: f64 = 200.0;

fn impact(e: f64, against_wall: bool) -> Impact {
    let mut mat = material(0.3, 0.5);
    mat.restitution = Some(e);
    let m = sphere_mass(RADIUS, DENSITY);
    let k = YOUNG * RADIUS; // kn = E·R for equal spheres and for a sphere on a wall
    let m_reduced = if against_wall { m } else { 0.5 * m };
    let tc = contact_duration(k, m_reduced, e);
    let dt = tc / STEPS_PER_CONTACT;
    let (mut world, mat) = cf_world(free_space(dt), mat);
    // Start a non-integer number of steps before touching.
    let gap = 7.37 * V0 * dt;
    if against_wall {
        add_floor(&mut world, 0.0, mat);
        add_free(&mut world, Vec3::new(0.0, 0.0, RADIUS + gap), RADIUS, mat, Vec3::new(0.0, 0.0, -V0), Vec3::zeros());
    } else {
        add_free(&mut world, Vec3::new(-RADIUS - gap, 0.0, 0.0), RADIUS, mat, Vec3::new(V0, 0.0, 0.0), Vec3::zeros());
        add_free(&mut world, Vec3::new(RADIUS + gap, 0.0, 0.0), RADIUS, mat, Vec3::new(-V0, 0.0, 0.0), Vec3::zeros());
    }
    let v_in = approach(&world, against_wall);
    let mut samples = vec![(world.time_s(), overlap(&world, against_wall))];
    let total = (3.0 * STEPS_PER_CONTACT) as usize;
    for _ in 0..total {
        world.step();
        samples.push((world.time_s(), overlap(&world, against_wall)));
    }
    assert!(samples.last().unwrap().1 < 0.0, "still in contact");
    let (start, end) = contact_window(&samples).expect("an impact");
    let v_out = -approach(&world, against_wall);
    Impact { duration_s: end - start, restitution: v_out / v_in, analytic_duration_s: tc }
}

fn check(against_wall: bool) {
    let what = if against_wall { "sphere-wall" } else { "sphere-sphere" };
    for e in [0.5, 0.8, 1.0] {
        let r = impact(e, against_wall);
        let t_err = rel_err(r.duration_s, r.analytic_duration_s);
        let e_err = rel_err(r.restitution, e);
        println!(
            "{what} e = {e}: t_c measured {:.6e} s, analytic {:.6e} s (rel. err. {t_err:.2e}); \
             restitution measured {:.6} (rel. err. {e_err:.2e})",
            r.duration_s, r.analytic_duration_s, r.restitution
        );
        assert!(t_err < 0.01, "{what} e = {e}: contact duration off by {t_err}");
        assert!(e_err < 0.01, "{what} e = {e}: restitution off by {e_err}");
    }
}

#[test]
fn head_on_sphere_sphere() {
    check(false);
}

#[test]
fn head_on_sphere_wall() {
    check(true);
}
