"""Learned closed-loop policies: the network and its file, the perturbed-start harness.

See docs/envs.md ("A policy that finishes").
"""

from totter.policy.harness import (
    DELAY_PROB,
    JUDGE_MAX_UPDATES,
    MAX_PRE_CLICK,
    Judgement,
    PilotRuns,
    Starts,
    judge,
    perturbed_starts,
    reference_starts,
    run_pilots,
)
from totter.policy.network import (
    FEATURES,
    POLICY_FORMAT,
    PolicyNet,
    is_policy_file,
    load_policy,
    n_params,
    save_policy,
)

__all__ = [
    "DELAY_PROB",
    "FEATURES",
    "JUDGE_MAX_UPDATES",
    "MAX_PRE_CLICK",
    "POLICY_FORMAT",
    "Judgement",
    "PilotRuns",
    "PolicyNet",
    "Starts",
    "is_policy_file",
    "judge",
    "load_policy",
    "n_params",
    "perturbed_starts",
    "reference_starts",
    "run_pilots",
    "save_policy",
]
