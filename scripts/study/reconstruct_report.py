"""Reconstruction part of the accuracy study report (issue 6, "Reconstruction sweeps", "Plots").

`section(dir)` reads DIR/reconstruction_voxel.csv (written by `tait study`, see
pipeline/study/study_reconstruct.cpp), draws the PNG plots into DIR and returns the markdown
section that scripts/study/report.py appends to accuracy.md. Every number in the text is computed
from the CSV.

Run with Debian's python3 (matplotlib, numpy); matplotlib uses the Agg backend (no display).
"""

import csv
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402  (after the backend is chosen)
from matplotlib.ticker import FuncFormatter, LogLocator  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from pareto import pareto_front  # noqa: E402  (the folder's shared helper)

CSV_NAME = "reconstruction_voxel.csv"

# Method keys (kernel, smoothing) in table and legend order, with their plot style and label.
METHODS = [
    (("iso", "n/a"), dict(marker="o", color="tab:blue"), "iso"),
    (("aniso", "on"), dict(marker="^", color="tab:red"), "aniso, smoothing on"),
    (("aniso", "off"), dict(marker="v", color="tab:orange"), "aniso, smoothing off"),
    (("openvdb", "n/a"), dict(marker="s", color="tab:green"), "OpenVDB particle surfacer"),
]
METHOD_LABEL = {key: label for key, _, label in METHODS}

# What each shipped_default value of the CSV means (the command that uses it).
DEFAULT_LABEL = {
    "default": "shipped default (the library's, which every command starts from)",
    "iso_default": "`--kernel iso` default",
}
# Where each default's label goes (offset in points, horizontal alignment), so that defaults
# close together on a plot do not write over each other.
DEFAULT_OFFSET = {
    "default": ((9, 7), "left"),
    "iso_default": ((9, -13), "left"),
}
DEFAULT_SHORT = {
    "default": "default",
    "iso_default": "--kernel iso default",
}

SHAPE_TITLE = {
    "sphere": "Analytic sphere",
    "box": "Jittered box",
    "dam_break": "Dam-break frame",
}

# The plots, one per question: (shape, metric column, y transform, y label, question, file stem).
PLOTS = [
    ("sphere", "rms_distance", abs, "RMS distance from the equivalent sphere (spacings dx)",
     "How close to a curved surface does each setting get?", "sphere_rms"),
    ("sphere", "volume_error", lambda v: 100 * abs(v), "|volume error| (% of N dx³)",
     "How much volume does each setting add or lose on a curved surface?", "sphere_volume"),
    ("box", "bumpiness", abs, "top-face bumpiness: RMS from best-fit plane (dx)",
     "How flat does a noisy flat surface come out?", "box_bumpiness"),
    ("box", "rms_distance", abs, "RMS distance from the true box surface (dx)",
     "How close to a box with sharp edges does each setting get?", "box_rms"),
    ("box", "volume_error", lambda v: 100 * abs(v), "|volume error| (% of box volume)",
     "How much volume does each setting add or lose on a box?", "box_volume"),
    ("dam_break", "volume_error", lambda v: 100 * abs(v), "|volume error| (% of N m / ρ0)",
     "How much volume does a real frame gain or lose?", "dam_break_volume"),
]

NUMERIC = ["voxel_size", "volume_error", "rms_distance", "bumpiness", "triangles", "seconds",
           "peak_memory_mb", "particles", "vertices", "components", "mean_offset", "repeats",
           "seconds_median", "particles_per_second", "rss_before_mb", "peak_increase_mb",
           "threads"]


def _float(text):
    try:
        return float(text)
    except (TypeError, ValueError):
        return math.nan


def read_rows(directory):
    """The CSV rows as dicts, numeric columns as floats (NaN where "nan" or absent)."""
    path = os.path.join(directory, CSV_NAME)
    if not os.path.exists(path):
        return []
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    for r in rows:
        for c in NUMERIC:
            r[c] = _float(r.get(c))
        for c in ("closed", "manifold"):
            r[c] = r.get(c) == "true"
        r["key"] = (r["kernel"], r["smoothing"])
        r.setdefault("shipped_default", "none")
    return rows


def ok(v):
    return v is not None and not math.isnan(v)


