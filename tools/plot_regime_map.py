#!/usr/bin/python3
"""Figures of a regime-map study folder (written by `bagnold study regime-map --out DIR`).

Usage:
    /usr/bin/python3 tools/plot_regime_map.py DIR [--format png|pdf|svg]

Reads DIR/regime_map.csv (required) and DIR/boundary.csv (optional) and writes, each file
atomically (a temporary file in the same folder, then os.replace), into DIR/figures/:

  regime_map.<fmt>       x = nu, y = log10 k*: one marker per soft point, coloured and shaped by
                         its regime; the boundary k*_c(nu) with its low/high band (crossed series;
                         series that are inertial everywhere or never inertial get an open arrow at
                         the edge of their sweep); contours of log10(t_c omega) when the map has at
                         least 3 distinct nu and k*, else the values written next to the points.
  stress_vs_kstar.<fmt>  left: tau* against k* for each nu with error bars, the hard limit as a
                         dashed line with a shaded +-err band; right: tau d/K against k* (log-log)
                         with slope guides -1, -1/2 and 0 (Campbell 2002, JFM 465).

NaN cells, a single series, a failed hard case (no hard limit) and series missing from
boundary.csv are drawn as far as the data allows. Prints the path of every file written; exits
with status 2 and a message when DIR or DIR/regime_map.csv is missing.

Only the standard library, numpy and matplotlib (Agg backend) are used.
"""

import argparse
import csv
import math
import os
import sys
import tempfile

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402  (the backend must be chosen first)
import matplotlib.tri as mtri  # noqa: E402
import numpy as np  # noqa: E402

# Every regime the classifier can give, in legend order, with a fixed look so that figures of
# different studies compare at a glance.
REGIMES = {
    "inertial": {"color": "tab:green", "marker": "o"},
    "elastic-inertial": {"color": "tab:orange", "marker": "s"},
    "elastic-quasistatic": {"color": "tab:red", "marker": "D"},
    "hard-model-fails": {"color": "black", "marker": "X"},
    "no-data": {"color": "tab:gray", "marker": "x"},
}
UNKNOWN_REGIME = {"color": "tab:purple", "marker": "?"}


def number(text):
    """A CSV cell as a float: empty, 'nan' or unreadable cells are NaN ('inf' stays inf)."""
    try:
        return float(text)
    except (TypeError, ValueError):
        return math.nan


def read_table(path):
    """The rows of a CSV file as dicts of text (RFC 4180, via the csv module)."""
    with open(path, newline="", encoding="utf-8-sig") as f:
        return list(csv.DictReader(f))


class Point:
    """One row of regime_map.csv, with the numbers the figures use."""

    NUMBERS = ("nu", "kstar", "tau_bagnold", "tau_bagnold_err", "tau_elastic", "tau_elastic_err",
               "tc_omega", "tau_hard", "tau_hard_err")

    def __init__(self, row):
        self.series = row.get("series", "") or ""
        self.regime = row.get("regime", "") or "no-data"
        self.hard_state = row.get("hard_state", "") or ""
        for name in self.NUMBERS:
            setattr(self, name, number(row.get(name)))
        self.x = self.nu  # where the map draws it: nu, moved aside when series share a nu (dodge_series)

    @property
    def placed(self):
        """Whether the point has a place on the map (finite nu and positive finite k*)."""
        return math.isfinite(self.nu) and math.isfinite(self.kstar) and self.kstar > 0


def group_series(points):
    """{series: [points sorted by k*]}, ordered by nu then name."""
    groups = {}
    for p in points:
        groups.setdefault(p.series, []).append(p)
    for members in groups.values():
        members.sort(key=lambda p: (p.kstar if math.isfinite(p.kstar) else math.inf))

    def key(item):
        nus = [p.nu for p in item[1] if math.isfinite(p.nu)]
        return (nus[0] if nus else math.inf, item[0])

    return dict(sorted(groups.items(), key=key))


