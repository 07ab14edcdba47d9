//! Measures of a sample of spheres inside an axis-aligned box: the
//! Love–Weber stress tensor, the fabric tensor of the contact normals, the
//! mechanical coordination number without rattlers, and the porosity. These
//! are what YADE's `getStress`, `fabricTensor` and `porosity` give, and what
//! a triaxial or oedometric test reports.
//!
//! A sphere belongs to the sample when its centre lies in the box. Its
//! contacts count whoever the other body is (a sphere outside the box or a
//! wall), so a sample held by walls includes the forces the walls apply.
//!
//! **Stress** (compression positive, as in soil mechanics):
//! σ = −(1/V) Σ_p Σ_c (x_c − x_p) ⊗ f_c→p, summed over the sample's spheres
//! p and their contacts c, where f_c→p is the force that contact applies to
//! p (N), x_p the centre and x_c the point where the force acts (m): the
//! middle of the overlap between two spheres, the wall's surface for a wall.
//! V is the box's volume (m³). For a pair of spheres both in the sample the
//! two terms add up to −l ⊗ f, with l the branch vector from sphere 1 to
//! sphere 2 and f the force on sphere 1.
//!
//! **Fabric**: F = (1/C) Σ_c n_c ⊗ n_c over the C sphere–sphere contacts
//! with at least one sphere in the sample (trace 1; one third of the
//! identity for an isotropic packing).
//!
//! **Mechanical coordination** (Thornton 2000): Z_m = (2·C_ss + C_sw − N₁) /
//! (N − N₀ − N₁), over the sample's N spheres, with C_ss its sphere–sphere
//! contacts (both spheres in the sample), C_sw its contacts with walls or
//! spheres outside, N₀ the spheres without contact and N₁ those with one.
//!
//! **Porosity**: 1 − Σ (4/3)πr³ / V over the sample's spheres (their
//! overlaps, and the parts of spheres that stick out of the box, are not
//! subtracted: for the small overlaps of DEM the error is of order δ/R).
//!
//! The sums are exact ([`ExactSum`], rounded once), so a world split over
//! several ranks gets the same bits by adding up each rank's [`SampleSums`]:
//! a sphere's terms are counted by the rank that owns it, a pair's counts
//! and fabric by the owner of its first sphere.

use crate::exact_sum::ExactSum;
use crate::world::World;
use dem_contact::{ContactLaw, Vec3};
use nalgebra::Matrix3;
use serde::{Deserialize, Serialize};

/// The measures of a sample (see the module documentation).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SampleMeasures {
    /// Love–Weber stress tensor, Pa, compression positive.
    pub stress_pa: Matrix3<f64>,
    /// Fabric tensor of the sphere–sphere contact normals (trace 1; zero with no contact).
    pub fabric: Matrix3<f64>,
    /// Mechanical coordination number Z_m (0 when every sphere is a rattler).
    pub mechanical_coordination: f64,
    /// Porosity of the box.
    pub porosity: f64,
    /// Spheres in the sample.
    pub spheres: usize,
    /// Contacts counted in the fabric.
    pub sphere_contacts: usize,
}

impl SampleMeasures {
    /// Mean stress p = tr σ / 3, Pa.
    pub fn mean_stress_pa(&self) -> f64 {
        self.stress_pa.trace() / 3.0
    }

    /// Deviatoric stress q = sqrt(3·J₂), Pa, with J₂ = ½ s:s and s the
    /// deviator of the symmetric part of the stress tensor (for an axial
    /// test with equal lateral stresses, q = |σ₁ − σ₃|).
    pub fn deviatoric_stress_pa(&self) -> f64 {
        let symmetric = 0.5 * (self.stress_pa + self.stress_pa.transpose());
        let deviator = symmetric - Matrix3::identity() * self.mean_stress_pa();
        (1.5 * deviator.norm_squared()).sqrt()
    }
}

/// The sums that make a sample's measures, over some of a world's spheres
/// and pairs (see the module documentation); merged over the ranks.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct SampleSums {
    /// Σ (x_c − x_p) ⊗ f_c→p, N·m, row-major.
    moment: [ExactSum; 9],
    /// Σ n ⊗ n over the sphere–sphere contacts, row-major.
    fabric: [ExactSum; 9],
    /// Σ (4/3)πr³ of the sample's spheres, m³.
    solid_m3: ExactSum,
    /// Spheres in the sample; of them, those with no contact and with one.
    spheres: u64,
    rattlers: [u64; 2],
    /// Sphere–sphere contacts with both spheres in the sample.
    inner_pairs: u64,
    /// Contacts with one sphere in the sample (with a sphere outside or a wall).
    outer_contacts: u64,
    /// Sphere–sphere contacts with at least one sphere in the sample.
    sphere_contacts: u64,
}

impl SampleSums {
    /// Adds the sums of `other` (other spheres and pairs).
    pub fn merge(&mut self, other: &SampleSums) {
        for (a, b) in self.moment.iter_mut().zip(&other.moment).chain(self.fabric.iter_mut().zip(&other.fabric)) {
            a.merge(b);
        }
        self.solid_m3.merge(&other.solid_m3);
        self.spheres += other.spheres;
        self.rattlers[0] += other.rattlers[0];
        self.rattlers[1] += other.rattlers[1];
        self.inner_pairs += other.inner_pairs;
        self.outer_contacts += other.outer_contacts;
        self.sphere_contacts += other.sphere_contacts;
    }

