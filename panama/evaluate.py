"""``python -m panama.evaluate``: the Hydra entry point for evaluation (kept thin on purpose).

Examples:
    python -m panama.evaluate policies=[lacam,pibt] scenarios=../shared/movingai/scen \
        agents=[8,16,32] time_limit_s=10
    python -m panama.evaluate policy=random instances.family=random-32-32-10 instances.count=25
    python -m panama.evaluate benchmark=pogema benchmark.suites=[random,warehouse] \
        benchmark.agents=[32,64] benchmark.limit=8     # beside MAPF-GPT, SCRIMP, LaCAM, ...

Everything (results.csv, summary.md, paths.npz, plots/, animations/; with ``benchmark=``:
comparison.csv, comparison.md, paired.csv, episodes.csv, plots/ and runs/<suite>/n<N>/) goes to
Hydra's run dir (or ``out_dir=``). The options are the fields of
``panama.evaluation.config.EvalConfig``.
"""

from __future__ import annotations

import logging
from pathlib import Path

import hydra
from hydra.core.config_store import ConfigStore
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig, OmegaConf

from panama.evaluation.config import EvalConfig

ConfigStore.instance().store(name="evaluate_schema", node=EvalConfig)
log = logging.getLogger("panama.evaluate")


@hydra.main(version_base="1.3", config_path="pkg://panama.conf", config_name="evaluate")
def main(cfg: DictConfig) -> None:
    config: EvalConfig = OmegaConf.to_object(cfg)  # type: ignore[assignment]
    out_dir = Path(config.out_dir or HydraConfig.get().runtime.output_dir)
    if config.benchmark is not None:
        _benchmark(config, out_dir)
        return
    from panama.evaluation.runner import run_evaluation

    run = run_evaluation(config, out_dir)
    print(run.files["summary"].read_text())
    print(f"results: {out_dir}")


def _benchmark(config: EvalConfig, out_dir: Path) -> None:
    """Run the benchmark; a missing benchmark folder ends with its message, not a traceback."""
    from panama.evaluation.benchmark.run import run_benchmark
    from panama.evaluation.benchmark.suites import BenchmarkNotFound
    from panama.evaluation.benchmark.tables import console_table

    try:
        run = run_benchmark(config, out_dir)
    except BenchmarkNotFound as exc:
        log.error("%s", exc)
        raise SystemExit(2) from None
    print(console_table(run.comparison))
    print("\n".join(run.notes))
    print(f"results: {out_dir} (comparison.md, comparison.csv, paired.csv, plots/)")


if __name__ == "__main__":
    main()
