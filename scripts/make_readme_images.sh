#!/usr/bin/env bash
# Regenerates the images in docs/images/ that README.md and docs/*.md show (all but the judge's
# examples: `horti-bench judge sheet`, docs/tasks.md). Deterministic: the same build gives
# the same pixels. Usage: scripts/make_readme_images.sh [path/to/horti-bench]
set -euo pipefail
cd "$(dirname "$0")/.."
B=${1:-build/harness/cli/horti-bench}
D=docs/images
mkdir -p "$D"
pose() { scripts/arm_pose.py "$@"; }

for env in complex_poly mono simple_poly; do
  "$B" scene render --env "$env" --camera overview --width 960 --height 720 --out "$D/overview_$env.png"
done
# The same front view with MuJoCo's default visual settings and with ours.
"$B" scene render --env complex_poly --camera front --pose 1,-1.75,180 --profile mujoco-default --out "$D/front_mujoco_default.png"
"$B" scene render --env complex_poly --camera front --pose 1,-1.75,180 --out "$D/front_fast.png" \
  --depth "$D/front_depth.png" --seg "$D/front_seg.png"
# Each species from the tip camera at about 0.3 m.
"$B" scene render --env complex_poly --camera tip --pose -2,-1.75,-90 --joints "$(pose 0.45 0.85 0)" --width 480 --height 360 --out "$D/tip_tomato.png"
"$B" scene render --env complex_poly --camera tip --pose 2,-0.25,90 --joints "$(pose 0.45 0.5 10)" --width 480 --height 360 --out "$D/tip_red_pepper.png"
"$B" scene render --env complex_poly --camera tip --pose 2,-1.75,-90 --joints "$(pose 0.45 0.5 10)" --width 480 --height 360 --out "$D/tip_orange_pepper.png"
"$B" scene render --env complex_poly --camera tip --pose -2,-0.25,90 --joints "$(pose 0.40 0.42 20)" --width 480 --height 360 --out "$D/tip_eggplant.png"
"$B" scene render --env complex_poly --camera tip --pose 2,-1.6,-90 --joints "$(pose 0.27 0.38 15)" --width 480 --height 360 --out "$D/tip_strawberry.png"
"$B" scene render --env complex_poly --camera tip --pose 2,1.7,90 --joints "$(pose 0.45 0.68 50)" --width 480 --height 360 --out "$D/tip_lettuce.png"
# Each species from the front camera at about 2 m.
"$B" scene render --env mono --camera front --pose -3.3,-1.25,20 --width 480 --height 360 --out "$D/front_mono.png"
"$B" scene render --env simple_poly --camera front --pose -3.3,0.25,-10 --width 480 --height 360 --out "$D/front_simple_poly.png"
"$B" scene render --env complex_poly --camera front --pose 0.1,-1.75,-35 --width 480 --height 360 --out "$D/front_strawberries.png"
"$B" scene render --env complex_poly --camera front --pose 0.2,1.6,160 --width 480 --height 360 --out "$D/front_lettuce.png"
