//! Domain decomposition: a world split over P ranks (threads standing in for
//! MPI processes, `dem_core::domain::comm::LocalCluster`) steps to the same
//! bits as the world stepped on its own: positions, velocities, spins, wall
//! forces, contact states and bond breaks, for P = 1, 2 and 3, with spheres
//! and triads (clumps) moving through the ranks, and with a servo wall and
//! a wall removed while grains touch it; and a VTK frame written in pieces,
//! one per rank, holds the frame of the world stepped alone.

use dem_contact::law::CohesiveFrictional;
use dem_contact::Vec3;
use dem_core::domain::comm::{Comm, LocalCluster, SingleRank};
use dem_core::domain::{without_bodies, Cut, DomainError, DomainWorld};
use dem_core::{BreakEvent, Servo, ServoArea, WallShape, World};
use dem_tests::*;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// `n` spheres falling in a tall narrow box (z the longest side, so the
/// slabs are cut along z and the spheres fall through several of them),
/// with friction, rolling resistance and dashpots.
fn falling_down_a_chimney(n: usize) -> World<CohesiveFrictional> {
    let mut mat = material(0.3, 0.5);
    mat.rolling_friction = 0.1;
    mat.rolling_stiffness = 1.0;
    mat.restitution = Some(0.5);
    let dt = 0.2 * mat.p_wave_time_s(0.7 * RADIUS);
    let (mut world, mat) = cf_world(settings(gravity(), 0.2, dt), mat);
    let pitch = 2.4 * RADIUS;
    let per_layer = 9;
    let layers = n.div_ceil(per_layer);
    let side = 3.0 * pitch;
    add_box(&mut world, Vec3::zeros(), Vec3::new(side, side, (layers as f64 + 2.0) * pitch), mat);
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for k in 0..n {
        let (layer, cell) = (k / per_layer, k % per_layer);
        let x = Vec3::new(
            (0.5 + (cell % 3) as f64) * pitch,
            (0.5 + (cell / 3) as f64) * pitch,
            (0.5 + layer as f64) * pitch,
        ) + Vec3::from_fn(|_, _| rng.random_range(-0.1 * pitch..0.1 * pitch));
        let r = RADIUS * rng.random_range(0.7..1.0);
        let v = Vec3::new(0.0, 0.0, -rng.random_range(0.0..2.0));
        add_free(&mut world, x, r, mat, v, Vec3::from_fn(|_, _| rng.random_range(-10.0..10.0)));
    }
    world
}

/// `n` spheres flying to and fro along a long box (x its longest side)
/// at 4–8 m/s without gravity, colliding with each other and the ends:
/// each crosses the whole box, through every rank, several times.
fn gas_in_a_tube(n: usize) -> World<CohesiveFrictional> {
    let mut mat = material(0.3, 0.3);
    mat.restitution = Some(0.9);
    let dt = 0.2 * mat.p_wave_time_s(0.7 * RADIUS);
    let (mut world, mat) = cf_world(settings(Vec3::zeros(), 0.0, dt), mat);
    let pitch = 2.4 * RADIUS;
    let length = 24.0 * pitch;
    add_box(&mut world, Vec3::zeros(), Vec3::new(length, 3.0 * pitch, 3.0 * pitch), mat);
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    for k in 0..n {
        let (row, cell) = (k / 9, k % 9);
        let x = Vec3::new(
            (0.5 + 8.0 * row as f64) * pitch,
            (0.5 + (cell % 3) as f64) * pitch,
            (0.5 + (cell / 3) as f64) * pitch,
        );
        let speed = rng.random_range(4.0..8.0) * if rng.random_bool(0.5) { 1.0 } else { -1.0 };
        let v = Vec3::new(speed, rng.random_range(-0.5..0.5), rng.random_range(-0.5..0.5));
        add_free(&mut world, x, RADIUS * rng.random_range(0.7..1.0), mat, v, Vec3::zeros());
    }
    world
}

