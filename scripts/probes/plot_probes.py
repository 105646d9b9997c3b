#!/usr/bin/env python3
"""Plots a tait run's probes against time: OUT/probes.csv, one panel per kind of probe
(pressure and wall pressure in Pa, heights and fronts in m), with an optional reference CSV drawn beside them.

Run by `tait probes OUT --plot FILE.png [--reference REF.csv]` (docs/pipeline.md); usable on its
own:  plot_probes.py PROBES.csv RUN.json|- OUT.png [REF.csv]

The reference CSV has the same shape as probes.csv ("time,<name>,...", SI units): each of its
columns whose name is a probe's is drawn on that probe's panel as markers; other columns are
ignored (and listed on stderr).
"""
import csv
import json
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

UNITS = {"pressure": "pressure (Pa)", "height": "height above the floor (m)", "front": "front (m)"}


def read_columns(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    if not rows or rows[0][0] != "time":
        raise SystemExit(f"{path}: line 1: expected a header starting with 'time'")
    header = rows[0]
    columns = {name: [] for name in header}
    for number, row in enumerate(rows[1:], start=2):
        if len(row) != len(header):
            raise SystemExit(f"{path}: line {number}: {len(row)} fields, the header has {len(header)}")
        for name, cell in zip(header, row):
            try:
                columns[name].append(float(cell))
            except ValueError:
                raise SystemExit(f"{path}: line {number}: column '{name}': not a number: {cell!r}")
    return header, columns


def main(argv):
    if len(argv) not in (4, 5):
        raise SystemExit(__doc__)
    probes_csv, run_json, out_png = argv[1:4]
    header, data = read_columns(probes_csv)
    kinds = {}
    if run_json != "-":
        with open(run_json) as f:
            for probe in json.load(f).get("probes", []):
                kinds[probe["name"]] = probe["type"]
    names = header[1:]
    groups = []
    for kind in ("pressure", "height", "front", None):
        # A wall's pressure shares the pressure panel.
        members = [n for n in names
                   if (kinds.get(n) == "wall_pressure" and kind == "pressure") or kinds.get(n) == kind]
        if members:
            groups.append((kind, members))
    reference = None
    if len(argv) == 5:
        ref_header, reference = read_columns(argv[4])
        unused = [n for n in ref_header[1:] if n not in names]
        if unused:
            print(f"plot_probes: {argv[4]}: columns {', '.join(unused)} name no probe", file=sys.stderr)
    fig, axes = plt.subplots(len(groups), 1, figsize=(9, 3.2 * len(groups)), sharex=True, squeeze=False)
    for ax, (kind, members) in zip(axes[:, 0], groups):
        for name in members:
            line, = ax.plot(data["time"], data[name], label=name, linewidth=1.2)
            if reference is not None and name in reference:
                ax.plot(reference["time"], reference[name], "o", markersize=3, color=line.get_color(),
                        markerfacecolor="none", label=f"{name} (reference)")
        ax.set_ylabel(UNITS.get(kind, "value"))
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8, ncol=min(4, 2 * len(members)))
    axes[-1, 0].set_xlabel("time (s)")
    fig.suptitle(probes_csv, fontsize=9)
    fig.tight_layout()
    fig.savefig(out_png, dpi=120)


if __name__ == "__main__":
    main(sys.argv)
