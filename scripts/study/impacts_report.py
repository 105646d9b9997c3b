"""The violent-impacts section of the study's accuracy.md (impacts.csv of the impacts sweep).

Imported by report.py (section(directory) returns the Markdown, or "" without the CSV); it draws
impacts_speed.png into the study's folder.
"""
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import study_tables  # noqa: E402

# The order and the words the scenes are presented in.
SCENES = {
    "impact_into_wall": "a block thrown into a wall at 20 m/s",
    "impact_into_corner": "a block thrown into a corner at 30 m/s",
    "impact_head_on": "two blocks colliding head-on at 5 m/s each",
}


_read = study_tables.read
_num = study_tables.num
_g = study_tables.g
_table = study_tables.table


def _row(r):
    fluid = int(_num(r["fluid"]))
    return [r["solver"].upper(), f"{1000 * _num(r['spacing']):.3g} mm", _g(_num(r["cfl"]), 2),
            f"{fluid:,}", f"{_g(_num(r['peak_speed']))} ({_g(_num(r['peak_over_bound']))}x)",
            _g(_num(r["speed_fastest_1pct"])),
            f"{r['above_bound_ever']} ({100 * _num(r['above_bound_share']):.2g}%)",
            f"{100 * _num(r['peak_density_error']):.3g}%", _g(_num(r["kinetic_energy_ratio"]), 2),
            f"{_num(r['wall_seconds']):.3g} s"]


def _plot(directory, rows, default_cfl):
    fig, ax = plt.subplots(figsize=(7.5, 4.2), dpi=110)
    spacings = set()
    for scene, colour in zip(SCENES, ("C0", "C3", "C2")):
        for solver, style in (("wcsph", "-o"), ("dfsph", "--s")):
            pts = sorted((_num(r["spacing"]), _num(r["peak_over_bound"])) for r in rows
                         if r["scene"] == scene and r["solver"] == solver
                         and _num(r["cfl"]) == default_cfl)
            if len(pts) < 1:
                continue
            spacings.update(1000 * p[0] for p in pts)
            ax.plot([1000 * p[0] for p in pts], [p[1] for p in pts], style, color=colour,
                    label=f"{scene.replace('impact_', '')}, {solver.upper()}")
    ax.axhline(1.0, color="k", lw=0.8, ls=":", label="the bound")
    ax.set_xscale("log")
    ax.minorticks_off()
    ax.set_xticks(sorted(spacings))
    ax.set_xticklabels([f"{s:.3g}" for s in sorted(spacings)])
    ax.invert_xaxis()
    ax.set_xlabel("particle spacing, mm (finer to the right)")
    ax.set_ylabel("fastest particle / bound")
    ax.set_title("Fastest particle after any step against the spacing")
    ax.legend(fontsize=7, ncol=2)
    name = study_tables.save_figure(fig, directory, "impacts_speed.png")
    plt.close(fig)
    return name


def section(directory):
    rows = _read(os.path.join(directory, "impacts.csv"))
    if not rows:
        return ""
    default_cfl = _num(rows[0]["cfl"])
    md = ["## Violent impacts: what the fastest fluid is\n",
          "The hard cases `data/scenes/impact_into_wall.json`, `impact_into_corner.json` and "
          "`impact_head_on.json` (the scenes of `tests/hard_cases`) with each pressure solver, at "
          "their 2 cm and finer and, at 2 cm, at smaller CFL numbers. Every step is looked at, "
          "without landing on frames (so the figures differ slightly from the hard-case suite's, "
          "whose steps land on frames). The *bound* is 3 x (the fastest initial speed + the "
          "free-fall speed over the tank's height). *1% speed* is the speed exceeded by 1% of the "
          "particles, at the step where it was largest. *Above the bound* counts the particles "
          "that were faster than the bound after some step (and their share of the fluid). "
          "*Compression* is the largest rho / rho0 - 1 after any step; *KE* the kinetic energy at "
          "the end over that at the start.\n"]
    header = ["solver", "spacing", "CFL", "particles", "fastest, m/s (x bound)", "1% speed, m/s",
              "above the bound", "compression", "KE end/start", "wall time"]
    for scene, words in SCENES.items():
        mine = [r for r in rows if r["scene"] == scene]
        if not mine:
            continue
        bound = _num(mine[0]["bound"])
        md.append(f"**{scene}** ({words}; bound {_g(bound)} m/s):\n")
        md.append(_table(header, [_row(r) for r in mine]))
    md.append(f"![fastest particle against the spacing]({_plot(directory, rows, default_cfl)})\n")
    return "\n".join(md) + "\n"
