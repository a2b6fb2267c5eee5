#!/usr/bin/env bash
# Builds and runs every test of the Zenoh layer: the Rust crates (wire codec with its
# million-payload mutation test, settings, client, server across process boundaries: protocol,
# reaping, restart, shutdown, timeouts, TLS/credentials/access control; the robot rig:
# inchworm-rig-sim, ZenohRobot, `inchworm replay --robot zenoh:<id>`) and the Python remote
# client against a real server (bit-identical rollouts, SB3, scale-out when run as root), and
# inchworm.hardware.replay on a rig process from Python.
# Fails if any test fails.
#
#   bindings/zenoh/ci.sh
#
# `./run.sh test` calls it after the core's and the Python package's tests. Zenoh is built in
# a cargo target directory at a fixed path outside the clone, reused by later runs the way
# run.sh reuses the venv: CARGO_TARGET_DIR when set, else INCHWORM_ZENOH_TARGET (default
# ~/.cache/inchworm/zenoh-target, made on a fresh machine). INCHWORM_VENV as run.sh (default
# ~/.venvs/inchworm). The tests use a profile of their own (zenoh-ci: the dev profile with the
# physics crate optimised), so Zenoh is not compiled in release (~16 min on 2 cores) and
# nothing else in the target directory is rebuilt. Set INCHWORM_EXTENSION_BUILT=1 when the
# caller has just built the Python extension into the venv.
set -euo pipefail
cd "$(dirname "$0")/../.."

VENV=${INCHWORM_VENV:-$HOME/.venvs/inchworm}
export CARGO_TARGET_DIR=${CARGO_TARGET_DIR:-${INCHWORM_ZENOH_TARGET:-$HOME/.cache/inchworm/zenoh-target}}
TARGET=$CARGO_TARGET_DIR
PROFILE=(
    --config 'profile.zenoh-ci.inherits="dev"'
    --config 'profile.zenoh-ci.debug="line-tables-only"'
    --config 'profile.zenoh-ci.package.inchworm.opt-level=3'
    --profile zenoh-ci
)
CRATES=(-p inchworm-wire -p inchworm-zenoh -p inchworm-serve -p inchworm-rig)

echo "== Zenoh layer: Rust tests (profile zenoh-ci, target $TARGET)"
# The rig's replay test runs the core CLI from the same directory as its helper.
cargo build --locked "${PROFILE[@]}" -p inchworm --bins
cargo test --locked "${PROFILE[@]}" "${CRATES[@]}"
cargo build --locked "${PROFILE[@]}" -p inchworm-serve --bins

echo "== Zenoh layer: Python remote client"
if [ ! -x "$VENV/bin/python" ]; then
    echo "ci.sh: no Python environment at $VENV (run ./run.sh test first, or set INCHWORM_VENV)" >&2
    exit 1
fi
if ! "$VENV/bin/python" -c 'import zenoh' 2>/dev/null; then
    "$VENV/bin/python" -m pip install --quiet "$(grep -E '^eclipse-zenoh' requirements-dev.txt)"
fi
if [ "${INCHWORM_EXTENSION_BUILT:-0}" != 1 ]; then
    (cd bindings/python && VIRTUAL_ENV="$VENV" PATH="$VENV/bin:$PATH" maturin develop --release --quiet)
fi
INCHWORM_SERVE_BIN="$TARGET/zenoh-ci/inchworm-serve" INCHWORM_REMOTE_REQUIRED=1 \
    "$VENV/bin/python" -m pytest -q tests/test_remote.py tests/test_remote_scaleout.py
# The rig's DAQ bridge example, dry-run, driven by the core CLI through inchworm-robot-zenoh.
INCHWORM_CLI_BIN="$TARGET/zenoh-ci/inchworm" "$VENV/bin/python" -m pytest -q -p no:cacheprovider \
    bindings/zenoh/rig/examples/test_daq_bridge.py
# inchworm.hardware.replay on a rig from Python: the extension (no Zenoh in it) starts
# inchworm-robot-zenoh, which drives inchworm-rig-sim (both built by the cargo test above).
INCHWORM_RIG_BIN_DIR="$TARGET/zenoh-ci" INCHWORM_RIG_REQUIRED=1 "$VENV/bin/python" -m pytest -q tests/test_hardware_rig.py