/// `n` spheres and `n / 3` triads (three-sphere clumps, as the paper's
/// aggregated grains) falling down a tall box (z the longest side) with
/// spin, through the slabs of the ranks, onto a floor where they pile up.
fn triads_down_a_chimney(n: usize) -> World<CohesiveFrictional> {
    let mut mat = material(0.3, 0.5);
    mat.rolling_friction = 0.05;
    mat.rolling_stiffness = 1.0;
    mat.restitution = Some(0.5);
    let dt = 0.2 * mat.p_wave_time_s(0.5 * RADIUS);
    let (mut world, mat) = cf_world(settings(gravity(), 0.2, dt), mat);
    let pitch = 3.0 * RADIUS;
    let layers = n.div_ceil(4);
    let side = 2.0 * pitch;
    add_box(&mut world, Vec3::zeros(), Vec3::new(side, side, (layers as f64 + 2.0) * pitch), mat);
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    for k in 0..n {
        let (layer, cell) = (k / 4, k % 4);
        let x = Vec3::new(
            (0.5 + (cell % 2) as f64) * pitch,
            (0.5 + (cell / 2) as f64) * pitch,
            (0.5 + layer as f64) * pitch,
        );
        let v = Vec3::new(0.0, 0.0, -rng.random_range(1.0..3.0));
        let w = Vec3::from_fn(|_, _| rng.random_range(-20.0..20.0));
        if k % 2 == 0 {
            // A triad: three spheres of 0.45 R in a bent row about x.
            let r = 0.45 * RADIUS;
            let centres = [
                x + Vec3::new(-0.8 * r, -0.4 * r, 0.0),
                x + Vec3::new(0.0, 0.4 * r, 0.0),
                x + Vec3::new(0.8 * r, -0.4 * r, 0.0),
            ];
            world.add_clump(&centres, &[r, r, r], mat, v, w).expect("a triad");
        } else {
            add_free(&mut world, x, RADIUS * rng.random_range(0.5..0.9), mat, v, w);
        }
    }
    world
}

/// A cemented column of 3 × 3 × `layers` touching spheres, its bottom layer
/// and top layers pulled apart at 0.5 m/s each: the tensile waves from
/// the two ends meet in the middle, where the column breaks (across the
/// boundary of two ranks).
fn pulled_column(layers: usize) -> World<CohesiveFrictional> {
    let mut world = pulled_column_loose(layers);
    assert!(world.cement(1.05, true) > 9 * layers, "the column is bonded");
    world
}

/// The column of [`pulled_column`] before it is cemented.
fn pulled_column_loose(layers: usize) -> World<CohesiveFrictional> {
    let mut mat = material(0.3, 0.5);
    mat.normal_cohesion_pa = 2e5;
    mat.shear_cohesion_pa = 2e5;
    let dt = 0.2 * mat.p_wave_time_s(RADIUS);
    let (mut world, mat) = cf_world(settings(Vec3::zeros(), 0.1, dt), mat);
    let pitch = 1.98 * RADIUS;
    for layer in 0..layers {
        for cell in 0..9 {
            let x = Vec3::new((cell % 3) as f64 * pitch, (cell / 3) as f64 * pitch, layer as f64 * pitch);
            if layer == 0 {
                add_prescribed(&mut world, x, RADIUS, mat, Vec3::new(0.0, 0.0, -0.5));
            } else if layer == layers - 1 {
                add_prescribed(&mut world, x, RADIUS, mat, Vec3::new(0.0, 0.0, 0.5));
            } else {
                add_free(&mut world, x, RADIUS, mat, Vec3::zeros(), Vec3::zeros());
            }
        }
    }
    world
}

/// What is compared: every sphere's position, velocity and spin, every
/// wall's force, every contact state (as text) and every result.
fn fingerprint(world: &World<CohesiveFrictional>) -> (Vec<u64>, Vec<String>) {
    let mut bits = state_bits(world);
    bits.extend(world.walls().iter().flat_map(|w| w.force.iter().map(|c| c.to_bits()).collect::<Vec<_>>()));
    let pairs = world.sphere_pairs();
    let states = pairs
        .pairs()
        .iter()
        .zip(pairs.states())
        .zip(pairs.results())
        .filter(|((_, s), _)| s.is_some())
        .map(|((p, s), r)| format!("{p:?} {s:?} {r:?}"))
        .collect();
    (bits, states)
}

/// The world of `build` stepped `steps` times on its own: its fingerprint and breaks.
fn alone(build: fn() -> World<CohesiveFrictional>, steps: usize) -> ((Vec<u64>, Vec<String>), Vec<BreakEvent>) {
    let (fingerprint, breaks, _) = alone_counting(build, steps);
    (fingerprint, breaks)
}

/// [`alone`], with the number of sphere contacts summed over the steps.
fn alone_counting(
    build: fn() -> World<CohesiveFrictional>,
    steps: usize,
) -> ((Vec<u64>, Vec<String>), Vec<BreakEvent>, usize) {
    let mut world = build();
    let mut breaks = Vec::new();
    let mut contact_steps = 0;
    for _ in 0..steps {
        world.step();
        breaks.extend(world.take_break_events());
        contact_steps += world.contact_counts().0;
    }
    (fingerprint(&world), breaks, contact_steps)
}

