#!/usr/bin/env python3
"""Pareto plot of envmap-bench's CSV: run time (x, log) against error, one curve per mode.

    python3 bench/plot_pareto.py out/bench/envmap_bench_full.csv out/bench/envmap_bench_full.png [--size 512x512]

Three panels for one resolution (default: the largest in the CSV with every mode):
  PSNR over the mirror against the converged reference (the ray tracer at 8x8 rays per pixel, the
  real room; box projection on and off; higher is better),
  PSNR against its distant-environment twin (box off: interpolation error alone),
  mean direction error in texels (log; lower is better; the atlas modes and cubemap-vertex).
Each curve is one mode and box setting, its points the sphere tessellations (labelled with the
triangle count at the ends); the refined series (atlas-proj-refined: atlas-proj with
max_direction_error) is one curve per tessellation and box setting, its points the bounds (labelled
T = texels at the ends), so it can be read beside cubemap-pixel and plain atlas-proj. The black step
line is the Pareto front over all points of the panel.
The quality presets (rows with a `quality`: fast, balanced, reference, on the daemon's default sphere)
are one dotted line of stars per mode, fast to reference. The ray tracer is drawn as vertical lines
at its own time: one ray per pixel, and the reference.
"""
import argparse
import csv
import math
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

MODES = ["atlas", "atlas-proj", "cubemap-vertex", "cubemap-pixel", "spheremap"]
COLOURS = {"atlas": "tab:orange", "atlas-proj": "tab:blue", "cubemap-vertex": "tab:green",
           "cubemap-pixel": "tab:red", "spheremap": "tab:purple"}
REFINED = "atlas-proj-refined"
REFINED_COLOURS = ["tab:cyan", "tab:olive", "tab:pink", "tab:brown"]  # one per tessellation


def num(row, key):
    v = row.get(key, "")
    if v == "":
        return math.nan
    try:
        return float(v)
    except ValueError:
        return math.nan


