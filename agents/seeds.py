"""The seed streams of the experiments, in one place, so that no two uses ever share an
env stream.

A run with ``--seed s`` on ``n`` cars seeds car ``i`` of its training env with
``train_seed(s, i) = s * SEED_SPACING + i`` and car ``i`` of its evaluation env (SB3's
``EvalCallback``) with ``eval_seed(s, i) = EVAL_SEED_BASE + s * SEED_SPACING + i``.  Model
selection (``agents.protocol.validate``) uses the validation episodes from
``VALIDATION_SEED_BASE``, the benchmark and every table of results the test episodes from
``TEST_SEED_BASE``.  The bases keep the streams disjoint for training seeds
``s < MAX_TRAINING_SEED`` on fewer than ``SEED_SPACING`` cars each, and for fewer than
``TEST_SEED_BASE - VALIDATION_SEED_BASE`` (5e7) validation episodes.
"""

from __future__ import annotations

#: between the car seeds of two training seeds (a run has fewer cars than this)
SEED_SPACING = 100_000
#: the training runs' evaluation cars: ``EVAL_SEED_BASE + s * SEED_SPACING + i``
EVAL_SEED_BASE = 10**8
#: training seeds below this keep their evaluation cars below the validation seeds
MAX_TRAINING_SEED = 500
#: the hyperparameter search's validation episodes (model selection)
VALIDATION_SEED_BASE = EVAL_SEED_BASE + MAX_TRAINING_SEED * SEED_SPACING
#: the benchmark's test episodes and plant draws: above every other stream
TEST_SEED_BASE = 2 * 10**8


def train_seed(seed: int, car: int = 0) -> int:
    """The seed of car ``car`` of training seed ``seed``'s training env."""
    return seed * SEED_SPACING + car


def eval_seed(seed: int, car: int = 0) -> int:
    """The seed of car ``car`` of training seed ``seed``'s evaluation env."""
    return EVAL_SEED_BASE + seed * SEED_SPACING + car


__all__ = ["EVAL_SEED_BASE", "MAX_TRAINING_SEED", "SEED_SPACING", "TEST_SEED_BASE",
           "VALIDATION_SEED_BASE", "eval_seed", "train_seed"]
