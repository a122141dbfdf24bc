#!/usr/bin/env bash
# scripts/gpu-check.sh [--smoke] [--prebuilt] OUT_DIR
#
# The GPU checks for a machine with a real GPU, in one run (budget: under 8 minutes on a
# 16-core machine with one discrete GPU, the build included):
#   1. builds the CLI and the embedding example in release;
#   2. prints the adapter (`inhand adapter`) - a warning if it is lavapipe, not a GPU;
#   3. `inhand crosscheck` with 10^6 pairs on the bundled hand + bottle and on the Allegro
#      hand + YCB mustard bottle (GPU vs the parry reference vs the fast CPU backend);
#   4. `inhand bench` at 10^4, 10^5 and 10^6 particles for every backend, with the GPU time
#      of each pass where the adapter has TIMESTAMP_QUERY;
#   5. three frames of `examples/embed_render` at 10^4 and at 10^5 particles (its own
#      timing output: frame wall time and the GPU time of each pass);
#   6. `inhand bench --step` on the GPU and the fast CPU backend at 2,000 and 10^4 particles,
#      converged and wide clouds: the tracker's weighings, where pass 1 culls with the
#      cloud's reference bounds and warm starts (docs/gpu-proof.md, "The culling of pass 1").
# Every command's output goes to OUT_DIR (JSON where the command has --json, text
# otherwise); the terminal shows each stage with the elapsed time. The exit status is
# non-zero if any stage failed (a broken cross-check tolerance included); later stages
# still run.
#
# The CPU backends are limited so that the whole run fits the budget. Measured on the 2-core
# development machine (docs/gpu-proof.md bench: 3.8 us of one core per pair for the fast CPU backend,
# 75 us for parry) and extrapolated to 16 cores: the fast CPU backend needs ~5 s per
# weighing of 10^6 particles (1.7e7 pairs), so it weighs them twice (warm-up + 1 timed);
# parry would need ~100 s per weighing at 10^6, so it stops at 10^5 (warm-up + 1 timed,
# ~10 s each). Estimated total with a ~2-minute release build: 5-6 minutes. Not yet run on
# a GPU.
set -uo pipefail

# --smoke: the same stages at tiny sizes, to check the script itself on a machine without a
# GPU (lavapipe); its figures mean nothing.
# --prebuilt: no build. A machine lent with a GPU may have no network (no crates to fetch) and
# only minutes, so the binaries are built beforehand on the development machine
# (`cargo build --release --bins --examples`) and copied over with the working tree
# (target/release/inhand and target/release/examples/embed_render, ~40 MB). The run is cut
# to fit 4 minutes: parry at 10^4 only (one weighing of 10^5 is ~10 s on 16 cores, and a
# lent machine's minutes are few).
pairs=1000000 gpu_n=10000,100000,1000000 cpu_n=10000,100000 cpu_big=1000000
parry_n=10000,100000 embed_n=(10000 100000) frames=3 prebuilt=0 step_n=2000,10000 steps=3
while [[ ${1:-} == --* ]]; do
    case $1 in
    --smoke)
        pairs=2000 gpu_n=64,128,256 cpu_n=64,128 cpu_big=256 parry_n=64,128 embed_n=(50 100)
        frames=2 step_n=100 steps=1
        ;;
    --prebuilt)
        prebuilt=1
        [[ $pairs == 1000000 ]] && parry_n=10000
        ;;
    *)
        echo "unknown option $1" >&2
        exit 2
        ;;
    esac
    shift
done
if [[ $# -ne 1 ]]; then
    echo "usage: $0 [--smoke] [--prebuilt] OUT_DIR" >&2
    exit 2
fi
out=$1
root=$(cd "$(dirname "$0")/.." && pwd)
mkdir -p "$out" || exit 2
out=$(cd "$out" && pwd)
cd "$root" || exit 2

SECONDS=0
failed=()
stage() { printf '\n== [%dm%02ds] %s\n' $((SECONDS / 60)) $((SECONDS % 60)) "$*"; }
# run NAME FILE CMD...: runs CMD, its stdout into OUT_DIR/FILE and the terminal (stderr:
# the terminal only, so the JSON files stay JSON).
run() {
    local name=$1 file=$2
    shift 2
    stage "$name"
    if ! "$@" | tee "$out/$file"; then
        failed+=("$name")
    fi
}

target=${CARGO_TARGET_DIR:-$root/target}
bin=$target/release/inhand
example=$target/release/examples/embed_render
if [[ $prebuilt == 1 ]]; then
    stage "prebuilt binaries (no build)"
    for file in "$bin" "$example"; do
        if [[ ! -x $file ]]; then
            echo "--prebuilt: $file is missing: build it beforehand with" \
                "'cargo build --release --bins --examples' and copy it with the tree" >&2
            exit 1
        fi
        ls -l "$file"
    done
else
    stage "build (release)"
    cargo build --release --bin inhand --example embed_render || {
        echo "build failed" >&2
        exit 1
    }
fi

run "adapter" adapter.txt "$bin" adapter
if grep -qi llvmpipe "$out/adapter.txt"; then
    echo "WARNING: the adapter is lavapipe (the CPU), not a GPU: these are not GPU figures"
fi

bundled=(--hand assets/hands/inhand_hand/inhand_hand.urdf --object assets/objects/bottle.obj)
allegro=(--hand assets/third_party/allegro_hand/allegro_hand_right.urdf
    --object assets/third_party/ycb/mustard_bottle.obj)

run "crosscheck: bundled hand + bottle, $pairs pairs" crosscheck-bundled.json \
    "$bin" crosscheck "${bundled[@]}" --pairs "$pairs" --json
run "crosscheck: Allegro + mustard bottle, $pairs pairs" crosscheck-allegro-mustard.json \
    "$bin" crosscheck "${allegro[@]}" --pairs "$pairs" --json

run "bench gpu: $gpu_n particles" bench-gpu.json \
    "$bin" bench "${bundled[@]}" --backends gpu --particles "$gpu_n" --json
run "bench cpu: $cpu_n particles" bench-cpu.json \
    "$bin" bench "${bundled[@]}" --backends cpu --particles "$cpu_n" --json
run "bench cpu: $cpu_big particles (1 timed)" bench-cpu-1m.json \
    "$bin" bench "${bundled[@]}" --backends cpu --particles "$cpu_big" --repetitions 1 --json
run "bench parry: $parry_n particles (1 timed)" bench-parry.json \
    "$bin" bench "${bundled[@]}" --backends parry --particles "$parry_n" --repetitions 1 --json

for n in "${embed_n[@]}"; do
    run "embed_render: $n particles, $frames frames" "embed-render-$n.txt" \
        "$example" --out "$out/embed_$n.png" --particles "$n" --frames "$frames"
done

run "bench --step gpu,cpu: $step_n particles, $steps steps" bench-step.json \
    "$bin" bench "${bundled[@]}" --step --backends gpu,cpu --particles "$step_n" \
    --steps "$steps" --warmup 1 --json

stage "done"
if [[ ${#failed[@]} -gt 0 ]]; then
    printf 'FAILED: %s\n' "${failed[@]}"
    exit 1
fi
echo "all stages passed; outputs in $out"
