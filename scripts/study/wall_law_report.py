"""The bed-friction section of the study's accuracy.md: the effect wall_law (the law of the wall,
Spalding 1961) on the 2-D column against Martin & Moyce and on SPHERIC Test 2, beside the same
cases with free-slip walls.

Imported by report.py (section(directory) returns the Markdown, or "" without the CSVs); it
draws dam_break_wall_law.png into the study's folder.
"""
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import study_tables  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
MARTIN_MOYCE = os.path.join(HERE, "..", "..", "data", "reference", "martin_moyce_1952_n2.csv")

_read = study_tables.read
_num = study_tables.num
_g = study_tables.g
_table = study_tables.table


def _key(r):
    return (r["solver"], r["spacing"])


def _column_table(free, law):
    by_key = {_key(r): r for r in free}
    header = ["solver", "spacing (mm)", "RMS of Z, T ≤ 3: free-slip → wall law",
              "RMS of Z, all nine", "bias of Z", "wall time (s)"]
    body = []
    for r in law:
        f = by_key.get(_key(r))
        if f is None:
            continue
        body.append([r["solver"], f"{1000 * _num(r['spacing']):.3g}",
                     f"{_g(_num(f['rms_error_early']))} → {_g(_num(r['rms_error_early']))}",
                     f"{_g(_num(f['rms_error']))} → {_g(_num(r['rms_error']))}",
                     f"{_num(f['bias']):+.2f} → {_num(r['bias']):+.2f}",
                     f"{_g(_num(f['wall_seconds']))} → {_g(_num(r['wall_seconds']))}"])
    return _table(header, body)


def _spheric_table(free, law):
    by_key = {_key(r): r for r in free}
    header = ["solver", "spacing (mm)"] + [
        f"{sensor} {what}: free-slip → wall law" for sensor in ("P1", "P1_wall")
        for what in ("impact", "plateau")] + ["wall time (s)"]
    body = []
    for r in law:
        f = by_key.get(_key(r))
        if f is None:
            continue
        cells = [r["solver"], f"{1000 * _num(r['spacing']):.3g}"]
        for sensor in ("P1", "P1_wall"):
            for what in ("impact", "plateau"):
                k = f"{sensor}_{what}"
                cells.append(f"{_g(_num(f[k]))} ({100 * _num(f[k + '_error']):+.1f}%) → "
                             f"{_g(_num(r[k]))} ({100 * _num(r[k + '_error']):+.1f}%)")
        cells.append(f"{_g(_num(f['wall_seconds']))} → {_g(_num(r['wall_seconds']))}")
        body.append(cells)
    return _table(header, body)


def _plot(directory, free_series, law_series):
    """The WCSPH fronts at each spacing, free-slip dashed and with the wall law solid."""
    fig, ax = plt.subplots(figsize=(8, 4.5), dpi=110)
    spacings = sorted({r["spacing"] for r in law_series if r["solver"] == "wcsph"}, key=_num)
    for spacing in spacings:
        law = [r for r in law_series if r["solver"] == "wcsph" and r["spacing"] == spacing]
        free = [r for r in free_series if r["spacing"] == spacing]
        line, = ax.plot([_num(r["T"]) for r in law], [_num(r["Z_sim"]) for r in law],
                        linewidth=1.3, label=f"wall law, dx = {1000 * _num(spacing):.3g} mm")
        ax.plot([_num(r["T"]) for r in free], [_num(r["Z_sim"]) for r in free], "--",
                linewidth=0.9, color=line.get_color(), label="free-slip, same dx")
    reference = _read(MARTIN_MOYCE) or []
    ax.plot([_num(r["T"]) for r in reference], [_num(r["Z"]) for r in reference], "ko",
            markersize=4, label="Martin & Moyce 1952")
    ax.set_xlabel("T = t sqrt(2 g / a)")
    ax.set_ylabel("Z = front / a")
    ax.set_title("2-D column, WCSPH: the front with the law of the wall and with free-slip walls",
                 fontsize=9)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7)
    name = study_tables.save_figure(fig, directory, "dam_break_wall_law.png")
    plt.close(fig)
    return name


def section(directory):
    md = []
    free = _read(os.path.join(directory, "dam_break_front_solvers.csv"))
    law = _read(os.path.join(directory, "dam_break_front_wall_law.csv"))
    if free and law:
        md += ["## Bed friction: the law of the wall (`wall_law`)\n",
               "The dam-break column again, with the effect `wall_law` on the floor and the end "
               "walls (the slab's z faces are `container.slip`: they stand for the symmetry "
               "planes of the 2-D flow), against the same runs with free-slip walls. Each cell "
               "is free-slip → wall law.\n", _column_table(free, law)]
        free_series = _read(os.path.join(directory, "dam_break_front_series.csv")) or []
        law_series = _read(os.path.join(directory, "dam_break_front_wall_law_series.csv")) or []
        if free_series and law_series:
            md.append(f"![the front with and without the wall law]"
                      f"({_plot(directory, free_series, law_series)})\n")
    free = _read(os.path.join(directory, "spheric_test2.csv"))
    law = _read(os.path.join(directory, "spheric_test2_wall_law.csv"))
    if free and law:
        md += ["SPHERIC Test 2 with the law of the wall on the tank and the obstacle, against "
               "the same spacing with free-slip walls (measured P1: impact "
               f"{_g(_num(free[0]['P1_impact_exp']), 4)}, plateau "
               f"{_g(_num(free[0]['P1_plateau_exp']))}).\n", _spheric_table(free, law)]
    return "\n".join(md) + "\n" if md else ""
