use super::particles_csv::parse_particles_csv;
use super::*;
use crate::laws::Laws;
use std::path::{Path, PathBuf};

fn examples_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples")
}

const BASE: &str = r#"
[simulation]
duration = 1.0

[[materials]]
name = "sand"
density_kg_m3 = 2500.0
young_pa = 1.0e7
stiffness_ratio = 0.3
friction = 0.5

[[materials]]
name = "glass"
density_kg_m3 = 2500.0
young_pa = 1.0e7
stiffness_ratio = 0.3
friction = 0.5

[[particles]]
position = [0.0, 0.0, 0.0]
radius = 0.001
material = "sand"

[[particles]]
position = [0.01, 0.0, 0.0]
radius = 0.001
material = "sand"
"#;

fn parse(text: &str) -> Result<Scene, SceneError> {
    parse_scene_str(text, "scene.toml", Path::new(""), &Laws::builtin())
}

/// The error text of `text`, which must fail.
fn err(text: &str) -> String {
    match parse(text) {
        Ok(_) => panic!("expected an error for:\n{text}"),
        Err(e) => e.to_string(),
    }
}

fn assert_contains(msg: &str, parts: &[&str]) {
    for p in parts {
        assert!(msg.contains(p), "message {msg:?} lacks {p:?}");
    }
}

fn sand() -> Vec<Material> {
    parse(BASE).unwrap().materials
}

#[test]
fn base_scene_is_valid() {
    let s = parse(BASE).unwrap();
    assert_eq!(s.particles.len(), 2);
    assert_eq!(s.particles[1].source, "particles[1]");
    assert_eq!(s.simulation.gravity, [0.0, 0.0, -9.81]);
    assert_eq!(s.simulation.damping, 0.0);
    assert_eq!(s.simulation.dt_safety, 0.5);
    assert_eq!(s.simulation.seed, 1);
    assert!((s.simulation.skin - 1e-4).abs() < 1e-18);
    assert_eq!(s.output.series_every, 1e-3);
    assert!(s.output.final_state && s.output.contacts_in_vtk && s.output.vtk_every.is_none());
    assert_eq!(s.stop.check_every, 100);
    assert_eq!(s.law, crate::law_choice::LawChoice::default());
    assert!(s.cementation.is_none());
    // P-wave: r·sqrt(ρ/E) = 1e-3·sqrt(2.5e-4), times 0.5.
    let pw = 1e-3 * (2500.0f64 / 1e7).sqrt();
    assert!((s.p_wave_time_step().unwrap() - pw).abs() < 1e-18);
    assert!((s.time_step().unwrap() - 0.5 * pw).abs() < 1e-18);
}

#[test]
fn head_on_example_loads() {
    let s = load_scene(&examples_dir().join("head_on/scene.toml"), &Laws::builtin()).unwrap();
    assert_eq!(s.materials.len(), 1);
    assert_eq!(s.materials[0].name, "glass");
    assert_eq!(s.materials[0].restitution, Some(0.8));
    assert_eq!(s.simulation.dt, Some(1e-7));
    assert_eq!(s.simulation.duration, Some(2e-3));
    assert_eq!(s.simulation.gravity, [0.0; 3]);
    assert_eq!(s.particles.len(), 2);
    assert_eq!(s.particles[0].velocity, [0.5, 0.0, 0.0]);
    assert_eq!(s.particles[1].velocity, [-0.5, 0.0, 0.0]);
    assert_eq!(s.particles[1].material_index, 0);
    assert_eq!(s.time_step(), Some(1e-7));
    assert!((s.output.series_every - 2e-6).abs() < 1e-18);
    assert!(s.walls.is_empty() && s.clumps.is_empty());
}

#[test]
fn features_example_loads() {
    let path = examples_dir().join("features/scene.toml");
    let s = load_scene(&path, &Laws::builtin()).unwrap();
    assert_eq!(s.particles.len(), 22);
    assert!(s.particles[0].fixed && s.particles[1].fixed);
    assert_eq!(s.particles[1].velocity, [0.001, 0.0, 0.0]);
    assert_eq!(s.particles[0].source, "particles[0]");
    let csv = &s.particles[2];
    assert_eq!(csv.id, Some(1));
    assert!(csv.source.ends_with("cloud.csv line 4"), "{}", csv.source);
    assert_eq!(csv.radius, 0.001);
    assert_eq!(s.particles_csv.as_deref(), Some(path.parent().unwrap().join("cloud.csv").as_path()));
    for p in &s.particles[2..] {
        assert!(p.position[2] >= 0.01 && p.position[2] <= 0.03);
        assert!(p.position[0] >= 0.01 && p.position[0] <= 0.04);
        assert!(p.position[1] >= 0.01 && p.position[1] <= 0.04);
    }
    let m = &s.materials[0];
    assert_eq!((m.twisting_friction(), m.twisting_stiffness()), (0.15, 0.5));
    assert_eq!(m.restitution, None);
    assert_eq!(s.simulation.threads, Some(2));
    assert_eq!(s.simulation.damping, 0.4);
    assert_eq!(s.simulation.dt, None);
    let cem = s.cementation.as_ref().unwrap();
    assert_eq!((cem.time, cem.detection_factor, cem.stress_free), (0.0, 1.0, false));
    assert_eq!(s.clumps.len(), 1);
    assert_eq!(s.clumps[0].members.len(), 3);
    assert_eq!(s.clumps[0].members[2].position, [0.0, 0.053, 0.2]);
    assert_eq!(s.clumps[0].angular_velocity, [10.0, 20.0, 5.0]);
    assert_eq!(s.walls.len(), 2);
    assert_eq!(s.walls[0].name, "wall0");
    assert_eq!(s.walls[1].name, "wall1");
    assert_eq!(s.walls[1].remove_at, Some(0.2));
    match s.walls[1].geometry {
        WallGeometry::Plane { normal, bounds, .. } => {
            assert_eq!(normal, [-1.0, 0.0, 0.0]);
            assert!(bounds.is_none());
        }
        _ => panic!(),
    }
    assert_eq!(s.output.vtk_every, Some(0.05));
    assert_eq!(s.output.series_every, 0.001);
    // The CSV cloud does not overlap itself (the check is skipped with cementation).
    let mut no_cem = s.clone();
    no_cem.cementation = None;
    no_cem.validate().unwrap();
    // Serialises (e.g. as JSON next to the output).
    let json = serde_json::to_string(&s).unwrap();
    let back: Scene = serde_json::from_str(&json).unwrap();
    assert_eq!(back, s);
}

