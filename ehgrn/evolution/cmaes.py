"""CMA-ES over the 26 upper-layer parameters (pycma's ask/tell; this module owns evaluation).

The paper's settings by default: population 200, 100 parents, 50 generations, theta in
its bounds, discrete genes read as < 0.5 -> 0. The state is checkpointed after every
generation, so an interrupted run keeps its best genome and resumes where it stopped; the
same seed gives the same result, resumed or not.
"""

from __future__ import annotations

import json
import math
import platform
import time
from contextlib import nullcontext
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path

import cma
import numpy as np
from numpy.typing import NDArray

from ehgrn import __version__
from ehgrn.errors import InputError, read_input
from ehgrn.evolution.environments import TRAINING_SET, Environment
from ehgrn.evolution.objective import ParallelObjective
from ehgrn.outputs import write_json
from ehgrn.upper.genome import LOWER_BOUNDS, UPPER_BOUNDS, genome_from_vector
from ehgrn.upper.options import PatternRequirement, UpperLayerOptions, describe, option


@dataclass(frozen=True)
class EvolutionOptions:
    """Settings of one evolution run."""

    generations: int = option(50, "generations to run (paper: 50)")
    popsize: int = option(200, "offspring per generation, lambda (paper: 200)")
    parents: int = option(100, "parents selected per generation, mu (paper: 100)")
    seed: int = option(0, "seed of the numpy Generator that draws every sample")
    initial_step: float = option(0.3, "initial step size as a fraction of each bound's width")
    resolution: float = option(0.2, "cell size (m) of the training grids")
    workers: int = option(2, "processes that share a generation's evaluations")


class GeneratorNormal:
    """pycma's ``randn`` drawn from a passed-in Generator (picklable, unlike a lambda)."""

    def __init__(self, rng: np.random.Generator) -> None:
        self.rng = rng

    def __call__(self, *shape: int) -> NDArray:
        return self.rng.standard_normal(shape)


@dataclass
class EvolutionState:
    """Everything a run needs to go on: its settings, pycma's state and what it found."""

    options: EvolutionOptions
    strategy: cma.CMAEvolutionStrategy
    generation: int = 0
    history: list[dict] = field(default_factory=list)
    best_vector: NDArray | None = None
    best_fitness: float = float("inf")
    elapsed: float = 0.0
    scores: list[list[float]] = field(default_factory=list)  # every generation's fitnesses


def _new_state(options: EvolutionOptions) -> EvolutionState:
    rng = np.random.default_rng(options.seed)
    width = UPPER_BOUNDS - LOWER_BOUNDS
    start = LOWER_BOUNDS + width * rng.uniform(0.3, 0.7, size=width.shape)
    strategy = cma.CMAEvolutionStrategy(
        start,
        1.0,
        {
            "bounds": [LOWER_BOUNDS.tolist(), UPPER_BOUNDS.tolist()],
            "CMA_stds": (options.initial_step * width).tolist(),
            "popsize": options.popsize,
            "CMA_mu": options.parents,
            "seed": np.nan,
            "randn": GeneratorNormal(rng),
            "verbose": -9,
            "verb_log": 0,
            "verb_disp": 0,
            "maxiter": options.generations,
            "tolfun": 0.0,
            "tolflatfitness": options.generations + 1,
            "tolstagnation": options.generations + 1,
            "tolx": 0.0,
        },
    )
    return EvolutionState(options, strategy)


CHECKPOINT_VERSION = 1


def save_checkpoint(state: EvolutionState, path: str | Path) -> None:
    """A versioned JSON checkpoint (no pickle): settings, every generation's fitnesses and
    what was found. pycma's state is rebuilt on resume by replaying the same seeded samples
    and fitnesses (``load_checkpoint``), which gives exactly the uninterrupted run."""
    mean = state.strategy.mean
    write_json(
        path,
        {
            "format": "ehgrn.evolution.checkpoint",
            "format_version": CHECKPOINT_VERSION,
            "options": asdict(state.options),
            "generation": state.generation,
            "scores": state.scores,
            "history": state.history,
            "best_vector": None if state.best_vector is None else state.best_vector.tolist(),
            "best_fitness": state.best_fitness if math.isfinite(state.best_fitness) else None,
            "elapsed": state.elapsed,
            "mean": [float(v) for v in mean],
            "sigma": float(state.strategy.sigma),
            "versions": {"cma": cma.__version__, "numpy": np.__version__},
        },
    )


def _numbers(value: object, count: int | None, source: str, name: str) -> list[float]:
    if not isinstance(value, list) or (count is not None and len(value) != count):
        raise InputError(source, name, f"must be a list of {count or 'some'} numbers")
    for item in value:
        if isinstance(item, bool) or not isinstance(item, int | float) or not math.isfinite(item):
            raise InputError(source, name, f"holds {item!r}, not a finite number")
    return [float(item) for item in value]


def _options(value: object, source: str) -> EvolutionOptions:
    defaults = asdict(EvolutionOptions())
    if not isinstance(value, dict) or set(value) != set(defaults):
        raise InputError(source, "options", f"must hold exactly {sorted(defaults)}")
    for key, default in defaults.items():
        item = value[key]
        if isinstance(item, bool) or not isinstance(item, type(default) | int):
            raise InputError(source, f"options.{key}", f"must be a {type(default).__name__}")
        if not math.isfinite(item) or item <= 0 and key != "seed" or item < 0:
            raise InputError(source, f"options.{key}", f"is out of range: {item!r}")
    if value["parents"] > value["popsize"]:
        raise InputError(source, "options.parents", "exceeds options.popsize")
    return EvolutionOptions(**value)


