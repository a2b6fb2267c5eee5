#!/usr/bin/env bash
# inchworm's one entry point. On a fresh machine with Rust and Python 3.10+ it installs what it needs.
#
#   ./run.sh [--quick]  the main job: solve the paper's arches, crawl in the open and through the
#                       paper's step roof with its three arches, diagnose synthetic measurements
#                       with a hidden effect, compare the scripted gaits on the step roof and a
#                       short PPO run; reports and pictures in out/ (embedded default robot).
#                       --quick trains PPO for 4 096 steps instead of 50 000 (the rest is the same)
#   ./run.sh test       every test: Rust (unit, closed-form, reference.json, CLI, environments),
#                       then the Python package built into the venv and its tests (gymnasium and
#                       SB3 checkers, SyncVectorEnv parity, SB3 adapter, the README's commands)
#   ./run.sh bench      the criterion benchmarks of the solver, the crawl simulator and the diagnosis
#
# Both main and test build the CLI and put it into the venv's bin/ (`source VENV/bin/activate`
# and `inchworm --help` works). Environment:
#   INCHWORM_VENV        the Python environment, made when missing (default ~/.venvs/inchworm)
#   INCHWORM_OUT         where the main job writes (default out/ beside this script)
#   CARGO_TARGET_DIR     cargo's as usual; the CLI is found wherever cargo puts it
#   INCHWORM_SKIP_BUILD  1: use the CLI and the venv as they are (no cargo build, pip or maturin);
#                        the README test sets it, since it runs on the build `./run.sh test` made
set -euo pipefail
self=$(readlink -f "${BASH_SOURCE[0]}")
here=$(dirname "$self")
# Paths given relative to where the script was called from.
OUT=$(realpath -m "${INCHWORM_OUT:-$here/out}")
VENV=$(realpath -m "${INCHWORM_VENV:-$HOME/.venvs/inchworm}")
SKIP_BUILD=${INCHWORM_SKIP_BUILD:-0}
cd "$here"

usage() {
    echo "usage: ./run.sh [main] [--quick] | ./run.sh test | ./run.sh bench" >&2
}

# Where cargo puts the release binaries (CARGO_TARGET_DIR, a config's build.target-dir or target/).
release_dir() {
    cargo metadata --format-version 1 --no-deps --locked |
        python3 -c 'import json, sys; print(json.load(sys.stdin)["target_directory"])' |
        sed 's|$|/release|'
}

# Builds the CLI (unless INCHWORM_SKIP_BUILD=1) and sets CLI to its path.
build_cli() {
    if [ "$SKIP_BUILD" != 1 ]; then
        cargo build --release --locked -p inchworm --bin inchworm
    fi
    CLI="$(release_dir)/inchworm"
    if [ ! -x "$CLI" ]; then
        echo "error: the CLI is not at $CLI (build it: cargo build --release -p inchworm --bin inchworm)" >&2
        exit 1
    fi
}

# Creates (or reuses) the venv, installs the dev requirements when they changed, builds the
# extension into it, and links the CLI into its bin/.
python_env() {
    build_cli
    if [ "$SKIP_BUILD" != 1 ]; then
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
    fi
    ln -sf "$CLI" "$VENV/bin/inchworm"
}

# One line about a crawl's JSON (`inchworm crawl --json`): stride, where it went, the closest
# approach to the roof's safety line, collisions.
crawl_summary() {
    "$VENV/bin/python" - "$1" <<'EOF'
import json, sys
d = json.load(open(sys.argv[1]))
per = d["displacement_per_cycle_cm"]
start = round(d["back_x_cm"] - d["total_displacement_cm"], 6) + 0.0  # no "-0.0"
line = f"{len(per)} cycles at {per[-1]:.4f} cm/cycle: back end {start:.1f} -> {d['back_x_cm']:.1f} cm"
if d["roof"] is not None:
    c = d["min_clearance_cm"]
    line += ", no roof over the body" if c is None else f", closest to the safety line {c:.3f} cm"
print(line + (", COLLIDED" if d["collided"] else ", no collision"))
EOF
}

