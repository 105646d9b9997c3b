"""What the study's report sections share: reading a CSV of the study, its numbers, and
Markdown tables. Imported by validation_report.py and impacts_report.py (each puts this folder on
the module path first)."""
import csv
import math
import os


def read(path):
    """The rows of the CSV at `path` as dicts, or None when it is absent."""
    if not os.path.exists(path):
        return None
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def num(text):
    """A CSV cell as a float (NaN when it is empty or not a number)."""
    try:
        return float(text)
    except (TypeError, ValueError):
        return math.nan


def g(value, digits=3):
    """`value` with `digits` significant digits, a dash when it is not finite."""
    return "—" if not math.isfinite(value) else f"{value:.{digits}g}"


def table(header, rows):
    """A Markdown table."""
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(row) + " |" for row in rows]
    return "\n".join(lines) + "\n"


def save_figure(fig, directory, name):
    """Lays out `fig`, writes it to DIRECTORY/NAME and returns NAME (the caller closes it)."""
    fig.tight_layout()
    fig.savefig(os.path.join(directory, name))
    return name
