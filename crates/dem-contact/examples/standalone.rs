//! dem-contact on its own: a head-on impact of two glass spheres on plain
//! vectors, with the broad phase, the contact store, the geometry, the
//! cohesive-frictional law and a hand-written leapfrog loop.
//!
//! Two spheres of radius 1 mm approach at 0.1 m/s each (a third one lies
//! far away and never touches). A linear spring kn with a dashpot set from
//! a restitution coefficient e is a damped oscillator of the overlap, so
//! the contact lasts t_c = π·sqrt(m*/kn) / sqrt(1 − ζ²) (m* the reduced
//! mass, ζ the damping ratio of e; ζ = 0 without dashpot) and the spheres
//! leave with e times their approach speed. The impact is run without a
//! dashpot and with e = 0.5; the measured duration and restitution are
//! printed beside the analytic ones, and the program exits with status 1
//! if any differs by more than 1 %.
//!
//! `cargo run --release --example standalone`

use dem_contact::broad_phase::{default_broad_phase, SkinTracker};
use dem_contact::geometry::{sphere_sphere, BodyMotion};
use dem_contact::law::{CohesiveFrictional, CohesiveState};
use dem_contact::material::damping_ratio_from_restitution;
use dem_contact::mechanics::{contact_torques, reduced_mass_kg};
use dem_contact::{ContactKinematics, ContactLaw, ContactStore, Material, PairInfo, Vec3};
use std::f64::consts::PI;
use std::process::ExitCode;

/// Radius (m), density (kg/m³), Young's modulus (Pa) and approach speed
/// of each sphere (m/s).
const RADIUS_M: f64 = 1e-3;
const DENSITY_KG_M3: f64 = 2500.0;
const YOUNG_PA: f64 = 1e8;
const SPEED_M_S: f64 = 0.1;
/// Largest relative error accepted against the analytic answers.
const TOLERANCE: f64 = 0.01;

/// The spheres, one slot each, in SI units.
struct Spheres {
    position: Vec<Vec3>,
    velocity: Vec<Vec3>,
    angular_velocity: Vec<Vec3>,
    radius: Vec<f64>,
    mass_kg: Vec<f64>,
}

impl Spheres {
    fn motion(&self, i: usize) -> BodyMotion {
        BodyMotion { center: self.position[i], velocity: self.velocity[i], angular_velocity: self.angular_velocity[i] }
    }
}

/// What one impact gave.
struct Impact {
    duration_s: f64,
    restitution: f64,
    largest_torque_n_m: f64,
}