#[test]
fn negative_radius() {
    let msg =
        err(&BASE
            .replace("position = [0.01, 0.0, 0.0]\nradius = 0.001", "position = [0.01, 0.0, 0.0]\nradius = -0.001"));
    assert_contains(&msg, &["scene.toml", "particles[1].radius = -0.001", "must be positive"]);
    assert!(msg.starts_with("scene.toml line 26: "), "{msg}");
    let msg = err(&BASE.replace(
        "radius = 0.001\nmaterial = \"sand\"\n\n[[particles]]",
        "radius = 0.0\nmaterial = \"sand\"\n\n[[particles]]",
    ));
    assert_contains(&msg, &["particles[0].radius = 0.0", "must be positive"]);
}

#[test]
fn unknown_field_names_table_and_alternatives() {
    let msg = err(&BASE.replacen("radius = 0.001", "radious = 0.001", 1));
    assert_contains(
        &msg,
        &["scene.toml line 21, column 1", "unknown field `radious` in particles[0]", "`radius`", "`position`"],
    );
    let msg = err(&format!("{BASE}\n[foo]\nx = 1\n"));
    assert_contains(&msg, &["unknown field `foo` at the top level", "`simulation`"]);
    let msg = err(&BASE.replace("duration = 1.0", "duration = 1.0\ndamp = 0.1"));
    assert_contains(&msg, &["unknown field `damp` in simulation", "`damping`"]);
    // Inside an inline table of an array.
    let clump = "[[clumps]]\nmaterial = \"glass\"\nmembers = [ { position = [0.0, 1.0, 0.0], radius = 0.001 },\n  { position = [0.0, 1.1, 0.0], radiux = 0.001 } ]\n";
    let msg = err(&format!("{BASE}\n{clump}"));
    assert_contains(&msg, &["unknown field `radiux` in clumps[0].members[1]"]);
}

#[test]
fn type_errors_name_path_and_value() {
    let msg = err(&BASE.replacen("radius = 0.001", "radius = \"x\"", 1));
    assert_contains(&msg, &["particles[0].radius = \"x\"", "invalid type"]);
    let msg = err(&BASE.replacen("position = [0.0, 0.0, 0.0]", "position = [0.0, 0.0]", 1));
    assert_contains(&msg, &["particles[0].position = [0.0, 0.0]", "length"]);
    let msg = err(&BASE.replacen("radius = 0.001\n", "", 1));
    assert_contains(&msg, &["particles[0]", "missing field `radius`"]);
    let msg = err(&BASE.replace("duration = 1.0", "duration = 1.0\nthreads = -2"));
    assert_contains(&msg, &["simulation.threads = -2"]);
    let msg = err("[simulation\n");
    assert_contains(&msg, &["scene.toml line 1"]);
    let wall = "[[walls]]\nkind = \"sphere\"\nmaterial = \"sand\"\n";
    let msg = err(&format!("{BASE}\n{wall}"));
    assert_contains(&msg, &["walls[0].kind = \"sphere\"", "`plane`"]);
    // Integers are accepted for floats.
    parse(&BASE.replace("duration = 1.0", "duration = 1\ngravity = [0, 0, -10]")).unwrap();
}

#[test]
fn unknown_and_missing_material() {
    let text = format!("{BASE}\n[[particles]]\nposition = [0.0, 0.1, 0.0]\nradius = 0.001\nmaterial = \"snad\"\n");
    let msg = err(&text);
    assert_contains(
        &msg,
        &["scene.toml", "particles[2].material = \"snad\"", "no material of that name (known: sand, glass)"],
    );
    let text = format!("{BASE}\n[[particles]]\nposition = [0.0, 0.1, 0.0]\nradius = 0.001\n");
    assert_contains(&err(&text), &["particles[2].material", "more than one material"]);
    // With one material it may be omitted.
    let one = "[simulation]\nduration = 1.0\n[[materials]]\nname = \"a\"\ndensity_kg_m3 = 1.0\nyoung_pa = 1.0\nstiffness_ratio = 0.0\nfriction = 0.0\n[[particles]]\nposition = [0.0, 0.0, 0.0]\nradius = 1.0\n";
    assert_eq!(parse(one).unwrap().particles[0].material_index, 0);
    let wall = "[[walls]]\nkind = \"plane\"\npoint = [0.0, 0.0, 0.0]\nnormal = [0.0, 0.0, 1.0]\nmaterial = \"stone\"\n";
    assert_contains(&err(&format!("{BASE}\n{wall}")), &["walls[0].material = \"stone\""]);
}