/// The same on `ranks` ranks (threads): the whole world put together at
/// the end, its breaks, and the largest number of ranks any sphere (any
/// clump member, when there are clumps) was owned by.
fn decomposed(
    build: fn() -> World<CohesiveFrictional>,
    steps: usize,
    ranks: usize,
) -> ((Vec<u64>, Vec<String>), Vec<BreakEvent>, usize) {
    decomposed_from(build, steps, ranks, Start::EveryRank)
}

/// Where the ranks' world comes from.
#[derive(Clone, Copy, PartialEq)]
enum Start {
    /// Each rank builds it and keeps its part.
    EveryRank,
    /// Rank 0 builds it and sends each rank its part (and gets the whole back at the end).
    RankZero,
}

fn decomposed_from(
    build: fn() -> World<CohesiveFrictional>,
    steps: usize,
    ranks: usize,
    start: Start,
) -> ((Vec<u64>, Vec<String>), Vec<BreakEvent>, usize) {
    let threads: Vec<_> = LocalCluster::ranks(ranks)
        .into_iter()
        .map(|comm| {
            std::thread::spawn(move || {
                let mut world = match start {
                    Start::EveryRank => DomainWorld::scatter(build(), comm),
                    Start::RankZero => {
                        let whole = (comm.rank() == 0).then(build);
                        DomainWorld::scatter_from_root(whole.as_ref(), comm)
                    }
                }
                .expect("the world splits");
                let mut breaks = Vec::new();
                // The owned spheres' ids, each marked when it is a clump's member.
                let owner_log = |w: &DomainWorld<_, LocalCluster>| -> Vec<(u64, bool)> {
                    let s = w.part().spheres();
                    let member = |i: usize| s.clump()[i] != dem_core::spheres::NO_CLUMP;
                    (0..s.len()).filter(|&i| w.owns(i)).map(|i| (s.id()[i], member(i))).collect()
                };
                let mut owners: Vec<Vec<(u64, bool)>> = vec![owner_log(&world)];
                for _ in 0..steps {
                    world.step().expect("a step");
                    breaks.extend(world.take_break_events().expect("the breaks"));
                    owners.push(owner_log(&world));
                }
                let whole = match start {
                    Start::EveryRank => Some(world.whole().expect("the whole world")),
                    Start::RankZero => world.gather_whole().expect("the whole world"),
                };
                let rank = world.comm().rank();
                assert_eq!(whole.is_some(), start == Start::EveryRank || rank == 0);
                (whole.map(|w| fingerprint(&w)).unwrap_or_default(), breaks, rank, owners)
            })
        })
        .collect();
    let results: Vec<_> = threads.into_iter().map(|t| t.join().expect("a rank")).collect();
    // Ranks each sphere id was owned by, over the run (clump members only,
    // when there are any).
    let mut ranks_of: std::collections::HashMap<u64, std::collections::BTreeSet<usize>> = Default::default();
    let any_member = results.iter().any(|r| r.3.iter().flatten().any(|(_, member)| *member));
    for (_, _, rank, owners) in &results {
        for (id, member) in owners.iter().flatten() {
            if *member || !any_member {
                ranks_of.entry(*id).or_default().insert(*rank);
            }
        }
    }
    let most = ranks_of.values().map(|r| r.len()).max().unwrap_or(0);
    let (fingerprint, breaks, _, _) = results.into_iter().next().expect("rank 0");
    (fingerprint, breaks, most)
}

#[test]
fn spheres_falling_down_a_chimney_on_three_ranks_step_as_on_one() {
    let build = || falling_down_a_chimney(270);
    let steps = 8000;
    let (expected, _) = alone(build, steps);
    for ranks in [1, 2, 3] {
        let (got, _, most) = decomposed(build, steps, ranks);
        assert!(got.0 == expected.0, "{ranks} ranks: positions, velocities, spins or wall forces differ");
        assert!(got.1 == expected.1, "{ranks} ranks: contact states differ");
        assert!(most <= ranks);
    }
    assert!(expected.1.len() > 100, "the spheres touch: {} contacts", expected.1.len());
}

#[test]
fn triads_falling_through_three_ranks_step_as_on_one() {
    let build = || triads_down_a_chimney(120);
    let steps = 12_000;
    let (expected, _, contact_steps) = alone_counting(build, steps);
    assert!(contact_steps > 20_000, "the bodies touch: {contact_steps} contact-steps");
    for ranks in [2, 3] {
        let (got, _, most) = decomposed(build, steps, ranks);
        assert!(got.0 == expected.0, "{ranks} ranks: positions, velocities, spins or wall forces differ");
        assert!(got.1 == expected.1, "{ranks} ranks: contact states differ");
        assert!(most >= 2, "some triad crossed from one rank to another");
    }
    let (got, _, _) = decomposed_from(build, steps, 3, Start::RankZero);
    assert!(got == expected, "shared out by rank 0: the results differ");
}

