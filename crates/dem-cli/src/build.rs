//! Turns a validated [`Scene`] into an engine world and a run plan, and runs it.

use crate::cli::RunArgs;
use crate::error::CliError;
use crate::provenance::Provenance;
use crate::run_loop::{self, RunContext};
use crate::runner::{execute, CementationPlan, Invocation, RunPlan, RunSummary};
use crate::scene::{SampleSpec, Scene, WallGeometry, WallSpec};
use dem_contact::law::NamedLaw;
use dem_contact::{ContactLaw, Vec3};
use dem_core::record::{RecorderSettings, SampleRegion};
use dem_core::spheres::Motion;
use dem_core::wall::Rectangle;
use dem_core::{Servo, ServoArea, Settings, StopCriteria, Wall, WallShape, World};
use std::collections::BTreeMap;

/// Refuses a scene whose spheres would not fit in memory in the step loop
/// ([`crate::budget`]), before the world is built.
fn check_memory(scene: &Scene) -> Result<(), CliError> {
    let members: usize = scene.clumps.iter().map(|c| c.members.len()).sum();
    let flag = format!("{}: spheres", scene.file);
    let need = crate::budget::Need {
        flag: &flag,
        count: (scene.particles.len() + members) as u64,
        bytes_per_sphere: crate::budget::STEP_LOOP_BYTES_PER_SPHERE,
        what: "the run",
    };
    crate::budget::check(&need).map_err(CliError::Message)
}

/// Builds the scene's world with `law` and runs it as `args` say: every
/// output, checkpoint and progress bar of `dem run`. `scene.law` is not
/// read (the registry in [`crate::laws`] builds `law` from it).
pub fn run_with<L>(law: L, scene: &Scene, args: &RunArgs) -> Result<RunSummary, CliError>
where
    L: NamedLaw,
{
    check_memory(scene)?;
    // On several ranks the others build nothing: rank 0 shares its world
    // out (and releases them, should it fail to build it).
    crate::ranks::part_ways::<L>()?;
    let world = build_world(law, scene)?;
    let plan = run_plan(scene, &world)?;
    let scene_text =
        std::fs::read(&args.scene).map_err(|e| CliError::Message(format!("{}: {e}", args.scene.display())))?;
    let mut inputs = BTreeMap::from([("scene", args.scene.display().to_string())]);
    if let Some(csv) = &scene.particles_csv {
        inputs.insert("particles_csv", csv.display().to_string());
    }
    let fingerprint = serde_json::to_vec(scene).map_err(|e| CliError::Message(e.to_string()))?;
    let context = RunContext {
        out: args.out.clone(),
        input_copy_name: SCENE_COPY,
        input_copy: scene_text,
        input_digest: run_loop::digest(&fingerprint),
        provenance: Provenance::of_this_run(scene.simulation.seed, inputs, SCENE_COPY),
        checkpoint_every_s: run_loop::checkpoint_every(args.checkpoint_every)?,
        stop_after_steps: args.stop_after_steps,
        quiet: args.quiet,
    };
    execute(world, plan, Invocation { context, resume: args.resume, overwrite: args.overwrite })
}

/// Name of the copy of the scene file in the output folder.
const SCENE_COPY: &str = "effective_scene.toml";

fn vec3(a: &[f64; 3]) -> Vec3 {
    Vec3::new(a[0], a[1], a[2])
}