#[test]
fn material_errors() {
    let msg = err(&BASE.replace("name = \"glass\"", "name = \"sand\""));
    assert_contains(&msg, &["materials[1].name = \"sand\"", "duplicate material name"]);
    let msg = err(&BASE.replacen("density_kg_m3 = 2500.0", "density_kg_m3 = nan", 1));
    assert_contains(&msg, &["materials[0].density_kg_m3 = NaN", "positive"]);
    let msg = err(&BASE.replacen("young_pa = 1.0e7", "young_pa = -1.0", 1));
    assert_contains(&msg, &["materials[0].young_pa = -1.0", "positive"]);
    // The keys of earlier versions are refused with their new names.
    let msg = err(&BASE.replacen("friction = 0.5", "friction = 0.5\nfriction_angle_deg = 30.0", 1));
    assert_contains(&msg, &["unknown field `friction_angle_deg` in materials[0]", "now called friction"]);
    let msg = err(&BASE.replacen("young_pa = 1.0e7", "young = 1.0e7", 1));
    assert_contains(&msg, &["unknown field `young` in materials[0]", "now called young_pa"]);
    let msg = err(&BASE.replacen("friction = 0.5\n", "", 1));
    assert_contains(&msg, &["line 5, column 1: materials[0]: missing field `friction`"]);
    let msg = err(&BASE.replacen("friction = 0.5", "friction = 0.5\nrestitution = 1.5", 1));
    assert_contains(&msg, &["materials[0].restitution = 1.5", "(0, 1]"]);
    let msg = err(&BASE.replacen("friction = 0.5", "friction = 0.5\nrolling_friction = inf", 1));
    assert_contains(&msg, &["materials[0].rolling_friction = inf", "finite"]);
    // A negative rolling friction is YADE's elastic (uncapped) moment.
    let s = parse(&BASE.replacen("friction = 0.5", "friction = 0.5\nrolling_friction = -1.0", 1)).unwrap();
    assert_eq!((s.materials[0].rolling_friction, s.materials[0].twisting_friction()), (-1.0, -1.0));
    let msg = err(&BASE.replacen("friction = 0.5", "friction = 0.5\nmax_plastic_opening_m = 1e-5", 1));
    assert_contains(&msg, &["materials[0].max_plastic_opening_m = 1e-5", "fragile = false"]);
    let msg =
        err(&BASE.replacen("friction = 0.5", "friction = 0.5\nfragile = false\nmax_plastic_opening_m = -1e-5", 1));
    assert_contains(&msg, &["materials[0].max_plastic_opening_m = -1e-5", "non-negative"]);
    let s = parse(&BASE.replacen("friction = 0.5", "friction = 0.5\nfragile = false\nmax_plastic_opening_m = 2e-5", 1))
        .unwrap();
    assert_eq!((s.materials[0].fragile, s.materials[0].max_plastic_opening_m), (false, Some(2e-5)));
    assert!(s.materials[1].fragile, "bonds are fragile by default");
    let s =
        parse(&BASE.replacen("friction = 0.5", "friction = 0.5\nrolling_friction = 0.2\ntwisting_stiffness = 0.7", 1))
            .unwrap();
    let m = &s.materials[0];
    assert_eq!((m.twisting_friction(), m.twisting_stiffness(), m.rolling_stiffness), (0.2, 0.7, 0.0));
    let no_mat = "[simulation]\nduration = 1.0\n[[particles]]\nposition = [0.0, 0.0, 0.0]\nradius = 1.0\n";
    assert_contains(&err(no_mat), &["materials", "at least one"]);
}

#[test]
fn non_finite_values() {
    let msg = err(&BASE.replacen("radius = 0.001", "radius = nan", 1));
    assert_contains(&msg, &["particles[0].radius = NaN", "finite"]);
    let msg = err(&BASE.replace("duration = 1.0", "duration = 1.0\ngravity = [0.0, 0.0, inf]"));
    assert_contains(&msg, &["simulation.gravity = [0.0, 0.0, inf]", "finite"]);
    let msg = err(&BASE.replacen("position = [0.0, 0.0, 0.0]", "position = [0.0, -inf, 0.0]", 1));
    assert_contains(&msg, &["particles[0].position = [0.0, -inf, 0.0]"]);
    let msg = err(&BASE.replace("duration = 1.0", "duration = nan"));
    assert_contains(&msg, &["simulation.duration = NaN"]);
}

#[test]
fn simulation_errors() {
    let with = |extra: &str| BASE.replace("duration = 1.0", &format!("duration = 1.0\n{extra}"));
    assert_contains(&err(&with("damping = 1.0")), &["simulation.damping = 1.0", "[0, 1)"]);
    assert_contains(&err(&with("damping = -0.1")), &["simulation.damping = -0.1", "[0, 1)"]);
    assert_contains(&err(&with("dt = 0.0")), &["simulation.dt = 0.0", "positive"]);
    assert_contains(&err(&with("dt = -1e-7")), &["simulation.dt = -1e-7", "positive"]);
    assert_contains(&err(&with("dt_safety = 1.5")), &["simulation.dt_safety = 1.5", "(0, 1]"]);
    assert_contains(&err(&with("threads = 0")), &["simulation.threads = 0"]);
    assert_contains(&err(&with("skin = -1.0")), &["simulation.skin = -1.0"]);
    assert_contains(
        &err(&with("domain = { min = [0.0, 0.0, 0.0], max = [1.0, 0.0, 1.0] }")),
        &["simulation.domain.max = [1.0, 0.0, 1.0]", "greater than"],
    );
    assert_contains(&err(&BASE.replace("duration = 1.0", "duration = -1.0")), &["simulation.duration = -1.0"]);
    let msg = err(&BASE.replace("duration = 1.0", ""));
    assert_contains(&msg, &["simulation.duration", "missing", "stop.max_steps"]);
    // max_steps alone is an end: series_every from the P-wave time step.
    let s = parse(&BASE.replace("duration = 1.0", "[stop]\nmax_steps = 1000\nkinetic_energy = 1e-9")).unwrap();
    assert!((s.output.series_every - s.time_step().unwrap()).abs() < 1e-18);
    assert_eq!(s.stop.kinetic_energy, Some(1e-9));
    let s = parse(&BASE.replace("duration = 1.0", "seed = 7\nskin = 0.0005\n[stop]\nmax_time = 2.0")).unwrap();
    assert_eq!((s.simulation.seed, s.simulation.skin), (7, 0.0005));
    assert_eq!(s.end_time(), Some(2.0));
    assert_contains(&err(&format!("{BASE}\n[stop]\nmax_time = -2.0\n")), &["stop.max_time = -2.0"]);
    assert_contains(&err(&format!("{BASE}\n[stop]\ncheck_every = 0\n")), &["stop.check_every = 0"]);
    assert_contains(&err(&format!("{BASE}\n[output]\nvtk_every = 0.0\n")), &["output.vtk_every = 0.0"]);
    assert_contains(&err(&format!("{BASE}\n[output]\nseries_every = -1.0\n")), &["output.series_every = -1.0"]);
}

