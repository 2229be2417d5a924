"""Planner studies at scale: seeded random scenes x planner variants, on local cores or a Dask cluster.

``python -m mobman_pin.sweep`` is the command; :func:`run_sweep` the API.
"""

from .api import SweepResult, definition, run_sweep, sweep_tasks
from .report import OUTCOMES, summary, wilson, write_report
from .runner import ROW_COLUMNS, Task, run_batch, run_task
from .scenes import Scene, SceneSpec, random_scene
from .variants import Variant, parse_vary, variant_grid

__all__ = [
    "OUTCOMES",
    "ROW_COLUMNS",
    "Scene",
    "SceneSpec",
    "SweepResult",
    "Task",
    "Variant",
    "definition",
    "parse_vary",
    "random_scene",
    "run_batch",
    "run_sweep",
    "run_task",
    "summary",
    "sweep_tasks",
    "variant_grid",
    "wilson",
    "write_report",
]
