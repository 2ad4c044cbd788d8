#!/usr/bin/env bash
# End-to-end checks of the horti-bench executable: what a user types, the exit codes and messages
# they get, and that a failing command leaves no file behind.
# Usage: cli_test.sh PATH/TO/horti-bench
set -u
BIN=$1
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT
source "$(dirname "$0")/check_lib.sh"

check "help" 0 "scene" -- "$BIN" --help
check "scene render help" 0 "--camera" -- "$BIN" scene render --help
check "scene list" 0 "complex_poly .*mono|mono" -- "$BIN" scene list
check "scene info" 0 "plants +44: tomato 44" -- "$BIN" scene info --env mono
check "unknown env" 2 "unknown environment 'jungle'" -- "$BIN" scene info --env jungle
check "no scene given" 2 "give a built-in environment" -- "$BIN" scene info

check "render overview" 0 "wrote" -- "$BIN" scene render --env complex_poly --camera overview --out "$TMP/gh.png"
check "png signature" 0 "PNG image data, 640 x 480" -- file "$TMP/gh.png"
check "render rgbd+seg" 0 "wrote" -- "$BIN" scene render --env mono --camera tip --arm scanning --pose -3.3,0.25,0 \
  --out "$TMP/rgb.png" --depth "$TMP/depth.png" --seg "$TMP/seg.png" --width 320 --height 240
check "depth is 16-bit" 0 "320 x 240, 16-bit grayscale" -- file "$TMP/depth.png"
check "seg written" 0 "320 x 240" -- file "$TMP/seg.png"

check "pose inside plant" 2 "--pose: .* is inside plant tomato" -- "$BIN" scene render --env mono --pose -2.5,-2,0 --out "$TMP/bad1.png"
absent "no file after bad pose" "$TMP/bad1.png"
check "pose outside" 2 "outside the greenhouse" -- "$BIN" scene render --env mono --pose 9,0,0 --out "$TMP/bad2.png"
check "pose malformed" 2 "expected x,y,yaw_deg" -- "$BIN" scene render --env mono --pose 1,2 --out "$TMP/bad3.png"
check "joints outside limits" 2 "--joints: arm_j2: 170 deg is outside the joint limits" -- "$BIN" scene render --env mono --joints 0,170,0,0,0,0 --out "$TMP/bad7.png"
check "joints render" 0 "camera tip" -- "$BIN" scene render --env mono --camera tip --joints 0,-40,130,0,0,0 --out "$TMP/joints.png"
check "bad camera" 2 "camera" -- "$BIN" scene render --env mono --camera side --out "$TMP/bad4.png"
absent "no file after bad camera" "$TMP/bad4.png"
check "bad arm" 2 "unknown arm configuration 'dancing'" -- "$BIN" scene render --env mono --arm dancing --out "$TMP/bad5.png"
check "bad size" 2 "image size must be between" -- "$BIN" scene render --env mono --width 5000 --out "$TMP/bad6.png"
absent "no file after bad size" "$TMP/bad6.png"
check "missing out dir" 2 "does not exist" -- "$BIN" scene render --env mono --out "$TMP/nodir/x.png"

cat >"$TMP/bad.yaml" <<'YAML'
name: broken
walls:
  - {name: north, center: [0, 2], length_m: 4}
rows:
  - {name: r1, crop: tomato, start: [0, 0], spacing_m: -1.5, count: 3}
YAML
check "bad scene file" 2 "bad.yaml: rows\[0\].spacing_m: must be > 0, got -1.5" -- "$BIN" scene info --scene "$TMP/bad.yaml"
echo "name: [unclosed" >"$TMP/malformed.yaml"
check "malformed yaml" 2 "malformed.yaml: malformed YAML" -- "$BIN" scene info --scene "$TMP/malformed.yaml"
check "missing scene file" 2 "cannot read scene file" -- "$BIN" scene info --scene "$TMP/none.yaml"

