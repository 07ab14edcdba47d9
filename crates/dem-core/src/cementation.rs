//! Cementation: bonding every pair of spheres in contact (or closer than a
//! detection factor times the sum of their radii) at a moment the user
//! chooses, and, when asked, every sphere touching a wall (or whose centre
//! is closer to it than the detection factor times its radius). Contacts
//! formed later are frictional only.

use crate::world::World;
use dem_contact::ContactLaw;

impl<L: ContactLaw> World<L> {
    /// Bonds every pair of spheres whose centre distance is at most
    /// `detection_factor`·(R1 + R2) (members of one clump excepted) and
    /// returns the number of bonds made. `stress_free`: the bonds start
    /// without force; otherwise they keep the force their contact carries.
    pub fn cement(&mut self, detection_factor: f64, stress_free: bool) -> usize {
        let factor = detection_factor.max(1.0);
        self.rebuild_pairs();
        let reach = (factor - 1.0) * 2.0 * self.max_radius_m();
        if reach > 0.0 {
            let mut far = Vec::new();
            self.find_sphere_pairs(reach + self.skin.skin_m(), &mut far);
            let merged = merge_sorted(&self.sphere_pairs.pairs, &far);
            let alive = &self.spheres.alive;
            self.sphere_pairs.rebuild(merged, |p| alive[p[0] as usize] && alive[p[1] as usize]);
            self.adjacency = crate::contacts::Adjacency::build(self.spheres.len(), &self.sphere_pairs.pairs);
        }
        self.bond_pairs_within(factor, stress_free, &|_| true)
    }

    /// Bonds every pair of the pair list whose centre distance is at most
    /// `factor`·(R1 + R2) (`factor` ≥ 1), as [`World::cement`] does, and
    /// returns the number of bonds made between pairs whose first sphere
    /// `counted` marks.
    pub(crate) fn bond_pairs_within(
        &mut self,
        factor: f64,
        stress_free: bool,
        counted: &dyn Fn(usize) -> bool,
    ) -> usize {
        let mut bonds = 0;
        for k in 0..self.sphere_pairs.pairs.len() {
            let [i, j] = self.sphere_pairs.pairs[k].map(|v| v as usize);
            let s = &self.spheres;
            let limit = factor * (s.radius[i] + s.radius[j]);
            // Touching pairs (distance exactly R1 + R2) count as in contact.
            if (s.position[j] - s.position[i]).norm() > limit {
                continue;
            }
            let Some(kin) = self.sphere_pair_kinematics(i, j) else { continue };
            let existing = self.sphere_pairs.states[k].take();
            let (info, bodies) = (self.sphere_pair_info(i, j), self.sphere_pair_bodies(i, j));
            let mut state = existing.unwrap_or_else(|| self.law.new_contact_between(&info, &bodies, &kin));
            self.law.bond_between(&info, &bodies, &kin, &mut state, stress_free);
            if self.law.is_bonded(&state) && counted(i) {
                bonds += 1;
            }
            self.sphere_pairs.states[k] = Some(state);
        }
        bonds
    }
}

impl<L: ContactLaw> World<L> {
    /// Bonds every sphere to each active wall whose face its centre is at
    /// most `detection_factor`·R from (R the sphere's radius, the wall's
    /// radius in the law; touching spheres count), and returns the number
    /// of bonds made. `stress_free` as for [`World::cement`]. A bond's
    /// strengths come from the two materials as between spheres (C_n·R²
    /// and C_s·R², with the smaller cohesion of the sphere's and the
    /// wall's materials).
    pub fn cement_walls(&mut self, detection_factor: f64, stress_free: bool) -> usize {
        let factor = detection_factor.max(1.0);
        let reach = (factor - 1.0) * self.max_radius_m();
        let near = self.find_wall_pairs(reach + self.skin_m());
        let merged = merge_sorted(&self.wall_pairs.pairs, &near);
        let (alive, walls) = (&self.spheres.alive, &self.walls);
        self.wall_pairs.rebuild(merged, |p| alive[p[0] as usize] && walls[p[1] as usize].active);
        let mut bonds = 0;
        for k in 0..self.wall_pairs.pairs.len() {
            let [i, w] = self.wall_pairs.pairs[k].map(|v| v as usize);
            if !self.spheres.alive[i] || !self.walls[w].active {
                continue;
            }
            let r = self.spheres.radius[i];
            let Some(geometry) = self.walls[w].shape.contact(&self.spheres.position[i], r) else { continue };
            // The centre at most factor·R from the face: overlap ≥ −(factor − 1)·R.
            if geometry.overlap_m < -(factor - 1.0) * r {
                continue;
            }
            let kin = self.wall_pair_kinematics(i, w, geometry);
            let existing = self.wall_pairs.states[k].take();
            let (info, bodies) = (self.wall_pair_info(i, w), self.wall_pair_bodies(i, w));
            let mut state = existing.unwrap_or_else(|| self.law.new_contact_between(&info, &bodies, &kin));
            self.law.bond_between(&info, &bodies, &kin, &mut state, stress_free);
            if self.law.is_bonded(&state) {
                bonds += 1;
            }
            self.wall_pairs.states[k] = Some(state);
        }
        bonds
    }
}

/// Union of two sorted, duplicate-free pair lists.
fn merge_sorted(a: &[[u32; 2]], b: &[[u32; 2]]) -> Vec<[u32; 2]> {
    let mut out = Vec::with_capacity(a.len() + b.len());
    let (mut i, mut j) = (0, 0);
    while i < a.len() && j < b.len() {
        match a[i].cmp(&b[j]) {
            std::cmp::Ordering::Less => {
                out.push(a[i]);
                i += 1;
            }
            std::cmp::Ordering::Greater => {
                out.push(b[j]);
                j += 1;
            }
            std::cmp::Ordering::Equal => {
                out.push(a[i]);
                i += 1;
                j += 1;
            }
        }
    }
    out.extend_from_slice(&a[i..]);
    out.extend_from_slice(&b[j..]);
    out
}