#[test]
fn cementation_errors() {
    assert_contains(&err(&format!("{BASE}\n[cementation]\ntime = -1.0\n")), &["cementation.time = -1.0"]);
    assert_contains(
        &err(&format!("{BASE}\n[cementation]\ndetection_factor = 0.9\n")),
        &["cementation.detection_factor = 0.9", "at least 1.0"],
    );
    let s = parse(&format!("{BASE}\n[cementation]\nstress_free = true\n")).unwrap();
    assert_eq!(s.cementation, Some(Cementation { stress_free: true, ..Cementation::default() }));
    let s = parse(&format!("{BASE}\n[cementation]\nwalls = true\n")).unwrap();
    assert!(s.cementation.is_some_and(|c| c.walls));
}

#[test]
fn particles_behind_or_outside_their_walls_and_shared_centres() {
    let wall = |body: &str| format!("{BASE}\n[[walls]]\nmaterial = \"sand\"\nname = \"w\"\n{body}\n");
    // Behind an infinite one-sided plane.
    let msg = err(&wall("kind = \"plane\"\npoint = [0.0, 0.0, 0.001]\nnormal = [0.0, 0.0, 1.0]"));
    assert_contains(&msg, &["particles[0].position = [0.0, 0.0, 0.0]", "behind wall `w`", "fall through"]);
    // Outside a box, and outside a cylinder within its height.
    let msg = err(&wall("kind = \"box\"\nmin = [-1.0, -1.0, -1.0]\nmax = [0.005, 1.0, 1.0]"));
    assert_contains(&msg, &["particles[1].position = [0.01, 0.0, 0.0]", "outside wall `w`", "box"]);
    let msg = err(&wall("kind = \"cylinder\"\ncenter = [0.0, 0.0]\nradius = 0.005\nz_min = -1.0\nz_max = 1.0"));
    assert_contains(&msg, &["particles[1].position = [0.01, 0.0, 0.0]", "outside wall `w`", "0.01 m from the axis"]);
    assert!(parse(&wall("kind = \"cylinder\"\ncenter = [0.0, 0.0]\nradius = 0.005\nz_min = 0.5\nz_max = 1.0")).is_ok());
    // Behind a bounded plane: allowed, with a warning that counts them.
    let s = parse(&wall(
        "kind = \"plane\"\npoint = [0.0, 0.0, 0.001]\nnormal = [0.0, 0.0, 1.0]\nbounds = { half_size = [0.002, 0.002] }",
    ))
    .unwrap();
    let warnings = s.warnings();
    assert_eq!(warnings.len(), 1, "{warnings:?}");
    assert_contains(&warnings[0], &["1 particle(s) start behind wall `w`"]);
    assert!(parse(BASE).unwrap().warnings().is_empty());
    // Two spheres with one centre never touch: refused even where overlaps are allowed.
    let same = BASE.replacen("position = [0.01, 0.0, 0.0]", "position = [-0.0, 0.0, 0.0]", 1);
    let msg = err(&format!("{same}\n[cementation]\n"));
    assert_contains(&msg, &["particles[1].position = [-0.0, 0.0, 0.0]", "particles[0] has the same centre"]);
}

#[test]
fn time_steps_that_blow_up_or_never_end_are_refused() {
    // The estimate of BASE: R·sqrt(ρ/E) = 1e-3·sqrt(2500/1e7) = 1.58e-5 s.
    let estimate = 1e-3 * (2500.0f64 / 1e7).sqrt();
    let msg = err(&BASE.replace("duration = 1.0", "duration = 1.0\ndt = 1e-3"));
    assert_contains(&msg, &["simulation.dt = 0.001", "critical estimate", &format!("{estimate:.4e} s")]);
    assert!(parse(&BASE.replace("duration = 1.0", &format!("duration = 1.0\ndt = {estimate:e}"))).is_ok());
    // Radii of 1e-300 m make a step of 7.9e-303 s: 1.3e302 steps.
    let tiny = BASE.replace("radius = 0.001", "radius = 1e-300");
    let msg = err(&tiny);
    assert_contains(&msg, &["simulation.duration = 1.0", "needs 1.265e302 steps", "stop.max_steps"]);
    assert!(parse(&tiny.replace("duration = 1.0", "duration = 1.0\n[stop]\nmax_steps = 100")).is_ok());
}