check "export" 0 "wrote" -- "$BIN" scene export --env simple_poly --out "$TMP/scene.xml"
check "export json" 0 "horti-bench scene metadata" -- cat "$TMP/scene.json"
check "export deterministic" 0 "" -- bash -c "'$BIN' scene export --env simple_poly --out '$TMP/again.xml' >/dev/null && cmp '$TMP/scene.xml' '$TMP/again.xml' && cmp '$TMP/scene.json' '$TMP/again.json'"
# A failed export must not replace files from an earlier run.
cp "$TMP/scene.xml" "$TMP/keep.xml"
check "export bad scene" 2 "spacing_m" -- "$BIN" scene export --scene "$TMP/bad.yaml" --out "$TMP/scene.xml"
check "earlier export intact" 0 "" -- cmp "$TMP/scene.xml" "$TMP/keep.xml"

check "render deterministic" 0 "" -- bash -c "'$BIN' scene render --env complex_poly --camera front --out '$TMP/a.png' >/dev/null && '$BIN' scene render --env complex_poly --camera front --out '$TMP/b.png' >/dev/null && cmp '$TMP/a.png' '$TMP/b.png'"

check "view map" 0 "x east to the right, y north up, metres" -- "$BIN" view map --env complex_poly --out "$TMP/map_view.png"
check "view map png" 0 "PNG image data" -- file "$TMP/map_view.png"
check "view map lists objects" 0 "id 0: eggplant plant at \(-3, 0.5\), radius" -- "$BIN" view map --env complex_poly --out "$TMP/map_view.png"
check "view map deterministic" 0 "" -- bash -c "'$BIN' view map --env mono --out '$TMP/m1.png' >/dev/null && '$BIN' view map --env mono --out '$TMP/m2.png' >/dev/null && cmp '$TMP/m1.png' '$TMP/m2.png'"
check "view map missing out dir" 2 "--out: directory of .* does not exist" -- "$BIN" view map --env mono --out "$TMP/nodir/map.png"
check "map build for view" 0 "wrote" -- "$BIN" map build --env mono --out "$TMP/mono_gt.json"
check "view map from file" 0 "Global map of scene mono" -- "$BIN" view map --env mono --map "$TMP/mono_gt.json" --out "$TMP/map_file.png"
check "view map of another scene" 2 "map was built for scene 'mono'" -- "$BIN" view map --env complex_poly --map "$TMP/mono_gt.json" --out "$TMP/bad_map.png"
absent "no file after wrong map" "$TMP/bad_map.png"
check "view robot-map" 0 "bearing [-+]?[0-9]+ deg \((left|right|straight ahead)\)" -- "$BIN" view robot-map --env simple_poly --out "$TMP/robot_view.png"
check "view robot-map size" 0 "PNG image data, 640 x 688" -- file "$TMP/robot_view.png"
check "view robot-map bad pose" 2 "--pose: .* is outside the greenhouse" -- "$BIN" view robot-map --env mono --pose 9,0,0 --out "$TMP/bad_robot.png"
absent "no file after bad robot-map pose" "$TMP/bad_robot.png"
check "view polar" 0 "id 1: turn 60 deg right, then forward 0.5 m" -- "$BIN" view polar --env complex_poly --out "$TMP/polar_view.png"
check "view polar png" 0 "PNG image data, 640 x 480" -- file "$TMP/polar_view.png"
check "view polar bad size" 2 "image size must be between" -- "$BIN" view polar --env mono --width 5000 --out "$TMP/bad_polar.png"
absent "no file after bad polar size" "$TMP/bad_polar.png"
check "view tip" 0 "Pixel \(0, 0\) is the top-left corner" -- "$BIN" view tip --env mono --pose -3.3,0.25,0 --out "$TMP/tip_view.png"
check "view tip png" 0 "PNG image data, 640 x 480" -- file "$TMP/tip_view.png"
check "view tip jpeg + text" 0 "wrote .*tip_view.jpg .* and .*tip_view.txt" -- "$BIN" view tip --env mono --out "$TMP/tip_view.jpg" --text "$TMP/tip_view.txt"
check "view tip jpeg data" 0 "JPEG image data" -- file "$TMP/tip_view.jpg"
check "view tip text file" 0 "grid lines every 80 px" -- cat "$TMP/tip_view.txt"
check "view tip bad pose" 2 "--pose: .* is inside plant tomato" -- "$BIN" view tip --env mono --pose -2.5,-2,0 --out "$TMP/bad_tip.png"
absent "no file after bad view pose" "$TMP/bad_tip.png"
check "view bad format" 2 "--format" -- "$BIN" view tip --env mono --format gif --out "$TMP/bad_fmt.png"