/// Runs the impact with time step `dt_s`; `restitution: None` means no dashpot.
fn impact(restitution: Option<f64>, dt_s: f64) -> Impact {
    let mut glass = Material::frictional("glass", DENSITY_KG_M3, YOUNG_PA, 0.3, 0.5);
    glass.restitution = restitution;
    let law = CohesiveFrictional::default();
    let mass = DENSITY_KG_M3 * 4.0 / 3.0 * PI * RADIUS_M.powi(3);
    let inertia = 0.4 * mass * RADIUS_M * RADIUS_M;
    // Sphere 0 and 1 start 20 µm apart on the x axis; sphere 2 is far away.
    let gap_m = 2e-5;
    let mut s = Spheres {
        position: vec![Vec3::zeros(), Vec3::new(2.0 * RADIUS_M + gap_m, 0.0, 0.0), Vec3::new(0.0, 0.1, 0.0)],
        velocity: vec![Vec3::new(SPEED_M_S, 0.0, 0.0), Vec3::new(-SPEED_M_S, 0.0, 0.0), Vec3::zeros()],
        angular_velocity: vec![Vec3::zeros(); 3],
        radius: vec![RADIUS_M; 3],
        mass_kg: vec![mass; 3],
    };
    let active = [true; 3];
    let mut broad_phase = default_broad_phase();
    let mut skin = SkinTracker::new(0.1 * RADIUS_M);
    let mut store: ContactStore<CohesiveState> = ContactStore::new();
    let mut candidates = Vec::new();

    let approach_speed = (s.velocity[0] - s.velocity[1]).x;
    let (mut first_touch_s, mut last_touch_s) = (None, None);
    let mut largest_torque_n_m: f64 = 0.0;
    let mut time_s = 0.0;
    while time_s < 1e-3 && last_touch_s.is_none() {
        // Broad phase when a sphere has moved half the skin; states carried over.
        if skin.needs_rebuild(&s.position, &active) {
            broad_phase.find_pairs(&s.position, &s.radius, &active, skin.skin_m(), &mut candidates);
            store.rebuild(&candidates, &law);
            skin.record(&s.position);
        }
        // Contacts: forces and torques on both bodies.
        let mut force = vec![Vec3::zeros(); s.position.len()];
        let mut torque = vec![Vec3::zeros(); s.position.len()];
        let (pairs, states) = store.slots_mut();
        for (&[i, j], state) in pairs.iter().zip(states.iter_mut()) {
            let (i, j) = (i as usize, j as usize);
            let Some(geometry) = sphere_sphere(&s.position[i], s.radius[i], &s.position[j], s.radius[j]) else {
                continue;
            };
            if state.is_none() && geometry.overlap_m <= 0.0 {
                continue;
            }
            let info = PairInfo {
                material_1: &glass,
                material_2: &glass,
                radius_1_m: s.radius[i],
                radius_2_m: s.radius[j],
                reduced_mass_kg: reduced_mass_kg(s.mass_kg[i], s.mass_kg[j]),
                with_wall: false,
            };
            let kinematics = ContactKinematics::new(geometry, &s.motion(i), &s.motion(j));
            let state_now = state.get_or_insert_with(|| law.new_contact(&info, &kinematics));
            let out = law.compute(&info, &kinematics, state_now, dt_s);
            if out.alive {
                first_touch_s.get_or_insert(time_s);
                let torques =
                    contact_torques(&geometry.point, &s.position[i], &s.position[j], &out.force_on_1, &out.moment_on_1);
                force[i] += out.force_on_1;
                force[j] -= out.force_on_1;
                torque[i] += torques[0];
                torque[j] += torques[1];
                largest_torque_n_m = largest_torque_n_m.max(torques[0].norm()).max(torques[1].norm());
            } else {
                // The contact has ended: its state goes.
                *state = None;
                if first_touch_s.is_some() {
                    last_touch_s = Some(time_s);
                }
            }
        }
        // Leapfrog: velocities at t + dt/2, then positions at t + dt.
        for i in 0..s.position.len() {
            s.velocity[i] += force[i] * (dt_s / s.mass_kg[i]);
            s.angular_velocity[i] += torque[i] * (dt_s / inertia);
            s.position[i] += s.velocity[i] * dt_s;
        }
        time_s += dt_s;
    }
    let duration_s = match (first_touch_s, last_touch_s) {
        (Some(start), Some(end)) => end - start,
        _ => f64::NAN,
    };
    let leaving_speed = (s.velocity[1] - s.velocity[0]).x;
    Impact { duration_s, restitution: leaving_speed / approach_speed, largest_torque_n_m }
}

fn main() -> ExitCode {
    let mass = DENSITY_KG_M3 * 4.0 / 3.0 * PI * RADIUS_M.powi(3);
    let m_star = reduced_mass_kg(mass, mass);
    let kn = YOUNG_PA * RADIUS_M; // equal spheres: kn = E·R
    let undamped_s = PI * (m_star / kn).sqrt();
    let dt_s = undamped_s / 1000.0;
    println!("head-on impact of two glass spheres, R = {RADIUS_M} m, E = {YOUNG_PA:e} Pa, v = ±{SPEED_M_S} m/s");
    println!("m* = {m_star:.6e} kg, kn = {kn:.6e} N/m, pi*sqrt(m*/kn) = {undamped_s:.6e} s, dt = {dt_s:.3e} s");
    println!(
        "{:>12} {:>14} {:>14} {:>9} {:>12} {:>12} {:>9}",
        "e set", "t_c (s)", "analytic (s)", "error", "e measured", "analytic", "error"
    );
    let mut all_close = true;
    for restitution in [None, Some(0.5)] {
        let zeta = restitution.map_or(0.0, damping_ratio_from_restitution);
        let expected_s = undamped_s / (1.0 - zeta * zeta).sqrt();
        let expected_e = restitution.unwrap_or(1.0);
        let got = impact(restitution, dt_s);
        let duration_error = (got.duration_s - expected_s).abs() / expected_s;
        let restitution_error = (got.restitution - expected_e).abs() / expected_e;
        let label = restitution.map_or("none".to_string(), |e| e.to_string());
        println!(
            "{label:>12} {:>14.6e} {expected_s:>14.6e} {:>8.3}% {:>12.6} {expected_e:>12.6} {:>8.3}%",
            got.duration_s,
            100.0 * duration_error,
            got.restitution,
            100.0 * restitution_error
        );
        // Head-on: the force passes through both centres, no torque.
        all_close &= duration_error <= TOLERANCE && restitution_error <= TOLERANCE && got.largest_torque_n_m <= 1e-15;
    }
    if all_close {
        println!("duration and restitution within {}% of the analytic values", 100.0 * TOLERANCE);
        ExitCode::SUCCESS
    } else {
        eprintln!("a measured value is more than {}% from the analytic one", 100.0 * TOLERANCE);
        ExitCode::FAILURE
    }
}
