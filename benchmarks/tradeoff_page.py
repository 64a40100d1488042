"""Regenerate the network trade-off section of docs/results.md: blackouts and SINR against makespan.

    python benchmarks/tradeoff_page.py                    # every panel (about an hour on 2 cores)
    python benchmarks/tradeoff_page.py --panels pogema-warehouse --limit 4   # a quick look

Four panels, D-Net on for every measurement: the MovingAI warehouse (even-1..25), 25 instances
with random starts and goals on each of the MovingAI maps random-32-32-10 and room-32-32-4 (they
have no even scenarios here), and the POGEMA benchmark's warehouse (its dev-half instances at
their horizon of 128 steps). In each, every entry of :data:`ENTRIES` runs on the same instances:
the shipped policies raw and shielded, the shield's blackout cost on ``panama_cs`` and the env's
on ``panama_net_cs`` as curves, and the five planners as points. Every solution is checked.
Run dirs keep their journals under ``--out``, so a second call recomputes only what changed (a
new checkpoint, a new setting). Writes docs/results/tradeoff/<panel>.png (every row goes to
``--out``/<panel>.csv), one GIF per policy under docs/results/tradeoff/gifs/, and replaces
the block between the trade-off markers in docs/results.md (``benchmarks/results.py`` keeps it).
"""

from __future__ import annotations

import argparse
import math
import subprocess
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from panama.evaluation.config import EvalConfig
from panama.evaluation.reports import splice_block, write_csv
from panama.evaluation.runner import build_instances
from panama.evaluation.tradeoff import instance_bounds, paired_tradeoff
from panama.evaluation.tradeoff_sweep import Entry, Point, points, run_entries, run_entry, tagged
from panama.evaluation.types import ResultRow
from panama.viz.tradeoff import plot_tradeoff

REPO = Path(__file__).resolve().parents[1]
BLOCK = "tradeoff"
BASE, NET, PLANNER = "panama_cs", "panama_net_cs", "lacam_net"
ENTRIES: tuple[Entry, ...] = (
    tagged("panama", False),
    tagged("panama_cs", False),
    *(tagged("panama_cs", False, shield=c) for c in (1, 2, 4)),
    tagged("panama_net", True),
    tagged("panama_net_cs", True),  # the policy's own env blackout cost (its card's)
    *(tagged("panama_net_cs", True, env=e) for e in (0, 1)),
    tagged("panama_net_cs", True, env=0, shield=2),  # plain waypoints, the shield's cost
    tagged("lacam", False), tagged("pibt_swap", False),
    tagged("lacam_net", True), tagged("pibt_net", True), tagged("pibt_swap_net", True),
)
HEADLINE = (NET, f"{NET}@e0s2", f"{NET}@e1", "panama_cs@c2", "pibt_swap_net")  # paired, per N
# One warehouse episode per policy of the figure (even-1, 16 agents), over the SINR map.
GIF_ENTRIES = ("panama", "panama_cs", "panama_cs@c2", "panama_net", NET, "lacam", "lacam_net",
               "pibt_swap", "pibt_net", "pibt_swap_net")
# A moving crowd on this map costs about 15 KB per frame at 55 dpi (the whole frame changes):
# 24 frames at 50 dpi keep a GIF near 0.3 MB (40 frames at 90 dpi: 1 MB)
GIF_AGENTS, GIF_MAX_FRAMES, GIF_DPI = 16, 24, 50


@dataclass(frozen=True)
class Panel:
    """One figure: a map and its instances."""

    name: str
    map: str  # the rows' map column
    title: str
    agents: tuple[int, ...]
    max_steps: int

    def slices(self, root: Path, limit: int | None) -> list[tuple[int, dict[str, Any]]]:
        """(N, the EvalConfig fields naming its instances) per evaluated N."""
        movingai, pogema = root / "movingai", root / "pogema-benchmark"
        if self.name == "pogema-warehouse":
            out = []
            for n in self.agents:
                files = sorted((pogema / "warehouse" / "scen" / f"n{n}").glob("*.scen"),
                               key=lambda p: int(p.stem.split("__s")[1].split("__")[0]))
                out.append((n, {"scenarios": [str(p) for p in files[: limit or 16]],
                                "map": str(pogema / "warehouse" / "maps"), "agents": [n]}))
            return out
        if self.name == "movingai-warehouse":
            scen = sorted((movingai / "scen").rglob(f"{self.map}-even-*.scen"),
                          key=lambda p: int(p.stem.rsplit("-", 1)[1]))[: limit or 25]
            which = {"scenarios": [str(p) for p in scen], "map": str(movingai / "maps")}
        else:
            which = {"instances": {"family": str(movingai / "maps" / f"{self.map}.map"),
                                   "count": limit or 25, "swap_fraction": 0.0}}
        return [(0, {**which, "agents": list(self.agents)})]


