"""Genetic operators: selection, crossover, mutation and replacement, with registries."""

from totter.ga.operators.crossover import (
    CROSSOVERS,
    Crossover,
    CrossoverScheme,
    CutAndSplice,
    TwoPoint,
    check_probability,
)
from totter.ga.operators.mutation import (
    CREEP_MODES,
    MUTATIONS,
    PAPER_MUTATIONS,
    Deletion,
    DurationCreep,
    Insertion,
    Mutation,
    MutationScheme,
    Swap,
    UniformReplacement,
)
from totter.ga.operators.real import (
    REAL_CROSSOVERS,
    REAL_MUTATIONS,
    BlendCrossover,
    GaussianMutation,
    operators_for,
)
from totter.ga.operators.replacement import (
    REPLACEMENTS,
    DynamicReplacement,
    Replacement,
    WorstK,
)
from totter.ga.operators.selection import (
    SELECTIONS,
    RandomSelection,
    RouletteSelection,
    Selection,
    TournamentSelection,
    paper_tournament_size,
)

# The real-valued operators (controllers) join the registries.
CROSSOVERS.update(REAL_CROSSOVERS)
MUTATIONS.update(REAL_MUTATIONS)

__all__ = [
    "CREEP_MODES",
    "CROSSOVERS",
    "MUTATIONS",
    "PAPER_MUTATIONS",
    "REPLACEMENTS",
    "SELECTIONS",
    "BlendCrossover",
    "Crossover",
    "CrossoverScheme",
    "CutAndSplice",
    "Deletion",
    "DurationCreep",
    "DynamicReplacement",
    "GaussianMutation",
    "Insertion",
    "Mutation",
    "MutationScheme",
    "RandomSelection",
    "Replacement",
    "RouletteSelection",
    "Selection",
    "Swap",
    "TournamentSelection",
    "TwoPoint",
    "UniformReplacement",
    "WorstK",
    "check_probability",
    "operators_for",
    "paper_tournament_size",
]