def pareto(points, higher_is_better):
    """Non-dominated points (time ascending), for a step line."""
    front, best = [], None
    for t, e in sorted(points):
        if math.isnan(e) or math.isinf(e):
            continue
        if best is None or (e > best if higher_is_better else e < best):
            front.append((t, e))
            best = e
    return front


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("csv")
    ap.add_argument("png")
    ap.add_argument("--size", help="resolution to plot, WxH (default: the largest)")
    args = ap.parse_args()

    with open(args.csv, newline="") as f:
        rows = [r for r in csv.DictReader(f) if r["kind"] == "render"]
    if not rows:
        print("plot_pareto: no render rows in " + args.csv, file=sys.stderr)
        return 1
    sizes = sorted({(int(r["width"]), int(r["height"])) for r in rows}, key=lambda s: s[0] * s[1])
    if args.size:
        w, h = (int(x) for x in args.size.split("x"))
    else:
        w, h = sizes[-1]
    rows = [r for r in rows if int(r["width"]) == w and int(r["height"]) == h]
    presets = [r for r in rows if r.get("quality")]
    rows = [r for r in rows if not r.get("quality")]
    setting = rows[0]["setting"]
    backend = next((r["backend"] for r in rows if r["backend"] not in ("", "cpu")), "")

    panels = [
        ("psnr_db", "PSNR over the mirror vs the converged reference (dB)", True, (0, 1), False),
        ("psnr_distant_db", "PSNR vs the distant-environment reference (dB), box off", True, (0,), False),
        ("dir_mean_texels", "mean direction error (texels)", False, (0, 1), True),
    ]
    fig, axes = plt.subplots(1, 3, figsize=(18, 6))
    traces = sorted((r for r in rows if r["mode"] == "raytrace"), key=lambda r: num(r, "samples"))
    for ax, (col, label, higher, boxes, logy) in zip(axes, panels):
        allpts = []
        for mode in MODES:
            for box in boxes:
                cells = sorted((r for r in rows if r["mode"] == mode and int(r["box"]) == box),
                               key=lambda r: int(r["triangles"]))
                pts = [(num(r, "frame_ms"), num(r, col), int(r["triangles"])) for r in cells]
                pts = [p for p in pts if not math.isnan(p[1]) and not math.isinf(p[1])]
                if not pts:
                    continue
                allpts += [(t, e) for t, e, _ in pts]
                ax.plot([p[0] for p in pts], [p[1] for p in pts], marker="o" if box == 0 else "s",
                        linestyle="-" if box == 0 else "--", color=COLOURS[mode],
                        label=mode + (" + box" if box else ""))
                for t, e, n in (pts[0], pts[-1]):
                    ax.annotate(f"{n:,}", (t, e), textcoords="offset points", xytext=(4, 4), fontsize=7,
                                color=COLOURS[mode])
        tessellations = sorted({int(r["triangles"]) for r in rows if r["mode"] == REFINED})
        for k, n in enumerate(tessellations):
            colour = REFINED_COLOURS[k % len(REFINED_COLOURS)]
            for box in boxes:
                cells = sorted((r for r in rows if r["mode"] == REFINED and int(r["box"]) == box
                                and int(r["triangles"]) == n), key=lambda r: -num(r, "max_direction_error"))
                pts = [(num(r, "frame_ms"), num(r, col), num(r, "max_direction_error")) for r in cells]
                pts = [p for p in pts if not math.isnan(p[1]) and not math.isinf(p[1])]
                if not pts:
                    continue
                allpts += [(t, e) for t, e, _ in pts]
                ax.plot([p[0] for p in pts], [p[1] for p in pts], marker="^" if box == 0 else "v",
                        linestyle="-" if box == 0 else "--", color=colour,
                        label=f"{REFINED} {n:,} tris" + (" + box" if box else ""))
                for t, e, bound in (pts[0], pts[-1]):
                    ax.annotate(f"T={bound:g}", (t, e), textcoords="offset points", xytext=(4, -10), fontsize=7,
                                color=colour)
        if col != "psnr_distant_db":  # the presets take box projection: not an interpolation-only figure
            for mode in MODES:
                order = {"fast": 0, "balanced": 1, "reference": 2}
                cells = sorted((r for r in presets if r["mode"] == mode), key=lambda r: order.get(r["quality"], 3))
                pts = [(num(r, "frame_ms"), num(r, col), r["quality"]) for r in cells]
                pts = [p for p in pts if not math.isnan(p[1]) and not math.isinf(p[1])]
                if not pts:
                    continue
                allpts += [(t, e) for t, e, _ in pts]
                ax.plot([p[0] for p in pts], [p[1] for p in pts], marker="*", markersize=10, linestyle=":",
                        color=COLOURS[mode], label=mode + " presets")
                for t, e, q in pts:
                    ax.annotate(q, (t, e), textcoords="offset points", xytext=(4, -10), fontsize=7,
                                color=COLOURS[mode])
        front = pareto(allpts, higher)
        if front:
            ax.step([p[0] for p in front], [p[1] for p in front], where="post", color="black", linewidth=1,
                    alpha=0.6, label="Pareto front")
        for ray in traces:
            if not math.isnan(num(ray, "frame_ms")):
                n = ray.get("samples") or "1"
                ax.axvline(num(ray, "frame_ms"), color="grey", linestyle=":" if n == "1" else "-.",
                           label=f"raytrace {n}x{n} time" + (" (the reference)" if n != "1" else ""))
        ax.set_xscale("log")
        if logy:
            ax.set_yscale("log")
        ax.set_xlabel("frame time, median (ms, log)")
        ax.set_ylabel(label)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle(f"envmap-bench --{setting}: run time vs error, {w}x{h}, {backend} "
                 "(points along each curve: sphere tessellations; refined series: error bounds T in texels)")
    fig.tight_layout()
    fig.savefig(args.png, dpi=110)
    return 0


if __name__ == "__main__":
    sys.exit(main())