#[test]
fn spheres_crossing_every_rank_step_as_on_one() {
    let build = || gas_in_a_tube(27);
    let steps = 8000;
    let (expected, _) = alone(build, steps);
    let (got, _, most) = decomposed(build, steps, 3);
    assert!(got.0 == expected.0, "positions, velocities, spins or wall forces differ");
    assert!(got.1 == expected.1, "contact states differ");
    assert_eq!(most, 3, "some sphere was owned by each of the three ranks");
}

#[test]
fn a_bonded_column_breaks_across_ranks_as_on_one() {
    let build = || pulled_column(12);
    let steps = 5000;
    let (expected, expected_breaks) = alone(build, steps);
    let middle = 5.5 * 1.98 * RADIUS;
    let near_middle = expected_breaks.iter().filter(|b| (b.position.z - middle).abs() < 2.0 * RADIUS).count();
    assert!(near_middle >= 9, "the column breaks in the middle: {near_middle} of {} breaks", expected_breaks.len());
    for ranks in [2, 3] {
        let (got, breaks, _) = decomposed(build, steps, ranks);
        assert!(got.0 == expected.0, "{ranks} ranks: positions, velocities or spins differ");
        assert!(got.1 == expected.1, "{ranks} ranks: bond states differ");
        assert_eq!(breaks, expected_breaks, "{ranks} ranks: the breaks differ");
    }
    let (got, breaks, _) = decomposed_from(build, steps, 3, Start::RankZero);
    assert!(got == expected, "shared out by rank 0: the results differ");
    assert_eq!(breaks, expected_breaks);
}

/// A pair of the pulled column across its middle, where two ranks meet,
/// and a shear force given to it after the cementation, N.
const SHEARED_PAIR: ([u32; 2], Vec3) = ([49, 58], Vec3::new(2e-3, -1e-3, 0.0));

/// The pulled column cemented on one rank, its bonds keeping the force of
/// their overlaps, and [`SHEARED_PAIR`] sheared.
fn column_cemented_alone() -> World<CohesiveFrictional> {
    let mut world = pulled_column_loose(12);
    assert!(world.cement(1.0, false) > 9 * 12, "the column is bonded");
    let (pair, force) = SHEARED_PAIR;
    let k = world.sphere_pairs().find(pair).expect("the pair touches");
    assert!(world.set_sphere_pair_shear_force(k, force));
    world
}

#[test]
fn a_column_built_and_cemented_on_its_ranks_breaks_as_one_cemented_whole() {
    let steps = 3000;
    let start = column_cemented_alone();
    let (bonds_alone, totals_alone) = (start.bond_count(), start.sphere_totals(&|_| true));
    let finals_alone = format!("{:?}", start.final_spheres());
    let (expected, expected_breaks) = alone(column_cemented_alone, steps);
    assert!(!expected_breaks.is_empty(), "the column breaks");
    for ranks in [2, 3] {
        let threads: Vec<_> = LocalCluster::ranks(ranks)
            .into_iter()
            .map(|comm| {
                std::thread::spawn(move || {
                    // Every rank builds only the spheres it is to own.
                    let whole = pulled_column_loose(12);
                    let s = whole.spheres();
                    let cut = Cut::of_spheres(s.position(), s.radius(), comm.size(), whole.settings().skin_m)
                        .expect("the column splits");
                    let mut own = without_bodies(&whole);
                    let mut global = Vec::new();
                    for i in (0..s.len()).filter(|&i| cut.owner(&s.position()[i]) == comm.rank()) {
                        let (x, v, w) = (s.position()[i], s.velocity()[i], s.angular_velocity()[i]);
                        own.add_sphere(x, s.radius()[i], s.material()[i], v, w, s.motion()[i]).expect("a sphere");
                        global.push(i as u64);
                    }
                    let mut part = DomainWorld::from_own(own, global, cut, comm).expect("the parts");
                    let bonds = part.cement(false).expect("the cementation");
                    let (pair, force) = SHEARED_PAIR;
                    let sheared = part.set_pair_shear_force(pair.map(u64::from), force);
                    let sheared: usize = part.gathered(&sheared).expect("a gather").into_iter().map(usize::from).sum();
                    let totals = part.sphere_totals().expect("the totals");
                    let finals = part.gather_final_spheres().expect("the final spheres").map(|f| format!("{f:?}"));
                    let mut breaks = Vec::new();
                    for _ in 0..steps {
                        part.step().expect("a step");
                        breaks.extend(part.take_break_events().expect("the breaks"));
                    }
                    let fingerprint = fingerprint(&part.whole().expect("the whole world"));
                    (bonds, sheared, totals, finals, breaks, fingerprint)
                })
            })
            .collect();
        let results: Vec<_> = threads.into_iter().map(|t| t.join().expect("a rank")).collect();
        let (bonds, sheared, totals, finals, breaks, got) = &results[0];
        assert_eq!(*bonds, bonds_alone, "{ranks} ranks: the bonds made");
        assert_eq!(*sheared, 1, "{ranks} ranks: the sheared pair is counted once");
        assert_eq!(totals.mass_kg.value().to_bits(), totals_alone.mass_kg.value().to_bits());
        assert_eq!(totals.top_m.to_bits(), totals_alone.top_m.to_bits());
        assert_eq!(finals.as_ref(), Some(&finals_alone), "{ranks} ranks: rank 0 gathers every sphere in order");
        assert!(results[1..].iter().all(|r| r.3.is_none()), "only rank 0 gathers");
        assert!(got.0 == expected.0, "{ranks} ranks: positions, velocities or spins differ");
        assert!(got.1 == expected.1, "{ranks} ranks: bond states differ");
        assert_eq!(*breaks, expected_breaks, "{ranks} ranks: the breaks differ");
    }
}