#[test]
fn wall_errors_and_geometry() {
    let wall = |body: &str| format!("{BASE}\n[[walls]]\nmaterial = \"sand\"\n{body}\n");
    let msg = err(&wall("kind = \"plane\"\npoint = [0.0, 0.0, 0.0]\nnormal = [0.0, 0.0, 0.0]"));
    assert_contains(&msg, &["walls[0].normal = [0.0, 0.0, 0.0]", "nonzero"]);
    let msg = err(&wall("kind = \"box\"\nmin = [0.0, 0.0, 0.0]\nmax = [1.0, 0.0, 1.0]"));
    assert_contains(&msg, &["walls[0].max = [1.0, 0.0, 1.0]", "walls[0].min = [0.0, 0.0, 0.0]"]);
    let msg = err(&wall("kind = \"cylinder\"\ncenter = [0.0, 0.0]\nradius = 1.0\nz_min = 1.0\nz_max = 0.5"));
    assert_contains(&msg, &["walls[0].z_max = 0.5", "z_min = 1.0"]);
    let msg = err(&wall("kind = \"cylinder\"\ncenter = [0.0, 0.0]\nradius = -1.0\nz_min = 0.0\nz_max = 0.5"));
    assert_contains(&msg, &["walls[0].radius = -1.0"]);
    let msg = err(&wall("kind = \"plane\"\npoint = [0.0, 0.0, 0.0]\nnormal = [0.0, 0.0, 1.0]\nremove_at = -0.1"));
    assert_contains(&msg, &["walls[0].remove_at = -0.1"]);
    let msg = err(&wall("kind = \"plane\"\npoint = [0.0, 0.0, 0.0]"));
    assert_contains(&msg, &["walls[0].normal", "missing", "plane"]);
    let msg = err(&wall("kind = \"plane\"\npoint = [0.0, 0.0, 0.0]\nnormal = [0.0, 0.0, 1.0]\nradius = 2.0"));
    assert_contains(&msg, &["walls[0].radius = 2.0", "not used by kind = \"plane\""]);

    // Normalised normal and default in-plane axis.
    let s = parse(&wall(
        "kind = \"plane\"\nname = \"floor\"\npoint = [0.0, 0.0, -1.0]\nnormal = [0.0, 0.0, 2.0]\nbounds = { half_size = [0.5, 0.25] }",
    ))
    .unwrap();
    let WallGeometry::Plane { normal, bounds: Some(b), .. } = s.walls[0].geometry else { panic!() };
    assert_eq!(normal, [0.0, 0.0, 1.0]);
    assert_eq!((b.axis_u, b.axis_v, b.half_size), ([1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.5, 0.25]));
    assert_eq!(s.walls[0].name, "floor");
    // Given axis_u is projected onto the plane.
    let s = parse(&wall(
        "kind = \"plane\"\npoint = [0.0, 0.0, 0.0]\nnormal = [0.0, 0.0, 1.0]\nbounds = { half_size = [1.0, 1.0], axis_u = [0.0, 3.0, 1.0] }",
    ))
    .unwrap();
    let WallGeometry::Plane { bounds: Some(b), .. } = s.walls[0].geometry else { panic!() };
    assert_eq!((b.axis_u, b.axis_v), ([0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]));
    let msg = err(&wall(
        "kind = \"plane\"\npoint = [0.0, 0.0, 0.0]\nnormal = [0.0, 0.0, 1.0]\nbounds = { half_size = [1.0, 1.0], axis_u = [0.0, 0.0, 1.0] }",
    ));
    assert_contains(&msg, &["walls[0].bounds.axis_u = [0.0, 0.0, 1.0]", "parallel"]);
    let msg = err(&wall(
        "kind = \"plane\"\npoint = [0.0, 0.0, 0.0]\nnormal = [0.0, 0.0, 1.0]\nbounds = { half_size = [1.0, 0.0] }",
    ));
    assert_contains(&msg, &["walls[0].bounds.half_size = [1.0, 0.0]"]);

    // A box gives six named faces; names must be unique.
    let s = parse(&wall("kind = \"box\"\nname = \"b\"\nmin = [-1.0, -1.0, -1.0]\nmax = [1.0, 2.0, 3.0]")).unwrap();
    let faces = s.walls[0].expand_box();
    let names: Vec<_> = faces.iter().map(|w| w.name.as_str()).collect();
    assert_eq!(names, ["b.xmin", "b.xmax", "b.ymin", "b.ymax", "b.zmin", "b.zmax"]);
    let inside = [0.0, 0.5, 1.0];
    for f in &faces {
        let WallGeometry::Plane { point, normal, bounds: Some(b) } = f.geometry else { panic!() };
        let d = [inside[0] - point[0], inside[1] - point[1], inside[2] - point[2]];
        assert!(d[0] * normal[0] + d[1] * normal[1] + d[2] * normal[2] > 0.0, "{}", f.name);
        assert!(super::schema::dot(b.axis_u, normal) == 0.0);
    }
    let two = format!(
        "{}\n[[walls]]\nkind = \"plane\"\nname = \"b.zmin\"\nmaterial = \"sand\"\npoint = [0.0, 0.0, 0.0]\nnormal = [0.0, 0.0, 1.0]\n",
        wall("kind = \"box\"\nname = \"b\"\nmin = [-1.0, -1.0, -1.0]\nmax = [1.0, 2.0, 3.0]")
    );
    assert_contains(&err(&two), &["walls[1].name = \"b.zmin\"", "duplicate wall name", "walls[0]"]);
}

#[test]
fn overlap_without_cementation_is_refused() {
    let close = BASE.replace("position = [0.01, 0.0, 0.0]", "position = [0.0015, 0.0, 0.0]");
    let msg = err(&close);
    assert_contains(&msg, &["scene.toml: particles[0] and particles[1] overlap by 5.0000e-4 m", "[cementation]"]);
    // Accepted with cementation.
    parse(&format!("{close}\n[cementation]\ntime = 0.0\n")).unwrap();
    // Touching exactly is not an overlap.
    parse(&BASE.replace("position = [0.01, 0.0, 0.0]", "position = [0.002, 0.0, 0.0]")).unwrap();
    // Members of one clump may overlap; a member and a particle may not.
    let clump = "[[clumps]]\nmaterial = \"glass\"\nmembers = [ { position = [0.0, 1.0, 0.0], radius = 0.001 },\n  { position = [0.0, 1.001, 0.0], radius = 0.001 } ]\n";
    parse(&format!("{BASE}\n{clump}")).unwrap();
    let clump2 = "[[clumps]]\nmembers = [ { position = [0.01, 0.0015, 0.0], radius = 0.001 } ]\nmaterial = \"sand\"\n";
    let msg = err(&format!("{BASE}\n{clump}\n{clump2}"));
    assert_contains(&msg, &["particles[1] and clumps[1].members[0] overlap by"]);
    // Two different clumps.
    let clump3 = "[[clumps]]\nmembers = [ { position = [0.0, 1.0019, 0.0], radius = 0.001 } ]\nmaterial = \"sand\"\n";
    let msg = err(&format!("{BASE}\n{clump}\n{clump3}"));
    assert_contains(&msg, &["clumps[0].members[0] and clumps[1].members[0] overlap by"]);
}

