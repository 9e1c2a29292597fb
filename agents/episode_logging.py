"""The episodes' physical metrics in TensorBoard, beside Stable-Baselines3's own scalars.

* :class:`EpisodeMetricsCallback` logs every finished training episode's metrics
  (``agents.metrics.episode_row``: a_w, VDV, pitch and roll acceleration, travel,
  the working space exceeded, tire load, actuator force and power) as
  ``episode/<metric>``, the mean over the episodes that ended since SB3's last dump.
* :class:`MetricsEvalCallback` is SB3's ``EvalCallback`` that also logs each evaluation's
  episode metrics as ``eval/<metric>`` (the mean over the evaluation's episodes, the
  ones ``evaluate_policy`` counts), dumped with ``eval/mean_reward``.
* :func:`write_text` writes a Markdown text (``train.py``'s closing table) as a
  TensorBoard text summary of the run.

The metrics come from the env's ``info["episode_metrics"]`` (``SB3VecEnv`` passes them
on at each episode's end), so they are the same numbers the benchmark reports.
"""

from __future__ import annotations

import math
import os

from stable_baselines3.common.callbacks import BaseCallback, EvalCallback
from stable_baselines3.common.logger import Logger

from . import runs
from .metrics import OUTCOME, episode_row

#: the TensorBoard prefixes of the training episodes' and the evaluations' metrics
TRAIN_PREFIX, EVAL_PREFIX = "episode", "eval"
#: the sub-directory of the run's ``tb/`` that holds the text summaries
TEXT_DIR = "summary"


def record_episode(logger: Logger, prefix: str, info: dict) -> bool:
    """Record the metrics of the episode that ended with ``info`` (if it carries them)
    into SB3's ``logger`` as running means under ``prefix``; whether it did."""
    metrics = info.get("episode_metrics")
    if not metrics:
        return False
    for name, value in episode_row(metrics).items():
        if math.isfinite(value):  # (a quarter car has no pitch)
            logger.record_mean(f"{prefix}/{name}", value)
    logger.record_mean(f"{prefix}/{OUTCOME}", float(info.get("termination") is not None))
    return True


class EpisodeMetricsCallback(BaseCallback):
    """Every finished training episode's metrics as ``episode/<metric>`` scalars."""

    def _on_step(self) -> bool:
        for info in self.locals["infos"]:
            record_episode(self.logger, TRAIN_PREFIX, info)
        return True


class MetricsEvalCallback(EvalCallback):
    """SB3's ``EvalCallback``, also logging each evaluation's episode metrics as
    ``eval/<metric>``.  ``evaluate_policy`` calls :meth:`_log_success_callback` at every
    step of an episode it counts, so the means are over exactly its episodes."""

    def _log_success_callback(self, locals_: dict, globals_: dict) -> None:
        super()._log_success_callback(locals_, globals_)
        if locals_["done"]:
            record_episode(self.logger, EVAL_PREFIX, locals_["info"])


def write_text(run_dir: str, tag: str, text: str, step: int = 0) -> str:
    """``text`` (Markdown) as the TensorBoard text summary ``tag`` of the run in
    ``run_dir`` (under ``tb/summary/``); returns the directory written."""
    from torch.utils.tensorboard import SummaryWriter
    folder = os.path.join(run_dir, runs.TENSORBOARD_DIR, TEXT_DIR)
    writer = SummaryWriter(log_dir=folder)
    try:
        writer.add_text(tag, text, global_step=step)
    finally:
        writer.close()
    return folder


__all__ = ["EVAL_PREFIX", "TEXT_DIR", "TRAIN_PREFIX", "EpisodeMetricsCallback",
           "MetricsEvalCallback", "record_episode", "write_text"]
