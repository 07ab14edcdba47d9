//! One time step: broad phase (when needed) → contacts → forces on bodies →
//! integration → walls and deletion. Every parallel loop writes only its own
//! slots and sums in a fixed order, so results do not depend on the number
//! of threads.

use crate::contacts::{Adjacency, ContactResult};
use crate::events::BreakEvent;
use crate::integrate;
use crate::spheres::{Motion, NO_CLUMP};
use crate::timing::lap;
use crate::world::World;
use dem_contact::geometry::{sphere_sphere, BodyMotion, ContactGeometry};
use arrayvec::ArrayVec;
use dem_contact::{ContactJob, ContactKinematics, ContactLaw, LawOutput, PairInfo, Vec3};
use rayon::prelude::*;
use std::time::Instant;

/// Candidate pairs per batch of the contact loop (per parallel task).
const CONTACT_BATCH: usize = 64;

/// Reduced mass of two bodies; a prescribed body counts as infinitely heavy.
#[inline]
fn reduced_mass(m1: f64, prescribed_1: bool, m2: f64, prescribed_2: bool) -> f64 {
    match (prescribed_1, prescribed_2) {
        (false, true) => m1,
        (true, false) => m2,
        _ => m1 * m2 / (m1 + m2),
    }
}

impl<L: ContactLaw> World<L> {
    /// Advances the world by one time step.
    pub fn step(&mut self) {
        let mut mark = Instant::now();
        let mut timings = self.timings;
        self.remove_due_walls();
        if self.needs_rebuild() {
            lap(&mut mark, &mut timings.other);
            self.rebuild_pairs();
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
        integrate::advance_bodies(self);
        lap(&mut mark, &mut timings.integration);
        self.record_breaks();
        let dt = self.settings.dt_s;
        for w in self.walls.iter_mut().filter(|w| w.active) {
            w.advance(dt);
        }
        self.delete_escaped();
        self.time_s += dt;
        self.step_count += 1;
        lap(&mut mark, &mut timings.other);
        self.timings = timings;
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

    fn skin_m(&self) -> f64 {
        if self.settings.skin_m > 0.0 {
            self.settings.skin_m
        } else {
            0.1 * self.min_radius_m()
        }
    }

    fn needs_rebuild(&self) -> bool {
        let half_skin = 0.5 * self.skin.skin_m();
        self.topology_changed
            || self.skin.needs_rebuild(&self.spheres.position, &self.spheres.alive)
            || self.walls.iter().any(|w| w.active && w.moved_since_rebuild_m > half_skin)
    }

    /// Rebuilds the candidate pairs (sphere–sphere and sphere–wall), keeping contact state.
    pub fn rebuild_pairs(&mut self) {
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
        let alive = &self.spheres.alive;
        self.sphere_pairs.rebuild(pairs, |p| alive[p[0] as usize] && alive[p[1] as usize]);

        let walls = &self.walls;
        let spheres = &self.spheres;
        let wall_pairs: Vec<[u32; 2]> = (0..spheres.len())
            .into_par_iter()
            .filter(|&i| spheres.alive[i])
            .flat_map_iter(|i| {
                walls.iter().enumerate().filter_map(move |(w, wall)| {
                    let near = wall.active && wall.shape.may_touch(&spheres.position[i], spheres.radius[i], skin);
                    near.then_some([i as u32, w as u32])
                })
            })
            .collect();
        self.wall_pairs.rebuild(wall_pairs, |p| alive[p[0] as usize] && walls[p[1] as usize].active);

        self.adjacency = Adjacency::build(self.spheres.len(), &self.sphere_pairs.pairs);
        self.skin.record(&self.spheres.position);
        for w in &mut self.walls {
            w.moved_since_rebuild_m = 0.0;
        }
        self.topology_changed = false;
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
    #[inline]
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

    /// Geometry of spheres `i` and `j`, if their centres differ.
    #[inline]
    fn sphere_pair_geometry(&self, i: usize, j: usize) -> Option<ContactGeometry> {
        let s = &self.spheres;
        sphere_sphere(&s.position[i], s.radius[i], &s.position[j], s.radius[j])
    }

    /// Kinematics of spheres `i` and `j` touching with `geometry`.
    #[inline]
    fn sphere_pair_motion(&self, geometry: ContactGeometry, i: usize, j: usize) -> ContactKinematics {
        ContactKinematics::new(geometry, &self.body_motion(i), &self.body_motion(j))
    }

    /// Geometry and kinematics of spheres `i` and `j`, if their centres differ.
    #[inline]
    pub(crate) fn sphere_pair_kinematics(&self, i: usize, j: usize) -> Option<ContactKinematics> {
        self.sphere_pair_geometry(i, j).map(|g| self.sphere_pair_motion(g, i, j))
    }

    #[inline]
    fn body_motion(&self, i: usize) -> BodyMotion {
        let s = &self.spheres;
        BodyMotion { center: s.position[i], velocity: s.velocity[i], angular_velocity: s.angular_velocity[i] }
    }

    /// Every sphere–sphere pair: geometry and kinematics one pair at a time,
    /// then the law on the touching ones in batches (which a law may vectorise).
    fn compute_sphere_contacts(&mut self) {
        let dt = self.settings.dt_s;
        let mut pairs = std::mem::take(&mut self.sphere_pairs);
        {
            let this = &*self;
            let chunks = pairs.pairs.par_chunks(CONTACT_BATCH);
            let chunks = chunks.zip(pairs.states.par_chunks_mut(CONTACT_BATCH));
            chunks.zip(pairs.results.par_chunks_mut(CONTACT_BATCH)).for_each(|((pairs, states), results)| {
                let mut jobs = ArrayVec::<ContactJob<'_, L::State>, CONTACT_BATCH>::new();
                let mut slots = ArrayVec::<usize, CONTACT_BATCH>::new();
                for (slot, ((pair, state), result)) in pairs.iter().zip(states.iter_mut()).zip(results.iter_mut()).enumerate() {
                    let (i, j) = (pair[0] as usize, pair[1] as usize);
                    *result = ContactResult::default();
                    if !this.spheres.alive[i] || !this.spheres.alive[j] {
                        *state = None;
                        continue;
                    }
                    // Kinematics only for pairs that touch or hold state.
                    let Some(geometry) = this.sphere_pair_geometry(i, j) else { continue };
                    if state.is_none() && geometry.overlap_m <= 0.0 {
                        continue;
                    }
                    let kinematics = this.sphere_pair_motion(geometry, i, j);
                    let pair = this.sphere_pair_info(i, j);
                    let state = state.get_or_insert_with(|| this.law.new_contact(&pair, &kinematics));
                    jobs.push(ContactJob { pair, kinematics, state, output: LawOutput::default() });
                    slots.push(slot);
                }
                this.law.compute_batch(&mut jobs, dt);
                let mut ended = ArrayVec::<usize, CONTACT_BATCH>::new();
                for (&slot, job) in slots.iter().zip(&jobs) {
                    if !job.output.alive {
                        ended.push(slot);
                    }
                    results[slot] = contact_result(job.output, &job.kinematics.geometry);
                }
                drop(jobs);
                for slot in ended {
                    states[slot] = None;
                }
            });
        }
        self.sphere_pairs = pairs;
    }

    fn compute_wall_contacts(&mut self) {
        let dt = self.settings.dt_s;
        let mut pairs = std::mem::take(&mut self.wall_pairs);
        {
            let this = &*self;
            pairs.pairs.par_iter().zip(pairs.states.par_iter_mut()).zip(pairs.results.par_iter_mut()).for_each(
                |((pair, state), result)| {
                    let (i, w) = (pair[0] as usize, pair[1] as usize);
                    *result = ContactResult::default();
                    let wall = &this.walls[w];
                    if !this.spheres.alive[i] || !wall.active {
                        *state = None;
                        return;
                    }
                    let s = &this.spheres;
                    let Some(geometry) = wall.shape.contact(&s.position[i], s.radius[i]) else {
                        *state = None;
                        return;
                    };
                    if state.is_none() && geometry.overlap_m <= 0.0 {
                        return;
                    }
                    let wall_motion =
                        BodyMotion { center: geometry.point, velocity: wall.velocity, angular_velocity: Vec3::zeros() };
                    let kin = ContactKinematics::new(geometry, &this.body_motion(i), &wall_motion);
                    let info = PairInfo {
                        material_1: &this.materials[s.material[i] as usize],
                        material_2: &this.materials[wall.material as usize],
                        radius_1_m: s.radius[i],
                        radius_2_m: s.radius[i],
                        reduced_mass_kg: s.body_mass[i],
                        with_wall: true,
                    };
                    let law = &this.law;
                    let st = state.get_or_insert_with(|| law.new_contact(&info, &kin));
                    let out = law.compute(&info, &kin, st, dt);
                    if !out.alive {
                        *state = None;
                    }
                    *result = contact_result(out, &geometry);
                },
            );
        }
        self.wall_pairs = pairs;
    }

    /// Contact forces and torques on every sphere, every clump and every wall.
    fn sum_forces(&mut self) {
        let results = &self.sphere_pairs.results;
        let adjacency = &self.adjacency;
        let position = &self.spheres.position;
        self.spheres.force.par_iter_mut().zip(self.spheres.torque.par_iter_mut()).enumerate().for_each(
            |(i, (f, t))| {
                let mut force = Vec3::zeros();
                let mut torque = Vec3::zeros();
                for &(k, first) in adjacency.of(i) {
                    let r = &results[k as usize];
                    if first {
                        force += r.law.force_on_1;
                        torque += r.torque_on_1(&position[i]);
                    } else {
                        force -= r.law.force_on_1;
                        torque += r.torque_on_2(&position[i]);
                    }
                }
                *f = force;
                *t = torque;
            },
        );
        for w in &mut self.walls {
            w.force = Vec3::zeros();
        }
        for (pair, r) in self.wall_pairs.pairs.iter().zip(&self.wall_pairs.results) {
            if r.law.alive {
                let i = pair[0] as usize;
                self.spheres.force[i] += r.law.force_on_1;
                self.spheres.torque[i] += r.torque_on_1(&self.spheres.position[i]);
                self.walls[pair[1] as usize].force -= r.law.force_on_1;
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

    fn record_breaks(&mut self) {
        let time = self.time_s;
        let ids = &self.spheres.id;
        let pairs = &self.sphere_pairs;
        let events: Vec<BreakEvent> = pairs
            .results
            .par_iter()
            .zip(pairs.pairs.par_iter())
            .filter_map(|(r, p)| {
                r.law.broke.map(|mode| BreakEvent {
                    time_s: time,
                    ids: [ids[p[0] as usize], ids[p[1] as usize]],
                    position: r.point,
                    normal: r.normal,
                    mode,
                })
            })
            .collect();
        self.pending_breaks.extend(events);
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

/// World-frame result of a law's output.
#[inline]
fn contact_result(out: LawOutput, g: &ContactGeometry) -> ContactResult {
    ContactResult { law: out, point: g.point, normal: g.normal, overlap_m: g.overlap_m }
}