#[test]
fn overlaps_are_counted_and_accepted_on_request() {
    // Three spheres in a row, 1.5 mm apart (overlap 0.5 R each), and one of
    // radius 0.5 mm overlapping the last by 0.2 mm (0.4 of its radius).
    let row = BASE.replace("position = [0.01, 0.0, 0.0]", "position = [0.0015, 0.0, 0.0]")
        + "[[particles]]\nposition = [0.003, 0.0, 0.0]\nradius = 0.001\nmaterial = \"sand\"\n\
           [[particles]]\nposition = [0.003, 0.0013, 0.0]\nradius = 0.0005\nmaterial = \"sand\"\n";
    let msg = err(&row);
    assert_contains(
        &msg,
        &["particles[0] and particles[1] overlap by", "3 pair(s) overlap in all, the largest by 50.000 %"],
    );
    assert_contains(&msg, &["accept_initial_overlaps = true under [simulation]"]);
    let accepted = row.replace("duration = 1.0", "duration = 1.0\naccept_initial_overlaps = true");
    assert!(parse(&accepted).unwrap().simulation.accept_initial_overlaps);
    let refused = row.replace("duration = 1.0", "duration = 1.0\naccept_initial_overlaps = false");
    assert_contains(&err(&refused), &["3 pair(s) overlap"]);
    let typo = row.replace("duration = 1.0", "duration = 1.0\naccept_initial_overlaps = 1");
    assert_contains(&err(&typo), &["accept_initial_overlaps"]);
}

#[test]
fn overlap_check_scales() {
    // 10^6 spheres on a touching cubic lattice, plus one intruder at the end.
    let n = 100;
    let mut s = parse(BASE).unwrap();
    let template = s.particles[0].clone();
    s.particles.clear();
    for i in 0..n {
        for j in 0..n {
            for k in 0..n {
                let mut p = template.clone();
                p.position = [i as f64 * 0.002, j as f64 * 0.002, k as f64 * 0.002];
                p.source = format!("particles[{}]", s.particles.len());
                s.particles.push(p);
            }
        }
    }
    let t = std::time::Instant::now();
    s.validate().unwrap();
    let mut p = template.clone();
    p.position = [0.101, 0.1, 0.1];
    p.source = "intruder".into();
    s.particles.push(p);
    let msg = s.validate().unwrap_err().to_string();
    assert_contains(&msg, &["and intruder overlap by"]);
    assert!(t.elapsed().as_secs_f64() < 30.0, "{:?}", t.elapsed());
}

#[test]
fn clumps() {
    let clump = "[[clumps]]\nmaterial = \"glass\"\nposition_is_centroid = true\nposition = [1.0, 2.0, 3.0]\nmembers = [ { position = [0.0, 0.0, 0.0], radius = 0.001 },\n  { position = [0.003, 0.0, 0.0], radius = 0.001 } ]\nvelocity = [0.1, 0.0, 0.0]\n";
    let s = parse(&format!("{BASE}\n{clump}")).unwrap();
    let c = &s.clumps[0];
    assert_eq!(c.material_index, 1);
    assert!((c.members[0].position[0] - 0.9985).abs() < 1e-12);
    assert!((c.members[1].position[0] - 1.0015).abs() < 1e-12);
    assert_eq!(c.members[1].position[1..], [2.0, 3.0]);
    assert_eq!(c.velocity, [0.1, 0.0, 0.0]);
    assert_eq!(c.source, "clumps[0]");
    let msg = err(&format!("{BASE}\n{}", clump.replace("position = [1.0, 2.0, 3.0]\n", "")));
    assert_contains(&msg, &["clumps[0].position", "missing", "position_is_centroid"]);
    let msg = err(&format!("{BASE}\n{}", clump.replace("position_is_centroid = true", "position_is_centroid = false")));
    assert_contains(&msg, &["clumps[0].position = [1.0, 2.0, 3.0]", "only used with position_is_centroid"]);
    let msg = err(&format!("{BASE}\n[[clumps]]\nmaterial = \"sand\"\nmembers = []\n"));
    assert_contains(&msg, &["clumps[0].members = []", "at least one member"]);
    let msg = err(&format!(
        "{BASE}\n[[clumps]]\nmaterial = \"sand\"\nmembers = [ {{ position = [0.0, 1.0, 0.0], radius = -0.001 }} ]\n"
    ));
    assert_contains(&msg, &["clumps[0].members[0].radius = -0.001", "positive"]);
}

#[test]
fn fixed_particles_do_not_rotate() {
    let text = BASE.replacen(
        "material = \"sand\"",
        "material = \"sand\"\nfixed = true\nangular_velocity = [0.0, 1.0, 0.0]",
        1,
    );
    assert_contains(&err(&text), &["particles[0].angular_velocity = [0.0, 1.0, 0.0]", "fixed"]);
}

