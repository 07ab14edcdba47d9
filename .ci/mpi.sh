#!/usr/bin/env bash
# The MPI transport (feature `mpi` of dem-cli, crates/dem-cli/src/mpi_comm.rs):
# installs Open MPI and libclang if missing (the mpi crate's bindings are made
# by bindgen at build time, which needs libclang), builds `dem` with the
# feature, then runs the hidden `dem mpi-selftest`:
#   - without mpirun (an MPI singleton, one rank);
#   - under mpirun with 2 ranks (with the ping-pong timings) and 3 ranks
#     (more ranks than this machine's 2 cores: --oversubscribe);
#   - the dead-rank check: rank 1 leaves with an error at round 3 while the
#     others wait in a collective; mpirun must then end the job with a
#     non-zero code, in seconds, not hang (timeout 60 s).
# Then lints and documents the feature's code and runs tests/mpi_runs.rs
# (`dem run` on 1, 2 and 3 ranks). mpirun runs as root here (CI), hence
# --allow-run-as-root.
set -euo pipefail
cd "$(dirname "$0")/.."
root="$(pwd)"
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$root/target}"

if ! command -v mpirun >/dev/null 2>&1 || ! command -v mpicc >/dev/null 2>&1 \
    || ! ls /usr/lib/llvm-*/lib/libclang*.so* >/dev/null 2>&1; then
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq
    apt-get install -y -qq libopenmpi-dev openmpi-bin libclang-dev
fi
mpirun --version 2>&1 | sed -n 1p

cargo build --release -p dem-cli --features mpi
bin="$CARGO_TARGET_DIR/release/dem"
mpi=(mpirun --allow-run-as-root --oversubscribe)

# One rank, started without mpirun.
"$bin" mpi-selftest
# Two and three ranks: every byte checked on every rank, one line per rank.
"${mpi[@]}" -n 2 "$bin" mpi-selftest --ping-pong
"${mpi[@]}" -n 3 "$bin" mpi-selftest

# The dead-rank check: must fail (exit code neither 0 nor timeout's 124).
log="$(mktemp)"
trap 'rm -f "$log"' EXIT
start=$SECONDS
set +e
timeout --kill-after=10 60 "${mpi[@]}" -n 3 "$bin" mpi-selftest --die-at-round 3 >"$log" 2>&1
code=$?
set -e
elapsed=$((SECONDS - start))
if [ "$code" -eq 0 ] || [ "$code" -eq 124 ] || [ "$code" -eq 137 ] \
    || ! grep -q "rank 1 of 3 leaves at round 3" "$log"; then
    cat "$log"
    echo "dead-rank check FAILED: mpirun exited $code after $elapsed s (0 = no failure seen, 124/137 = hung)" >&2
    exit 1
fi
echo "dead-rank check: mpirun stopped every rank, exit code $code, after $elapsed s"
echo "mpi: selftest passed on 1, 2 and 3 ranks"

# The code behind the feature is linted and documented like the rest, and
# `dem run` on 1, 2 and 3 ranks gives the same files (tests/mpi_runs.rs).
cargo clippy -p dem-cli --features mpi --all-targets -- -D warnings
RUSTDOCFLAGS="-D warnings" cargo doc --no-deps -p dem-cli --features mpi
cargo test --release -p dem-cli --features mpi --lib mpi
cargo test --release -p dem-cli --features mpi --test mpi_runs