def g(v, digits=3):
    """A number in `digits` significant digits (no exponent for ordinary magnitudes)."""
    if not ok(v):
        return "–"
    if v == 0:
        return "0"
    if abs(v) >= 10 ** digits or abs(v) < 1e-3:
        return f"{v:.{digits - 1}e}"
    return f"{v:.{digits}g}" if abs(v) < 10 ** (digits - 1) else f"{v:.0f}"


def method_name(r):
    return f"{METHOD_LABEL.get(r['key'], r['kernel'])} at {g(r['voxel_size'])} dx"


def _tick(v, _pos=None):
    return f"{v:g}"


def log_axes(ax):
    """Log scales on both axes with plain-number labels on the 1-2-5 ticks too (the data span
    less than two decades, where the powers of ten alone leave an axis unlabelled)."""
    ax.set_xscale("log")
    ax.set_yscale("log")
    for axis in (ax.xaxis, ax.yaxis):
        axis.set_major_formatter(FuncFormatter(_tick))
        axis.set_minor_locator(LogLocator(base=10, subs=(2.0, 5.0)))
        axis.set_minor_formatter(FuncFormatter(_tick))
        axis.set_tick_params(which="minor", labelsize=7)


def plot_question(rows, shape, metric, transform, ylabel, question, path):
    """Error against seconds on log axes, one marker style per method, voxel sizes annotated,
    the Pareto front as a step line and the shipped defaults as stars. Returns the points used
    (cost, error, row) and the front, or None when there is nothing to plot."""
    points = []
    for r in rows:
        if r["shape"] != shape or not ok(r[metric]) or not ok(r["seconds"]):
            continue
        e = transform(r[metric])
        if e > 0 and r["seconds"] > 0:
            points.append((r["seconds"], e, r))
    if not points:
        return None
    front = pareto_front(points)
    fig, ax = plt.subplots(figsize=(7.5, 5.2))
    for key, style, label in METHODS:
        pts = [p for p in points if p[2]["key"] == key]
        if not pts:
            continue
        pts.sort(key=lambda p: -p[2]["voxel_size"])
        ax.plot([p[0] for p in pts], [p[1] for p in pts], linestyle=":", linewidth=0.8,
                markersize=7, label=label, zorder=6, **style)
        for p in pts:
            ax.annotate(g(p[2]["voxel_size"], 2), (p[0], p[1]), textcoords="offset points",
                        xytext=(5, 4), fontsize=7, color=style["color"], zorder=8)
    fx = [p[0] for p in front]
    fy = [p[1] for p in front]
    ax.step(fx, fy, where="post", color="black", linewidth=1.2, alpha=0.6,
            label="Pareto front (no setting both faster and more accurate)")
    ax.plot(fx, fy, linestyle="none", marker="o", markersize=12, markerfacecolor="none",
            markeredgecolor="black", alpha=0.6)
    for p in points:
        d = p[2]["shipped_default"]
        if d in DEFAULT_SHORT:
            ax.plot([p[0]], [p[1]], marker="*", markersize=24, color="gold",
                    markeredgecolor="black", zorder=4)
            offset, align = DEFAULT_OFFSET.get(d, ((9, -13), "left"))
            ax.annotate(DEFAULT_SHORT[d], (p[0], p[1]), textcoords="offset points",
                        xytext=offset, ha=align, fontsize=8, fontweight="bold", zorder=7)
    log_axes(ax)
    ax.margins(0.08)
    ax.set_xlabel("wall time per frame (s)")
    ax.set_ylabel(ylabel)
    ax.set_title(f"{SHAPE_TITLE[shape]}: {question}\n(numbers: voxel size in spacings dx; "
                 "★ shipped default)", fontsize=9)
    ax.grid(True, which="both", alpha=0.25)
    ax.legend(fontsize=7, loc="best")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return points, front


