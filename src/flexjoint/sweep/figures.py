"""Summary figures of a sweep table (matplotlib, Agg backend, PNG files).

* ``metrics.png`` (and ``metrics-2.png`` ...): a histogram per metric, over the runs that
  produced a finite value;
* ``claims.png``: the probability that each claim holds, with a 95 % Wilson interval,
  over the runs that assessed it; ``claims-by-<field>.png``: the same per grid value of
  the first grid field;
* ``map-<n>.png``: a robustness map — mean of a metric, or probability of a claim, over
  two parameters (grid fields as categories, continuous fields in bins); runs that
  diverged or failed are marked.
"""

from __future__ import annotations

import math
import os
import re

import numpy as np

from flexjoint.sweep.schema import MapSpec, SweepError, SweepSpec

__all__ = [
    "summary_figures",
    "metric_histograms",
    "claim_probabilities",
    "robustness_map",
    "wilson_interval",
    "resolve_column",
]

_PER_FIGURE = 16


def _plt():
    import matplotlib

    if matplotlib.get_backend().lower() != "agg":
        matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    return plt


def wilson_interval(k: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion ``k / n`` (95 % for ``z = 1.96``)."""
    if n <= 0:
        return (math.nan, math.nan)
    p = k / n
    den = 1.0 + z * z / n
    centre = (p + z * z / (2 * n)) / den
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    return (max(0.0, centre - half), min(1.0, centre + half))


def resolve_column(df, name: str, kinds=("param", "draw", "metric", "claim")) -> str:
    """The table column a figure refers to: exact, or ``<kind>:<name>`` for the kinds given."""
    if name in df.columns:
        return name
    for kind in kinds:
        if f"{kind}:{name}" in df.columns:
            return f"{kind}:{name}"
    raise SweepError("maps", name, "a varied field, a metric or a claim of this sweep's table")


def _short(name: str, n: int = 48) -> str:
    return name if len(name) <= n else name[: n - 1] + "…"


def _safe(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", name)[:60]


def metric_histograms(df, folder: str) -> list[str]:
    """Histogram of every ``metric:`` column (finite values); returns the PNG paths."""
    plt = _plt()
    cols = [c for c in df.columns if c.startswith("metric:")]
    paths = []
    for page in range(0, len(cols), _PER_FIGURE):
        chunk = cols[page : page + _PER_FIGURE]
        nc = min(4, len(chunk))
        nr = math.ceil(len(chunk) / nc)
        fig, axes = plt.subplots(nr, nc, figsize=(3.4 * nc, 2.6 * nr), squeeze=False)
        for ax, c in zip(axes.flat, chunk):
            x = df[c].to_numpy(dtype=float)
            x = x[np.isfinite(x)]
            if x.size:
                ax.hist(
                    x, bins=min(30, max(5, int(math.sqrt(x.size)))), color="tab:blue", alpha=0.8
                )
            else:
                ax.text(
                    0.5, 0.5, "no finite value", ha="center", va="center", transform=ax.transAxes
                )
            ax.set_title(_short(c[len("metric:") :]), fontsize=8)
            ax.tick_params(labelsize=7)
            ax.set_ylabel("runs", fontsize=7)
        for ax in list(axes.flat)[len(chunk) :]:
            ax.axis("off")
        fig.tight_layout()
        p = os.path.join(
            folder, "metrics.png" if page == 0 else f"metrics-{page // _PER_FIGURE + 1}.png"
        )
        fig.savefig(p, dpi=90)
        plt.close(fig)
        paths.append(p)
    return paths


def claim_probabilities(df, folder: str, by: str | None = None) -> list[str]:
    """P(claim holds) per claim, with Wilson intervals; also per value of column ``by``."""
    plt = _plt()
    cols = [c for c in df.columns if c.startswith("claim:")]
    if not cols:
        return []
    paths: list[str] = []
    fig, ax = plt.subplots(figsize=(7.5, 0.45 * len(cols) + 1.2))
    ps, lo, hi, labels = [], [], [], []
    for c in cols:
        v = df[c].dropna()
        k, n = int(v.sum()), int(v.size)
        p = k / n if n else math.nan
        a, b = wilson_interval(k, n)
        ps.append(p)
        lo.append(max(0.0, p - a) if n else 0.0)  # rounding can put a bound past p
        hi.append(max(0.0, b - p) if n else 0.0)
        labels.append(f"{_short(c[len('claim:') :], 60)}  ({k}/{n})")
    y = np.arange(len(cols))
    ax.barh(y, ps, xerr=[lo, hi], color="tab:green", alpha=0.8, capsize=3)
    ax.set_yticks(y, labels, fontsize=7)
    ax.set_xlim(0, 1)
    ax.invert_yaxis()
    ax.set_xlabel("probability that the claim holds")
    fig.tight_layout()
    path = os.path.join(folder, "claims.png")
    fig.savefig(path, dpi=90)
    plt.close(fig)
    paths.append(path)
    if by is not None and by in df.columns:
        values = sorted(df[by].dropna().unique().tolist())
        fig, ax = plt.subplots(figsize=(7.5, 4.0))
        xs = np.arange(len(values))
        for c in cols:
            pr = []
            for val in values:
                v = df.loc[df[by] == val, c].dropna()
                pr.append(v.mean() if v.size else math.nan)
            ax.plot(xs, pr, marker="o", label=_short(c[len("claim:") :], 50))
        ax.set_xticks(xs, [f"{v:g}" if isinstance(v, float) else str(v) for v in values])
        ax.set_xlabel(by.split(":", 1)[-1])
        ax.set_ylabel("P(claim holds)")
        ax.set_ylim(-0.03, 1.03)
        ax.legend(fontsize=6, loc="best")
        fig.tight_layout()
        path = os.path.join(folder, f"claims-by-{_safe(by.split(':', 1)[-1])}.png")
        fig.savefig(path, dpi=90)
        plt.close(fig)
        paths.append(path)
    return paths


def _axis(df, col: str, bins: int, categorical: bool):
    """(cell index per row, edges, tick positions, tick labels, is_categorical)."""
    x = df[col]
    if categorical:
        values = sorted(x.dropna().unique().tolist())
        pos = {v: i for i, v in enumerate(values)}
        idx = x.map(pos).to_numpy(dtype=float)
        edges = np.arange(len(values) + 1) - 0.5
        labels = [f"{v:g}" if isinstance(v, float) else str(v) for v in values]
        return idx, edges, np.arange(len(values)), labels, True
    v = x.to_numpy(dtype=float)
    finite = v[np.isfinite(v)]
    lo, hi = (float(finite.min()), float(finite.max())) if finite.size else (0.0, 1.0)
    if hi <= lo:
        hi = lo + 1.0
    edges = np.linspace(lo, hi, bins + 1)
    idx = np.clip(np.searchsorted(edges, v, side="right") - 1, 0, bins - 1).astype(float)
    idx[~np.isfinite(v)] = np.nan
    return idx, edges, None, None, False


def robustness_map(df, spec: SweepSpec, m: MapSpec, path: str) -> str:
    """Mean of ``m.color`` (metric, or claim as a probability) over ``m.x`` × ``m.y``."""
    plt = _plt()
    xc = resolve_column(df, m.x, ("param", "draw"))
    yc = resolve_column(df, m.y, ("param", "draw"))
    cc = resolve_column(df, m.color, ("metric", "claim"))
    grid_fields = {f"param:{f}" for v in spec.grids for f in (v.field, *v.also)}
    xi, xe, xt, xl, xcat = _axis(df, xc, m.bins, xc in grid_fields)
    yi, ye, yt, yl, ycat = _axis(df, yc, m.bins, yc in grid_fields)
    is_claim = cc.startswith("claim:")
    c = df[cc].astype(float).to_numpy() if is_claim else df[cc].to_numpy(dtype=float)
    status = df["status"].astype(str).to_numpy()
    use = (status != "failed") & np.isfinite(c) & np.isfinite(xi) & np.isfinite(yi)
    nx, ny = len(xe) - 1, len(ye) - 1
    acc = np.zeros((ny, nx))
    cnt = np.zeros((ny, nx))
    np.add.at(acc, (yi[use].astype(int), xi[use].astype(int)), c[use])
    np.add.at(cnt, (yi[use].astype(int), xi[use].astype(int)), 1)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = np.where(cnt > 0, acc / np.maximum(cnt, 1), np.nan)
    fig, ax = plt.subplots(figsize=(6.4, 4.8))
    kw = {"vmin": 0.0, "vmax": 1.0, "cmap": "RdYlGn"} if is_claim else {"cmap": "viridis"}
    mesh = ax.pcolormesh(xe, ye, np.ma.masked_invalid(mean), shading="flat", **kw)
    cb = fig.colorbar(mesh, ax=ax)
    cb.set_label(
        ("P(holds): " if is_claim else "mean ") + _short(cc.split(":", 1)[1], 40), fontsize=8
    )
    # mark the runs in which the variant behind the colour diverged (a claim: any variant)
    variant = cc.split(":", 1)[1].split(".", 1)[0] if not is_claim else None
    dcol = f"diverged:{variant}" if variant else None
    if dcol in df.columns:
        status = np.where(
            np.isfinite(df[dcol].to_numpy(dtype=float)),
            "diverged",
            np.where(status == "failed", "failed", "ok"),
        )
    elif variant is not None:
        status = np.where(status == "failed", "failed", "ok")
    bad = status != "ok"
    if bad.any():

        def pos(idx, edges, cat, col):
            if cat:
                return idx + 0.0
            return df[col].to_numpy(dtype=float)

        px, py = pos(xi, xe, xcat, xc), pos(yi, ye, ycat, yc)
        for st, mk, colr in (("diverged", "x", "red"), ("failed", "+", "black")):
            sel = status == st
            if sel.any():
                jitter = 0.0
                what = f"{variant} diverged" if st == "diverged" and variant else st
                ax.scatter(
                    px[sel] + jitter,
                    py[sel],
                    marker=mk,
                    c=colr,
                    s=18,
                    label=f"{what} ({int(sel.sum())})",
                )
        ax.legend(fontsize=7, loc="upper right")
    if xcat:
        ax.set_xticks(xt, xl)
    if ycat:
        ax.set_yticks(yt, yl)
    ax.set_xlabel(xc.replace(":", ": ", 1))
    ax.set_ylabel(yc.replace(":", ": ", 1))
    ax.set_title(f"{spec.name}: {len(df)} runs", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def _default_maps(df, spec: SweepSpec) -> list[MapSpec]:
    if len(spec.vary) < 2:
        return []
    claims = [c for c in df.columns if c.startswith("claim:")]
    metrics = [c for c in df.columns if c.startswith("metric:")]
    color = claims[0] if claims else (metrics[0] if metrics else None)
    if color is None:
        return []
    return [MapSpec(x=spec.vary[0].field, y=spec.vary[1].field, color=color)]


def summary_figures(df, spec: SweepSpec, folder: str) -> list[str]:
    """Write every summary figure of the table ``df`` into ``folder``; return the paths."""
    os.makedirs(folder, exist_ok=True)
    paths = metric_histograms(df, folder)
    by = f"param:{spec.grids[0].field}" if spec.grids else None
    paths += claim_probabilities(df, folder, by)
    for k, m in enumerate(spec.maps or _default_maps(df, spec), start=1):
        try:
            paths.append(robustness_map(df, spec, m, os.path.join(folder, f"map-{k}.png")))
        except SweepError as e:  # a metric/claim name only known after the runs: skip, say so
            import sys

            sys.stderr.write(f"flexjoint sweep: map {k} skipped: {e}\n")
    return paths