#[test]
fn the_whole_world_of_one_rank_steps_on_as_the_original() {
    // A world put together from its parts (pairs rebuilt at its next step)
    // continues to the same bits as the original: what a checkpoint of a
    // decomposed run relies on.
    let build = || pulled_column(8);
    let (expected, expected_breaks) = alone(build, 1200);
    let mut world = DomainWorld::scatter(build(), SingleRank).unwrap();
    let mut breaks = Vec::new();
    for _ in 0..600 {
        world.step().unwrap();
        breaks.extend(world.take_break_events().unwrap());
    }
    let mut whole = world.whole().unwrap();
    for _ in 0..600 {
        whole.step();
        breaks.extend(whole.take_break_events());
    }
    assert!(fingerprint(&whole) == expected);
    assert_eq!(breaks, expected_breaks);
}

#[test]
fn too_many_ranks_for_the_domain_are_refused() {
    let comms = LocalCluster::ranks(40);
    let refusals: Vec<_> = comms
        .into_iter()
        .map(|c| {
            std::thread::spawn(move || match DomainWorld::scatter(pulled_column(12), c) {
                Err(DomainError::TooManyRanks { most, .. }) => Ok(most),
                Err(e) => Err(e.to_string()),
                Ok(_) => Err("accepted".to_string()),
            })
        })
        .collect();
    for t in refusals {
        let most = t.join().unwrap().expect("refused as too many");
        assert!((2..40).contains(&most), "at most {most} ranks");
    }
}

/// [`falling_down_a_chimney`] with a servo side wall (the box's x = max
/// face, held at half the grains' weight over that face, moving at most
/// 0.5 m/s) that the grains touch at every height (so on every rank), and
/// a second wall in the place of the other x face, taken away at 0.12 s
/// while grains lean on it (their contacts with it end then, on every rank).
fn servo_wall_on_a_chimney() -> World<CohesiveFrictional> {
    let mut world = falling_down_a_chimney(270);
    let weight = world.spheres().mass().iter().sum::<f64>() * 9.81;
    let servo = Servo {
        target_stress_pa: 1.0,
        area: ServoArea::BetweenWalls { first: [2, 3], second: [4, 5] },
        gain: Servo::DEFAULT_GAIN,
        max_speed_m_s: 0.5,
    };
    let area = world.servo_area_m2(&servo.area).expect("the box's x face");
    let servo = Servo { target_stress_pa: 0.5 * weight / area, ..servo };
    world.set_servo(SERVO_WALL, Some(servo)).expect("a servo wall");
    let mut twin = world.walls()[0].clone();
    twin.name = "twin of box.xmin".into();
    twin.remove_at_s = Some(0.12);
    world.add_wall(twin).expect("a second side wall");
    world
}

/// The x = max face of [`add_box`]'s walls, and the wall added after them.
const SERVO_WALL: usize = 1;
const TWIN: usize = 6;

fn wall_x(world: &World<CohesiveFrictional>) -> f64 {
    match world.walls()[SERVO_WALL].shape {
        WallShape::Plane { point, .. } => point.x,
        WallShape::Cylinder { .. } => unreachable!("the wall is a plane"),
    }
}

