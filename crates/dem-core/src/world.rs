//! The world: materials, spheres, clumps, walls, contacts and the clock, and
//! the builder methods that fill it.

use crate::clump::mass_properties::clump_mass_properties;
use crate::clump::Clump;
use crate::contacts::{Adjacency, PairList};
use crate::error::CoreError;
use crate::events::BreakEvent;
use crate::spheres::{Motion, Spheres, NO_CLUMP};
use crate::timing::StageTimings;
use crate::wall::Wall;
use dem_contact::broad_phase::{BroadPhase, SkinTracker};
use dem_contact::{ContactLaw, Material, RelativeVelocity, Vec3};
use serde::{de::DeserializeOwned, Deserialize, Serialize};

/// Global settings of a simulation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Settings {
    /// Gravitational acceleration, m/s².
    pub gravity: Vec3,
    /// Cundall local damping λ ∈ [0, 1).
    pub damping: f64,
    /// Time step, s.
    pub dt_s: f64,
    /// Verlet skin of the broad phase, m (0: 0.1 × the smallest radius).
    pub skin_m: f64,
    /// Spheres whose centre leaves this box [min, max] are deleted.
    pub domain: Option<[Vec3; 2]>,
    /// How the relative velocity of two touching spheres is formed (YADE's
    /// branch vectors by default; walls always use the contact points).
    pub relative_velocity: RelativeVelocity,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            gravity: Vec3::new(0.0, 0.0, -9.81),
            damping: 0.0,
            dt_s: 0.0,
            skin_m: 0.0,
            domain: None,
            relative_velocity: RelativeVelocity::default(),
        }
    }
}

/// A simulation: everything that is stepped, saved and measured.
///
/// Its parts are read through methods of the same names ([`World::spheres`],
/// [`World::walls`], [`World::sphere_pairs`], ...) and changed only through
/// methods that keep them consistent: the sphere arrays of equal length,
/// the pair lists sorted and of one length with their states and results,
/// the per-sphere rows of pairs built from the pairs, and the candidate
/// pairs rebuilt at the next step after a sphere or a wall is added,
/// deleted, placed or removed.
#[derive(Serialize, Deserialize)]
#[serde(bound = "L: Serialize + DeserializeOwned")]
pub struct World<L: ContactLaw> {
    /// The contact law.
    pub(crate) law: L,
    /// Materials, referred to by index.
    pub(crate) materials: Vec<Material>,
    /// All spheres, clump members included.
    pub(crate) spheres: Spheres,
    /// Rigid clumps of spheres.
    pub(crate) clumps: Vec<Clump>,
    /// Walls.
    pub(crate) walls: Vec<Wall>,
    /// Gravity, damping, time step, skin, domain.
    pub(crate) settings: Settings,
    /// Simulated time, s.
    pub(crate) time_s: f64,
    /// Steps done.
    pub(crate) step_count: u64,
    /// Candidate sphere–sphere pairs and their contacts.
    pub(crate) sphere_pairs: PairList<L::State>,
    /// Candidate sphere–wall pairs ([sphere, wall]) and their contacts.
    pub(crate) wall_pairs: PairList<L::State>,
    /// Bond breaks not yet taken by [`World::take_break_events`].
    pub(crate) pending_breaks: Vec<BreakEvent>,
    pub(crate) skin: SkinTracker,
    pub(crate) topology_changed: bool,
    #[serde(skip)]
    pub(crate) adjacency: Adjacency,
    #[serde(skip)]
    pub(crate) broad_phase: Option<Box<dyn BroadPhase>>,
    /// Run the AVX2 versions of the hot loops ([`World::set_avx2`]); only
    /// ever true on a CPU that has AVX2.
    #[serde(skip, default = "crate::step::has_avx2")]
    pub(crate) use_avx2: bool,
    /// Wall-clock time spent in each stage of the step.
    #[serde(skip)]
    pub(crate) timings: StageTimings,
}

