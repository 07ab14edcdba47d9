//! Keys that earlier versions of the scene files and case configs spelled
//! otherwise. Materials now have one set of names everywhere (those of
//! [`dem_contact::Material`]); an unknown key that is an old name gets its
//! new one in the error message.

/// Old key → the key that replaced it.
const RENAMED: &[(&str, &str)] = &[
    ("density", "density_kg_m3"),
    ("young", "young_pa"),
    ("poisson", "stiffness_ratio (the ratio ks/kn; YADE calls it poisson)"),
    ("normal_cohesion", "normal_cohesion_pa"),
    ("shear_cohesion", "shear_cohesion_pa"),
    ("max_plastic_opening", "max_plastic_opening_m"),
    ("friction_angle_deg", "friction (μ = tan φ: 0.577 for 30°)"),
];

/// "; this key is now called …" for an old key, else an empty string.
pub fn hint(unknown_key: &str) -> String {
    RENAMED
        .iter()
        .find(|(old, _)| *old == unknown_key)
        .map(|(_, new)| format!("; this key is now called {new}"))
        .unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::hint;

    #[test]
    fn old_material_keys_name_their_successor_and_others_get_nothing() {
        assert_eq!(hint("young"), "; this key is now called young_pa");
        assert!(hint("poisson").contains("stiffness_ratio"));
        assert_eq!(hint("youngs"), "");
    }
}