#[test]
fn a_servo_wall_and_a_removed_wall_act_on_ranks_as_on_one() {
    let steps = 12_000;
    let mut world = servo_wall_on_a_chimney();
    let start = wall_x(&world);
    for _ in 0..steps {
        world.step();
    }
    assert!(start - wall_x(&world) > 0.002, "the servo wall moved in: {} m", start - wall_x(&world));
    assert!(world.walls()[SERVO_WALL].force.x > 0.0, "and presses on the grains");
    assert!(!world.walls()[TWIN].active, "the second side wall is gone");
    let expected = fingerprint(&world);
    for ranks in [2, 3] {
        let (got, _, _) = decomposed(servo_wall_on_a_chimney, steps, ranks);
        assert!(got.0 == expected.0, "{ranks} ranks: positions, velocities, spins or wall forces differ");
        assert!(got.1 == expected.1, "{ranks} ranks: contact states differ");
    }
}

/// The whole world's figures (kinetic energy, mean contact force,
/// unbalanced force, counts) every 500 steps, as bits.
fn figures_bits(f: &dem_core::measures::Figures) -> [u64; 6] {
    [
        f.kinetic_energy_j.to_bits(),
        f.mean_contact_force_n.to_bits(),
        f.unbalanced_force_ratio.to_bits(),
        f.contacts.0 as u64,
        f.contacts.1 as u64,
        f.bonds as u64,
    ]
}

/// The measures of a sample as bits: stress, fabric, coordination,
/// porosity and counts.
fn sample_bits(m: &dem_core::sample::SampleMeasures) -> Vec<u64> {
    let tensors = m.stress_pa.iter().chain(m.fabric.iter()).map(|v| v.to_bits());
    let scalars = [m.mechanical_coordination.to_bits(), m.porosity.to_bits()];
    tensors.chain(scalars).chain([m.spheres as u64, m.sphere_contacts as u64]).collect()
}

/// A box holding the lower half of `world`'s spheres (by their centres at
/// the start), across the slabs of every rank.
fn lower_half(world: &World<CohesiveFrictional>) -> (Vec3, Vec3) {
    let centres = world.spheres().position();
    let lo = centres.iter().fold(Vec3::repeat(f64::INFINITY), |a, c| a.inf(c)) - Vec3::repeat(RADIUS);
    let hi = centres.iter().fold(Vec3::repeat(f64::NEG_INFINITY), |a, c| a.sup(c)) + Vec3::repeat(RADIUS);
    (lo, Vec3::new(hi.x, hi.y, 0.5 * (lo.z + hi.z)))
}

#[test]
fn the_figures_reduced_over_ranks_are_those_of_the_whole_world() {
    // Triads (clumps, counted by their owner) and spheres piling up on a
    // floor, and a bonded column breaking: exact sums give the same bits
    // however the terms are split over the ranks, for the figures and for
    // the measures of a sample (stress, fabric, coordination, porosity).
    let builds: [fn() -> World<CohesiveFrictional>; 2] = [|| triads_down_a_chimney(120), || pulled_column(12)];
    for build in builds {
        let (steps, every) = (6000, 500);
        let mut world = build();
        let (min, max) = lower_half(&world);
        let mut expected = Vec::new();
        for k in 1..=steps {
            world.step();
            if k % every == 0 {
                let sample = world.sample_measures(min, max).expect("a box");
                expected.push((figures_bits(&world.figures()), sample_bits(&sample)));
            }
        }
        assert!(expected.iter().any(|f| f.0[3] > 0), "the bodies touch");
        assert!(expected.iter().any(|f| f.1[9 + 9 + 3] > 0), "contacts in the sample: {:?}", expected.last());
        for ranks in [2, 3] {
            let threads: Vec<_> = LocalCluster::ranks(ranks)
                .into_iter()
                .map(|comm| {
                    std::thread::spawn(move || {
                        let mut world = DomainWorld::scatter(build(), comm).expect("the world splits");
                        let mut got = Vec::new();
                        for k in 1..=steps {
                            world.step().expect("a step");
                            world.take_break_events().expect("the breaks");
                            if k % every == 0 {
                                let sample = world.sample_measures(min, max).expect("the sums").expect("a box");
                                got.push((figures_bits(&world.figures().expect("the figures")), sample_bits(&sample)));
                            }
                        }
                        got
                    })
                })
                .collect();
            for t in threads {
                assert_eq!(
                    t.join().expect("a rank"),
                    expected,
                    "{ranks} ranks: every rank has the whole world's figures"
                );
            }
        }
    }
}

/// The rows of a frame's particles and contacts (whole, or in pieces),
/// sorted: the same rows whatever the order of the points and lines.
fn frame_rows(dir: &std::path::Path, extension: &str) -> [Vec<Vec<u64>>; 2] {
    use dem_core::output::vtk_read::{line_rows, point_rows};
    let mut particles = point_rows(&dir.join(format!("vtk/particles_000007.{extension}"))).expect("particles");
    let mut contacts = line_rows(&dir.join(format!("vtk/contacts_000007.{extension}"))).expect("contacts");
    particles.sort();
    contacts.sort();
    [particles, contacts]
}