/// A copy of the world as a checkpoint saves it: the state that is stepped,
/// without the caches that the next step rebuilds (broad phase, adjacency)
/// or the stage timings. A copy then steps exactly as the original does,
/// as a resumed run continues exactly (e.g. one packing tested at several
/// confining pressures).
impl<L: ContactLaw + Clone> Clone for World<L> {
    fn clone(&self) -> Self {
        World {
            law: self.law.clone(),
            materials: self.materials.clone(),
            spheres: self.spheres.clone(),
            clumps: self.clumps.clone(),
            walls: self.walls.clone(),
            settings: self.settings.clone(),
            time_s: self.time_s,
            step_count: self.step_count,
            sphere_pairs: self.sphere_pairs.clone(),
            wall_pairs: self.wall_pairs.clone(),
            pending_breaks: self.pending_breaks.clone(),
            skin: self.skin.clone(),
            topology_changed: self.topology_changed,
            adjacency: Adjacency::default(),
            broad_phase: None,
            use_avx2: self.use_avx2,
            timings: StageTimings::default(),
        }
    }
}

impl<L: ContactLaw> World<L> {
    /// An empty world with this law and these settings.
    pub fn new(law: L, settings: Settings) -> Self {
        World {
            law,
            materials: Vec::new(),
            spheres: Spheres::default(),
            clumps: Vec::new(),
            walls: Vec::new(),
            settings,
            time_s: 0.0,
            step_count: 0,
            sphere_pairs: PairList::default(),
            wall_pairs: PairList::default(),
            pending_breaks: Vec::new(),
            skin: SkinTracker::new(0.0),
            topology_changed: true,
            adjacency: Adjacency::default(),
            broad_phase: None,
            use_avx2: crate::step::has_avx2(),
            timings: StageTimings::default(),
        }
    }

    /// The contact law.
    pub fn law(&self) -> &L {
        &self.law
    }

    /// The materials, by index.
    pub fn materials(&self) -> &[Material] {
        &self.materials
    }

    /// All spheres, clump members included.
    pub fn spheres(&self) -> &Spheres {
        &self.spheres
    }

    /// All spheres, to set their positions and velocities
    /// ([`Spheres::velocity_mut`], ...); none can be added or removed there.
    pub fn spheres_mut(&mut self) -> &mut Spheres {
        &mut self.spheres
    }

    /// The rigid clumps of spheres.
    pub fn clumps(&self) -> &[Clump] {
        &self.clumps
    }

    /// The walls, by index.
    pub fn walls(&self) -> &[Wall] {
        &self.walls
    }

    /// Gravity, damping, time step, skin, domain.
    pub fn settings(&self) -> &Settings {
        &self.settings
    }

    /// Simulated time, s.
    pub fn time_s(&self) -> f64 {
        self.time_s
    }

    /// Steps done.
    pub fn step_count(&self) -> u64 {
        self.step_count
    }

    /// Candidate sphere–sphere pairs and their contacts.
    pub fn sphere_pairs(&self) -> &PairList<L::State> {
        &self.sphere_pairs
    }

    /// Candidate sphere–wall pairs ([sphere, wall]) and their contacts.
    pub fn wall_pairs(&self) -> &PairList<L::State> {
        &self.wall_pairs
    }

    /// Wall-clock time spent in each stage of the step since the world was
    /// made, loaded or copied, or since [`World::reset_timings`].
    pub fn timings(&self) -> &StageTimings {
        &self.timings
    }

    /// Starts the stage timings again from zero.
    pub fn reset_timings(&mut self) {
        self.timings = StageTimings::default();
    }

    /// Sets the time step, s (checked by [`World::validate_settings`]).
    pub fn set_time_step(&mut self, dt_s: f64) {
        self.settings.dt_s = dt_s;
    }

    /// Sets the Verlet skin of the broad phase, m (0: 0.1 × the smallest
    /// radius); the next rebuild of the candidate pairs uses it.
    pub fn set_skin(&mut self, skin_m: f64) {
        self.settings.skin_m = skin_m;
    }

    /// Sets the box [min, max], m, out of which a sphere's centre is
    /// deleted (`None`: no box).
    pub fn set_domain(&mut self, domain: Option<[Vec3; 2]>) {
        self.settings.domain = domain;
    }

