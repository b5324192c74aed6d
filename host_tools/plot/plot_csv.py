#!/usr/bin/python3
"""Render columns of a CSV file as a PNG figure (matplotlib, headless).

One tool for every plot the project writes (paper figures, workspace, telemetry), so the host
tools and the simulator only write CSV and call this. Usage:

  plot_csv.py CSV PNG --x t --panel "theta dot (rad/s)=dtheta1,dtheta2,dtheta3" \
      [--panel "LABEL=col,col" ...] [--title TITLE] [--scale col=factor] [--scatter]

Each --panel is one subplot sharing the x axis: LABEL is the y-axis label, then the columns.
Exits non-zero with one line naming the problem (missing file, unknown column).
"""
import argparse
import csv
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def fail(msg):
    print(f"plot_csv: error: {msg}", file=sys.stderr)
    sys.exit(2)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("csv")
    ap.add_argument("png")
    ap.add_argument("--x", required=True)
    ap.add_argument("--panel", action="append", required=True)
    ap.add_argument("--title", default="")
    ap.add_argument("--xlabel", default=None)
    ap.add_argument("--scale", action="append", default=[],
                    help="col=factor, multiply a column before plotting (unit change)")
    ap.add_argument("--scatter", action="store_true")
    args = ap.parse_args()

    try:
        with open(args.csv, newline="") as f:
            rows = list(csv.reader(row for row in f if not row.startswith("#")))
    except OSError as e:
        fail(f"cannot read {args.csv}: {e.strerror}")
    if len(rows) < 2:
        fail(f"{args.csv}: no data rows")
    header = [h.strip() for h in rows[0]]
    cols = {h: [] for h in header}
    for lineno, row in enumerate(rows[1:], start=2):
        if len(row) != len(header):
            fail(f"{args.csv}:{lineno}: {len(row)} fields, header has {len(header)}")
        for h, v in zip(header, row):
            try:
                cols[h].append(float(v))
            except ValueError:
                cols[h].append(float("nan"))
    scale = {}
    for s in args.scale:
        name, _, factor = s.partition("=")
        scale[name] = float(factor)

    def column(name):
        if name not in cols:
            fail(f"{args.csv}: no column '{name}' (have: {', '.join(header)})")
        k = scale.get(name, 1.0)
        return [v * k for v in cols[name]]

    x = column(args.x)
    fig, axes = plt.subplots(len(args.panel), 1, sharex=True, squeeze=False,
                             figsize=(9, 2.6 * len(args.panel) + 0.6))
    for ax, panel in zip(axes[:, 0], args.panel):
        label, _, names = panel.rpartition("=")
        for name in [n.strip() for n in names.split(",") if n.strip()]:
            if args.scatter:
                ax.scatter(x, column(name), s=2, label=name)
            else:
                ax.plot(x, column(name), label=name, linewidth=1.2)
        ax.set_ylabel(label or names)
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize=8)
    axes[-1, 0].set_xlabel(args.xlabel or args.x)
    if args.title:
        fig.suptitle(args.title)
    fig.tight_layout()
    fig.savefig(args.png, dpi=110)


if __name__ == "__main__":
    main()