def load_checkpoint(path: str | Path) -> EvolutionState:
    """Read and validate a checkpoint, then rebuild pycma's state by replaying it.

    Any problem is an ``InputError`` naming the file and the field (exit 2).
    """
    source = str(path)
    text = read_input(path, "checkpoint")
    try:
        data = json.loads(text)
    except (json.JSONDecodeError, RecursionError):
        raise InputError(source, "checkpoint", "is not valid JSON") from None
    if not isinstance(data, dict) or data.get("format") != "ehgrn.evolution.checkpoint":
        raise InputError(source, "format", "is not an ehgrn evolution checkpoint")
    version = data.get("format_version")
    if isinstance(version, bool) or version != CHECKPOINT_VERSION:
        raise InputError(source, "format_version", f"must be {CHECKPOINT_VERSION}, got {version!r}")
    options = _options(data.get("options"), source)
    generation = data.get("generation")
    if isinstance(generation, bool) or not isinstance(generation, int) or generation < 0:
        raise InputError(source, "generation", f"must be an integer >= 0, got {generation!r}")
    scores = data.get("scores")
    history = data.get("history")
    if not isinstance(scores, list) or len(scores) != generation:
        raise InputError(source, "scores", f"must hold {generation} generations")
    if not isinstance(history, list) or len(history) != generation:
        raise InputError(source, "history", f"must hold {generation} generations")
    if not all(isinstance(entry, dict) for entry in history):
        raise InputError(source, "history", "must be a list of objects")
    scores = [
        _numbers(row, options.popsize, source, f"scores[{index}]")
        for index, row in enumerate(scores)
    ]
    best = data.get("best_vector")
    best_vector = (
        None if best is None else np.array(_numbers(best, len(LOWER_BOUNDS), source, "best_vector"))
    )
    best_fitness = data.get("best_fitness")
    if best_fitness is None:
        best_fitness = float("inf")
    best_fitness = _numbers([best_fitness], 1, source, "best_fitness")[0]
    elapsed = _numbers([data.get("elapsed")], 1, source, "elapsed")[0]
    if generation and best_vector is None:
        raise InputError(source, "best_vector", "is missing")
    state = _new_state(options)
    for row in scores:  # the same seeded samples, told the same fitnesses
        candidates = np.array(state.strategy.ask())
        state.strategy.tell(list(candidates), row)
    mean = _numbers(data.get("mean"), len(LOWER_BOUNDS), source, "mean")
    if not np.array_equal(np.asarray(state.strategy.mean, dtype=float), np.array(mean)):
        raise InputError(
            source, "mean", "does not match the replayed run (another cma or numpy version?)"
        )
    state.generation, state.scores, state.history = generation, scores, history
    state.best_vector, state.best_fitness, state.elapsed = best_vector, best_fitness, elapsed
    return state


def evolve(
    options: EvolutionOptions,
    checkpoint: str | Path | None = None,
    resume: bool = False,
    environments: tuple[Environment, ...] = TRAINING_SET,
    progress: bool = False,
    on_generation=None,
) -> EvolutionState:
    """Run (or resume) CMA-ES. ``on_generation(state)`` is called after each generation."""
    if resume and checkpoint and Path(checkpoint).exists():
        state = load_checkpoint(checkpoint)
        state.options = replace(state.options, generations=options.generations)
        options = state.options
    else:
        state = _new_state(options)
    upper = UpperLayerOptions(resolution=options.resolution)
    display = nullcontext(None)
    if progress:
        from tqdm import tqdm

        display = tqdm(
            total=options.generations,
            initial=state.generation,
            desc="evolve",
            unit="gen",
            leave=False,
            dynamic_ncols=True,
        )
    with (
        ParallelObjective(environments, upper, PatternRequirement(), options.workers) as objective,
        display as bar,
    ):
        while state.generation < options.generations:
            started = time.perf_counter()
            candidates = np.array(state.strategy.ask())
            scores = objective(candidates)
            state.strategy.tell(list(candidates), scores.tolist())
            state.scores.append([float(v) for v in scores])
            best = int(np.argmin(scores))
            if scores[best] < state.best_fitness:
                state.best_fitness = float(scores[best])
                state.best_vector = candidates[best].copy()
            state.generation += 1
            state.elapsed += time.perf_counter() - started
            state.history.append(
                {
                    "generation": state.generation,
                    "best": float(scores[best]),
                    "median": float(np.median(scores)),
                    "best_so_far": state.best_fitness,
                    "evaluations": state.generation * options.popsize,
                }
            )
            if checkpoint:
                save_checkpoint(state, checkpoint)
            if bar is not None:
                bar.set_postfix(best=f"{state.best_fitness:.4f}", median=f"{np.median(scores):.4f}")
                bar.update(1)
            if on_generation is not None:
                on_generation(state)
    return state


def result_record(
    state: EvolutionState,
    options: EvolutionOptions,
    environments: tuple[Environment, ...] = TRAINING_SET,
    command: str = "",
    interrupted: bool = False,
) -> dict:
    """The output file: genome, fitness, history, settings, training set and versions."""
    import scipy
    import sklearn

    genome = genome_from_vector(state.best_vector)
    return {
        "genome": genome.to_dict(),
        "fitness": state.best_fitness,
        "vector": state.best_vector.tolist(),
        "generations_run": state.generation,
        "interrupted": interrupted,
        "history": state.history,
        "settings": asdict(options),
        "settings_described": describe(EvolutionOptions),
        "upper_layer": asdict(UpperLayerOptions(resolution=options.resolution)),
        "training_set": [env.to_dict() for env in environments],
        "elapsed_s": state.elapsed,
        "command": command,
        "versions": {
            "ehgrn": __version__,
            "cma": cma.__version__,
            "numpy": np.__version__,
            "scipy": scipy.__version__,
            "scikit-learn": sklearn.__version__,
            "python": platform.python_version(),
        },
    }
