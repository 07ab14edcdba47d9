//! One time step: broad phase (when needed) → contacts → forces on bodies →
//! integration → walls and deletion. Every parallel loop writes only its own
//! slots and sums in a fixed order, so results do not depend on the number
//! of threads.

use crate::contacts::{Adjacency, ContactResult};
use crate::events::{BondPartner, BreakEvent};
use crate::integrate;
use crate::spheres::{Motion, NO_CLUMP};
use crate::timing::lap;
use crate::world::World;
use arrayvec::ArrayVec;
use dem_contact::geometry::{sphere_sphere, sphere_sphere_overlap, BodyMotion, ContactGeometry};
use dem_contact::geometry::{BodyMotionOf, KinematicsOf};
use dem_contact::lanes::{lanes_array, Lanes, Real, LANES, V3};
use dem_contact::mechanics::{contact_torques_of, torque_about_of};
use dem_contact::{ContactKinematics, ContactLanes, ContactLaw, LawOutputLanes, PairBodies, PairInfo, Vec3};
use rayon::prelude::*;
use std::time::Instant;

/// Candidate pairs per batch of the contact loop (per parallel task).
const CONTACT_BATCH: usize = 64;

/// Spheres per parallel task in the force sums and the integration.
pub(crate) const SPHERE_BATCH: usize = 256;

/// What the sum of contact forces on each sphere reads.
struct ContactSums<'a> {
    results: &'a [ContactResult],
    adjacency: &'a Adjacency,
}

impl ContactSums<'_> {
    /// [`ContactSums::sum`] compiled for AVX2 (see [`World::sphere_contacts_avx2`]).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn sum_avx2(&self, first_sphere: usize, forces: &mut [Vec3], torques: &mut [Vec3]) {
        self.sum(first_sphere, forces, torques);
    }

    /// Force and torque on spheres `first_sphere..` from their sphere contacts.
    #[inline(always)]
    fn sum(&self, first_sphere: usize, forces: &mut [Vec3], torques: &mut [Vec3]) {
        for (n, (f, t)) in forces.iter_mut().zip(torques.iter_mut()).enumerate() {
            let i = first_sphere + n;
            let mut force = Vec3::zeros();
            let mut torque = Vec3::zeros();
            for entry in self.adjacency.of(i) {
                // Body 2 gets the opposite force; a sign and an index, not
                // a branch (which way a pair points is random).
                let side = entry.side();
                let r = &self.results[entry.pair()];
                force += r.force_on_1 * [1.0, -1.0][side];
                torque += r.torques[side];
            }
            *f = force;
            *t = torque;
        }
    }
}

/// True when the CPU runs AVX2 instructions (std caches the answer): the
/// default of [`World::set_avx2`].
#[inline]
pub(crate) fn has_avx2() -> bool {
    #[cfg(target_arch = "x86_64")]
    return std::is_x86_feature_detected!("avx2");
    #[cfg(not(target_arch = "x86_64"))]
    return false;
}

/// The elements `slots` (sorted, distinct, at most [`LANES`]) of `items`, each borrowed mutably.
#[inline(always)]
fn disjoint_mut<'a, T>(mut items: &'a mut [T], slots: &[usize]) -> ArrayVec<&'a mut T, LANES> {
    let mut picked = ArrayVec::new();
    let mut offset = 0;
    for &slot in slots {
        let (head, tail) = std::mem::take(&mut items).split_at_mut(slot - offset + 1);
        picked.push(head.last_mut().expect("slot lies in items"));
        items = tail;
        offset = slot + 1;
    }
    picked
}

/// The states of the touching pairs in `slots` (see [`disjoint_mut`]).
#[inline(always)]
fn touching_states<'a, S>(states: &'a mut [Option<S>], slots: &[usize]) -> ArrayVec<&'a mut S, LANES> {
    let mut picked = ArrayVec::new();
    // A loop, not `collect`: ArrayVec's `from_iter` is not inlined.
    for state in disjoint_mut(states, slots) {
        picked.push(state.as_mut().expect("a touching pair holds state"));
    }
    picked
}