# The paper's step-roof demonstration: arch 1 until its peak nears the roof, arch 2 under the
# 1.4 cm part until it nears the step, arch 3 under the 0.9 cm part to the roof's end. The gait
# starts and ends flat, so each crawl starts where the last one stopped. The cycle counts end
# each arch about 0.04 cm below the safety line (the paper's closest distances: 0.04-0.06 cm).
# The pictures show each arch's first and last cycle (arch 3 also under the low part alone).
step_roof() {
    local x=0 phase=0 voltages cycles pictured where
    while read -r voltages cycles pictured where; do
        phase=$((phase + 1))
        echo "arch $phase ($voltages V), $where:"
        "$CLI" crawl --voltages "$voltages" --cycles "$cycles" --roof scenarios/roofs/paper_step.toml \
            --start-x-cm "$x" --svg "$OUT/crawl_step_roof_$phase.svg" --svg-cycles "$pictured" --json >"$OUT/crawl_step_roof_$phase.json"
        echo "  $(crawl_summary "$OUT/crawl_step_roof_$phase.json")"
        x=$("$VENV/bin/python" -c 'import json, sys; print(json.load(open(sys.argv[1]))["back_x_cm"])' \
            "$OUT/crawl_step_roof_$phase.json")
    done <<'EOF'
300,258,-1292,258,300 188 1,188 peak 1.41 cm, until it nears the roof's start
300,232,-1160,232,300 327 1,327 peak 1.23 cm, under the 1.4 cm part until it nears the step
300,175,-800,175,300 2040 1,800,2040 peak 0.76 cm, under the 0.9 cm part to the roof's end
EOF
}

main_job() {
    local quick=$1 ppo_steps=50000 ppo_eval=10
    if [ "$quick" = 1 ]; then
        ppo_steps=4096 ppo_eval=2
    fi
    python_env
    mkdir -p "$OUT"
    echo "== The paper's second arch (300, 232, -1160, 232, 300 V) on the default robot"
    "$CLI" shape --voltages 300,232,-1160,232,300 --svg "$OUT/arch.svg" --csv "$OUT/arch.csv"
    echo
    echo "== Forward gait at the robot's command limits (500, 500, -1500, 500, 500 V), 20 cycles in the open"
    "$CLI" crawl --voltages 500,500,-1500,500,500 --cycles 20 --svg "$OUT/crawl_open.svg" \
        --json >"$OUT/crawl_open.json"
    crawl_summary "$OUT/crawl_open.json"
    echo
    echo "== The paper's step roof (1.4 cm over x = 55-95 cm, then 0.9 cm to 160 cm), crawled with its three arches"
    step_roof
    echo
    echo "== Model vs measurement: synthetic measurements with a hidden effect (precurvature), diagnosed"
    "$CLI" synth --effect precurvature:kappa0_per_m=0.3 --noise-mm 0.3 --shots 60 --seed 7 --out "$OUT/data"
    "$CLI" diagnose "$OUT/data/train.csv" --test "$OUT/data/test.csv" --json "$OUT/diagnosis.json" \
        --report "$OUT/diagnosis"
    echo
    echo "== Reinforcement learning: the scripted gaits through the paper's step roof, then a short PPO run"
    "$VENV/bin/python" baselines/evaluate.py --course paper_step --episodes 1 --substeps 4 --out "$OUT/paper_step"
    "$VENV/bin/python" baselines/train_sb3.py --algo ppo --timesteps "$ppo_steps" --substeps 4 \
        --action-mode gait_fraction --eval-episodes "$ppo_eval" --out "$OUT/ppo"
    echo
    echo "Reports and pictures are in $OUT/ (diagnosis/index.html, crawl_step_roof_*.svg, ppo/learning_curve.png,"
    echo "ppo/evaluation.md). The CLI is in $VENV/bin: source $VENV/bin/activate, then inchworm --help."
}

rust_tests() {
    cargo test --release --locked -p inchworm
}

python_tests() {
    python_env
    "$VENV/bin/python" -m pytest -q
}

command=main quick=0
for arg in "$@"; do
    case "$arg" in
        main | test | bench) command=$arg ;;
        --quick) quick=1 ;;
        -h | --help)
            sed -n '2,/^set -euo/p' "$self" | sed '$d; s/^# \{0,1\}//'
            exit 0
            ;;
        *)
            usage
            exit 2
            ;;
    esac
done
if [ "$quick" = 1 ] && [ "$command" != main ]; then
    echo "error: --quick shortens the main job only" >&2
    exit 2
fi
case "$command" in
    main) main_job "$quick" ;;
    test)
        rust_tests
        python_tests
        INCHWORM_EXTENSION_BUILT=1 bindings/zenoh/ci.sh  # the Zenoh server and clients (own target dir)
        ;;
    bench) cargo bench --locked -p inchworm --no-default-features --bench solver --bench crawl --bench diagnose ;;
esac
