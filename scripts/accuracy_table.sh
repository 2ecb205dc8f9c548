#!/usr/bin/env bash
# The accuracy tables (docs/accuracy.md): PSNR of every GL mode that maps the environment, under each
# quality preset (gl/quality_preset.h), at four poses of the built-in scene (the default
# 4000-triangle sphere, 512x512), against the converged reference: the ray tracer at REF_SAMPLES x
# REF_SAMPLES rays per pixel (default 8, envmap-render's default). Markdown on stdout.
#
#   scripts/accuracy_table.sh [ENVMAP_RENDER]   (default build/daemon/tools/envmap-render)
#
# Table 1: each preset and mode, the mirror's pixels (the object mask eroded by one pixel) and the
# whole frame against the real room traced at REF_SAMPLES, and the whole frame against a one-ray
# trace (the column named for it: a one-ray reference is itself aliased, so it flatters aliased
# frames). Table 2: the reference's convergence: the same frames against 4x4 and 8x8 traces. Table
# 3: refinement alone (box projection on, 2x2 samples), the bound swept, with the UV buffer's size
# from the UV summary. Times are envmap-bench's business (docs/benchmarks.md), not this table's.
set -euo pipefail

RENDER=${1:-build/daemon/tools/envmap-render}
REF_SAMPLES=${REF_SAMPLES:-8}
[ -x "$RENDER" ] || { echo "accuracy_table.sh: no envmap-render at $RENDER (build it first)" >&2; exit 2; }

# The poses. The mirror is make_default_scene's unit sphere at the origin (scene.h); the default eye
# is Pose's, at distance |(0.6, 1.2, 3.2)| = 3.47 from the centre.
read -r -a POSE_NAMES <<<"default close-up corner rim"
pose_args() {
  awk -v pose="$1" 'BEGIN {
    ex = 0.6; ey = 1.2; ez = 3.2; d = sqrt(ex * ex + ey * ey + ez * ez)
    if (pose == "default") {
      printf "--eye 0.6,1.2,3.2 --target 0,0,0 --fov 50\n"
    } else if (pose == "close-up") {
      # 0.25 from the surface along the default direction, 90 degrees: the sphere fills the view.
      k = 1.25 / d
      printf "--eye %.6f,%.6f,%.6f --target 0,0,0 --fov 90\n", ex * k, ey * k, ez * k
    } else if (pose == "corner") {
      # Down the cube-corner diagonal (1,1,1): the three faces +X, +Y, +Z meet at the centre of the
      # mirror, the clipping at its hardest.
      c = d / sqrt(3)
      printf "--eye %.6f,%.6f,%.6f --target 0,0,0 --fov 50\n", c, c, c
    } else if (pose == "rim") {
      # Grazing: from the default eye, a 12-degree view aimed at the sphere limb (the point where a
      # view ray is tangent, on the right of the silhouette). The view spans about 0.7 units at the
      # limb, so the visible mirror lies within 0.35 of it (the outer 37% of the silhouette radius),
      # where the normal turns 38 to 90 degrees from the view and the reflections sweep fastest; the
      # other half of the picture is the wall behind, the silhouette runs down its middle.
      ux = ex / d; uy = ey / d; uz = ez / d              # unit, centre to eye
      sx = uz; sy = 0; sz = -ux                          # right of the view: (-u) x (0,1,0)
      sl = sqrt(sx * sx + sz * sz); sx /= sl; sz /= sl
      a = 1 / d; b = sqrt(1 - 1 / (d * d))               # tangent circle: centre a*u, radius b
      printf "--eye 0.6,1.2,3.2 --target %.6f,%.6f,%.6f --fov 12\n", a * ux + b * sx, a * uy + b * sy, a * uz + b * sz
    }
  }'
}

# One render: prints the report line and the UV summary's "triangles out".
run_render() {
  local out err
  err=$(mktemp)
  out=$("$RENDER" --size 512 --sphere-triangles 4000 "$@" 2>"$err") || {
    echo "accuracy_table.sh: envmap-render $* failed:" >&2
    cat "$err" >&2
    rm -f "$err"
    exit 1
  }
  rm -f "$err"
  printf '%s\n' "$(grep '^mode=' <<<"$out") triangles_out=$(sed -n 's/^  triangles out *\([0-9]*\)$/\1/p' <<<"$out")"
}
key() { sed -n "s/.* $1=\([^ ]*\).*/\1/p" <<<"$2"; }