def dodge_series(groups):
    """Series that share a nu (another swept key, such as engine.dt_fraction, tells them apart) are
    drawn side by side around it instead of on top of each other. Returns {series: x offset} for the
    series that share a nu (the middle one of an odd number has offset 0), and {nu: [their names, left
    to right]}."""
    by_nu = {}
    for name, members in groups.items():
        nu = series_nu(members)
        if math.isfinite(nu):
            by_nu.setdefault(nu, []).append(name)
    nus = sorted(by_nu)
    gaps = [b - a for a, b in zip(nus, nus[1:]) if b > a]
    width = 0.15 * min(gaps) if gaps else 0.01  # narrow: the points must still read as that nu
    offsets, shared = {}, {}
    for nu, names in by_nu.items():
        k = len(names)
        if k == 1:
            continue
        shared[nu] = [series_label(name, groups[name]) for name in names]
        for i, name in enumerate(names):
            offsets[name] = (i - (k - 1) / 2) * width / k
            for p in groups[name]:
                p.x = p.nu + offsets[name]
    return offsets, shared


def shared_caption(shared):
    return "; ".join(f"at nu = {nu:g}, left to right: " + ", ".join(names) for nu, names in sorted(shared.items()))


def series_nu(members):
    nus = [p.nu for p in members if math.isfinite(p.nu)]
    return nus[0] if nus else math.nan


def series_label(name, members):
    nu = series_nu(members)
    if name and name != f"nu={nu:g}":
        return name
    return f"nu = {nu:g}" if math.isfinite(nu) else (name or "?")


def current_umask():
    mask = os.umask(0)
    os.umask(mask)
    return mask


def save_atomically(fig, path, fmt):
    """savefig into a temporary file next to `path`, then os.replace: never a half-written figure."""
    folder = os.path.dirname(path)
    fd, tmp = tempfile.mkstemp(prefix="." + os.path.basename(path) + ".", suffix=".tmp", dir=folder)
    try:
        with os.fdopen(fd, "wb") as f:
            fig.savefig(f, format=fmt, bbox_inches="tight")
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp, 0o666 & ~current_umask())  # mkstemp makes 0600; a figure is for sharing
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.remove(tmp)
        raise
    finally:
        plt.close(fig)
    print(path)


def no_data_note(ax, text="no data"):
    ax.text(0.5, 0.5, text, transform=ax.transAxes, ha="center", va="center", color="gray")


# ----------------------------------------------------------------------------------- regime map

def draw_regime_points(ax, placed):
    present = []
    for regime in list(REGIMES) + sorted({p.regime for p in placed} - set(REGIMES)):
        members = [p for p in placed if p.regime == regime]
        if not members:
            continue
        look = REGIMES.get(regime, UNKNOWN_REGIME)
        marker = look["marker"] if look["marker"] != "?" else "P"
        ax.scatter([p.x for p in members], [math.log10(p.kstar) for p in members], s=70, zorder=3,
                   c=look["color"], marker=marker, label=regime,
                   **({} if marker == "x" else {"edgecolors": "white", "linewidths": 0.5}))
        present.append(regime)
    return present