/// Reduced mass of two bodies, kg; a prescribed body counts as infinitely
/// heavy. For two free bodies this is [`dem_contact::mechanics::reduced_mass_kg`],
/// written out: that one's checks for infinite and zero masses, which the
/// engine's positive masses never need, cost 2 % of the sphere contact
/// loop's instructions here (it runs for every touching pair and step;
/// callgrind, `dem bench` of 1000 spheres).
#[inline(always)]
fn reduced_mass(m1: f64, prescribed_1: bool, m2: f64, prescribed_2: bool) -> f64 {
    match (prescribed_1, prescribed_2) {
        (false, true) => m1,
        (true, false) => m2,
        _ => m1 * m2 / (m1 + m2),
    }
}

/// Lane `l` of the law's outputs, its torques and overlap, as a result.
#[inline(always)]
fn lane_result(out: &LawOutputLanes, torques: &[V3<Lanes>; 2], overlap_m: Lanes, l: usize) -> ContactResult {
    ContactResult {
        force_on_1: out.force_on_1.lane(l),
        torques: [torques[0].lane(l), torques[1].lane(l)],
        overlap_m: overlap_m.lane(l),
        normal_force_n: out.normal_force_n.lane(l),
        shear_force_n: out.shear_force_n.lane(l),
        alive: out.alive[l],
    }
}

/// Where the step of one part of a decomposed world meets the other parts
/// (see [`crate::domain`]): whether to rebuild the pairs (any part may need
/// it), how (with the spheres that moved between parts), the walls' forces
/// and the stiffness of servo walls' contacts (summed over all parts) and
/// the bodies' new motion (sent to the parts
/// that hold copies). [`OneWorld`], the links of a world on its own, does
/// what [`World::step`] has always done.
pub(crate) trait StepLinks<L: ContactLaw> {
    /// What a link can fail with.
    type Error;
    /// True when the pairs are rebuilt this step; `here` says whether this part needs it.
    fn rebuild_due(&mut self, here: bool) -> Result<bool, Self::Error>;
    /// Rebuilds the candidate pairs.
    fn rebuild(&mut self, world: &mut World<L>) -> Result<(), Self::Error>;
    /// Called once the forces on spheres and walls are summed.
    fn walls_summed(&mut self, world: &mut World<L>) -> Result<(), Self::Error>;
    /// Each wall's servo stiffness, N/m ([`World::servo_stiffness_terms`],
    /// summed in the order of the sphere–wall pairs); asked only when a wall
    /// has a servo.
    fn servo_stiffness(&mut self, world: &World<L>) -> Result<Vec<f64>, Self::Error>;
    /// Called once the bodies have moved and the spheres that left the domain are deleted.
    fn bodies_moved(&mut self, world: &mut World<L>) -> Result<(), Self::Error>;
}

/// The links of a world that is not part of a decomposed one.
pub(crate) struct OneWorld;

impl<L: ContactLaw> StepLinks<L> for OneWorld {
    type Error = std::convert::Infallible;
    fn rebuild_due(&mut self, here: bool) -> Result<bool, Self::Error> {
        Ok(here)
    }
    fn rebuild(&mut self, world: &mut World<L>) -> Result<(), Self::Error> {
        world.rebuild_pairs();
        Ok(())
    }
    fn walls_summed(&mut self, _: &mut World<L>) -> Result<(), Self::Error> {
        Ok(())
    }
    fn servo_stiffness(&mut self, world: &World<L>) -> Result<Vec<f64>, Self::Error> {
        let mut stiffness = vec![0.0; world.walls.len()];
        for (_, w, k) in world.servo_stiffness_terms() {
            stiffness[w] += k;
        }
        Ok(stiffness)
    }
    fn bodies_moved(&mut self, _: &mut World<L>) -> Result<(), Self::Error> {
        Ok(())
    }
}

impl<L: ContactLaw> World<L> {
    /// Advances the world by one time step.
    pub fn step(&mut self) {
        match self.step_with(&mut OneWorld) {
            Ok(()) => {}
            Err(never) => match never {},
        }
    }