    /// Runs the AVX2 versions of the hot loops (four f64 per instruction,
    /// the default) if `on` and the CPU has AVX2; otherwise the SSE2
    /// versions, which give the same bits. Returns whether AVX2 is used.
    pub fn set_avx2(&mut self, on: bool) -> bool {
        self.use_avx2 = on && crate::step::has_avx2();
        self.use_avx2
    }

    /// Replaces the broad phase (the default is `default_broad_phase()`).
    pub fn set_broad_phase(&mut self, broad_phase: Box<dyn BroadPhase>) {
        self.broad_phase = Some(broad_phase);
        self.topology_changed = true;
    }

    /// Adds a material and returns its index.
    pub fn add_material(&mut self, material: Material) -> Result<u32, CoreError> {
        validate_material(&material)?;
        self.materials.push(material);
        Ok(self.materials.len() as u32 - 1)
    }

    /// Sets the friction coefficient of material `material`. A law that
    /// reads the materials at every step (the built-in ones) caps the shear
    /// force of existing contacts at the new limit in their next step.
    pub fn set_material_friction(&mut self, material: u32, friction: f64) -> Result<(), CoreError> {
        self.check_material(material, "friction")?;
        let mut changed = self.materials[material as usize].clone();
        changed.friction = friction;
        validate_material(&changed)?;
        self.materials[material as usize] = changed;
        Ok(())
    }

    fn check_material(&self, material: u32, what: &str) -> Result<(), CoreError> {
        if (material as usize) < self.materials.len() {
            Ok(())
        } else {
            Err(CoreError::invalid(format!("{what} material"), material, "no material with this index"))
        }
    }

    /// Adds a user column `name` (a per-sphere number the law may read when
    /// contacts form or are bonded, e.g. `calcite`); every sphere's value
    /// starts as NaN (not given). Returns the column's index.
    pub fn add_user_column(&mut self, name: &str) -> Result<usize, CoreError> {
        if name.trim().is_empty() || self.spheres.columns.index_of(name).is_some() {
            return Err(CoreError::invalid("user column name", format!("{name:?}"), "must be non-empty and new"));
        }
        Ok(self.spheres.columns.add_column(name, self.spheres.len()))
    }

    /// Sets sphere `sphere`'s value of user column `column` (finite).
    pub fn set_user_value(&mut self, sphere: usize, column: usize, value: f64) -> Result<(), CoreError> {
        if sphere >= self.spheres.len() || column >= self.spheres.columns.names().len() {
            return Err(CoreError::invalid("user value", format!("sphere {sphere}, column {column}"), "no such one"));
        }
        if !value.is_finite() {
            return Err(CoreError::invalid(
                format!("sphere {sphere} {}", self.spheres.columns.names()[column]),
                value,
                "must be a finite number",
            ));
        }
        self.spheres.columns.set(sphere, column, value);
        Ok(())
    }

    /// Adds a sphere and returns its index. Its id is its index unless set with [`World::set_sphere_id`].
    pub fn add_sphere(
        &mut self,
        position: Vec3,
        radius_m: f64,
        material: u32,
        velocity: Vec3,
        angular_velocity: Vec3,
        motion: Motion,
    ) -> Result<usize, CoreError> {
        let what = format!("sphere {}", self.spheres.len());
        self.check_material(material, &what)?;
        if !(radius_m > 0.0 && radius_m.is_finite()) {
            return Err(CoreError::invalid(format!("{what} radius"), radius_m, "must be a positive number"));
        }
        for (name, v) in [("position", position), ("velocity", velocity), ("angular velocity", angular_velocity)] {
            if !v.iter().all(|c| c.is_finite()) {
                return Err(CoreError::invalid(format!("{what} {name}"), format!("{v:?}"), "must be finite"));
            }
        }
        let density = self.materials[material as usize].density_kg_m3;
        let id = self.spheres.len() as u64;
        self.topology_changed = true;
        Ok(self.spheres.push(id, position, radius_m, density, material, velocity, angular_velocity, motion))
    }

    /// Sets the user-facing id of sphere `index`.
    pub fn set_sphere_id(&mut self, index: usize, id: u64) {
        self.spheres.id[index] = id;
    }

