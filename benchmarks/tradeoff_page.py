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
new checkpoint, a new setting). Writes docs/results/tradeoff/<panel>.png and .csv and replaces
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
from panama.evaluation.tradeoff_sweep import Entry, Point, points, run_entries, tagged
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
    tagged("panama_net_cs", True, env=0, shield=2),  # chosen on generated instances
    tagged("lacam", False), tagged("pibt_swap", False),
    tagged("lacam_net", True), tagged("pibt_net", True), tagged("pibt_swap_net", True),
)
HEADLINE = (NET, f"{NET}@e0s2", f"{NET}@e1", "panama_cs@c2", "pibt_swap_net")  # compared with BASE and PLANNER per N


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


def run_panel(panel: Panel, args: argparse.Namespace) -> tuple[list[ResultRow], dict]:
    rows: list[ResultRow] = []
    bounds: dict[str, float] = {}
    for n, which in panel.slices(Path(args.shared), args.limit):
        common = dict(**which, max_steps=panel.max_steps, link_metrics=True,
                      time_limit_s=args.time_limit, workers=args.workers, plots=False,
                      animations=0, save_paths=False, progress=True)
        out = Path(args.out, panel.name, f"n{n}" if n else "all")
        rows += run_entries(ENTRIES, common, out)
        insts = build_instances(EvalConfig(policies=["pibt"], **common))
        bounds.update({k: b for k, (_m, _n, b) in instance_bounds(insts).items()})
    return rows, bounds


def _cell(p: Point) -> str:
    if math.isnan(p.makespan):
        return f"{p.solved}/{p.runs} solved"
    return f"{p.blackout:.1f} @ {p.makespan:.1f}, {p.sinr_db:.1f} dB"


def panel_markdown(panel: Panel, rows: Sequence[ResultRow], bounds: dict[str, float],
                   figure: str) -> tuple[list[str], dict]:
    """The panel's tables; also the figure's data (N -> points, common size, bound)."""
    data: dict[int, tuple[list[Point], int, float]] = {}
    for n in panel.agents:
        pts, keys = points(rows, panel.map, n)
        lbs = [bounds[k] for k, _seed in keys if k in bounds]
        data[n] = (pts, len(keys), sum(lbs) / len(lbs) if lbs and len(lbs) == len(keys)
                   else math.nan)
    names = [e.name for e in ENTRIES]
    lines = [f"### {panel.title}", "",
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
              f"solved, pairs): against `{BASE}` and against `{PLANNER}`.", "",
              "| N | entry | vs " + BASE + " | vs " + PLANNER + " |", "|---|---|---|---|"]
    for n in panel.agents:
        for name in HEADLINE:
            cells = []
            for ref in (BASE, PLANNER):
                t = paired_tradeoff(rows, ref, name, panel.map, n)
                cells.append(f"{t.blackout_ratio:.2f} / {t.makespan_ratio:.3f} ({t.pairs})"
                             if t.pairs else "no pairs")
            lines.append(f"| {n} | {name} | {cells[0]} | {cells[1]} |")
    lines += ["", f"![{panel.name}]({figure})", ""]
    return lines, data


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
    args = ap.parse_args()
    t0 = time.perf_counter()
    assets = args.page.with_suffix("") / "tradeoff"
    assets.mkdir(parents=True, exist_ok=True)
    body: list[str] = []
    for panel in (p for p in PANELS if p.name in args.panels):
        rows, bounds = run_panel(panel, args)
        write_csv(rows, assets / f"{panel.name}.csv")
        figure = assets / f"{panel.name}.png"
        lines, data = panel_markdown(panel, rows, bounds,
                                     figure.relative_to(args.page.parent).as_posix())
        plot_tradeoff(data, panel.title, figure)
        body += lines
    rev = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=REPO, capture_output=True,
                         text=True, check=False).stdout.strip() or "unknown"
    command = "python benchmarks/tradeoff_page.py" + (
        f" --panels {' '.join(args.panels)}" if len(args.panels) < len(PANELS) else "") + (
        f" --limit {args.limit}" if args.limit else "")
    head = ["## The network trade-off", "",
            f"Regenerated by `{command}` at revision `{rev}` in "
            f"{(time.perf_counter() - t0) / 60:.0f} minutes (2 CPU cores; planners "
            f"{args.time_limit:g} s per instance). D-Net (wireless seed 0) measures every "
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
