//! The scene file as written: every optional key is an `Option`, nothing is
//! checked beyond types (that is `load.rs` and `validate.rs`).

use dem_contact::RelativeVelocity;
use serde::Deserialize;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawScene {
    pub particles_csv: Option<String>,
    pub simulation: Option<RawSimulation>,
    pub cementation: Option<super::schema::Cementation>,
    #[serde(default)]
    pub materials: Vec<dem_contact::Material>,
    #[serde(default)]
    pub particles: Vec<RawParticle>,
    #[serde(default)]
    pub clumps: Vec<RawClump>,
    #[serde(default)]
    pub walls: Vec<RawWall>,
    pub output: Option<RawOutput>,
    pub stop: Option<RawStop>,
    pub law: Option<crate::law_choice::LawChoice>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawSimulation {
    pub gravity: Option<[f64; 3]>,
    pub damping: Option<f64>,
    pub dt: Option<f64>,
    pub dt_safety: Option<f64>,
    pub duration: Option<f64>,
    pub threads: Option<usize>,
    pub seed: Option<u64>,
    pub skin: Option<f64>,
    pub domain: Option<RawDomain>,
    pub relative_velocity: Option<RelativeVelocity>,
    pub accept_initial_overlaps: Option<bool>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawDomain {
    pub min: [f64; 3],
    pub max: [f64; 3],
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawStop {
    pub max_time: Option<f64>,
    pub max_steps: Option<u64>,
    pub unbalanced_force: Option<f64>,
    pub mean_contact_force: Option<f64>,
    pub kinetic_energy: Option<f64>,
    pub check_every: Option<u64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawParticle {
    pub position: [f64; 3],
    pub radius: f64,
    pub material: Option<String>,
    pub velocity: Option<[f64; 3]>,
    pub angular_velocity: Option<[f64; 3]>,
    pub fixed: Option<bool>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawClump {
    pub material: Option<String>,
    pub members: Vec<RawMember>,
    pub position_is_centroid: Option<bool>,
    pub position: Option<[f64; 3]>,
    pub velocity: Option<[f64; 3]>,
    pub angular_velocity: Option<[f64; 3]>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawMember {
    pub position: [f64; 3],
    pub radius: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub(crate) enum RawWallKind {
    Plane,
    Box,
    Cylinder,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawWall {
    pub kind: RawWallKind,
    pub name: Option<String>,
    pub material: Option<String>,
    pub velocity: Option<[f64; 3]>,
    pub remove_at: Option<f64>,
    pub servo: Option<super::schema::ServoSpec>,
    // plane
    pub point: Option<[f64; 3]>,
    pub normal: Option<[f64; 3]>,
    pub bounds: Option<RawBounds>,
    // box
    pub min: Option<[f64; 3]>,
    pub max: Option<[f64; 3]>,
    // cylinder
    pub center: Option<[f64; 2]>,
    pub radius: Option<f64>,
    pub z_min: Option<f64>,
    pub z_max: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawBounds {
    pub half_size: [f64; 2],
    pub axis_u: Option<[f64; 3]>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawOutput {
    pub vtk_every: Option<f64>,
    pub series_every: Option<f64>,
    pub final_state: Option<bool>,
    pub contacts_in_vtk: Option<bool>,
    pub sample: Option<RawSample>,
}

/// `output.sample`: `{ min, max }` or `{ walls }`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawSample {
    pub min: Option<[f64; 3]>,
    pub max: Option<[f64; 3]>,
    pub walls: Option<Vec<String>>,
}