    /// [`World::step`], with the links of a world that is one part of a
    /// decomposed one ([`crate::domain`]) at the points where the parts meet.
    pub(crate) fn step_with<K: StepLinks<L>>(&mut self, links: &mut K) -> Result<(), K::Error> {
        let mut mark = Instant::now();
        let mut timings = self.timings;
        self.remove_due_walls();
        let rebuild_here = self.needs_rebuild();
        if links.rebuild_due(rebuild_here)? {
            lap(&mut mark, &mut timings.other);
            links.rebuild(self)?;
            timings.rebuilds += 1;
            lap(&mut mark, &mut timings.broad_phase);
        } else {
            self.restore_derived_data();
        }
        lap(&mut mark, &mut timings.other);
        self.compute_sphere_contacts();
        self.compute_wall_contacts();
        lap(&mut mark, &mut timings.contacts);
        self.sum_forces();
        links.walls_summed(self)?;
        integrate::advance_bodies(self);
        lap(&mut mark, &mut timings.integration);
        if self.walls.iter().any(|w| w.active && w.servo.is_some()) {
            let stiffness = links.servo_stiffness(self)?;
            self.drive_servo_walls(&stiffness);
        }
        let dt = self.settings.dt_s;
        for w in self.walls.iter_mut().filter(|w| w.active) {
            w.advance(dt);
        }
        self.delete_escaped();
        // After the deletions: a clump's owner deletes all its members when
        // one leaves the domain, which a rank holding a copy of another
        // member cannot see.
        links.bodies_moved(self)?;
        self.time_s += dt;
        self.step_count += 1;
        lap(&mut mark, &mut timings.other);
        self.timings = timings;
        Ok(())
    }

    fn remove_due_walls(&mut self) {
        // Half a step of tolerance so a removal time that is a multiple of dt is met exactly.
        let now = self.time_s + 0.5 * self.settings.dt_s;
        let due: Vec<usize> = (0..self.walls.len())
            .filter(|&w| self.walls[w].active && self.walls[w].remove_at_s.is_some_and(|t| t <= now))
            .collect();
        for w in due {
            self.remove_wall(w);
        }
    }

    /// After loading a checkpoint, rebuilds the per-sphere rows (not saved)
    /// from the saved pair list, without a broad-phase rebuild, so the run
    /// continues exactly as it would have.
    fn restore_derived_data(&mut self) {
        if self.adjacency.offsets.len() != self.spheres.len() + 1 {
            self.adjacency = Adjacency::build(self.spheres.len(), &self.sphere_pairs.pairs);
        }
    }

    /// The Verlet skin, m: the setting, or 0.1 × the smallest radius.
    pub(crate) fn skin_m(&self) -> f64 {
        skin_of(self.settings.skin_m, self.min_radius_m())
    }

    fn needs_rebuild(&self) -> bool {
        let half_skin = 0.5 * self.skin.skin_m();
        self.topology_changed
            || self.skin.needs_rebuild(&self.spheres.position, &self.spheres.alive)
            || self.walls.iter().any(|w| w.active && w.moved_since_rebuild_m > half_skin)
    }

    /// Rebuilds the candidate pairs (sphere–sphere and sphere–wall), keeping contact state.
    pub fn rebuild_pairs(&mut self) {
        self.rebuild_pairs_of(None);
    }