def draw_boundary(ax, boundary_rows, groups, offsets):
    """The crossing k*_c(nu) of crossed series, and edge arrows for one-sided series, each at its
    series' x (its nu, moved aside where series share a nu)."""
    sweep = {}  # series -> (lowest, highest) log10 k* of its placed points
    for name, members in groups.items():
        ks = [math.log10(p.kstar) for p in members if p.placed]
        if ks:
            sweep[name] = (min(ks), max(ks))
    nu_of = {name: series_nu(members) for name, members in groups.items()}

    def series_of(row, nu):
        name = (row.get("series") or "").strip()
        if name in groups:
            return name
        for known, value in nu_of.items():  # a boundary.csv without series names: by nu
            if math.isclose(value, nu, rel_tol=1e-9, abs_tol=1e-12):
                return known
        return None

    def edge(name, which):
        if name not in sweep:
            return math.nan
        lo, hi = sweep[name]
        return lo if which == "low" else hi

    crossed = []
    below, above = [], []
    for row in boundary_rows:
        nu, kind = number(row.get("nu")), (row.get("boundary") or "").strip()
        if not math.isfinite(nu):
            continue
        name = series_of(row, nu)
        x = nu + offsets.get(name, 0.0)
        if kind == "crossed":
            kc = number(row.get("kstar_c"))
            if math.isfinite(kc) and kc > 0:
                lo, hi = number(row.get("kstar_c_low")), number(row.get("kstar_c_high"))
                crossed.append((x, math.log10(kc),
                                math.log10(lo) if math.isfinite(lo) and lo > 0 else math.nan,
                                math.log10(hi) if math.isfinite(hi) and hi > 0 else math.nan))
        elif kind == "inertial-everywhere":
            y = edge(name, "low")
            if math.isfinite(y):
                below.append((x, y))
        elif kind == "never-inertial":
            y = edge(name, "high")
            if math.isfinite(y):
                above.append((x, y))

    if crossed:
        crossed.sort()
        x = np.array([c[0] for c in crossed])
        y = np.array([c[1] for c in crossed])
        # Error bars reach the low/high crossings where those exist; a missing side gets no bar.
        lower = np.array([c[1] - c[2] if math.isfinite(c[2]) else 0.0 for c in crossed])
        upper = np.array([c[3] - c[1] if math.isfinite(c[3]) else 0.0 for c in crossed])
        # One curve through the series' crossings, unless series share a nu: then no single curve joins
        # them (it would zigzag between the families), only each series' mark.
        joined = not any(offsets.values())
        ax.errorbar(x, y, yerr=[np.maximum(lower, 0), np.maximum(upper, 0)], color="tab:blue",
                    lw=2 if joined else 0, elinewidth=2, marker="_", ms=16, capsize=4, zorder=4,
                    label="boundary $k^*_c(\\nu)$")
        lo = np.array([c[2] for c in crossed])
        hi = np.array([c[3] for c in crossed])
        if joined and len(crossed) >= 2 and np.all(np.isfinite(lo)) and np.all(np.isfinite(hi)):
            ax.fill_between(x, lo, hi, color="tab:blue", alpha=0.15, zorder=1)
    offset = 0.25
    if below:
        ax.scatter([b[0] for b in below], [b[1] - offset for b in below], marker="v", s=90, zorder=4,
                   facecolors="none", edgecolors="tab:blue", linewidths=1.5,
                   label="$k^*_c$ below the sweep (inertial everywhere)")
    if above:
        ax.scatter([a[0] for a in above], [a[1] + offset for a in above], marker="^", s=90, zorder=4,
                   facecolors="none", edgecolors="tab:blue", linewidths=1.5,
                   label="$k^*_c$ above the sweep (top of the sweep not inertial)")


def draw_tc_omega(ax, placed):
    """Contours of log10(t_c omega), or its values next to the points when a surface cannot be drawn."""
    known = [p for p in placed if math.isfinite(p.tc_omega) and p.tc_omega > 0]
    if not known:
        return
    x = np.array([p.x for p in known])
    y = np.array([math.log10(p.kstar) for p in known])
    z = np.log10([p.tc_omega for p in known])
    if len(np.unique(x)) >= 3 and len(np.unique(y)) >= 3:
        try:
            triangulation = mtri.Triangulation(x, y)
            levels = np.unique(np.round(np.linspace(z.min(), z.max(), 7), 2))
            if len(levels) >= 2:
                contours = ax.tricontour(triangulation, z, levels=levels, colors="gray",
                                         linewidths=0.8, linestyles="dotted", zorder=2)
                ax.clabel(contours, fmt=lambda v: f"$10^{{{v:.2g}}}$", fontsize=7)
                ax.plot([], [], color="gray", lw=0.8, ls="dotted", label="$t_c\\,\\omega$ contours")
                return
        except (ValueError, RuntimeError):
            pass  # degenerate (e.g. collinear) points: fall through to annotations
    for xi, yi, zi in zip(x, y, z):
        ax.annotate(f"{zi:.2f}", (xi, yi), textcoords="offset points", xytext=(6, 4), fontsize=7,
                    color="dimgray")
    ax.plot([], [], ls="none", marker="$t$", color="dimgray",
            label="numbers: $\\log_{10}(t_c\\,\\omega)$")