    /// Gives sphere `index` the radius `radius_m` and the mass `mass_kg`
    /// (its body's too), with the moment of inertia 2/5·m·r² of a solid
    /// sphere: e.g. a packing grown in place. The candidate pairs are not
    /// rebuilt (the skin test watches motion, not growth): the caller calls
    /// [`World::rebuild_pairs`] before the growth since the last rebuild
    /// uses up the skin.
    ///
    /// # Panics
    ///
    /// If there is no sphere `index`, if it is a clump member (its clump's
    /// mass and inertia would not follow), or if the radius or the mass is
    /// not a positive number.
    pub fn set_sphere_size(&mut self, index: usize, radius_m: f64, mass_kg: f64) {
        let s = &mut self.spheres;
        assert!(s.clump[index] == NO_CLUMP, "sphere {index} is a clump member: its size is its clump's");
        let positive = |v: f64| v > 0.0 && v.is_finite();
        assert!(positive(radius_m) && positive(mass_kg), "sphere {index}: radius {radius_m} m, mass {mass_kg} kg");
        s.radius[index] = radius_m;
        s.mass[index] = mass_kg;
        s.body_mass[index] = mass_kg;
        s.inertia[index] = 0.4 * mass_kg * radius_m * radius_m;
    }

    /// Adds a rigid clump of spheres at the given world positions and returns
    /// its index; members never interact with each other.
    pub fn add_clump(
        &mut self,
        centers_m: &[Vec3],
        radii_m: &[f64],
        material: u32,
        velocity: Vec3,
        angular_velocity: Vec3,
    ) -> Result<usize, CoreError> {
        let index = self.clumps.len();
        self.check_material(material, &format!("clump {index}"))?;
        let density = self.materials[material as usize].density_kg_m3;
        let props =
            clump_mass_properties(centers_m, radii_m, density).map_err(|source| CoreError::Clump { index, source })?;
        let mut members = Vec::with_capacity(centers_m.len());
        let mut offsets = Vec::with_capacity(centers_m.len());
        for (c, &r) in centers_m.iter().zip(radii_m) {
            let i = self.add_sphere(*c, r, material, Vec3::zeros(), Vec3::zeros(), Motion::Free)?;
            self.spheres.clump[i] = index as u32;
            self.spheres.member_slot[i] = members.len() as u32;
            self.spheres.body_mass[i] = props.mass_kg;
            members.push(i as u32);
            offsets.push(props.principal_axes.inverse_transform_vector(&(c - props.centroid_m)));
        }
        let momentum = props.inertia_kg_m2 * angular_velocity;
        let clump = Clump {
            members,
            member_offsets_m: offsets,
            mass_kg: props.mass_kg,
            principal_inertia_kg_m2: props.principal_moments_kg_m2,
            position: props.centroid_m,
            velocity,
            orientation: props.principal_axes,
            angular_momentum: momentum,
            angular_velocity,
            force: Vec3::zeros(),
            torque: Vec3::zeros(),
            alive: true,
        };
        self.clumps.push(clump);
        self.sync_clump_members(index);
        Ok(index)
    }

    /// Adds a wall and returns its index.
    pub fn add_wall(&mut self, wall: Wall) -> Result<usize, CoreError> {
        self.check_material(wall.material, &format!("wall `{}`", wall.name))?;
        self.walls.push(wall);
        self.topology_changed = true;
        Ok(self.walls.len() - 1)
    }

    /// Puts wall `index` at `shape` now (a jump, not a motion: its contacts
    /// are re-detected at the next step).
    pub fn place_wall(&mut self, index: usize, shape: crate::wall::WallShape) {
        if let Some(w) = self.walls.get_mut(index) {
            w.shape = shape;
            self.topology_changed = true;
        }
    }

    /// Sets the prescribed velocity of wall `index`, m/s (a servo wall
    /// ignores it while under stress control).
    pub fn set_wall_velocity(&mut self, index: usize, velocity_m_s: Vec3) {
        if let Some(w) = self.walls.get_mut(index) {
            w.velocity = velocity_m_s;
        }
    }

