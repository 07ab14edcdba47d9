#!/usr/bin/env bash
# A user's bond law from its own crate (issue 14, item 4): checks the format
# and lints of examples/custom_law, a package outside the workspace with path
# dependencies on crates/dem-contact and crates/dem-cli, builds it, runs its tests
# (the law's analytic break, a scene, a refused key, a quick ucs run), then
# runs its binary once on a scene and once `ucs --quick`.
#
# The example takes the workspace's Cargo.lock (copied in, not committed
# twice: one lock to keep current) and the workspace's target folder, so
# that it uses the same dependency versions and reuses their compiled
# artifacts. Cargo works offline when the workspace build has filled the
# registry cache; if offline resolution fails, the step is retried online.
set -euo pipefail
cd "$(dirname "$0")/.."
root="$(pwd)"
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$root/target}"
manifest="$root/examples/custom_law/Cargo.toml"
cp Cargo.lock examples/custom_law/Cargo.lock

# cargo ARGS..., offline first, then online.
cargo_either() {
    if ! cargo --offline "$@"; then
        echo "offline 'cargo $*' failed; retrying online" >&2
        cargo "$@"
    fi
}

cargo fmt --manifest-path "$manifest" --check
# The dev profile, as the workspace's clippy step: its checked dependencies serve.
cargo_either clippy --manifest-path "$manifest" --all-targets -- -D warnings
cargo_either build --release --manifest-path "$manifest"
cargo_either test --release --manifest-path "$manifest"

dir="$(mktemp -d)"
trap 'rm -rf "$dir"' EXIT
bin="$CARGO_TARGET_DIR/release/custom-law"
"$bin" laws | grep -qx linear_bond

# The scene: two cemented spheres pulled apart at 0.01 m/s; the bond
# (k = 2e4 N/m, F_b = 0.5 N) breaks at t = F_b/(k·v) = 2.5e-3 s.
cat >"$dir/scene.toml" <<'SCENE'
[simulation]
gravity = [0.0, 0.0, 0.0]
dt = 1.0e-7
duration = 4.0e-3

[cementation]

[law]
kind = "linear_bond"

[law.linear_bond]
bond_stiffness_n_m = 2.0e4
break_force_n = 0.5

[[materials]]
name = "sand"
density_kg_m3 = 2650.0
young_pa = 1.0e7
stiffness_ratio = 0.4
friction = 0.5

[[particles]]
position = [0.0, 0.0, 0.0]
radius = 0.001
velocity = [-0.005, 0.0, 0.0]
fixed = true

[[particles]]
position = [0.002, 0.0, 0.0]
radius = 0.001
velocity = [0.005, 0.0, 0.0]
fixed = true
SCENE
"$bin" run "$dir/scene.toml" --out "$dir/scene-out" --quiet
grep -q '"bonds_broken": 1' "$dir/scene-out/summary.json"
echo "break: $(sed -n 2p "$dir/scene-out/break_events.csv") (analytic t = 2.5e-3 s)"

"$bin" ucs --quick --config examples/custom_law/ucs_linear_bond.toml --out "$dir/ucs-out" --quiet
grep -q '"law": "linear_bond"' "$dir/ucs-out/summary.json"
echo "custom law: scene and quick ucs ran"
