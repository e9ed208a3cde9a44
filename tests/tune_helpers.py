"""A Hydra callback for the tests: writes what the task function returned (what a sweeper plugin sees as
``JobReturn.return_value``) to a JSON file."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

from hydra.experimental.callback import Callback


class ReturnProbe(Callback):
    """``on_job_end``: ``{"type": ..., "value": ...}`` of the job's return value into ``path``."""

    def __init__(self, path: str) -> None:
        self.path = Path(path)

    def on_job_end(self, config: Any, job_return: Any, **kwargs: Any) -> None:
        value = job_return.return_value
        shown = None if isinstance(value, float) and math.isnan(value) else value
        self.path.write_text(json.dumps({"type": type(value).__name__, "value": shown}))