PANELS = (
    Panel("movingai-warehouse", "warehouse-10-20-10-2-1",
          "MovingAI warehouse-10-20-10-2-1, even-1..25", (8, 16, 32, 64), 1000),
    Panel("random", "random-32-32-10",
          "random-32-32-10, 25 instances with random starts and goals", (8, 16, 32, 64), 1000),
    Panel("room", "room-32-32-4",
          "room-32-32-4, 25 instances with random starts and goals", (8, 16, 32, 64), 1000),
    Panel("pogema-warehouse", "wfi_warehouse",
          "POGEMA warehouse (wfi_warehouse), dev-half seeds, horizon 128", (32, 64, 96, 128), 128),
)


def blackout_cells(grid: Any) -> tuple[int, int]:
    """(cells below kappa, free cells) of D-Net's map for wireless seed 0."""
    import numpy as np

    from panama.evaluation.links import kappa_db, sinr_db_map

    db = sinr_db_map(grid, 0)
    dark = 0 if db is None else int((np.nan_to_num(db, nan=np.inf) < kappa_db()).sum())
    return dark, int((~grid.blocked).sum())


def run_panel(panel: Panel, args: argparse.Namespace) -> tuple[list[ResultRow], dict, str]:
    """The panel's rows, blackout bounds per instance, and a line on its map's coverage."""
    rows: list[ResultRow] = []
    bounds: dict[str, float] = {}
    coverage = ""
    for n, which in panel.slices(Path(args.shared), args.limit):
        common = dict(**which, max_steps=panel.max_steps, link_metrics=True,
                      time_limit_s=args.time_limit, workers=args.workers, plots=False,
                      animations=0, save_paths=False, progress=True)
        out = Path(args.out, panel.name, f"n{n}" if n else "all")
        rows += run_entries(ENTRIES, common, out)
        insts = build_instances(EvalConfig(policies=["pibt"], **common))
        bounds.update({k: b for k, (_m, _n, b) in instance_bounds(insts).items()})
        dark, free = blackout_cells(insts[0].grid())
        coverage = f"D-Net leaves {dark} of its {free} free cells below kappa."
    return rows, bounds, coverage


def _cell(p: Point) -> str:
    if math.isnan(p.makespan):
        return f"{p.solved}/{p.runs} solved"
    return f"{p.blackout:.1f} @ {p.makespan:.1f}, {p.sinr_db:.1f} dB"


def panel_markdown(panel: Panel, rows: Sequence[ResultRow], bounds: dict[str, float],
                   figure: str, coverage: str) -> tuple[list[str], dict]:
    """The panel's tables; also the figure's data (N -> points, common size, bound)."""
    data: dict[int, tuple[list[Point], int, float]] = {}
    for n in panel.agents:
        pts, keys = points(rows, panel.map, n)
        lbs = [bounds[k] for k, _seed in keys if k in bounds]
        data[n] = (pts, len(keys), sum(lbs) / len(lbs) if lbs and len(lbs) == len(keys)
                   else math.nan)
    names = [e.name for e in ENTRIES]
    lines = [f"### {panel.title}", "", coverage + " "
             "Mean blackout agent-steps @ mean makespan, mean SINR along the paths, on the "
             "instances every drawn entry solved (an entry is drawn when it solved at least 80 % "
             "of them; otherwise its count is shown).", "",
             "| entry | " + " | ".join(f"N = {n} ({data[n][1]} common)" for n in panel.agents)
             + " |", "|---|" + "---|" * len(panel.agents)]
    for name in names:
        cells = []
        for n in panel.agents:
            got = [p for p in data[n][0] if p.entry == name]
            cells.append(_cell(got[0]) if got else "–")
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    lines.append("| lower bound | " + " | ".join(
        "–" if math.isnan(data[n][2]) else f"{data[n][2]:.1f}" for n in panel.agents) + " |")
    lines += ["", f"Paired by instance (blackouts / makespan, ratios of sums on the runs both "
              f"solved, pairs; – where the reference had no blackout step): against `{BASE}` "
              f"and against `{PLANNER}`.", "",
              "| N | entry | vs " + BASE + " | vs " + PLANNER + " |", "|---|---|---|---|"]
    for n in panel.agents:
        for name in HEADLINE:
            cells = []
            for ref in (BASE, PLANNER):
                t = paired_tradeoff(rows, ref, name, panel.map, n)
                b = "–" if math.isnan(t.blackout_ratio) else f"{t.blackout_ratio:.2f}"
                cells.append(f"{b} / {t.makespan_ratio:.3f} ({t.pairs})" if t.pairs
                             else "no pairs")
            lines.append(f"| {n} | {name} | {cells[0]} | {cells[1]} |")
    lines += ["", f"![{panel.name}]({figure})", ""]
    return lines, data