MODES=(atlas-proj atlas cubemap-pixel cubemap-vertex)
PRESETS=(fast balanced reference)

presets_table() {
  echo "### Presets against the converged reference (${REF_SAMPLES}x${REF_SAMPLES} rays per pixel)"
  echo
  echo "| pose | mode | preset | mirror (dB) | whole frame (dB) | whole frame vs one ray (dB) | max abs, mirror |"
  echo "|---|---|---|---:|---:|---:|---:|"
  local pose mode preset line one
  for pose in "${POSE_NAMES[@]}"; do
    read -r -a args <<<"$(pose_args "$pose")"
    for mode in "${MODES[@]}"; do
      for preset in "${PRESETS[@]}"; do
        line=$(run_render "${args[@]}" --mode "$mode" --quality "$preset" --reference-samples "$REF_SAMPLES")
        one=$(run_render "${args[@]}" --mode "$mode" --quality "$preset" --reference-samples 1)
        echo "| $pose | $mode | $preset | $(key psnr_db "$line") | $(key psnr_frame_db "$line") | $(key psnr_frame_db "$one") | $(key max_abs "$line") |"
      done
    done
  done
  echo
}

convergence_table() {
  echo "### The reference's convergence: atlas-proj against traces at 4x4 and 8x8 rays per pixel"
  echo
  echo "| pose | preset | mirror, 4x4 (dB) | mirror, 8x8 (dB) | difference | whole frame, 4x4 (dB) | whole frame, 8x8 (dB) | difference |"
  echo "|---|---|---:|---:|---:|---:|---:|---:|"
  local pose preset four eight
  for pose in "${POSE_NAMES[@]}"; do
    read -r -a args <<<"$(pose_args "$pose")"
    for preset in "${PRESETS[@]}"; do
      four=$(run_render "${args[@]}" --mode atlas-proj --quality "$preset" --reference-samples 4)
      eight=$(run_render "${args[@]}" --mode atlas-proj --quality "$preset" --reference-samples 8)
      awk -v pose="$pose" -v preset="$preset" -v m4="$(key psnr_db "$four")" -v m8="$(key psnr_db "$eight")" \
        -v f4="$(key psnr_frame_db "$four")" -v f8="$(key psnr_frame_db "$eight")" \
        'BEGIN { printf "| %s | %s | %s | %s | %+.2f | %s | %s | %+.2f |\n", pose, preset, m4, m8, m8 - m4, f4, f8, f8 - f4 }'
    done
  done
  echo
}

refinement_table() {
  echo "### Refinement alone: atlas-proj, box projection on, 2x2 samples, against the converged reference"
  echo
  echo "| pose | max direction error (texels) | mirror (dB) | whole frame (dB) | triangles out |"
  echo "|---|---|---:|---:|---:|"
  local pose t line
  for pose in "${POSE_NAMES[@]}"; do
    read -r -a args <<<"$(pose_args "$pose")"
    for t in 0 1 0.5 0.25 0.1 0.05; do
      line=$(run_render "${args[@]}" --mode atlas-proj --box --samples 2 --max-direction-error "$t" \
        --reference-samples "$REF_SAMPLES")
      echo "| $pose | $t | $(key psnr_db "$line") | $(key psnr_frame_db "$line") | $(key triangles_out "$line") |"
    done
  done
  echo
}

echo "envmap-render $("$RENDER" --version | sed 's/^envmap-render //'): 512x512, 4000-triangle sphere, face size 256, $(date -u +%Y-%m-%d), commit $(git rev-parse --short HEAD 2>/dev/null || echo unknown), $(lscpu | sed -n 's/^Model name: *//p' | head -1), $(nproc) cores"
echo
for pose in "${POSE_NAMES[@]}"; do echo "- $pose: $(pose_args "$pose")"; done
echo
presets_table
convergence_table
refinement_table