def plot_cost(rows, shape, path):
    """Seconds and peak memory against voxel size, per method (log axes)."""
    sel = [r for r in rows if r["shape"] == shape and ok(r["seconds"])]
    if not sel:
        return False
    fig, axes = plt.subplots(1, 2, figsize=(10, 4.2))
    for key, style, label in METHODS:
        pts = sorted((r for r in sel if r["key"] == key), key=lambda r: r["voxel_size"])
        if not pts:
            continue
        v = [r["voxel_size"] for r in pts]
        axes[0].plot(v, [r["seconds"] for r in pts], label=label, **style)
        axes[1].plot(v, [r["peak_memory_mb"] for r in pts], label=label, **style)
        for r in pts:
            if r["shipped_default"] in DEFAULT_SHORT:
                for ax, c in ((axes[0], "seconds"), (axes[1], "peak_memory_mb")):
                    ax.plot([r["voxel_size"]], [r[c]], marker="*", markersize=20, color="gold",
                            markeredgecolor="black", zorder=1)
    for ax, yl in ((axes[0], "wall time per frame (s)"), (axes[1], "peak resident memory (MB)")):
        log_axes(ax)
        ax.set_xlabel("voxel size (spacings dx)")
        ax.set_ylabel(yl)
        ax.grid(True, which="both", alpha=0.25)
        ax.invert_xaxis()
    axes[0].legend(fontsize=7)
    n = int(sel[0]["particles"]) if ok(sel[0]["particles"]) else 0
    fig.suptitle(f"{SHAPE_TITLE[shape]} ({n} particles): cost against voxel size "
                 "(★ shipped default)", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return True


def table(rows, shape):
    """Markdown table of one shape's rows."""
    sel = [r for r in rows if r["shape"] == shape]
    order = {key: i for i, (key, _, _) in enumerate(METHODS)}
    sel.sort(key=lambda r: (order.get(r["key"], 99), -r["voxel_size"]))
    analytic = shape != "dam_break"
    head = ["method", "voxel (dx)", "volume error"]
    if analytic:
        head += ["RMS distance (dx)", "mean offset (dx)"]
    if shape == "box":
        head += ["bumpiness (dx)"]
    head += ["triangles", "seconds", "peak MB (case +MB)", "closed / manifold", "default"]
    out = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in sel:
        cells = [METHOD_LABEL.get(r["key"], r["kernel"]), g(r["voxel_size"]),
                 f"{100 * r['volume_error']:+.2f}%" if ok(r["volume_error"]) else "–"]
        if analytic:
            cells += [g(r["rms_distance"]),
                      f"{r['mean_offset']:+.3f}" if ok(r["mean_offset"]) else "–"]
        if shape == "box":
            cells += [g(r["bumpiness"])]
        cells += [str(int(r["triangles"])) if ok(r["triangles"]) else "–", g(r["seconds"]),
                  f"{g(r['peak_memory_mb'])} (+{g(r['peak_increase_mb'], 2)})"
                  if ok(r["peak_increase_mb"]) else g(r["peak_memory_mb"]),
                  f"{'yes' if r['closed'] else 'NO'} / {'yes' if r['manifold'] else 'NO'}",
                  "★ " + DEFAULT_SHORT[r["shipped_default"]]
                  if r["shipped_default"] in DEFAULT_SHORT else ""]
        out.append("| " + " | ".join(cells) + " |")
    return "\n".join(out)


def timing_noise(rows):
    """Typical relative spread of repeated calls: the median over the cases of (median call /
    fastest call - 1), or NaN when no case was repeated."""
    spreads = sorted(r["seconds_median"] / r["seconds"] - 1 for r in rows
                     if r["repeats"] > 2 and ok(r["seconds_median"]) and r["seconds"] > 0)
    return spreads[len(spreads) // 2] if spreads else math.nan


def read_front(points, front, metric_words, unit, noise):
    """Sentences on one plot: the front, and where each shipped default stands against it.
    Times within `noise` (relative) of each other are called equal."""
    words = []
    parts = [f"{method_name(p[2])} ({g(p[0])} s, {g(p[1])}{unit})" for p in front]
    words.append(f"Pareto front for {metric_words}: " + "; ".join(parts) + ".")
    for p in points:
        d = p[2]["shipped_default"]
        if d not in DEFAULT_SHORT:
            continue
        if any(q[2] is p[2] for q in front):
            words.append(f"The {DEFAULT_LABEL[d]} ({method_name(p[2])}) is on the front.")
            continue
        better = [q for q in points if q[0] <= p[0] and q[1] <= p[1] and q[2] is not p[2]]
        if better:
            b = min(better, key=lambda q: q[1])
            speed = ("is about as fast (within the timing noise)"
                     if ok(noise) and b[0] > p[0] * (1 - noise) else "is faster")
            words.append(
                f"The {DEFAULT_LABEL[d]} ({method_name(p[2])}, {g(p[0])} s, {g(p[1])}{unit}) "
                f"is off the front on this measure: {method_name(b[2])} {speed} and better "
                f"({g(b[0])} s, {g(b[1])}{unit}).")
        else:
            words.append(f"The {DEFAULT_LABEL[d]} ({method_name(p[2])}) is off the front but "
                         "no single setting is both faster and better.")
    return " ".join(words)


def find(rows, shape, key, voxel):
    for r in rows:
        if r["shape"] == shape and r["key"] == key and abs(r["voxel_size"] - voxel) < 1e-9:
            return r
    return None


def halving(rows, shape, metric, transform, metric_words, unit):
    """'Halving the voxel costs Nx and changes the error by M%' per method, coarsest vs half."""
    out = []
    voxels = sorted({r["voxel_size"] for r in rows if r["shape"] == shape}, reverse=True)
    if len(voxels) < 2:
        return ""
    coarse = voxels[0]
    half = min(voxels, key=lambda v: abs(v - coarse / 2))
    if half == coarse:
        return ""
    for key, _, label in METHODS:
        a, b = find(rows, shape, key, coarse), find(rows, shape, key, half)
        if not a or not b or not ok(a[metric]) or not ok(b[metric]) or not a["seconds"]:
            continue
        ea, eb = transform(a[metric]), transform(b[metric])
        change = (eb / ea - 1) * 100 if ea > 0 else math.nan
        out.append(f"{label}: ×{g(b['seconds'] / a['seconds'], 2)} time, {metric_words} "
                   f"{g(ea)} → {g(eb)}{unit} ({change:+.0f}%)")
    if not out:
        return ""
    return (f"Going from {g(coarse)} dx to {g(half)} dx voxels on the {shape.replace('_', '-')}: "
            + "; ".join(out) + ".")


def smoothing_effect(rows):
    """Anisotropic smoothing on against off, per voxel size: error and time ratios."""
    out = []
    for shape, metric, words in (("box", "bumpiness", "top-face bumpiness"),
                                 ("box", "volume_error", "box |volume error|"),
                                 ("sphere", "rms_distance", "sphere RMS distance"),
                                 ("sphere", "volume_error", "sphere |volume error|")):
        ratios = []
        for r in rows:
            if r["shape"] != shape or r["key"] != ("aniso", "on"):
                continue
            off = find(rows, shape, ("aniso", "off"), r["voxel_size"])
            if off and ok(r[metric]) and ok(off[metric]) and off[metric] != 0:
                ratios.append((abs(r[metric] / off[metric]),
                               r["seconds"] / off["seconds"] if off["seconds"] else math.nan))
        if ratios:
            e = [x[0] for x in ratios]
            t = [x[1] for x in ratios if ok(x[1])]
            out.append(f"×{g(min(e), 2)}–×{g(max(e), 2)} the {words} at "
                       f"×{g(min(t), 2)}–×{g(max(t), 2)} the time")
    if not out:
        return ""
    return ("Anisotropic smoothing (Yu & Turk eq. 6 with the library's λ, against λ = 0), over "
            "the voxel sizes: smoothing on gives " + "; ".join(out) + " of smoothing off.")


def best_voxel(rows, shape, metric, words):
    """Per method, the voxel size with the smallest error, when it is not the finest one: a
    coarse grid low-pass filters the field, so finer is not always smoother."""
    out = []
    for key, _, label in METHODS:
        sel = [r for r in rows if r["shape"] == shape and r["key"] == key and ok(r[metric])]
        if len(sel) < 2:
            continue
        best = min(sel, key=lambda r: abs(r[metric]))
        finest = min(sel, key=lambda r: r["voxel_size"])
        if best is not finest:
            out.append(f"{label} at {g(best['voxel_size'])} dx ({g(abs(best[metric]))} dx, "
                       f"{g(abs(finest[metric]))} dx at {g(finest['voxel_size'])} dx)")
    if not out:
        return ""
    return (f"The least {words} is not at the finest voxel for: " + "; ".join(out)
            + ". Likely cause: a coarser grid smooths the colour field between its samples, "
            "a finer one resolves the field's own bumps.")


def sign_changes(rows):
    """Methods whose signed volume error changes sign across voxel sizes: there a near-zero
    |volume error| is a crossing, not a converged answer."""
    out = []
    for shape in ("sphere", "box", "dam_break"):
        for key, _, label in METHODS:
            v = [r["volume_error"] for r in rows
                 if r["shape"] == shape and r["key"] == key and ok(r["volume_error"])]
            if v and min(v) < 0 < max(v):
                out.append(f"{label} on the {shape.replace('_', '-')} "
                           f"({100 * min(v):+.2f}% to {100 * max(v):+.2f}%)")
    if not out:
        return ""
    return ("The signed volume error changes sign across voxel sizes for " + "; ".join(out)
            + ": a near-zero |volume error| on the log plots there is a crossing of zero, not a "
            "better method.")


def topology(rows):
    bad = [r for r in rows if not (r["closed"] and r["manifold"])]
    if not bad:
        return f"All {len(rows)} meshes are closed and manifold."
    names = "; ".join(f"{r['shape']} {method_name(r)}" for r in bad)
    return f"{len(bad)} of {len(rows)} meshes are not closed and manifold: {names}."


def dam_break_cost(rows):
    sel = [r for r in rows if r["shape"] == "dam_break"]
    if not sel:
        return ""
    words = []
    for r in sel:
        if r["shipped_default"] in DEFAULT_SHORT:
            words.append(f"the {DEFAULT_LABEL[r['shipped_default']]} ({method_name(r)}) takes "
                         f"{g(r['seconds'])} s and {g(r['peak_memory_mb'])} MB peak for "
                         f"{int(r['particles'])} particles "
                         f"({g(r['particles_per_second'])} particles/s), volume "
                         f"{100 * r['volume_error']:+.2f}%")
    fastest = min(sel, key=lambda r: r["seconds"])
    slowest = max(sel, key=lambda r: r["seconds"])
    words.append(f"the cheapest setting is {method_name(fastest)} ({g(fastest['seconds'])} s), "
                 f"the dearest {method_name(slowest)} ({g(slowest['seconds'])} s, "
                 f"{g(slowest['peak_memory_mb'])} MB)")
    return "On the dam-break frame " + "; ".join(words) + "."


def section(directory):
    """Draws the reconstruction plots into `directory` and returns the markdown section."""
    rows = read_rows(directory)
    md = ["## Reconstruction: voxel size × kernel × anisotropic smoothing", ""]
    if not rows:
        md.append(f"No reconstruction results ({CSV_NAME} is missing or empty).")
        return "\n".join(md) + "\n"
    threads = {int(r["threads"]) for r in rows if ok(r["threads"])}
    scopes = {r.get("memory_scope", "") for r in rows}
    repeats = [r["repeats"] for r in rows if ok(r["repeats"])] or [math.nan]
    details = {}
    for r in rows:
        details.setdefault(r["shape"], r.get("detail", ""))
    md += [
        "Each input is reconstructed at every voxel size with the isotropic kernel, Yu & Turk's "
        "anisotropic kernel with and without the Laplacian smoothing of kernel centres "
        "(λ = 0 turns it off), and OpenVDB's particle surfacer (union of spheres of radius 1 dx, "
        "the baseline). Lengths are in particle spacings dx, volume errors are signed and "
        "relative. Seconds are the wall time of one reconstruction call, the fastest of "
        f"{g(min(repeats), 2)}–{g(max(repeats), 2)} repeated calls (short calls are repeated "
        f"more), on {', '.join(map(str, sorted(threads)))} thread(s); peak memory is the "
        "process's peak resident set during the case "
        + ("(VmHWM reset before each case; in brackets its rise above the resident set before "
           "the case, which holds the input particles)."
           if scopes == {"case"} else
           "(VmHWM could not be reset for some cases: those show the process-wide peak).")
        + " The plots show error against time on log axes; the step line is the Pareto front "
        "(the settings no other setting beats on both), stars mark the shipped defaults.",
        "",
        "Inputs and references:",
        "",
    ]
    refs = {
        "sphere": "volume against the particles' volume N m / ρ0 = N dx³, distance from the "
                  "sphere of that volume (the equivalent sphere, as the reconstruction tests); "
                  "mean offset = mean signed radial distance (> 0: outside), the bias part of "
                  "the RMS",
        "box": "volume against the box the particles fill, distance from that box's surface "
               "(nearest face, edge or corner), bumpiness = RMS distance of the top-face "
               "vertices from their least-squares plane; mean "
               "offset = their mean height above the box top",
        "dam_break": "no analytic surface: volume against N m / ρ0, the fluid's volume at "
                     "rest density (the frame's mean cached density, above, is a summation "
                     "density and reads low at the free surface)",
    }
    for shape in ("sphere", "box", "dam_break"):
        if shape in details:
            md.append(f"- **{shape}**: {details[shape]}; {refs[shape]}.")
    md.append("")

    noise = timing_noise(rows)
    if ok(noise):
        md += [f"Timing noise: the median of a case's repeated calls is typically "
               f"{100 * noise:.0f}% slower than the fastest (median over the cases), so "
               "settings whose times differ by less than that cost the same.", ""]
    readings = []
    for shape, metric, transform, ylabel, question, stem in PLOTS:
        png = f"reconstruction_{stem}.png"
        res = plot_question(rows, shape, metric, transform, ylabel, question,
                            os.path.join(directory, png))
        if res is None:
            continue
        points, front = res
        unit = "%" if metric == "volume_error" else " dx"
        words = {"rms_distance": "RMS distance", "volume_error": "|volume error|",
                 "bumpiness": "bumpiness"}[metric]
        readings.append((shape, png, question,
                         read_front(points, front, f"{shape} {words}", unit, noise)))

    for shape in ("sphere", "box", "dam_break"):
        if shape not in details:
            continue
        md += [f"### {SHAPE_TITLE[shape]}", "", table(rows, shape), ""]
        for s, png, question, text in readings:
            if s == shape:
                md += [f"![{question}]({png})", "", text, ""]
        cost_png = f"reconstruction_{shape}_cost.png"
        if shape == "dam_break" and plot_cost(rows, shape, os.path.join(directory, cost_png)):
            md += [f"![cost against voxel size]({cost_png})", ""]

    md += ["### Reading", ""]
    for line in (
        halving(rows, "sphere", "rms_distance", abs, "RMS distance", " dx"),
        halving(rows, "box", "bumpiness", abs, "bumpiness", " dx"),
        halving(rows, "dam_break", "volume_error", lambda v: 100 * abs(v), "|volume error|", "%"),
        best_voxel(rows, "box", "bumpiness", "box bumpiness"),
        best_voxel(rows, "sphere", "rms_distance", "sphere RMS distance"),
        smoothing_effect(rows),
        sign_changes(rows),
        dam_break_cost(rows),
        topology(rows),
    ):
        if line:
            md += [f"- {line}"]
    md.append("")
    return "\n".join(md) + "\n"


if __name__ == "__main__":
    import sys

    print(section(sys.argv[1] if len(sys.argv) > 1 else "."))


THIN_CSV = "reconstruction_thin.csv"


def thin_section(directory):
    """The thin-feature sweep (reconstruction_thin.csv) as a markdown section."""
    path = os.path.join(directory, THIN_CSV)
    if not os.path.exists(path):
        return ""
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        return ""
    groups = {}
    for r in rows:
        groups.setdefault((r["kernel"], r["thin_features"], float(r["voxel_size"])), []).append(r)
    md = ["## Reconstruction: thin sheets", "",
          "A one-particle sheet, 40 x 40 at 1 cm, at tilts 0, 10, 30 and 45 degrees about z and "
          "a generic orientation, each at several offsets against the voxel lattice "
          f"({len(rows)} cases; docs/reconstruction.md, \"Thin features\"). A case is whole "
          "when its mesh is one closed, manifold component; area is against twice the sheet's.",
          "",
          "| kernel | thin_features | voxel (dx) | whole | worst pieces | area ratio | voxel used (dx) | mean s |",
          "|---|---|---|---|---|---|---|---|"]
    for (kernel, thin, voxel), v in sorted(groups.items(), key=lambda kv: (kv[0][0], kv[0][1], -kv[0][2])):
        whole = sum(1 for r in v if r["components"] == "1" and r["closed"] == "yes"
                    and r["manifold"] == "yes")
        worst = max(int(r["components"]) for r in v)
        areas = [float(r["area_ratio"]) for r in v]
        used = sorted({float(r["voxel_used"]) for r in v})
        secs = sum(float(r["seconds"]) for r in v) / len(v)
        star = " ★" if any(r["shipped_default"] == "default" for r in v) else ""
        md.append(f"| {kernel} | {thin}{star} | {g(voxel)} | {whole}/{len(v)} | {worst} | "
                  f"{g(min(areas))}–{g(max(areas))} | {', '.join(g(u) for u in used)} | "
                  f"{g(secs, 2)} |")
    md += ["", "★ the shipped default."]
    return "\n".join(md) + "\n"