/// The world of `scene`: materials, spheres, clumps and walls.
///
/// Ids: spheres from the CSV file keep their `id`; every other sphere
/// (listed particles, then clump members) is numbered on from the largest
/// CSV id + 1 (from 0 without CSV ids), so ids are unique.
pub fn build_world<L: ContactLaw>(law: L, scene: &Scene) -> Result<World<L>, CliError> {
    let s = &scene.simulation;
    let dt = scene.time_step().ok_or_else(|| {
        CliError::Message(format!(
            "{}: simulation.dt is missing and there is no sphere to estimate it from",
            scene.file
        ))
    })?;
    let settings = Settings {
        gravity: vec3(&s.gravity),
        damping: s.damping,
        dt_s: dt,
        skin_m: s.skin,
        domain: s.domain.as_ref().map(|d| [vec3(&d.min), vec3(&d.max)]),
        relative_velocity: s.relative_velocity,
    };
    let mut world = World::new(law, settings);
    for m in &scene.materials {
        world.add_material(m.clone())?;
    }
    let columns = scene.user_columns.iter().map(|name| world.add_user_column(name)).collect::<Result<Vec<_>, _>>()?;
    let mut next_id = scene.particles.iter().filter_map(|p| p.id).max().map_or(0, |m| m + 1);
    let mut fresh_id = || {
        next_id += 1;
        next_id - 1
    };
    for p in &scene.particles {
        let motion = if p.fixed { Motion::Prescribed } else { Motion::Free };
        let i = world.add_sphere(
            vec3(&p.position),
            p.radius,
            p.material_index as u32,
            vec3(&p.velocity),
            vec3(&p.angular_velocity),
            motion,
        )?;
        let id = p.id.unwrap_or_else(&mut fresh_id);
        world.set_sphere_id(i, id);
        for (&k, &v) in columns.iter().zip(&p.user_values).filter(|(_, v)| !v.is_nan()) {
            world.set_user_value(i, k, v)?;
        }
    }
    for c in &scene.clumps {
        let centers: Vec<Vec3> = c.members.iter().map(|m| vec3(&m.position)).collect();
        let radii: Vec<f64> = c.members.iter().map(|m| m.radius).collect();
        let k = world
            .add_clump(&centers, &radii, c.material_index as u32, vec3(&c.velocity), vec3(&c.angular_velocity))
            .map_err(|e| CliError::Message(format!("{}: {}: {e}", scene.file, c.source)))?;
        for (m, member) in world.clumps()[k].members.clone().into_iter().zip(&c.members) {
            let id = fresh_id();
            world.set_sphere_id(m as usize, id);
            for (&k, &v) in columns.iter().zip(&member.user_values).filter(|(_, v)| !v.is_nan()) {
                world.set_user_value(m as usize, k, v)?;
            }
        }
    }
    if let Some(c) = scene.cementation.as_ref() {
        if let Some(mean) = c.degree {
            let degree = dem_core::CementationDegree { mean, spread: c.degree_spread };
            world.set_cementation_degree(crate::law_choice::CALCITE_COLUMN, degree, scene.simulation.seed)?;
        }
    }
    for spec in &scene.walls {
        for face in expand(spec) {
            let mut wall = Wall::new(&face.name, wall_shape(&face.geometry), face.material_index as u32);
            wall.velocity = vec3(&face.velocity);
            wall.remove_at_s = face.remove_at;
            world.add_wall(wall)?;
        }
    }
    add_servos(&mut world, scene)?;
    Ok(world)
}

/// Puts the walls with a `servo` under stress control (after every wall is
/// in place, so that an area may name any of them).
fn add_servos<L: ContactLaw>(world: &mut World<L>, scene: &Scene) -> Result<(), CliError> {
    let index = |world: &World<L>, name: &str| {
        world
            .walls()
            .iter()
            .position(|w| w.name == name)
            .ok_or_else(|| CliError::Message(format!("{}: servo: no plane wall named {name:?}", scene.file)))
    };
    let min_radius = world.spheres().radius().iter().copied().fold(f64::INFINITY, f64::min);
    for (spec, s) in scene.walls.iter().filter_map(|w| w.servo.as_ref().map(|s| (w, s))) {
        let area = match (&s.area_between, s.area_m2) {
            (Some([a, b]), _) => ServoArea::BetweenWalls {
                first: [index(world, &a[0])?, index(world, &a[1])?],
                second: [index(world, &b[0])?, index(world, &b[1])?],
            },
            (None, area) => ServoArea::Fixed { area_m2: area.unwrap_or(f64::NAN) },
        };
        let mut servo = Servo::new(s.target_stress_pa, area, min_radius, world.settings().dt_s);
        servo.gain = s.gain;
        if let Some(v) = s.max_speed_m_s {
            servo.max_speed_m_s = v;
        }
        let wall = index(world, &spec.name)?;
        world
            .set_servo(wall, Some(servo))
            .map_err(|e| CliError::Message(format!("{}: {}: servo: {e}", scene.file, spec.source)))?;
    }
    Ok(())
}

