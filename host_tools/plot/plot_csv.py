#!/usr/bin/python3
"""Render columns of a CSV file as a PNG figure (matplotlib, headless).

One tool for every plot the project writes (paper figures, workspace, telemetry), so the host
tools and the simulator only write CSV and call this. Usage:

  plot_csv.py CSV PNG --x t --panel "theta dot (rad/s)=dtheta1,dtheta2,dtheta3" \
      [--panel "LABEL=col,col" ...] [--title TITLE] [--scale col=factor] [--scatter]
  plot_csv.py CSV PNG --heatmap X,Y,Z [--contour LEVEL] [--box XMIN,XMAX,YMIN,YMAX]
      (Z sampled on a full X-Y grid; the box outlines a claimed range, the contour a threshold)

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
    ap.add_argument("--x")
    ap.add_argument("--panel", action="append")
    ap.add_argument("--heatmap", help="X,Y,Z columns on a full grid")
    ap.add_argument("--contour", type=float, default=None)
    ap.add_argument("--box", default=None)
    ap.add_argument("--ylabel", default=None)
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

    if args.heatmap:
        heatmap(args, column)
        return
    if not args.x or not args.panel:
        fail("--x and at least one --panel are needed (or --heatmap)")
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


def heatmap(args, column):
    names = args.heatmap.split(",")
    if len(names) != 3:
        fail("--heatmap takes X,Y,Z")
    xs, ys, zs = (column(n) for n in names)
    ux, uy = sorted(set(xs)), sorted(set(ys))
    if len(ux) * len(uy) != len(zs):
        fail(f"{args.csv}: {names[0]} x {names[1]} is not a full grid")
    ix = {v: i for i, v in enumerate(ux)}
    iy = {v: i for i, v in enumerate(uy)}
    grid = [[float("nan")] * len(ux) for _ in uy]
    for x, y, z in zip(xs, ys, zs):
        grid[iy[y]][ix[x]] = z
    fig, ax = plt.subplots(figsize=(8, 6.5))
    im = ax.imshow(grid, origin="lower", aspect="auto", cmap="viridis",
                   extent=[ux[0], ux[-1], uy[0], uy[-1]])
    fig.colorbar(im, ax=ax, label=names[2])
    if args.contour is not None:
        cs = ax.contour(ux, uy, grid, levels=[args.contour], colors="red", linewidths=1.5)
        ax.clabel(cs, fmt={args.contour: f"{names[2]} = {args.contour:g}"}, fontsize=8)
    if args.box:
        x0, x1, y0, y1 = (float(v) for v in args.box.split(","))
        ax.plot([x0, x1, x1, x0, x0], [y0, y0, y1, y1, y0], "w--", linewidth=1.5,
                label="claimed range")
        ax.legend(loc="upper right", fontsize=8)
    ax.set_xlabel(args.xlabel or names[0])
    ax.set_ylabel(args.ylabel or names[1])
    if args.title:
        ax.set_title(args.title)
    fig.tight_layout()
    fig.savefig(args.png, dpi=110)


if __name__ == "__main__":
    main()
