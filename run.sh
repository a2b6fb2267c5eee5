#!/usr/bin/env bash
# inchworm's one entry point. On a fresh machine with Rust and Python 3.11 it installs what it needs.
#
#   ./run.sh          the main job: solve the paper's arches, crawl in the open and under the paper's
#                     step roof, diagnose synthetic measurements with a hidden effect, compare the
#                     scripted gaits and a short PPO run (builds the Python package into the venv);
#                     reports and pictures in out/ (embedded default robot)
#   ./run.sh test     every test: Rust (unit, closed-form, reference.json, CLI, environments),
#                     then the Python package built into a venv and its tests (gymnasium and
#                     SB3 checkers, SyncVectorEnv parity, SB3 adapter)
#   ./run.sh bench    the criterion benchmarks of the solver, the crawl simulator and the diagnosis
set -euo pipefail
cd "$(dirname "$0")"

OUT=${INCHWORM_OUT:-out}
# One Python environment at a fixed path, reused by later runs (and by CI when present).
VENV=${INCHWORM_VENV:-$HOME/.venvs/inchworm}

build_cli() {
    cargo build --release --locked -p inchworm --bin inchworm
}

main_job() {
    build_cli
    local cli=target/release/inchworm
    mkdir -p "$OUT"
    echo "== The paper's second arch (300, 232, -1160, 232, 300 V) on the default robot"
    "$cli" shape --voltages 300,232,-1160,232,300 --svg "$OUT/arch.svg" --csv "$OUT/arch.csv"
    echo
    echo "== Forward gait at (520, 520, -1500, 520, 520 V), 20 cycles in the open"
    "$cli" crawl --voltages 520,520,-1500,520,520 --cycles 20 --svg "$OUT/crawl_open.svg" \
        --json >"$OUT/crawl_open.json"
    python3 -c 'import json,sys; d=json.load(open(sys.argv[1])); print("displacement per cycle: %.4f cm, total %.3f cm" % (d["displacement_per_cycle_cm"][-1], d["total_displacement_cm"]))' "$OUT/crawl_open.json"
    echo
    echo "== Forward gait with the second arch under the paper's step roof (1.4 cm -> 0.9 cm)"
    "$cli" crawl --voltages 300,232,-1160,232,300 --cycles 8 --roof scenarios/roofs/paper_step.toml \
        --start-x-cm 30 --svg "$OUT/crawl_step_roof.svg"
    echo
    echo "== Model vs measurement: synthetic measurements with a hidden effect (precurvature), diagnosed"
    "$cli" synth --effect precurvature:kappa0_per_m=0.3 --noise-mm 0.3 --shots 60 --seed 7 --out "$OUT/data"
    "$cli" diagnose "$OUT/data/train.csv" --test "$OUT/data/test.csv" --json "$OUT/diagnosis.json" \
        --report "$OUT/diagnosis"
    echo
    echo "== Reinforcement learning: the scripted gaits on the paper's step roof, then a short PPO run"
    python_env
    "$VENV/bin/python" baselines/evaluate.py --course paper_step --episodes 1 --substeps 4 --out "$OUT/paper_step"
    "$VENV/bin/python" baselines/train_sb3.py --algo ppo --timesteps 50000 --substeps 4 --action-mode gait_fraction \
        --eval-episodes 10 --out "$OUT/ppo"
    echo
    echo "Reports and pictures are in $OUT/ (diagnosis/index.html, ppo/learning_curve.png, ppo/evaluation.md)."
}

rust_tests() {
    cargo test --release --locked -p inchworm
}

# Creates (or reuses) the venv, installs the dev requirements when they changed, and builds
# the extension into it.
python_env() {
    if [ ! -x "$VENV/bin/python" ]; then
        echo "== Creating the Python environment $VENV"
        python3 -m venv "$VENV"
    fi
    local stamp="$VENV/.inchworm-requirements"
    if ! cmp -s requirements-dev.txt "$stamp"; then
        echo "== Installing requirements-dev.txt into $VENV (the first time takes a few minutes: torch)"
        "$VENV/bin/python" -m pip install --quiet --upgrade pip
        "$VENV/bin/python" -m pip install --quiet -r requirements-dev.txt
        cp requirements-dev.txt "$stamp"
    fi
    echo "== Building the Python extension into $VENV"
    (cd bindings/python && VIRTUAL_ENV="$VENV" PATH="$VENV/bin:$PATH" maturin develop --release --quiet)
}

python_tests() {
    python_env
    "$VENV/bin/python" -m pytest -q
}

case "${1:-main}" in
    main) main_job ;;
    test)
        rust_tests
        python_tests
        ;;
    bench) cargo bench --locked -p inchworm --no-default-features --bench solver --bench crawl --bench diagnose ;;
    *)
        echo "usage: ./run.sh [main|test|bench]" >&2
        exit 2
        ;;
esac