#[test]
fn a_frame_written_in_pieces_on_three_ranks_is_the_frame_of_one() {
    // Triads (clumps, numbered as in the whole world on every rank) and
    // spheres in a box, and a bonded column breaking: each rank writes the
    // particles it owns and the contacts of its first spheres; together
    // they are the frame of the world stepped alone, point for point and
    // line for line. The centres gathered alone are the whole world's.
    use dem_core::record::frames;
    type Build = fn() -> World<CohesiveFrictional>;
    let cases: [(Build, usize, usize); 2] =
        [(|| triads_down_a_chimney(120), 8000, 240), (|| pulled_column(12), 3000, 108)];
    for (build, steps, spheres) in cases {
        let scratch = std::env::temp_dir().join(format!("dem-pieces-{}-{spheres}", std::process::id()));
        let (alone_dir, pieces_dir) = (scratch.join("alone"), scratch.join("pieces"));
        let mut world = build();
        for _ in 0..steps {
            world.step();
        }
        frames::write_frame(&alone_dir, 7, &world, true).expect("the frame of one");
        let threads: Vec<_> = LocalCluster::ranks(3)
            .into_iter()
            .map(|comm| {
                let dir = pieces_dir.clone();
                std::thread::spawn(move || {
                    let mut part = DomainWorld::scatter(build(), comm).expect("the world splits");
                    for _ in 0..steps {
                        part.step().expect("a step");
                        part.take_break_events().expect("the breaks");
                    }
                    let bounds = part.write_frame_pieces(&dir, 7, true).expect("the pieces");
                    let positions = part.gather_positions().expect("the centres");
                    let whole = part.whole().expect("the whole world");
                    if part.comm().rank() == 0 {
                        frames::write_frame_of_pieces(&dir, 7, &whole, bounds, true, 3).expect("the index");
                        assert!(positions.as_deref() == Some(whole.spheres().position()), "the centres gathered");
                    } else {
                        assert!(positions.is_none(), "rank 0 alone gets the centres");
                    }
                    part.owned_count()
                })
            })
            .collect();
        let owned: Vec<usize> = threads.into_iter().map(|t| t.join().expect("a rank")).collect();
        assert!(owned.iter().all(|&n| n > 0), "every rank owns spheres: {owned:?}");
        let [alone_particles, alone_contacts] = frame_rows(&alone_dir, "vtp");
        let [particles, contacts] = frame_rows(&pieces_dir, "pvtp");
        assert_eq!(particles.len(), spheres, "every sphere once");
        assert!(alone_contacts.len() > 25, "the bodies touch: {} contacts", alone_contacts.len());
        assert!(particles == alone_particles, "the particles of the pieces are those of the frame of one");
        assert!(contacts == alone_contacts, "the contacts of the pieces are those of the frame of one");
        let walls = "vtk/walls_000007.vtp";
        let read = |dir: &std::path::Path| std::fs::read(dir.join(walls)).ok();
        assert_eq!(read(&alone_dir), read(&pieces_dir), "the walls (a box around the triads; none by the column)");
        let _ = std::fs::remove_dir_all(&scratch);
    }
}