# Tool schemas.
check "tools polar" 0 '"name": "capture_front_camera_with_potential_actions"' -- "$BIN" tools --mode polar
check "tools robot_centric" 0 '"name": "rotate_robot_and_move_forward"' -- "$BIN" tools --mode robot_centric
check "tools bad mode" 2 "unknown mode 'v3' \(known: polar, robot_centric\)" -- "$BIN" tools --mode v3

# What the model is told first: the map's caveats only on a noisy map, no local-map example in
# polar mode.
check "prompt on the ground-truth map" 0 "built from the greenhouse itself" -- "$BIN" prompt
check "prompt on a noisy map" 0 "comes from an object detector" -- "$BIN" prompt --map noisy
check "no detector caveat on the ground-truth map" 1 "" -- bash -c "'$BIN' prompt --prompt few_shot | grep -E 'mislabelled|false positive'"
check "polar examples leave the local map out" 1 "" -- bash -c "'$BIN' prompt --prompt few_shot --mode polar --map noisy | grep 'local map'"
check "robot-centric examples use it" 0 "the local map puts it" -- "$BIN" prompt --prompt few_shot --mode robot_centric --map noisy
check "prompt bad map" 2 "--map: unknown map kind 'fuzzy' \(known: gt, noisy\)" -- "$BIN" prompt --map fuzzy

# Mock models of known skill: the flaws are read (and refused) before anything is loaded.
check "mock help documents flaws" 0 "--flaw KIND=P" -- "$BIN" mock-vlm --help
check "mock flaw unknown kind" 2 "--flaw: jump=0.1: unknown kind 'jump' \(known: early_done, wrong_goal" -- "$BIN" mock-vlm --policy expert --env mono --flaw repeat=0.1,jump=0.1
check "mock flaw bad probability" 2 "--flaw: repeat=1.5: probability must be a number in \[0, 1\], got '1.5'" -- "$BIN" mock-vlm --policy expert --env mono --flaw repeat=1.5
check "mock flaw twice" 2 "--flaw: repeat=0.3: repeat is given twice" -- "$BIN" mock-vlm --policy expert --env mono --flaw repeat=0.2 --flaw repeat=0.3
check "mock flaw needs the expert" 2 "--flaw: needs --policy expert" -- "$BIN" mock-vlm --script "$TMP/none.yaml" --flaw repeat=0.1

check "tool map" 0 "status: ok" -- "$BIN" tool --env complex_poly get_occupancy_map_with_objects '{"reasoning": "look"}' --out "$TMP/tool_map.png"
check "tool image written" 0 "PNG image data" -- file "$TMP/tool_map.png"
check "tool tip capture" 0 "Photo 1 taken" -- "$BIN" tool --env complex_poly --pose -2,-0.27,90 --arm scanning capture_tip_camera_image '{"reasoning": "photo"}'
check "tool move tip" 0 "move_tip_camera: done, the tip camera moved 10 cm" -- "$BIN" tool --arm scanning move_tip_camera '{"direction": "up", "reasoning": "r"}'
check "tool rotate" 0 "turned 60 deg right; now at \(0, 0\), heading 30 deg" -- "$BIN" tool --pose 0,0,90 rotate_robot '{"angle": 60, "direction": "right", "reasoning": "r"}'
check "tool navigate" 0 "status: ok" -- "$BIN" tool --pose 0,0,90 navigate_to_map_point '{"x": 0, "y": -1.75, "object_name": "", "reasoning": "r"}'
check "tool drive with arm out" 0 "status: failed" -- "$BIN" tool --arm scanning rotate_robot '{"angle": 60, "direction": "left", "reasoning": "r"}'
check "tool bad arguments" 2 "ARGUMENTS: reasoning: Invalid arguments for capture_tip_camera_image" -- "$BIN" tool capture_tip_camera_image '{"reasoning": 3}'
check "tool unknown" 2 "unknown tool 'fly'" -- "$BIN" tool fly '{}'