    /// The measures of the sample in a box of `volume_m3`.
    pub fn measures(&self, volume_m3: f64) -> SampleMeasures {
        let tensor = |sums: &[ExactSum; 9]| Matrix3::from_fn(|a, b| sums[3 * a + b].value());
        let [n0, n1] = self.rattlers;
        let bearing = self.spheres - n0 - n1;
        let mechanical_coordination = match bearing {
            0 => 0.0,
            _ => (2 * self.inner_pairs + self.outer_contacts - n1) as f64 / bearing as f64,
        };
        let fabric = tensor(&self.fabric);
        SampleMeasures {
            stress_pa: -tensor(&self.moment) / volume_m3,
            fabric: if self.sphere_contacts == 0 { fabric } else { fabric / self.sphere_contacts as f64 },
            mechanical_coordination,
            porosity: 1.0 - self.solid_m3.value() / volume_m3,
            spheres: self.spheres as usize,
            sphere_contacts: self.sphere_contacts as usize,
        }
    }
}

/// Adds the outer product u ⊗ v to the tensor `sums` (row-major).
fn add_outer(sums: &mut [ExactSum; 9], u: Vec3, v: Vec3) {
    for a in 0..3 {
        for b in 0..3 {
            sums[3 * a + b].add(u[a] * v[b]);
        }
    }
}

/// The volume of the box [`min`, `max`], m³, when it is positive and finite.
pub fn box_volume_m3(min: Vec3, max: Vec3) -> Option<f64> {
    let size = max - min;
    let volume = size.x * size.y * size.z;
    (volume > 0.0 && volume.is_finite()).then_some(volume)
}

impl<L: ContactLaw> World<L> {
    /// The measures of the sample of spheres whose centres lie in the box
    /// [`min`, `max`] (m), from the contact forces of the last step. `None`
    /// when the box has no volume.
    pub fn sample_measures(&self, min: Vec3, max: Vec3) -> Option<SampleMeasures> {
        let volume = box_volume_m3(min, max)?;
        Some(self.sample_sums(min, max, &|_| true).measures(volume))
    }

    /// The sums of the sample in the box [`min`, `max`] over the spheres
    /// `counted` marks and the pairs whose first sphere it marks: those a
    /// rank owns, of a world split over several (every sphere's contacts
    /// are in its part, [`crate::domain`]).
    pub(crate) fn sample_sums(&self, min: Vec3, max: Vec3, counted: &dyn Fn(usize) -> bool) -> SampleSums {
        let s = &self.spheres;
        let inside: Vec<bool> = (0..s.len())
            .map(|i| s.alive[i] && (0..3).all(|k| s.position[i][k] >= min[k] && s.position[i][k] <= max[k]))
            .collect();
        let mut sums = SampleSums::default();
        let mut contacts_of = vec![0usize; s.len()];
        for (k, r) in self.sphere_pairs.results.iter().enumerate() {
            let [i, j] = self.sphere_pairs.pairs[k].map(|v| v as usize);
            if !r.alive || !(inside[i] || inside[j]) {
                continue;
            }
            let branch = s.position[j] - s.position[i];
            let normal = branch.normalize();
            // The lever to the contact point ⊗ the force on the sphere: on
            // sphere j the lever is −n (r_j − δ/2) and the force −f, so the
            // product is n (r_j − δ/2) ⊗ f.
            if inside[i] && counted(i) {
                add_outer(&mut sums.moment, normal * (s.radius[i] - 0.5 * r.overlap_m), r.force_on_1);
            }
            if inside[j] && counted(j) {
                add_outer(&mut sums.moment, normal * (s.radius[j] - 0.5 * r.overlap_m), r.force_on_1);
            }
            contacts_of[i] += usize::from(inside[i]);
            contacts_of[j] += usize::from(inside[j]);
            if !counted(i) {
                continue;
            }
            if inside[i] && inside[j] {
                sums.inner_pairs += 1;
            } else {
                sums.outer_contacts += 1;
            }
            add_outer(&mut sums.fabric, normal, normal);
            sums.sphere_contacts += 1;
        }
        for (k, r) in self.wall_pairs.results.iter().enumerate() {
            let [i, w] = self.wall_pairs.pairs[k].map(|v| v as usize);
            if !r.alive || !inside[i] {
                continue;
            }
            let Some(geometry) = self.walls[w].shape.surface_contact(&s.position[i], s.radius[i]) else { continue };
            contacts_of[i] += 1;
            if counted(i) {
                add_outer(&mut sums.moment, geometry.normal * (s.radius[i] - geometry.overlap_m), r.force_on_1);
                sums.outer_contacts += 1;
            }
        }
        for i in (0..s.len()).filter(|&i| inside[i] && counted(i)) {
            sums.spheres += 1;
            sums.rattlers[0] += u64::from(contacts_of[i] == 0);
            sums.rattlers[1] += u64::from(contacts_of[i] == 1);
            sums.solid_m3.add(4.0 / 3.0 * std::f64::consts::PI * s.radius[i].powi(3));
        }
        sums
    }
}
