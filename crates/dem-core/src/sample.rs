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

use crate::world::World;
use dem_contact::{ContactLaw, Vec3};
use nalgebra::Matrix3;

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

impl<L: ContactLaw> World<L> {
    /// The measures of the sample of spheres whose centres lie in the box
    /// [`min`, `max`] (m), from the contact forces of the last step. `None`
    /// when the box has no volume.
    pub fn sample_measures(&self, min: Vec3, max: Vec3) -> Option<SampleMeasures> {
        let size = max - min;
        let volume = size.x * size.y * size.z;
        if !(volume > 0.0 && volume.is_finite()) {
            return None;
        }
        let s = &self.spheres;
        let inside: Vec<bool> = (0..s.len())
            .map(|i| s.alive[i] && (0..3).all(|k| s.position[i][k] >= min[k] && s.position[i][k] <= max[k]))
            .collect();
        let mut moment = Matrix3::zeros();
        let mut fabric = Matrix3::zeros();
        let mut contacts_of = vec![0usize; s.len()];
        let (mut sphere_contacts, mut inner_pairs, mut outer_contacts) = (0usize, 0usize, 0usize);
        for (k, r) in self.sphere_pairs.results.iter().enumerate() {
            let [i, j] = self.sphere_pairs.pairs[k].map(|v| v as usize);
            if !r.alive || !(inside[i] || inside[j]) {
                continue;
            }
            let branch = s.position[j] - s.position[i];
            let normal = branch.normalize();
            let to_point_i = normal * (s.radius[i] - 0.5 * r.overlap_m);
            let to_point_j = -normal * (s.radius[j] - 0.5 * r.overlap_m);
            if inside[i] {
                moment += to_point_i * r.force_on_1.transpose();
                contacts_of[i] += 1;
            }
            if inside[j] {
                moment -= to_point_j * r.force_on_1.transpose();
                contacts_of[j] += 1;
            }
            if inside[i] && inside[j] {
                inner_pairs += 1;
            } else {
                outer_contacts += 1;
            }
            fabric += normal * normal.transpose();
            sphere_contacts += 1;
        }
        for (k, r) in self.wall_pairs.results.iter().enumerate() {
            let [i, w] = self.wall_pairs.pairs[k].map(|v| v as usize);
            if !r.alive || !inside[i] {
                continue;
            }
            let Some(geometry) = self.walls[w].shape.surface_contact(&s.position[i], s.radius[i]) else { continue };
            let to_surface = geometry.normal * (s.radius[i] - geometry.overlap_m);
            moment += to_surface * r.force_on_1.transpose();
            contacts_of[i] += 1;
            outer_contacts += 1;
        }
        let members = (0..s.len()).filter(|&i| inside[i]);
        let (mut n, mut n0, mut n1, mut solid) = (0usize, 0usize, 0usize, 0.0);
        for i in members {
            n += 1;
            n0 += usize::from(contacts_of[i] == 0);
            n1 += usize::from(contacts_of[i] == 1);
            solid += 4.0 / 3.0 * std::f64::consts::PI * s.radius[i].powi(3);
        }
        let bearing = n - n0 - n1;
        let mechanical_coordination =
            if bearing == 0 { 0.0 } else { (2 * inner_pairs + outer_contacts - n1) as f64 / bearing as f64 };
        Some(SampleMeasures {
            stress_pa: -moment / volume,
            fabric: if sphere_contacts == 0 { fabric } else { fabric / sphere_contacts as f64 },
            mechanical_coordination,
            porosity: 1.0 - solid / volume,
            spheres: n,
            sphere_contacts,
        })
    }
}
