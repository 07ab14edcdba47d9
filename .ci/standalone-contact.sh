#!/usr/bin/env bash
# dem-contact builds and works on its own (issue 14, item 5): copies
# crates/dem-contact out of the workspace, with the workspace's Cargo.lock
# (the same dependency versions), into a temporary folder and there
#   - builds it, with and without its default feature `parry`;
#   - runs its doctests, and all its tests without `parry`;
#   - runs examples/standalone.rs, which exits 1 unless the impact it
#     simulates matches the analytic duration and restitution.
# Cargo works offline when the workspace build has filled the registry
# cache; if offline resolution fails, the step is retried online.
set -euo pipefail
cd "$(dirname "$0")/.."

dir="$(mktemp -d)"
trap 'rm -rf "$dir"' EXIT
cp -r crates/dem-contact "$dir/dem-contact"
cp Cargo.lock "$dir/dem-contact/Cargo.lock"
cd "$dir/dem-contact"
echo "dem-contact alone, in $dir/dem-contact"

# cargo ARGS..., offline first, then online.
cargo_either() {
    if ! cargo --offline "$@"; then
        echo "offline 'cargo $*' failed; retrying online" >&2
        cargo "$@"
    fi
}

cargo_either build
cargo_either test --release --doc
cargo_either build --no-default-features
cargo_either test --release --no-default-features
cargo_either run --release --no-default-features --example standalone