#[test]
fn a_world_saved_in_pieces_on_three_ranks_is_put_together_and_steps_on_as_the_original() {
    // Each rank saves the spheres and clumps it owns as a checkpoint file
    // of its own; the whole world put together from them and from its
    // frame (no spheres) is the world stepped alone, and steps on as it.
    use dem_core::checkpoint::{self, Stamp};
    use dem_core::domain::{whole_of_saved, without_bodies, SavedPart, SavedPartsError};
    type Build = fn() -> World<CohesiveFrictional>;
    type Part = SavedPart<<CohesiveFrictional as dem_contact::ContactLaw>::State>;
    let cases: [(Build, usize, usize); 2] =
        [(|| triads_down_a_chimney(120), 6000, 2000), (|| pulled_column(12), 2000, 1500)];
    for (case, (build, steps, more)) in cases.into_iter().enumerate() {
        let scratch = std::env::temp_dir().join(format!("dem-saved-{}-{case}", std::process::id()));
        std::fs::create_dir_all(&scratch).expect("a scratch folder");
        let stamp = Stamp { program_version: "test".into(), law: "cohesive_frictional".into(), input_digest: 7 };
        let threads: Vec<_> = LocalCluster::ranks(3)
            .into_iter()
            .map(|comm| {
                let (dir, stamp) = (scratch.clone(), stamp.clone());
                std::thread::spawn(move || {
                    let mut part = DomainWorld::scatter(build(), comm).expect("the world splits");
                    for _ in 0..steps {
                        part.step().expect("a step");
                        part.take_break_events().expect("the breaks");
                    }
                    let path = dir.join(format!("piece_{}.bin", part.comm().rank()));
                    checkpoint::save(&part.saved_part(), &stamp, &path).expect("the piece saved");
                    let whole = part.whole().expect("the whole world");
                    (part.comm().rank() == 0).then(|| without_bodies(&whole))
                })
            })
            .collect();
        let frames: Vec<_> = threads.into_iter().map(|t| t.join().expect("a rank")).collect();
        let frame = frames.into_iter().flatten().next().expect("rank 0's frame");
        assert_eq!(frame.spheres().len(), 0, "the frame has no spheres");
        let load = |rank: usize| -> Part {
            checkpoint::load(&scratch.join(format!("piece_{rank}.bin")), &stamp).expect("a piece")
        };

        let mut alone = build();
        for _ in 0..steps {
            alone.step();
        }
        let mut whole = whole_of_saved(frame.clone(), (0..3).map(load).collect()).expect("the pieces fit");
        assert!(fingerprint(&whole) == fingerprint(&alone), "case {case}: put together, the world stepped alone");
        for _ in 0..more {
            alone.step();
            whole.step();
        }
        assert!(fingerprint(&whole) == fingerprint(&alone), "case {case}: and it steps on as that world");

        let swapped = whole_of_saved(frame.clone(), vec![load(1), load(0), load(2)]).err();
        assert!(
            matches!(swapped, Some(SavedPartsError::Mismatch { index: 0, rank: 1, ranks: 3, .. })),
            "pieces out of their places are refused"
        );
        let short = whole_of_saved(frame, vec![load(0), load(1)]).err();
        assert!(
            matches!(short, Some(SavedPartsError::Mismatch { expected_ranks: 2, ranks: 3, .. })),
            "a piece missing"
        );
        let _ = std::fs::remove_dir_all(&scratch);
    }
}

#[test]
fn a_bond_stretched_beyond_the_ghost_layer_is_refused_at_a_rebuild() {
    // Two bonded spheres driven apart at 1 m/s each, their bond too strong
    // to break, between two spheres far out that make room for two slabs:
    // alone the world keeps the bond; on two ranks, once it is longer than
    // the ghost layer, a rebuild finds its state lost and both refuse, alike.
    let mut mat = material(0.3, 0.5);
    mat.normal_cohesion_pa = 1e15;
    mat.shear_cohesion_pa = 1e15;
    let dt = 0.2 * mat.p_wave_time_s(RADIUS);
    let build = move || {
        let (mut world, mat) = cf_world(settings(Vec3::zeros(), 0.0, dt), mat.clone());
        for (x, v) in [(-30.0, 0.0), (-0.99, -1.0), (0.99, 1.0), (30.0, 0.0)] {
            add_prescribed(&mut world, Vec3::new(x * RADIUS, 0.0, 0.0), RADIUS, mat, Vec3::new(v, 0.0, 0.0));
        }
        assert_eq!(world.cement(1.05, true), 1, "one bond");
        world
    };
    // 3.5 radii further apart each: the ghost layer is 2.5 radii and the skin.
    let steps = (3.5 * RADIUS / (2.0 * dt)).ceil() as usize;
    let mut alone = build();
    for _ in 0..steps {
        alone.step();
    }
    assert_eq!(alone.bond_count(), 1, "alone, the bond holds");
    let threads: Vec<_> = LocalCluster::ranks(2)
        .into_iter()
        .map(|comm| {
            let build = build.clone();
            std::thread::spawn(move || {
                let mut part = DomainWorld::scatter(build(), comm).expect("the world splits");
                for step in 0..steps {
                    if let Err(e) = part.step() {
                        return Some((step, e));
                    }
                }
                None
            })
        })
        .collect();
    for (rank, refused) in threads.into_iter().map(|t| t.join().expect("a rank")).enumerate() {
        match refused {
            Some((step, DomainError::BeyondGhostLayer { id, ghost_layer_m, .. })) => {
                assert_eq!(id, 1, "rank {rank}: every rank names rank 0's sphere of the two");
                let stretch = 2.0 * step as f64 * dt;
                assert!(stretch > ghost_layer_m - 2.02 * RADIUS, "rank {rank}: stretched {stretch:e} m at step {step}");
            }
            other => panic!("rank {rank}: {:?}", other.map(|(step, e)| (step, e.to_string()))),
        }
    }
}