def set_padded_limits(ax, xs, ys):
    """Limits around the points with room for the markers (contours would clip them at the edge)."""
    def padded(lo, hi, least):
        pad = max(0.08 * (hi - lo), least)
        return lo - pad, hi + pad

    ax.set_xlim(*padded(min(xs), max(xs), 0.02))
    ax.set_ylim(*padded(min(ys), max(ys), 0.4))


def plot_regime_map(points, boundary_rows, path, fmt):
    fig, ax = plt.subplots(figsize=(7, 5))
    placed = [p for p in points if p.placed]
    groups = group_series(points)
    offsets, shared = dodge_series(groups)
    if placed:
        draw_regime_points(ax, placed)
        draw_boundary(ax, boundary_rows, groups, offsets)
        draw_tc_omega(ax, placed)
        # Series side by side at one nu: named, left to right, under the axes.
        if shared:
            text = shared_caption(shared)
            fig.text(0.01, 0.005, "series that share a nu are drawn side by side " + text, fontsize=6, wrap=True,
                     va="bottom")
            fig.subplots_adjust(bottom=0.16)
        set_padded_limits(ax, [p.x for p in placed], [math.log10(p.kstar) for p in placed])
        ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0)
    else:
        no_data_note(ax, "no soft point with nu and k*")
    ax.set_xlabel("solid fraction $\\nu$")
    ax.set_ylabel("$\\log_{10} k^*$,  $k^* = K / (\\rho_p d^D \\dot\\gamma^2)$")
    ax.set_title("Regime map: where the hard-particle model holds")
    ax.grid(alpha=0.3)
    save_atomically(fig, path, fmt)


# ---------------------------------------------------------------------------- stress vs stiffness

def finite_positive(values):
    return [v for v in values if math.isfinite(v) and v > 0]


def errors(values):
    """Error bars: NaN errors become 0 (no bar) rather than hiding the point."""
    return [e if math.isfinite(e) and e >= 0 else 0.0 for e in values]


def draw_bagnold_panel(ax, groups, colors):
    drawn = False
    values = []
    for (name, members), color in zip(groups.items(), colors):
        pts = [p for p in members if p.placed and math.isfinite(p.tau_bagnold)]
        label = series_label(name, members)
        hard = [p for p in members if math.isfinite(p.tau_hard)]
        if not hard:
            state = next((p.hard_state for p in members if p.hard_state), "")
            label += f" (no hard limit: {state})" if state and state != "ok" else " (no hard limit)"
        values += [p.tau_bagnold for p in pts if p.tau_bagnold > 0]
        values += [p.tau_hard for p in hard if p.tau_hard > 0]
        if pts:
            ax.errorbar([p.kstar for p in pts], [p.tau_bagnold for p in pts],
                        yerr=errors([p.tau_bagnold_err for p in pts]), marker="o", ms=4, capsize=3,
                        color=color, label=label)
            drawn = True
        if hard:
            tau, err = hard[0].tau_hard, hard[0].tau_hard_err
            ax.axhline(tau, color=color, ls="--", lw=1,
                       label=None if pts else f"{label} (hard limit only)")
            if math.isfinite(err) and err > 0:
                ax.axhspan(tau - err, tau + err, color=color, alpha=0.15, lw=0)
            drawn = True
    if drawn:
        ax.set_xscale("log")
        # Dense quasi-static series reach stresses orders of magnitude above the dilute ones.
        if values and max(values) > 30 * min(values):
            ax.set_yscale("log")
        ax.plot([], [], color="gray", ls="--", lw=1, label="hard limit $\\pm$ err")
        ax.legend(fontsize=8, loc="best")
    else:
        no_data_note(ax)
    ax.set_xlabel("$k^*$")
    ax.set_ylabel("$\\tau^* = \\tau / (\\rho_p d^2 \\dot\\gamma^2)$")
    ax.grid(alpha=0.3, which="both")


