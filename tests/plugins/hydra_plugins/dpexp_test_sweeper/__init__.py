"""A minimal Hydra sweeper plugin for the tests (``hydra/sweeper=best_of``): it launches one job per value
of ``hydra.sweeper.values`` for ``hydra.sweeper.key``, reads each job's return value (what an optimiser
plugin optimises) and writes them and the smallest one's value to ``hydra.sweeper.out`` (JSON).
No ``from __future__ import annotations``: Hydra's plugin scan imports the module outside sys.modules,
where dataclasses cannot resolve string annotations."""

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from hydra.core.config_store import ConfigStore
from hydra.core.plugins import Plugins
from hydra.plugins.sweeper import Sweeper


@dataclass
class BestOfConf:
    _target_: str = "hydra_plugins.dpexp_test_sweeper.BestOfSweeper"
    key: str = "controller.K1_scale"
    values: list[Any] = field(default_factory=lambda: [1.0, 2.0])
    out: str = "best_of.json"


ConfigStore.instance().store(group="hydra/sweeper", name="best_of", node=BestOfConf, provider="dpexp-test")


class BestOfSweeper(Sweeper):
    """Launch the jobs, keep the one whose returned float is the smallest."""

    def __init__(self, key: str, values: list, out: str) -> None:
        self.key, self.values, self.out = key, list(values), Path(out)

    def setup(self, *, hydra_context, task_function, config) -> None:
        self.config = config
        self.launcher = Plugins.instance().instantiate_launcher(hydra_context=hydra_context,
                                                                task_function=task_function, config=config)

    def sweep(self, arguments: list[str]) -> Any:
        jobs = [[*arguments, f"{self.key}={v}"] for v in self.values]
        returns = [r.return_value for r in self.launcher.launch(jobs, initial_job_idx=0)]
        finite = [i for i, r in enumerate(returns) if isinstance(r, float) and not math.isnan(r)]
        best = min(finite, key=returns.__getitem__) if finite else None
        found = {"returns": [str(r) for r in returns], "types": [type(r).__name__ for r in returns],
                 "best": None if best is None else self.values[best]}
        self.out.write_text(json.dumps(found))
        return returns
