"""The evaluation protocol: seeded batched episodes, per-episode records, Wilson intervals,
result files and comparisons."""

from safeland.evaluation.compare import compare
from safeland.evaluation.results import read_result, read_summary, write_result
from safeland.evaluation.runner import EvaluationResult, evaluate, evaluation_seeds
from safeland.evaluation.stats import wilson_interval

__all__ = [
    "EvaluationResult",
    "compare",
    "evaluate",
    "evaluation_seeds",
    "read_result",
    "read_summary",
    "wilson_interval",
    "write_result",
]
