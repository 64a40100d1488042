"""SINR heat map with sites, sector boresights and blackout cells (matplotlib imported lazily).

Cells take D-Net's one palette over its fixed SINR range (``panama.wireless.palette``).

python -m panama.wireless.plot --map warehouse-10-20-10-2-1 --out docs/img/sinr_warehouse.png
"""

from __future__ import annotations

import argparse
import warnings
from pathlib import Path

import numpy as np

from panama.wireless.config import WirelessConfig
from panama.wireless.network import build_network
from panama.wireless.palette import sinr_colorbar, sinr_rgb
from panama.wireless.twin import NetworkTwin


def plot_twin(twin: NetworkTwin, out: str | Path, title: str | None = None) -> Path:
    """Write a PNG of the twin's SINR map; returns the path."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    dep = twin.deployment
    cell = dep.cell_size_m
    h, w = twin.free.shape
    sites = np.asarray(dep.sites, dtype=np.float64) / cell  # (I, 2) in cell units (x, y)
    # Cell (r, c) spans [c, c+1) x [r, r+1). Far sites are drawn in a margin around the map, on
    # the line from the map centre towards them, labelled with their true position.
    margin = 0.16 * max(h, w)
    x_lo, x_hi, y_lo, y_hi = -margin, w + margin, -margin, h + margin
    centre = np.array([w / 2.0, h / 2.0])
    shown = []
    for x, y in sites:
        d = np.array([x, y]) - centre
        half = np.array([w / 2.0 + 0.6 * margin, h / 2.0 + 0.6 * margin])
        scale = min(1.0, float(np.min(half / np.maximum(np.abs(d), 1e-9))))
        shown.append((centre + scale * d, scale < 1.0))
    arrow = 0.35 * margin

    aspect = (y_hi - y_lo) / (x_hi - x_lo)
    fig_w = 11.0
    fig, ax = plt.subplots(figsize=(fig_w, max(3.5, fig_w * aspect * 0.9 + 1.2)), dpi=130)
    rgb = sinr_rgb(~twin.free, sinr_db=twin.sinr_db)
    ax.imshow(rgb, extent=(0, w, h, 0), interpolation="nearest")
    br, bc = np.nonzero(twin.blackout)
    ax.scatter(
        bc + 0.5,
        br + 0.5,
        marker="x",
        s=4,
        linewidths=0.5,
        c="black",  # readable on the palette's dark-red end and on the legend
        label=f"blackout (SINR < {twin.cfg.kappa_db:g} dB)",
    )
    bore = np.radians(np.asarray(dep.sector_boresights_deg, dtype=np.float64))
    for i, ((px, py), far) in enumerate(shown):
        ax.plot(px, py, marker="^", ms=9, c="white", mec="black", zorder=5)
        for b in bore:  # +y is the row direction, i.e. downward in the picture
            ax.annotate(
                "",
                xy=(px + arrow * np.cos(b), py + arrow * np.sin(b)),
                xytext=(px, py),
                arrowprops={"arrowstyle": "->", "color": "black", "lw": 1.0},
                zorder=4,
            )
        x_m, y_m = dep.sites[i]
        label = f"site {i}" + (f"\n({x_m:g},\n{y_m:g}) m" if far else "")
        ax.text(px, py + 0.5 * arrow, label, ha="center", va="top", fontsize=7, zorder=6)
    ax.set_xlim(x_lo, x_hi)
    ax.set_ylim(y_hi, y_lo)
    ax.set_xlabel(f"column (x = (col + 0.5)·{cell:g} m)")
    ax.set_ylabel(f"row (y = (row + 0.5)·{cell:g} m)")
    s = twin.summary()
    ax.set_title(
        title
        or (
            f"{twin.name}: SINR, {twin.cfg.pathloss.scenario}, {twin.cfg.los_mode} LoS, "
            f"seed {twin.seed} — blackout {100 * s['blackout_share']:.1f}%, "
            f"p10/p50/p90 {s['p10_db']:.1f}/{s['p50_db']:.1f}/{s['p90_db']:.1f} dB"
        ),
        fontsize=9,
    )
    sinr_colorbar(fig, ax, fraction=0.03, pad=0.02)
    if any(far for _, far in shown):
        ax.plot([], [], "^", c="white", mec="black", label="site (far ones drawn off-scale)")
    ax.legend(loc="lower right", fontsize=7, markerscale=1.5, framealpha=0.8)
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(out)
    plt.close(fig)
    return out


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--map", default="warehouse-10-20-10-2-1", help="map family name or .map")
    parser.add_argument("--out", default="docs/img/sinr_warehouse.png")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--scenario", default=None, help="path-loss scenario override")
    parser.add_argument(
        "--los-mode", default=None, help="raycast | all_los | all_nlos | stochastic"
    )
    args = parser.parse_args(argv)

    from panama.maps import make_map

    cfg = WirelessConfig()
    if args.scenario or args.los_mode:
        from dataclasses import replace

        cfg = replace(cfg, los_mode=args.los_mode or cfg.los_mode)
        if args.scenario:
            cfg = replace(cfg, pathloss=replace(cfg.pathloss, scenario=args.scenario))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        twin = build_network(make_map(args.map, seed=args.seed), cfg, args.seed).twin
    path = plot_twin(twin, args.out)
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
