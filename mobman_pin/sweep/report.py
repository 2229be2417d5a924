"""A sweep's summary: outcome rates with Wilson confidence intervals, per variant and density, and plots.

The rates are of runs, each an independent scene, so a rate k/n has the
Wilson score interval (95 % by default), which stays inside [0, 1] and is
honest for k = 0 or k = n, unlike the normal approximation.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..plots import pyplot
from .store import pandas
from .variants import from_key

#: outcomes whose torques do not enter the summaries' medians and shares (see :func:`summary`)
UNMEASURED = ("diverged", "error")

#: the outcomes a row's status can take, in the order the summary lists them
OUTCOMES = ("converged", "local minimum", "collision", "diverged", "finished", "error")

#: the variant fields that are numbers, for the outcome map
GAINS = ("kp", "kv", "k0", "rho0")


def wilson(k: int, n: int, z: float = 1.959963984540054) -> tuple[float, float]:
    """The Wilson score interval of a rate k/n (default 95 %); (nan, nan) for n = 0."""
    if n == 0:
        return math.nan, math.nan
    p = k / n
    denom = 1.0 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denom
    # the bounds are exactly 0 at k = 0 and 1 at k = n (rounding would leave them a hair off)
    lo = 0.0 if k == 0 else max(0.0, min(p, centre - half))
    hi = 1.0 if k == n else min(1.0, max(p, centre + half))
    return lo, hi


def _varied(rows) -> list[str]:
    """The variant columns that take more than one value in ``rows``."""
    cols = ["repulsion", "kp", "kv", "k0", "rho0", "limits", "escape", "goal_scaling", "law"]
    return [c for c in cols if c in rows and rows[c].nunique(dropna=False) > 1]


def _variant_labels(rows) -> dict[str, str]:
    """Each variant key's label: the variant's own fields that differ between the variants, as given.

    Two variants can resolve to the same scene values (kv = 2 and kv = 'critical' where kp = 1): their
    rows' resolved columns are alike, so the label is read from the variants, not from the rows.
    """
    keys = [k for k in dict.fromkeys(rows["variant"]) if isinstance(k, str)] if "variant" in rows else []
    try:
        fields = {k: from_key(k).fields() for k in keys}
    except Exception:  # noqa: BLE001 - a key this version cannot read: the rows' columns label it
        return {}
    names = [f for f in (fields[keys[0]] if keys else {}) if len({repr(fields[k][f]) for k in keys}) > 1]
    return {k: ", ".join(f"{n}={_fmt(fields[k][n])}" for n in names) for k in keys}


def summary(rows, by: Sequence[str] = ("variant",)):
    """One line per group: n, each outcome's rate with its 95 % interval, and medians.

    Columns: the group keys, ``label`` (the varied fields), ``n``, ``<outcome>`` and
    ``<outcome>_lo`` / ``<outcome>_hi`` for each of :data:`OUTCOMES`, ``t_converged_median`` [s],
    ``peak_tau_ratio_median``, ``over_limit`` (rate of runs with a torque above its limit),
    ``wall_time_median`` [s].

    The outcome rates count every row. The torque medians and ``over_limit`` leave out the rows
    in :data:`UNMEASURED`: a diverged run's last steps hold blow-up values (a peak τ ratio of 1e10)
    that say how it failed, not what the law asks of the motors, and an error row has none.
    Their share is the ``diverged`` and ``error`` rates.
    """
    pd = pandas()
    varied = _varied(rows)
    named = _variant_labels(rows) if "variant" in by else {}
    out = []
    for keys, group in rows.groupby(list(by), sort=False):
        keys = keys if isinstance(keys, tuple) else (keys,)
        line: dict[str, Any] = dict(zip(by, keys, strict=True))
        first = group.iloc[0]
        line["label"] = named.get(first["variant"]) or ", ".join(f"{c}={_fmt(first[c])}" for c in varied) or "all"
        n = len(group)
        line["n"] = n
        for o in OUTCOMES:
            k = int((group["status"] == o).sum())
            line[o] = k / n
            line[f"{o}_lo"], line[f"{o}_hi"] = wilson(k, n)
        conv = group.loc[group["status"] == "converged", "t_converged"]
        line["t_converged_median"] = float(conv.median()) if len(conv) else math.nan
        ratio = group.loc[~group["status"].isin(UNMEASURED), "peak_tau_ratio"].dropna()
        line["peak_tau_ratio_median"] = float(ratio.median()) if len(ratio) else math.nan
        line["over_limit"] = float((ratio > 1.0 + 1e-9).mean()) if len(ratio) else math.nan
        line["wall_time_median"] = float(group.loc[group["status"] != "error", "wall_time"].median())
        out.append(line)
    return pd.DataFrame(out)


def _fmt(x: Any) -> str:
    if isinstance(x, float | np.floating):
        return f"{x:.4g}"
    return str(x)


def markdown(table, columns: Sequence[str] = ("label", "n", "converged", "local minimum", "collision", "diverged")) -> str:
    """A Markdown table of a :func:`summary`; rates as percentages with their 95 % interval."""
    head = "| " + " | ".join(columns) + " | median t_conv [s] | median peak tau/tau_max | over limit |"
    rule = "|" + "---|" * (len(columns) + 3)
    lines = [head, rule]
    for _, r in table.iterrows():
        cells = []
        for c in columns:
            if c in OUTCOMES:
                cells.append(f"{100 * r[c]:.1f} % ({100 * r[c + '_lo']:.1f}-{100 * r[c + '_hi']:.1f})")
            else:
                cells.append(_fmt(r[c]))
        cells += [_fmt(r["t_converged_median"]), _fmt(r["peak_tau_ratio_median"]), f"{100 * r['over_limit']:.1f} %"]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def plot_density(rows, path: str | Path, outcome: str = "converged") -> Path:
    """The rate of ``outcome`` against obstacle density, one line per variant, with 95 % intervals."""
    plt = pyplot()
    table = summary(rows, by=("variant", "density"))
    fig, ax = plt.subplots(figsize=(7, 4.2), constrained_layout=True)
    for _, group in table.groupby("variant", sort=False):
        group = group.sort_values("density")
        rate, lo, hi = group[outcome].to_numpy(), group[f"{outcome}_lo"].to_numpy(), group[f"{outcome}_hi"].to_numpy()
        ax.errorbar(group["density"], 100 * rate, yerr=100 * np.clip(np.vstack([rate - lo, hi - rate]), 0.0, None), marker="o", capsize=3, label=group["label"].iloc[0])
    n = int(table["n"].min()) if len(table) else 0
    ax.set_xlabel("obstacle density [1/m^2]")
    ax.set_ylabel(f"{outcome} [% of runs]")
    ax.set_ylim(-2, 102)
    ax.set_title(f"{outcome} rate against obstacle density\n(95 % Wilson intervals, at least {n} scenes per point)", fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _requested(rows, field: str) -> list:
    """The value of ``field`` each row's variant asked for (``"critical"`` stays itself), or the scene's if unset."""
    out = []
    for key, used in zip(rows["variant"], rows[field], strict=True):
        asked = getattr(from_key(key), field)
        out.append(used if asked is None else asked)
    return out


def _order(values: list) -> list:
    """Numbers ascending, then words (such as 'critical')."""
    uniq = list(dict.fromkeys(values))
    return sorted(v for v in uniq if not isinstance(v, str)) + sorted(v for v in uniq if isinstance(v, str))


def outcome_grid(rows, x: str, y: str, outcome: str = "converged") -> tuple[list, list, np.ndarray, np.ndarray]:
    """(x values, y values, rate (ny, nx), runs (ny, nx)) of ``outcome`` over two fields as the variants name them.

    ``kv="critical"`` is one column, whatever kp makes of it; every other field is pooled.
    """
    rows = rows.assign(**{f"_{x}": _requested(rows, x), f"_{y}": _requested(rows, y)})
    xs, ys = _order(list(rows[f"_{x}"])), _order(list(rows[f"_{y}"]))
    grid = np.full((len(ys), len(xs)), np.nan)
    counts = np.zeros((len(ys), len(xs)), dtype=int)
    for (xv, yv), group in rows.groupby([f"_{x}", f"_{y}"]):
        i, j = ys.index(yv), xs.index(xv)
        grid[i, j] = float((group["status"] == outcome).mean())
        counts[i, j] = len(group)
    return xs, ys, grid, counts


def plot_outcome_map(rows, path: str | Path, x: str, y: str, outcome: str = "converged") -> Path:
    """The rate of ``outcome`` over two swept gains ``x`` and ``y`` (:func:`outcome_grid`), as a map."""
    plt = pyplot()
    xs, ys, grid, counts = outcome_grid(rows, x, y, outcome)
    fig, ax = plt.subplots(figsize=(6, 4.5), constrained_layout=True)
    im = ax.imshow(100 * grid, origin="lower", cmap="viridis", vmin=0, vmax=100, aspect="auto")
    for i in range(len(ys)):
        for j in range(len(xs)):
            if counts[i, j]:
                ink = "k" if grid[i, j] > 0.6 else "w"  # readable on viridis' yellow and on its purple
                ax.text(j, i, f"{100 * grid[i, j]:.0f}%\nn={counts[i, j]}", ha="center", va="center", fontsize=8, color=ink)
    ax.set_xticks(range(len(xs)), [_fmt(v) for v in xs])
    ax.set_yticks(range(len(ys)), [_fmt(v) for v in ys])
    ax.set_xlabel(x)
    ax.set_ylabel(y)
    ax.set_title(f"{outcome} rate over {x} and {y}")
    fig.colorbar(im, ax=ax, label=f"{outcome} [%]")
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def write_report(rows, folder: str | Path) -> dict[str, Path]:
    """summary.csv, summary.md, success_vs_density.png and (when two gains vary) outcome_map.png in ``folder``."""
    folder = Path(folder)
    files: dict[str, Path] = {}
    table = summary(rows)
    files["summary.csv"] = folder / "summary.csv"
    table.to_csv(files["summary.csv"], index=False)
    by_density = summary(rows, by=("variant", "density"))
    text = "# Sweep summary\n\nRates per variant with 95 % Wilson intervals.\n\n" + markdown(table)
    text += "\n\n## Per density\n\n" + markdown(by_density, columns=("label", "density", "n", "converged", "local minimum", "collision"))
    files["summary.md"] = folder / "summary.md"
    files["summary.md"].write_text(text + "\n")
    files["success_vs_density.png"] = plot_density(rows, folder / "success_vs_density.png")
    swept = [from_key(k) for k in rows["variant"].unique()]
    gains = [g for g in GAINS if len({getattr(v, g) for v in swept}) > 1]
    if len(gains) >= 2:
        files["outcome_map.png"] = plot_outcome_map(rows, folder / "outcome_map.png", gains[0], gains[1])
    return files