# Maps.
check "map build gt" 0 "wrote .*gt map of mono, 44 objects" -- "$BIN" map build --env mono --mode gt --out "$TMP/mono_gt.json"
check "map preview" 0 "PNG image data" -- file "$TMP/mono_gt.png"
check "map octree" 0 "" -- test -s "$TMP/mono_gt.bt"
check "tool on a map file" 0 "move_tip_camera: done" -- "$BIN" tool --env mono --arm scanning --map "$TMP/mono_gt.json" move_tip_camera '{"direction": "up", "reasoning": "r"}'
cp "$TMP/mono_gt.bt" "$TMP/mono_gt.bt.keep"
printf 'x' >> "$TMP/mono_gt.bt"
check "foreign octree" 2 "mono_gt.json: octree.hash: .*mono_gt.bt' has .*does not belong to this map" -- "$BIN" map stats "$TMP/mono_gt.json"
rm "$TMP/mono_gt.bt"
check "missing octree" 2 "mono_gt.json: octree.file: .*mono_gt.bt: cannot read octree file" -- "$BIN" tool --env mono --map "$TMP/mono_gt.json" move_tip_camera '{"direction": "up", "reasoning": "r"}'
mv "$TMP/mono_gt.bt.keep" "$TMP/mono_gt.bt"
check "map stats" 0 "recall +1.000 +\(44 of 44 plants found\)" -- "$BIN" map stats "$TMP/mono_gt.json"
check "map for another scene" 2 "map was built for scene 'mono', not 'complex_poly'" -- "$BIN" map stats "$TMP/mono_gt.json" --env complex_poly
head -c 300 "$TMP/mono_gt.json" > "$TMP/broken.json"
check "corrupted map" 2 "broken.json: malformed JSON" -- "$BIN" map stats "$TMP/broken.json"
echo "miss_probabilty: 0.2" > "$TMP/det.yaml"
check "unknown detector key" 2 "det.yaml: miss_probabilty: unknown key" -- "$BIN" map build --env mono --mode noisy --detector "$TMP/det.yaml" --out "$TMP/noisy.json"
absent "no map after bad detector" "$TMP/noisy.json"
absent "no octree after bad detector" "$TMP/noisy.bt"
check "shipped map loads" 0 "noisy, scene complex_poly" -- "$BIN" map stats "$(dirname "$0")/../../../maps/complex_poly_noisy.json"

# Base navigation.
check "nav plan" 0 "motion +ok: followed the path" -- "$BIN" nav plan --env complex_poly --to -2,1.25
check "nav plan traveled" 0 "^traveled [0-9.]+ m" -- "$BIN" nav plan --env mono --from -3.3,0.25,0 --to 2,-1.5
check "nav plan unreachable" 0 "plan +unreachable: the goal \(20, 0\) is not free space" -- "$BIN" nav plan --env mono --to 20,0
check "nav plan bad goal" 2 "--to: expected x,y" -- "$BIN" nav plan --env mono --to 1
check "nav plan bad start" 2 "--from: 9,0,0 is outside the greenhouse" -- "$BIN" nav plan --env mono --from 9,0,0 --to 0,0
check "nav bench" 0 "median [0-9.]+ ms" -- "$BIN" nav bench --trials 5
check "nav bench bad trials" 2 "--trials: must be >= 1, got 0" -- "$BIN" nav bench --trials 0

finish