fn expand(spec: &WallSpec) -> Vec<WallSpec> {
    match spec.geometry {
        WallGeometry::Box { .. } => spec.expand_box(),
        _ => vec![spec.clone()],
    }
}

fn wall_shape(g: &WallGeometry) -> WallShape {
    match g {
        WallGeometry::Plane { point, normal, bounds } => WallShape::Plane {
            point: vec3(point),
            normal: vec3(normal),
            bounds: bounds.as_ref().map(|b| Rectangle {
                axis_u: vec3(&b.axis_u),
                axis_v: vec3(&b.axis_v),
                half_size_m: b.half_size,
            }),
        },
        WallGeometry::Cylinder { center, radius, z_min, z_max } => WallShape::Cylinder {
            axis_point: Vec3::new(center[0], center[1], 0.0),
            radius_m: *radius,
            z_min_m: *z_min,
            z_max_m: *z_max,
        },
        // Boxes are expanded into planes by `expand` before this is called.
        WallGeometry::Box { min, max } => {
            WallShape::Plane { point: vec3(min), normal: (vec3(max) - vec3(min)).normalize(), bounds: None }
        }
    }
}

/// Stop criteria, cementation and outputs of `scene` (`world`: the
/// scene's, whose walls the sample may name).
fn run_plan<L: ContactLaw>(scene: &Scene, world: &World<L>) -> Result<RunPlan, CliError> {
    let stop = StopCriteria {
        duration_s: scene.simulation.duration,
        max_steps: scene.stop.max_steps,
        max_time_s: scene.stop.max_time,
        unbalanced_force: scene.stop.unbalanced_force,
        mean_contact_force_n: scene.stop.mean_contact_force,
        kinetic_energy_j: scene.stop.kinetic_energy,
        check_every: scene.stop.check_every,
    };
    Ok(RunPlan {
        stop,
        cementation: scene.cementation.as_ref().map(|c| CementationPlan {
            time_s: c.time,
            detection_factor: c.detection_factor,
            stress_free: c.stress_free,
            walls: c.walls,
        }),
        recorder: RecorderSettings {
            vtk_every_s: scene.output.vtk_every,
            series_every_s: scene.output.series_every,
            contacts_in_vtk: scene.output.contacts_in_vtk,
            final_state: scene.output.final_state,
            sample: scene.output.sample.as_ref().map(|s| sample_region(scene, s, world)).transpose()?,
        },
        warnings: scene.warnings(),
    })
}

/// The engine's region for `output.sample`, its walls by index in `world`.
fn sample_region<L: ContactLaw>(
    scene: &Scene,
    sample: &SampleSpec,
    world: &World<L>,
) -> Result<SampleRegion, CliError> {
    match sample {
        SampleSpec::Box { min, max } => Ok(SampleRegion::Box { min: vec3(min), max: vec3(max) }),
        SampleSpec::BetweenWalls { walls } => {
            let mut indices = [0; 6];
            for (index, name) in indices.iter_mut().zip(walls) {
                *index = world.walls().iter().position(|w| &w.name == name).ok_or_else(|| {
                    CliError::Message(format!("{}: output.sample.walls: no wall named {name:?}", scene.file))
                })?;
            }
            Ok(SampleRegion::BetweenWalls { walls: indices })
        }
    }
}
