#!/usr/bin/env bash
# The accuracy tables of the accuracy issue: PSNR of cubemap-pixel, atlas-proj and atlas-proj with
# error-bounded refinement (--max-direction-error T) at four poses of the built-in scene (the default
# 4000-triangle sphere, 512x512), as markdown, from envmap-render's report line and UV summary.
#
#   scripts/accuracy_table.sh [ENVMAP_RENDER]   (default build-ci/daemon/tools/envmap-render)
#
# Table 1: box projection off, against the distant-environment reference (psnr_distant_db: the
# interpolation error alone, what refinement can reduce). Table 2: box projection on, against the real
# room (psnr_db: box projection's target). Both PSNRs are printed in both; "vs cubemap-pixel" is the
# table's target PSNR minus cubemap-pixel's at the same pose. Triangles out and UV generation time
# come from the UV summary (the CPU generator, one thread, no frustum culling); frame ms is the one
# Renderer::render() call (a first frame: UV generation, draw, read-back). REF_SAMPLES=N traces both
# references with N x N rays per pixel (envmap-render --reference-samples; default 1, which samples
# the walls at the pixel centres as the rasteriser does).
set -euo pipefail

RENDER=${1:-build-ci/daemon/tools/envmap-render}
REF_SAMPLES=${REF_SAMPLES:-1}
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

# One render: prints "psnr_distant psnr_room triangles_out uv_ms frame_ms".
measure() {
  local out err
  err=$(mktemp)
  out=$("$RENDER" --size 512 --sphere-triangles 4000 --reference-samples "$REF_SAMPLES" "$@" 2>"$err") || {
    echo "accuracy_table.sh: envmap-render $* failed:" >&2
    cat "$err" >&2
    rm -f "$err"
    exit 1
  }
  rm -f "$err"
  local line
  line=$(grep '^mode=' <<<"$out")
  key() { sed -n "s/.* $1=\([^ ]*\).*/\1/p" <<<"$line"; }
  printf '%s %s %s %s %s\n' "$(key psnr_distant_db)" "$(key psnr_db)" \
    "$(sed -n 's/^  triangles out *\([0-9]*\)$/\1/p' <<<"$out")" \
    "$(sed -n 's/^uv generation: \([0-9.]*\) ms$/\1/p' <<<"$out")" "$(key frame_ms)"
}

VARIANTS=("cubemap-pixel" "atlas-proj" "atlas-proj 1" "atlas-proj 0.5" "atlas-proj 0.25" "atlas-proj 0.1" "atlas-proj 0.05")

# table <box: 0|1> <title>
table() {
  local box=$1
  echo "### $2"
  echo
  echo "| pose | mode | max direction error (texels) | PSNR distant (dB) | PSNR real room (dB) | vs cubemap-pixel (dB) | triangles out | UV generation (ms) | frame (ms) |"
  echo "|---|---|---|---|---|---|---|---|---|"
  local pose variant mode t baseline
  for pose in "${POSE_NAMES[@]}"; do
    read -r -a args <<<"$(pose_args "$pose")"
    baseline=
    for variant in "${VARIANTS[@]}"; do
      read -r mode t <<<"$variant"
      local extra=(--mode "$mode")
      [ -n "${t:-}" ] && extra+=(--max-direction-error "$t")
      [ "$box" = 1 ] && extra+=(--box)
      local distant room tris uv_ms frame_ms target
      read -r distant room tris uv_ms frame_ms <<<"$(measure "${args[@]}" "${extra[@]}")"
      if [ "$box" = 1 ]; then target=$room; else target=$distant; fi
      [ -z "$baseline" ] && baseline=$target
      local delta
      delta=$(awk -v a="$target" -v b="$baseline" 'BEGIN { printf "%+.2f", a - b }')
      echo "| $pose | $mode | ${t:-off} | $distant | $room | $delta | $tris | $uv_ms | $frame_ms |"
    done
  done
  echo
}

echo "envmap-render: 512x512, 4000-triangle sphere, face size 256, reference samples ${REF_SAMPLES}x${REF_SAMPLES}"
echo
for pose in "${POSE_NAMES[@]}"; do echo "- $pose: $(pose_args "$pose")"; done
echo
table 0 "Box projection off, against the distant environment (target: PSNR distant)"
table 1 "Box projection on, against the real room (target: PSNR real room)"