def episode_gifs(args: argparse.Namespace, assets: Path) -> list[Path]:
    """GIFs of one MovingAI warehouse episode per :data:`GIF_ENTRIES` entry (titled by entry)."""
    from panama.evaluation.animate import animate_solution
    from panama.evaluation.policies import resolve_policies

    scen = sorted(Path(args.shared, "movingai", "scen").rglob(f"{PANELS[0].map}-even-1.scen"))
    if not scen:
        return []
    common = dict(scenarios=[str(scen[0])], map=str(Path(args.shared, "movingai", "maps")),
                  agents=[GIF_AGENTS], max_steps=PANELS[0].max_steps, link_metrics=True,
                  time_limit_s=args.time_limit, workers=1, plots=False, animations=0,
                  save_paths=True, progress=False)
    by_name = {e.name: e for e in ENTRIES}
    files = []
    for name in GIF_ENTRIES:
        entry = by_name[name]
        run = run_entry(entry, common, Path(args.out, "gif"))
        row, sol = run.rows[0], run.solutions[0]
        kind = resolve_policies([entry.policy])[0].kind
        verdict = "solved" if row.solved else "unsolved"
        title = (f"{name} (network {'on' if entry.network else 'off'}) · {row.scenario} · "
                 f"N={row.agents} · {verdict} · {row.blackout_steps:.0f} blackout steps")
        out = animate_solution(sol, assets / "gifs" / f"{name.replace('@', '-')}.gif", kind=kind,
                               max_frames=GIF_MAX_FRAMES, title=title, dpi=GIF_DPI)
        for f in out.values():  # the GIF; its trajectory PNG is not kept
            if f.suffix == ".gif":
                files.append(f)
            else:
                f.unlink()
    return files


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--shared", default=str(REPO.parent / "shared"),
                    help="holds movingai/ and pogema-benchmark/")
    ap.add_argument("--panels", nargs="*", default=[p.name for p in PANELS],
                    choices=[p.name for p in PANELS])
    ap.add_argument("--limit", type=int, default=None,
                    help="instances per panel and N (default: 25; 16 on the POGEMA warehouse)")
    ap.add_argument("--time-limit", type=float, default=2.0, help="planner seconds")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", default="/tmp/panama-tradeoff-page", help="run dirs (journals)")
    ap.add_argument("--page", type=Path, default=REPO / "docs" / "results.md")
    ap.add_argument("--no-gifs", action="store_true", help="skip the per-policy episode GIFs")
    args = ap.parse_args()
    t0 = time.perf_counter()
    assets = args.page.with_suffix("") / "tradeoff"
    assets.mkdir(parents=True, exist_ok=True)
    body: list[str] = []
    for panel in (p for p in PANELS if p.name in args.panels):
        rows, bounds, coverage = run_panel(panel, args)
        write_csv(rows, Path(args.out, f"{panel.name}.csv"))  # every row, beside the run dirs
        figure = assets / f"{panel.name}.png"
        lines, data = panel_markdown(panel, rows, bounds,
                                     figure.relative_to(args.page.parent).as_posix(), coverage)
        plot_tradeoff(data, panel.title, figure)
        body += lines
    gifs = [] if args.no_gifs else episode_gifs(args, assets)
    if gifs:
        body += [f"### One warehouse episode per policy ({PANELS[0].map} even-1, "
                 f"{GIF_AGENTS} agents, over the SINR map; at most {GIF_MAX_FRAMES} frames)", ""]
        body += [f"![{g.stem}]({g.relative_to(args.page.parent).as_posix()})" for g in gifs]
        body.append("")
    rev = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=REPO, capture_output=True,
                         text=True, check=False).stdout.strip() or "unknown"
    command = "python benchmarks/tradeoff_page.py" + (
        f" --panels {' '.join(args.panels)}" if len(args.panels) < len(PANELS) else "") + (
        f" --limit {args.limit}" if args.limit else "")
    head = ["## The network trade-off", "",
            f"Regenerated by `{command}` at revision `{rev}` in "
            f"{(time.perf_counter() - t0) / 60:.0f} minutes (2 CPU cores; planners "
            f"{args.time_limit:g} s per instance; results whose job digest, weights included, "
            "matched a journal under its --out were read back, not rerun). D-Net (wireless seed 0) measures every "
            "solution; a blackout agent-step is an agent below kappa = -8.47 dB before its "
            "arrival. `panama_cs@c<k>`: the shield's blackout cost k on `panama` (network off); "
            "`panama_net_cs@e<k>`: `panama_net` with the env's blackout cost k (its own is 2); "
            "lower bound: per agent the fewest blackout steps over paths at most 10 % longer "
            "than its shortest, other agents ignored, summed, on the common instances.", ""]
    text = args.page.read_text() if args.page.is_file() else ""
    args.page.write_text(splice_block(text, BLOCK, "\n".join(head + body)))
    print("\n".join(head + body))
    print(f"wrote the {BLOCK} block of {args.page} and {assets}/")


if __name__ == "__main__":
    main()