    /// Removes wall `index` now (its contacts end).
    pub fn remove_wall(&mut self, index: usize) {
        if let Some(w) = self.walls.get_mut(index) {
            w.active = false;
            w.force = Vec3::zeros();
            self.topology_changed = true;
        }
    }

    /// Deletes sphere `index` (its whole clump if it is a member).
    pub fn delete_sphere(&mut self, index: usize) {
        let c = self.spheres.clump[index];
        if c == NO_CLUMP {
            self.spheres.alive[index] = false;
        } else {
            let clump = &mut self.clumps[c as usize];
            clump.alive = false;
            for &m in &clump.members {
                self.spheres.alive[m as usize] = false;
            }
        }
        self.topology_changed = true;
    }

    /// Puts the members of clump `index` where the clump says and gives them its motion.
    pub(crate) fn sync_clump_members(&mut self, index: usize) {
        let clump = &self.clumps[index];
        for (k, &m) in clump.members.iter().enumerate() {
            let member = clump.member_motion(k);
            let m = m as usize;
            self.spheres.position[m] = member.position;
            self.spheres.velocity[m] = member.velocity;
            self.spheres.angular_velocity[m] = member.angular_velocity;
        }
    }

    /// The P-wave time-step estimate min_i R_i·sqrt(ρ_i/E_i), s (∞ with no spheres).
    pub fn p_wave_time_step_s(&self) -> f64 {
        (0..self.spheres.len())
            .filter(|&i| self.spheres.alive[i])
            .map(|i| self.materials[self.spheres.material[i] as usize].p_wave_time_s(self.spheres.radius[i]))
            .fold(f64::INFINITY, f64::min)
    }

    /// Smallest radius of the spheres alive, m.
    pub fn min_radius_m(&self) -> f64 {
        self.alive_radii().fold(f64::INFINITY, f64::min)
    }

    /// Largest radius of the spheres alive, m.
    pub fn max_radius_m(&self) -> f64 {
        self.alive_radii().fold(0.0, f64::max)
    }

    fn alive_radii(&self) -> impl Iterator<Item = f64> + '_ {
        self.spheres.radius.iter().zip(&self.spheres.alive).filter(|(_, a)| **a).map(|(r, _)| *r)
    }

    /// Checks the settings before the first step.
    pub fn validate_settings(&self) -> Result<(), CoreError> {
        let s = &self.settings;
        if !(s.dt_s > 0.0 && s.dt_s.is_finite()) {
            return Err(CoreError::invalid("simulation.dt", s.dt_s, "must be a positive number"));
        }
        if !(0.0..1.0).contains(&s.damping) {
            return Err(CoreError::invalid("simulation.damping", s.damping, "must be in [0, 1)"));
        }
        if !s.gravity.iter().all(|g| g.is_finite()) {
            return Err(CoreError::invalid("simulation.gravity", format!("{:?}", s.gravity), "must be finite"));
        }
        Ok(())
    }

    /// Sets the shear force (on the pair's first sphere, N, in the contact
    /// plane) of the contact in slot `k` of the sphere pairs
    /// ([`PairList::find`] gives the slot of a pair) through the law,
    /// [`ContactLaw::set_shear_force`]: e.g. one carried over from the
    /// packing the contact was made in; the law caps it at its own limit in
    /// the next step. Returns false, changing nothing, when the pair holds
    /// no contact state or the law keeps no shear force.
    pub fn set_sphere_pair_shear_force(&mut self, k: usize, force_n: Vec3) -> bool {
        match self.sphere_pairs.states.get_mut(k) {
            Some(Some(state)) => self.law.set_shear_force(state, force_n),
            _ => false,
        }
    }

    /// Takes the bond breaks recorded since the last call.
    pub fn take_break_events(&mut self) -> Vec<BreakEvent> {
        std::mem::take(&mut self.pending_breaks)
    }
}

/// [`Material::validate`], the error naming the material.
fn validate_material(material: &Material) -> Result<(), CoreError> {
    material
        .validate()
        .map_err(|e| CoreError::invalid(format!("material `{}` {}", material.name, e.field), e.value, e.expected))
}