    /// [`World::rebuild_pairs`], keeping only the pairs of at least one
    /// sphere that `wanted` marks (all, when `None`): a part of a decomposed
    /// world needs no pair between two copies of other parts' spheres.
    pub(crate) fn rebuild_pairs_of(&mut self, wanted: Option<&[bool]>) {
        let skin = self.skin_m();
        if self.skin.skin_m() != skin {
            self.skin = dem_contact::broad_phase::SkinTracker::new(skin);
        }
        // The last results and the adjacency are rebuilt below: free them
        // before the search, which is when memory peaks.
        self.sphere_pairs.results = Vec::new();
        self.adjacency = Adjacency::default();
        let mut pairs = Vec::new();
        self.find_sphere_pairs(skin, &mut pairs);
        let wanted_sphere = |i: u32| wanted.is_none_or(|w| w[i as usize]);
        if wanted.is_some() {
            pairs.retain(|p| wanted_sphere(p[0]) || wanted_sphere(p[1]));
        }
        let alive = &self.spheres.alive;
        self.sphere_pairs.rebuild(pairs, |p| {
            alive[p[0] as usize] && alive[p[1] as usize] && (wanted_sphere(p[0]) || wanted_sphere(p[1]))
        });

        let mut wall_pairs = self.find_wall_pairs(skin);
        if wanted.is_some() {
            wall_pairs.retain(|p| wanted_sphere(p[0]));
        }
        let walls = &self.walls;
        self.wall_pairs
            .rebuild(wall_pairs, |p| alive[p[0] as usize] && walls[p[1] as usize].active && wanted_sphere(p[0]));

        self.adjacency = Adjacency::build(self.spheres.len(), &self.sphere_pairs.pairs);
        self.skin.record(&self.spheres.position);
        for w in &mut self.walls {
            w.moved_since_rebuild_m = 0.0;
        }
        self.topology_changed = false;
    }

    /// Candidate sphere–wall pairs ([sphere, wall], sorted) within `margin_m`.
    pub(crate) fn find_wall_pairs(&self, margin_m: f64) -> Vec<[u32; 2]> {
        let walls = &self.walls;
        let spheres = &self.spheres;
        (0..spheres.len())
            .into_par_iter()
            .filter(|&i| spheres.alive[i])
            .flat_map_iter(|i| {
                walls.iter().enumerate().filter_map(move |(w, wall)| {
                    let near = wall.active && wall.shape.may_touch(&spheres.position[i], spheres.radius[i], margin_m);
                    near.then_some([i as u32, w as u32])
                })
            })
            .collect()
    }

    /// Candidate sphere pairs within `margin_m`, without pairs of one clump.
    pub(crate) fn find_sphere_pairs(&mut self, margin_m: f64, pairs: &mut Vec<[u32; 2]>) {
        let mut broad_phase = self.broad_phase.take().unwrap_or_else(dem_contact::broad_phase::default_broad_phase);
        broad_phase.find_pairs(&self.spheres.position, &self.spheres.radius, &self.spheres.alive, margin_m, pairs);
        self.broad_phase = Some(broad_phase);
        let clump = &self.spheres.clump;
        pairs.retain(|p| {
            let (a, b) = (clump[p[0] as usize], clump[p[1] as usize]);
            a == NO_CLUMP || a != b
        });
    }

