"""The design set of a study: grid, uniform random or scrambled Sobol' points over the parameters' ranges, keyed."""

from __future__ import annotations

import hashlib
import itertools
import json
import warnings
from dataclasses import dataclass

import numpy as np

from .study import Study


@dataclass(frozen=True)
class Design:
    """One design: its index in the study's design set, its parameter values and the key they hash to."""

    index: int
    values: dict[str, float]
    """Parameter name -> value (the study's parameter order)."""
    key: str
    """Hash of the values (:func:`design_key`): a design already in results.csv is recognised by it."""


def design_key(values: dict[str, float]) -> str:
    """16 hex digits of the sha256 of the values by name, each written exactly (``repr``)."""
    text = json.dumps({k: repr(float(v)) for k, v in sorted(values.items())}, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def unit_points(study: Study) -> np.ndarray:
    """The design set in the unit cube, (n_designs, n_parameters), in design order."""
    k = len(study.parameters)
    if study.method == "grid":
        axes = [np.linspace(0.0, 1.0, p.levels or 1) for p in study.parameters]
        return np.array(list(itertools.product(*axes)), dtype=float).reshape(-1, k)
    n = int(study.samples or 0)
    if study.method == "random":
        return np.random.default_rng(study.seed).random((n, k))
    from scipy.stats import qmc

    with warnings.catch_warnings():  # scipy warns when n is not a power of 2: the set is still a valid sample
        warnings.simplefilter("ignore", UserWarning)
        return qmc.Sobol(d=k, scramble=True, seed=study.seed).random(n)


def designs(study: Study) -> list[Design]:
    """Every design of the study, in order: the unit points mapped onto each parameter's [low, high]."""
    out = []
    for i, u in enumerate(unit_points(study)):
        values = {}
        for p, t in zip(study.parameters, u, strict=True):
            v = p.low + float(t) * (p.high - p.low)
            values[p.name] = p.high if t == 1.0 else v  # the grid's last level is exactly high
        out.append(Design(i, values, design_key(values)))
    return out