def draw_slope_guides(ax, kstars, taus):
    """Lines of slope -1, -1/2 and 0 through the geometric centre of the data."""
    k0 = math.exp(np.mean(np.log(kstars)))
    t0 = math.exp(np.mean(np.log(taus)))
    lo, hi = min(kstars), max(kstars)
    if hi <= lo:
        lo, hi = lo / 3, hi * 3
    k = np.geomspace(lo, hi, 2)
    for slope, style, text in ((-1.0, "-.", "$-1$"), (-0.5, "--", "$-1/2$"), (0.0, ":", "$0$")):
        ax.plot(k, t0 * (k / k0) ** slope, color="gray", ls=style, lw=1, label=f"slope {text}")


def draw_elastic_panel(ax, groups, colors):
    all_k, all_t = [], []
    for (name, members), color in zip(groups.items(), colors):
        pts = [p for p in members if p.placed and math.isfinite(p.tau_elastic) and p.tau_elastic > 0]
        if not pts:
            continue
        ks, ts = [p.kstar for p in pts], [p.tau_elastic for p in pts]
        # A log axis cannot show a bar that reaches zero: clip the lower bar just above it.
        errs = errors([p.tau_elastic_err for p in pts])
        lower = [min(e, 0.999 * t) for e, t in zip(errs, ts)]
        ax.errorbar(ks, ts, yerr=[lower, errs], marker="o", ms=4, capsize=3, color=color,
                    label=series_label(name, members))
        all_k += ks
        all_t += ts
    if all_k:
        draw_slope_guides(ax, finite_positive(all_k), finite_positive(all_t))
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.legend(fontsize=8, loc="best")
    else:
        no_data_note(ax)
    ax.set_xlabel("$k^*$")
    ax.set_ylabel("$\\tau d / K$")
    ax.grid(alpha=0.3, which="both")


def plot_stress(points, path, fmt):
    groups = group_series(points)
    cmap = plt.get_cmap("tab10")
    colors = [cmap(i % 10) for i in range(len(groups))]
    fig, (left, right) = plt.subplots(1, 2, figsize=(11, 4.5))
    draw_bagnold_panel(left, groups, colors)
    left.set_title("Bagnold scaling (inertial: flat in $k^*$)")
    draw_elastic_panel(right, groups, colors)
    right.set_title("elastic scaling (Campbell: $k^{*-1/2}$, then flat)")
    fig.tight_layout()
    save_atomically(fig, path, fmt)


# -------------------------------------------------------------------------------------- driver

def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("dir", help="a study folder written by `bagnold study regime-map --out DIR`")
    parser.add_argument("--format", default="png", choices=("png", "pdf", "svg"), help="figure format")
    args = parser.parse_args(argv)

    if not os.path.isdir(args.dir):
        print(f"plot_regime_map: error: no study folder {args.dir!r}", file=sys.stderr)
        return 2
    map_path = os.path.join(args.dir, "regime_map.csv")
    if not os.path.isfile(map_path):
        print(f"plot_regime_map: error: {map_path!r} is missing: is {args.dir!r} the --out folder of a "
              "finished `bagnold study regime-map`?", file=sys.stderr)
        return 2
    try:
        points = [Point(row) for row in read_table(map_path)]
        boundary_path = os.path.join(args.dir, "boundary.csv")
        boundary_rows = read_table(boundary_path) if os.path.isfile(boundary_path) else []
    except (OSError, csv.Error, UnicodeDecodeError) as e:
        print(f"plot_regime_map: error: cannot read the study tables: {e}", file=sys.stderr)
        return 2

    figures = os.path.join(args.dir, "figures")
    os.makedirs(figures, exist_ok=True)
    plot_regime_map(points, boundary_rows, os.path.join(figures, f"regime_map.{args.format}"), args.format)
    plot_stress(points, os.path.join(figures, f"stress_vs_kstar.{args.format}"), args.format)
    return 0


if __name__ == "__main__":
    sys.exit(main())