    /// The pair description the law needs for spheres `i` and `j`.
    #[inline(always)]
    pub(crate) fn sphere_pair_info(&self, i: usize, j: usize) -> PairInfo<'_> {
        let s = &self.spheres;
        PairInfo {
            material_1: &self.materials[s.material[i] as usize],
            material_2: &self.materials[s.material[j] as usize],
            radius_1_m: s.radius[i],
            radius_2_m: s.radius[j],
            reduced_mass_kg: reduced_mass(
                s.body_mass[i],
                s.motion[i] == Motion::Prescribed,
                s.body_mass[j],
                s.motion[j] == Motion::Prescribed,
            ),
            with_wall: false,
        }
    }

    /// Who spheres `i` and `j` are, with their user columns (for the law's
    /// hooks when a contact forms or is bonded).
    pub(crate) fn sphere_pair_bodies(&self, i: usize, j: usize) -> PairBodies<'_> {
        let s = &self.spheres;
        PairBodies {
            id_1: s.id[i],
            id_2: s.id[j],
            column_names: s.columns.names(),
            values_1: s.columns.row(i),
            values_2: s.columns.row(j),
        }
    }

    /// Who sphere `i` and wall `w` are (body 2's id is the wall's index).
    pub(crate) fn wall_pair_bodies(&self, i: usize, w: usize) -> PairBodies<'_> {
        let s = &self.spheres;
        PairBodies {
            id_1: s.id[i],
            id_2: w as u64,
            column_names: s.columns.names(),
            values_1: s.columns.row(i),
            values_2: &[],
        }
    }

    /// Geometry of spheres `i` and `j`, if their centres differ.
    #[inline(always)]
    fn sphere_pair_geometry(&self, i: usize, j: usize) -> Option<ContactGeometry> {
        let s = &self.spheres;
        sphere_sphere(&s.position[i], s.radius[i], &s.position[j], s.radius[j])
    }

    /// Geometry and kinematics of spheres `i` and `j`, if their centres
    /// differ (one pair of the contact loop's lanes, with its bits).
    #[inline]
    pub(crate) fn sphere_pair_kinematics(&self, i: usize, j: usize) -> Option<ContactKinematics> {
        self.sphere_pair_geometry(i, j)?;
        let body = |k: usize| BodyMotionOf::from(&self.body_motion(k));
        let (r1, r2) = (self.spheres.radius[i], self.spheres.radius[j]);
        Some(KinematicsOf::sphere_pair(&body(i), r1, &body(j), r2, self.settings.relative_velocity).lane(0))
    }

    #[inline(always)]
    fn body_motion(&self, i: usize) -> BodyMotion {
        let s = &self.spheres;
        BodyMotion { center: s.position[i], velocity: s.velocity[i], angular_velocity: s.angular_velocity[i] }
    }

    /// Every sphere–sphere pair, in chunks of [`CONTACT_BATCH`] (one
    /// parallel task each): the touching pairs go through the law
    /// [`LANES`] at a time. Bond breaks are recorded in pair order.
    fn compute_sphere_contacts(&mut self) {
        let mut pairs = std::mem::take(&mut self.sphere_pairs);
        let avx2 = self.use_avx2;
        let breaks = pairs.collect_chunks(CONTACT_BATCH, |pairs, states, results| {
            #[cfg(target_arch = "x86_64")]
            if avx2 {
                // SAFETY: `use_avx2` is set only when the CPU has AVX2.
                return unsafe { self.sphere_contacts_avx2(pairs, states, results) };
            }
            self.sphere_contacts(pairs, states, results)
        });
        self.sphere_pairs = pairs;
        self.pending_breaks.extend(breaks);
    }

    /// The chunk functions compiled for AVX2 (four f64 per instruction
    /// instead of SSE2's two). The results are the same bits: AVX2 brings no
    /// fused multiply-add that the code does not write.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn sphere_contacts_avx2(
        &self,
        pairs: &[[u32; 2]],
        states: &mut [Option<L::State>],
        results: &mut [ContactResult],
    ) -> Vec<BreakEvent> {
        self.sphere_contacts(pairs, states, results)
    }

    /// See [`World::sphere_contacts_avx2`].
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn wall_contacts_avx2(
        &self,
        pairs: &[[u32; 2]],
        states: &mut [Option<L::State>],
        results: &mut [ContactResult],
    ) -> Vec<BreakEvent> {
        self.wall_contacts(pairs, states, results)
    }

    /// One chunk of sphere–sphere pairs: finds the pairs that touch or hold
    /// state (forming the state of a new contact), then runs their
    /// kinematics and the law [`LANES`] at a time. Returns the bond breaks.
    #[inline(always)]
    fn sphere_contacts(
        &self,
        pairs: &[[u32; 2]],
        states: &mut [Option<L::State>],
        results: &mut [ContactResult],
    ) -> Vec<BreakEvent> {
        let mut active = ArrayVec::<usize, CONTACT_BATCH>::new();
        for (slot, ((pair, state), result)) in pairs.iter().zip(states.iter_mut()).zip(results.iter_mut()).enumerate() {
            let (i, j) = (pair[0] as usize, pair[1] as usize);
            // The lanes write every field of an active pair's result.
            if !self.spheres.alive[i] || !self.spheres.alive[j] {
                *state = None;
                *result = ContactResult::default();
                continue;
            }
            let s = &self.spheres;
            let Some(overlap) = sphere_sphere_overlap(&s.position[i], s.radius[i], &s.position[j], s.radius[j]) else {
                *result = ContactResult::default();
                continue;
            };
            if state.is_none() {
                if overlap <= 0.0 {
                    *result = ContactResult::default();
                    continue;
                }
                let kinematics = self.sphere_pair_kinematics(i, j).expect("the centres differ");
                *state = Some(self.law.new_contact_between(
                    &self.sphere_pair_info(i, j),
                    &self.sphere_pair_bodies(i, j),
                    &kinematics,
                ));
            }
            active.push(slot);
        }
        let mut ended = ArrayVec::<usize, CONTACT_BATCH>::new();
        let mut breaks = Vec::new();
        for group in active.chunks(LANES) {
            self.contact_lanes(pairs, group, states, results, &mut breaks);
            ended.extend(group.iter().copied().filter(|&slot| !results[slot].alive));
        }
        for slot in ended {
            states[slot] = None;
        }
        breaks
    }

    /// Motion and radius of spheres `i[l]`, side by side.
    #[inline(always)]
    fn spheres_in_lanes(&self, i: [usize; LANES]) -> (BodyMotionOf<Lanes>, Lanes) {
        let s = &self.spheres;
        let body = BodyMotionOf {
            center: V3::from_fn(|l| s.position[i[l]]),
            velocity: V3::from_fn(|l| s.velocity[i[l]]),
            angular_velocity: V3::from_fn(|l| s.angular_velocity[i[l]]),
        };
        (body, Lanes(lanes_array(|l| s.radius[i[l]])))
    }

    /// Kinematics and law of the touching pairs in `slots` (up to
    /// [`LANES`], sorted) side by side; missing lanes repeat the last.
    /// Bond breaks are pushed to `breaks`.
    #[inline(always)]
    fn contact_lanes(
        &self,
        pairs: &[[u32; 2]],
        slots: &[usize],
        states: &mut [Option<L::State>],
        results: &mut [ContactResult],
        breaks: &mut Vec<BreakEvent>,
    ) {
        let ij: [[usize; 2]; LANES] = lanes_array(|l| {
            let pair = pairs[slots[l.min(slots.len() - 1)]];
            [pair[0] as usize, pair[1] as usize]
        });
        let (body_1, radius_1) = self.spheres_in_lanes(lanes_array(|l| ij[l][0]));
        let (body_2, radius_2) = self.spheres_in_lanes(lanes_array(|l| ij[l][1]));
        let kinematics =
            KinematicsOf::sphere_pair(&body_1, radius_1, &body_2, radius_2, self.settings.relative_velocity);
        // Written out: a closure per lane was not inlined (`lanes_array` checks LANES is 4).
        let pair_infos = [
            self.sphere_pair_info(ij[0][0], ij[0][1]),
            self.sphere_pair_info(ij[1][0], ij[1][1]),
            self.sphere_pair_info(ij[2][0], ij[2][1]),
            self.sphere_pair_info(ij[3][0], ij[3][1]),
        ];
        let mut contacts =
            ContactLanes { pairs: pair_infos, kinematics: &kinematics, states: touching_states(states, slots) };
        let out = self.law.compute_lanes(&mut contacts, self.settings.dt_s);
        let torques =
            contact_torques_of(&kinematics.point, &body_1.center, &body_2.center, &out.force_on_1, &out.moment_on_1);
        for (l, result) in disjoint_mut(results, slots).into_iter().enumerate() {
            *result = lane_result(&out, &torques, kinematics.overlap_m, l);
            if let Some(mode) = out.broke[l] {
                let ids = &self.spheres.id;
                breaks.push(BreakEvent {
                    time_s: self.time_s,
                    id: ids[ij[l][0]],
                    partner: BondPartner::Sphere(ids[ij[l][1]]),
                    position: kinematics.point.lane(l),
                    normal: kinematics.normal.lane(l),
                    mode,
                });
            }
        }
    }

    /// Every sphere–wall pair, in chunks as for spheres: the geometry one
    /// pair at a time, the law [`LANES`] at a time. Bond breaks are recorded
    /// in pair order, after those between spheres.
    fn compute_wall_contacts(&mut self) {
        let mut pairs = std::mem::take(&mut self.wall_pairs);
        let avx2 = self.use_avx2;
        let breaks = pairs.collect_chunks(CONTACT_BATCH, |pairs, states, results| {
            #[cfg(target_arch = "x86_64")]
            if avx2 {
                // SAFETY: `use_avx2` is set only when the CPU has AVX2.
                return unsafe { self.wall_contacts_avx2(pairs, states, results) };
            }
            self.wall_contacts(pairs, states, results)
        });
        self.wall_pairs = pairs;
        self.pending_breaks.extend(breaks);
    }

    /// Kinematics of sphere `i` against wall `w` at `geometry` (the wall
    /// translates without spinning; the relative velocity is that of the
    /// contact point).
    #[inline(always)]
    pub(crate) fn wall_pair_kinematics(&self, i: usize, w: usize, geometry: ContactGeometry) -> ContactKinematics {
        let wall_motion =
            BodyMotion { center: geometry.point, velocity: self.walls[w].velocity, angular_velocity: Vec3::zeros() };
        ContactKinematics::new(geometry, &self.body_motion(i), &wall_motion)
    }

    /// One chunk of sphere–wall pairs, with the rules of
    /// [`World::sphere_contacts`]: a pair gets state when it first touches,
    /// keeps it while the law says it is alive, and loses it when the law
    /// ends it or a body is gone (a deleted sphere, a removed wall; no break
    /// is recorded then). Returns the bond breaks.
    #[inline(always)]
    fn wall_contacts(
        &self,
        pairs: &[[u32; 2]],
        states: &mut [Option<L::State>],
        results: &mut [ContactResult],
    ) -> Vec<BreakEvent> {
        let mut active = ArrayVec::<(usize, ContactKinematics), CONTACT_BATCH>::new();
        for (slot, ((pair, state), result)) in pairs.iter().zip(states.iter_mut()).zip(results.iter_mut()).enumerate() {
            let (i, w) = (pair[0] as usize, pair[1] as usize);
            *result = ContactResult::default();
            let wall = &self.walls[w];
            if !self.spheres.alive[i] || !wall.active {
                *state = None;
                continue;
            }
            let (x, r) = (&self.spheres.position[i], self.spheres.radius[i]);
            let geometry = match wall.shape.contact(x, r) {
                Some(geometry) => geometry,
                // Off the wall's face (beyond a bounded plane's edge or a
                // cylinder's ends) a contact ends, but an intact bond holds
                // to the wall's surface extended, until the law breaks it,
                // as a bond between spheres holds across a gap.
                None if state.as_ref().is_some_and(|s| self.law.is_bonded(s)) => {
                    // No normal even there (the centre behind the plane or on
                    // the cylinder's axis): no force, the state is kept, as
                    // for spheres whose centres meet.
                    let Some(geometry) = wall.shape.surface_contact(x, r) else { continue };
                    geometry
                }
                None => {
                    *state = None;
                    continue;
                }
            };
            if state.is_none() && geometry.overlap_m <= 0.0 {
                continue;
            }
            let kinematics = self.wall_pair_kinematics(i, w, geometry);
            if state.is_none() {
                *state = Some(self.law.new_contact_between(
                    &self.wall_pair_info(i, w),
                    &self.wall_pair_bodies(i, w),
                    &kinematics,
                ));
            }
            active.push((slot, kinematics));
        }
        let mut ended = ArrayVec::<usize, CONTACT_BATCH>::new();
        let mut breaks = Vec::new();
        for group in active.chunks(LANES) {
            let slots: ArrayVec<usize, LANES> = group.iter().map(|(slot, _)| *slot).collect();
            let kinematics = KinematicsOf::<Lanes>::from_fn(|l| &group[l.min(group.len() - 1)].1);
            let pair = |l: usize| pairs[slots[l.min(slots.len() - 1)]];
            let center = V3::from_fn(|l| self.spheres.position[pair(l)[0] as usize]);
            let pair_infos = lanes_array(|l| self.wall_pair_info(pair(l)[0] as usize, pair(l)[1] as usize));
            let mut contacts =
                ContactLanes { pairs: pair_infos, kinematics: &kinematics, states: touching_states(states, &slots) };
            let out = self.law.compute_lanes(&mut contacts, self.settings.dt_s);
            // The wall takes no torque.
            let torques = [torque_about_of(&center, &kinematics.point, &out.force_on_1, &out.moment_on_1), V3::zeros()];
            for (l, result) in disjoint_mut(results, &slots).into_iter().enumerate() {
                *result = lane_result(&out, &torques, kinematics.overlap_m, l);
                if let Some(mode) = out.broke[l] {
                    let [i, w] = pair(l);
                    breaks.push(BreakEvent {
                        time_s: self.time_s,
                        id: self.spheres.id[i as usize],
                        partner: BondPartner::Wall(w),
                        position: kinematics.point.lane(l),
                        normal: kinematics.normal.lane(l),
                        mode,
                    });
                }
            }
            ended.extend(slots.into_iter().filter(|&slot| !results[slot].alive));
        }
        for slot in ended {
            states[slot] = None;
        }
        breaks
    }

    /// The pair description the law needs for sphere `i` against wall `w`.
    #[inline(always)]
    pub(crate) fn wall_pair_info(&self, i: usize, w: usize) -> PairInfo<'_> {
        let s = &self.spheres;
        PairInfo {
            material_1: &self.materials[s.material[i] as usize],
            material_2: &self.materials[self.walls[w].material as usize],
            radius_1_m: s.radius[i],
            radius_2_m: s.radius[i],
            reduced_mass_kg: s.body_mass[i],
            with_wall: true,
        }
    }

    /// Contact forces and torques on every sphere, every clump and every wall.
    fn sum_forces(&mut self) {
        let avx2 = self.use_avx2;
        let sums = ContactSums { results: &self.sphere_pairs.results, adjacency: &self.adjacency };
        let forces = self.spheres.force.par_chunks_mut(SPHERE_BATCH);
        forces.zip(self.spheres.torque.par_chunks_mut(SPHERE_BATCH)).enumerate().for_each(|(c, (f, t))| {
            #[cfg(target_arch = "x86_64")]
            if avx2 {
                // SAFETY: `use_avx2` is set only when the CPU has AVX2.
                return unsafe { sums.sum_avx2(c * SPHERE_BATCH, f, t) };
            }
            sums.sum(c * SPHERE_BATCH, f, t);
        });
        for w in &mut self.walls {
            w.force = Vec3::zeros();
        }
        for (pair, r) in self.wall_pairs.pairs.iter().zip(&self.wall_pairs.results) {
            if r.alive {
                let i = pair[0] as usize;
                self.spheres.force[i] += r.force_on_1;
                self.spheres.torque[i] += r.torques[0];
                self.walls[pair[1] as usize].force -= r.force_on_1;
            }
        }
        let spheres = &self.spheres;
        self.clumps.par_iter_mut().filter(|c| c.alive).for_each(|c| {
            let mut force = Vec3::zeros();
            let mut torque = Vec3::zeros();
            for &m in &c.members {
                let m = m as usize;
                force += spheres.force[m];
                torque += spheres.torque[m] + (spheres.position[m] - c.position).cross(&spheres.force[m]);
            }
            c.force = force;
            c.torque = torque;
        });
    }

    fn delete_escaped(&mut self) {
        let Some([lo, hi]) = self.settings.domain else { return };
        let outside = |x: &Vec3| (0..3).any(|k| x[k] < lo[k] || x[k] > hi[k]);
        let escaped: Vec<usize> =
            (0..self.spheres.len()).filter(|&i| self.spheres.alive[i] && outside(&self.spheres.position[i])).collect();
        for i in escaped {
            if self.spheres.alive[i] {
                self.delete_sphere(i);
            }
        }
    }
}

/// The skin of a world whose skin setting is `setting_m` (m; 0 or less:
/// derived) and whose smallest sphere has radius `min_radius_m` (m).
pub(crate) fn skin_of(setting_m: f64, min_radius_m: f64) -> f64 {
    if setting_m > 0.0 {
        setting_m
    } else {
        0.1 * min_radius_m
    }
}