#[test]
fn law_section() {
    let pb =
        "[law]\nkind = \"parallel_bond\"\n[law.parallel_bond.cement.default]\nnormal_stiffness_per_area_pa_m = 1e12\n\
              shear_stiffness_per_area_pa_m = 5e11\ntensile_strength_pa = 1e6\nshear_strength_pa = 2e6\n\
              [law.parallel_bond.contact]\nrolling = false\n";
    let s = parse(&format!("{BASE}\n{pb}")).unwrap();
    assert_eq!(s.law.kind, "parallel_bond");
    let law: dem_contact::law::ParallelBond = s.law.build(&s.materials).unwrap();
    assert!(!law.contact.rolling && law.contact.friction);
    assert_eq!((law.cement.default.radius_multiplier, law.cement.default.tensile_strength_pa), (1.0, 1e6));
    let msg = err(&format!("{BASE}\n{}", pb.replace("tensile_strength_pa = 1e6\n", "")));
    assert_contains(&msg, &["scene.toml line", "law.parallel_bond", "missing field `tensile_strength_pa`"]);
    let msg = err(&format!("{BASE}\n{}", pb.replace("shear_strength_pa = 2e6", "shear_strength_pa = -2e6")));
    assert_contains(&msg, &["law.parallel_bond.cement.default.shear_strength_pa = -2000000.0", "positive"]);
    // A material the per-material table names must exist.
    let named = pb.replace("[law.parallel_bond.contact]", "[law.parallel_bond.cement.materials.clay]\nnormal_stiffness_per_area_pa_m = 1e12\n\
        shear_stiffness_per_area_pa_m = 5e11\ntensile_strength_pa = 1e6\nshear_strength_pa = 2e6\n[law.parallel_bond.contact]");
    assert_contains(
        &err(&format!("{BASE}\n{named}")),
        &["law.parallel_bond.cement.materials.clay", "no material is named \"clay\""],
    );
    // Old flat keys, tables of another law, unknown keys and kinds.
    let msg = err(&format!("{BASE}\n[law]\ntensile_strength = 1e6\n"));
    assert_contains(&msg, &["law.tensile_strength = 1000000.0", "goes in [law.cohesive_frictional]"]);
    let msg = err(&format!("{BASE}\n[law]\nkind = \"calcite_bond\"\n[law.parallel_bond.contact]\nrolling = false\n"));
    assert_contains(&msg, &["law.parallel_bond", "but law.kind = \"calcite_bond\""]);
    let msg = err(&format!("{BASE}\n[law.cohesive_frictional]\nrolling = false\nroling = true\n"));
    assert_contains(&msg, &["law.cohesive_frictional", "unknown field `roling`"]);
    let s = parse(&format!("{BASE}\n[law.cohesive_frictional]\nviscous = false\ncohesion = false\n")).unwrap();
    let law: dem_contact::law::CohesiveFrictional = s.law.build(&s.materials).unwrap();
    assert!(!law.viscous && !law.cohesion && law.twisting);
    assert_contains(
        &err(&format!("{BASE}\n[law]\nkind = \"hertz\"\n")),
        &["law.kind = \"hertz\"", "unknown law", "\"calcite_bond\""],
    );
    let msg = err(&format!("{BASE}\n[law]\nkind = \"calcite_bond\"\n[law.calcite_bond]\ncalcite = 2.0\n"));
    assert_contains(&msg, &["line", "law.calcite_bond.calcite = 2.0", "[0, 1]"]);
}

#[test]
fn csv_bad_number_names_file_line_column() {
    let text = "# comment\nid,x,y,z,r\n1,0.0,0.0,0.0,0.001\n\n2,0.01,0.0,0.0,abc\n";
    let e = parse_particles_csv(text, "cloud.csv", &sand()[..1]).unwrap_err();
    assert_eq!(e.to_string(), "cloud.csv line 5, column r = abc: not a number");
}

#[test]
fn csv_user_columns_are_kept_in_order_and_announced() {
    let dir = std::env::temp_dir().join(format!("dem-user-columns-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(
        dir.join("grains.csv"),
        "id,x,y,z,r,material,calcite,moisture,clump\n1,0,0,0.1,0.01,sand,0.12,,-1\n2,0.05,0,0.1,0.01,sand,0.3,0.02,-1\n\
         3,0.1,0,0.1,0.01,sand,0.07,,0\n4,0.115,0,0.1,0.01,sand,0.09,,0\n",
    )
    .unwrap();
    let text = format!("particles_csv = \"grains.csv\"\n{BASE}");
    let s = parse_scene_str(&text, "scene.toml", &dir, &Laws::builtin()).unwrap();
    assert_eq!(s.user_columns, ["calcite", "moisture"]);
    let from_csv: Vec<&ParticleSpec> = s.particles.iter().filter(|p| p.id.is_some()).collect();
    assert_eq!(from_csv[1].user_values, [0.3, 0.02]);
    assert_eq!(from_csv[0].user_values[0], 0.12);
    assert!(from_csv[0].user_values[1].is_nan(), "an empty cell is no value");
    assert!(s.particles.iter().filter(|p| p.id.is_none()).all(|p| p.user_values.is_empty()));
    let warnings = s.warnings();
    assert!(warnings.iter().any(|w| w.contains("`calcite`, `moisture`") && w.contains("user columns")), "{warnings:?}");
    // The built world holds them.
    let world = crate::build::build_world(dem_contact::law::CohesiveFrictional::default(), &s).unwrap();
    let i = world.spheres().id().iter().position(|&id| id == 2).unwrap();
    assert_eq!(world.spheres().columns().get(i, "calcite"), Some(0.3));
    // A clump's members keep their rows' values, in row order.
    assert_eq!(s.clumps[0].members.iter().map(|m| m.user_values[0]).collect::<Vec<_>>(), [0.07, 0.09]);
    let members = &world.clumps()[0].members;
    let calcite = |m: u32| world.spheres().columns().get(m as usize, "calcite");
    assert_eq!((calcite(members[0]), calcite(members[1])), (Some(0.07), Some(0.09)));
}

#[test]
fn csv_rows_and_errors() {
    let mats = sand();
    let text = "id, x, y, z, r, material, vz, fixed\n7, 1, 2, 3, 0.5, glass, -1, 1\n# skipped\n\n8,0,0,0,1,,0,false\n";
    let err_two_materials = parse_particles_csv(text, "c.csv", &mats).unwrap_err().to_string();
    assert_contains(&err_two_materials, &["c.csv line 5", "more than one material"]);
    let ps = parse_particles_csv(&text.replace(",,0,false", ",sand,0,false"), "c.csv", &mats).unwrap().particles;
    assert_eq!(ps.len(), 2);
    assert_eq!(ps[0].id, Some(7));
    assert_eq!(ps[0].position, [1.0, 2.0, 3.0]);
    assert_eq!(ps[0].velocity, [0.0, 0.0, -1.0]);
    assert_eq!(ps[0].material_index, 1);
    assert!(ps[0].fixed && !ps[1].fixed);
    assert_eq!(ps[1].source, "c.csv line 5");

    let one = &mats[..1];
    let e = |t: &str| parse_particles_csv(t, "c.csv", one).unwrap_err().to_string();
    assert_contains(
        &e("id,x,y,z,r\n1,0,0,0,1\n1,5,0,0,1\n"),
        &["c.csv line 3, column id = 1", "duplicate id (first used on line 2)"],
    );
    assert_contains(
        &e("id,x,y,z,r,material\n1,0,0,0,1,snad\n"),
        &["c.csv line 2, column material = \"snad\"", "known: sand"],
    );
    assert_contains(&e("id,x,y,z\n1,0,0,0\n"), &["c.csv line 1", "missing required column `r`"]);
    assert_contains(&e("id,x,y,z,r,colour,colour\n"), &["c.csv line 1", "column `colour` appears twice"]);
    assert_contains(
        &e("id,x,y,z,r,calcite\n1,0,0,0,1,lots\n"),
        &["c.csv line 2, column calcite = lots", "user column"],
    );
    assert_contains(&e("id,x,y,z,r\n1,0,0,0\n"), &["c.csv line 2", "4 fields", "5 columns"]);
    assert_contains(&e("id,x,y,z,r\n1,0,0,0,-1\n"), &["c.csv line 2, column r = -1", "positive"]);
    assert_contains(&e("id,x,y,z,r\n1,nan,0,0,1\n"), &["c.csv line 2, column x = nan", "finite"]);
    assert_contains(&e("id,x,y,z,r\n-1,0,0,0,1\n"), &["c.csv line 2, column id = -1"]);
    assert_contains(&e("# only a comment\n"), &["c.csv", "no header"]);
    assert_eq!(parse_particles_csv("id,x,y,z,r\n", "c.csv", one).unwrap().particles.len(), 0);
    // A material column can be absent when there is one material.
    assert_eq!(parse_particles_csv("id,x,y,z,r\n3,0,0,0,1\n", "c.csv", one).unwrap().particles[0].material_index, 0);
    // Rows sharing a clump number >= 0 make one clump (the form `dem pack` writes).
    let csv =
        parse_particles_csv("id,x,y,z,r,clump\n0,0,0,0,1,-1\n1,5,0,0,1,0\n2,7,0,0,1,0\n3,9,9,9,1,\n", "c.csv", one)
            .unwrap();
    let (singles, clumps) = (csv.particles, csv.clumps);
    assert_eq!(singles.len(), 2);
    assert_eq!(clumps.len(), 1);
    assert_eq!(clumps[0].members.len(), 2);
    assert_eq!(clumps[0].members[1].position, [7.0, 0.0, 0.0]);
    assert_contains(&e("id,x,y,z,r,clump\n1,0,0,0,1,a\n"), &["c.csv line 2, column clump = a", "integer"]);
    // −1 is `dem pack`'s "single sphere"; other negative numbers are mistakes.
    assert_contains(&e("id,x,y,z,r,clump\n1,0,0,0,1,-2\n"), &["c.csv line 2, column clump = -2", "≥ 0", "−1"]);
}

#[test]
fn csv_via_scene_file_and_overlap_naming_rows() {
    let dir = std::env::temp_dir().join(format!("dem-scene-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("pts.csv"), "id,x,y,z,r,material\n1,1,0,0,0.001,sand\n2,1.0015,0,0,0.001,glass\n").unwrap();
    let scene = format!("particles_csv = \"pts.csv\"\n{BASE}");
    std::fs::write(dir.join("scene.toml"), &scene).unwrap();
    let path = dir.join("scene.toml");
    let msg = load_scene(&path, &Laws::builtin()).unwrap_err().to_string();
    let csv = dir.join("pts.csv").display().to_string();
    assert_contains(&msg, &[&format!("{csv} line 2 and {csv} line 3 overlap by")]);
    std::fs::write(dir.join("pts.csv"), "id,x,y,z,r\n1,1,0,0,0.001\n").unwrap();
    assert_contains(
        &load_scene(&path, &Laws::builtin()).unwrap_err().to_string(),
        &[&format!("{csv} line 2"), "more than one material"],
    );
    std::fs::remove_file(dir.join("pts.csv")).unwrap();
    assert_contains(&load_scene(&path, &Laws::builtin()).unwrap_err().to_string(), &[&csv, "cannot read"]);
    let _ = std::fs::remove_dir_all(&dir);
    // A CSV particle failing validation in code is named by its row.
    let mut s = parse(BASE).unwrap();
    s.particles[1].source = "cloud.csv line 9".into();
    s.particles[1].radius = -1.0;
    assert_eq!(s.validate().unwrap_err().to_string(), "cloud.csv line 9: radius = -1.0: must be positive");
}

#[test]
fn scene_without_particles_is_refused() {
    let text = "[simulation]\nduration = 1.0\n[[materials]]\nname = \"a\"\ndensity_kg_m3 = 1.0\nyoung_pa = 1.0\nstiffness_ratio = 0.0\nfriction = 0.0\n";
    assert_contains(&err(text), &["particles", "no particles"]);
}

/// The TOML blocks of docs/scene.md: the two examples are the example files,
/// and the sketch of the other sections parses.
#[test]
fn documentation_examples_parse() {
    let doc = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/scene.md")).unwrap();
    let blocks: Vec<&str> = doc.split("```toml\n").skip(1).map(|b| b.split("```").next().unwrap()).collect();
    assert_eq!(blocks.len(), 3);
    for (block, file) in blocks[..2].iter().zip(["head_on/scene.toml", "features/scene.toml"]) {
        let text = std::fs::read_to_string(examples_dir().join(file)).unwrap();
        assert_eq!(*block, text, "docs/scene.md differs from examples/{file}");
    }
    let sketch = format!(
        "{}\n[[materials]]\nname = \"a\"\ndensity_kg_m3 = 2500.0\nyoung_pa = 1e7\nstiffness_ratio = 0.3\nfriction = 0.577\n\
         [[particles]]\nposition = [0.0, 0.0, 0.1]\nradius = 0.001\n",
        blocks[2]
    );
    let s = parse(&sketch).unwrap();
    assert_eq!(s.walls.len(), 3);
    assert_eq!(s.walls[0].names()[5], "container.zmax");
    assert_eq!(s.law.kind, "parallel_bond");
    assert_eq!(s.stop.unbalanced_force, Some(0.01));
    assert_eq!(s.output.series_every, 5e-3);
}
