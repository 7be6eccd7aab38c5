"""Child populations: per-child parameters drawn from fitted distributions, not one average child.

A population file (``scenarios/populations/NAME.toml``) names a base profile whose numbers every child
shares, and for each varying parameter a logit-normal distribution on a bounded range: child ``i``'s
value is ``low + (high - low) * sigmoid(mu + sigma * z_i)`` with ``z_i`` a standard normal drawn from
the session's seed. The same seed is always the same child, so a session with a population is as
deterministic as one with a fixed profile, and a calibration that holds the ``z`` fixed (common random
numbers) evaluates exactly the children a scenario with that seed would meet.

A population is selected like a profile: ``[child] profile = "study-2019"`` in a scenario, or
``population = "study-2019"`` in a study file. ``[fit]`` records how the numbers were obtained
(``sandtray calibrate``) and what the simulated children did next to the real ones.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated, Any

import numpy as np
from pydantic import Field, model_validator

from scenarios.schema import ChildParams, Strict

POPULATIONS_DIR = Path(__file__).parent / "populations"
#: The tag of the seed stream a child's parameters come from (the session's own streams are
#: ``SeedSequence(seed).spawn(3)`` and the bot's ``[seed, 1]``; this one is independent of both).
PARAMS_STREAM = 2


class ParamDistribution(Strict):
    """One varying parameter: logit-normal on [low, high]."""

    low: float
    high: float
    mu: float = 0.0
    """Location on the logit scale (0: the middle of the range)."""
    sigma: Annotated[float, Field(ge=0.0)] = 0.0
    """Spread on the logit scale (0: every child has the same value)."""
    mean: float | None = None
    """The distribution's mean and sd in the parameter's own units (informative; written by the fit)."""
    sd: float | None = None

    @model_validator(mode="after")
    def _range(self) -> ParamDistribution:
        if not self.high > self.low:
            raise ValueError(f"high must be above low (got low={self.low}, high={self.high})")
        return self

    def value(self, z: float) -> float:
        return self.low + (self.high - self.low) / (1.0 + math.exp(-(self.mu + self.sigma * z)))


class Population(Strict):
    """A population of scripted children (see the module docstring)."""

    description: str = ""
    base: str = "typical"
    """The child profile whose other numbers every child of the population shares."""
    params: dict[str, ParamDistribution]
    fit: dict[str, Any] = Field(default_factory=dict)
    """How the numbers were fitted, and the fit's figures (``sandtray calibrate`` writes it)."""

    @model_validator(mode="after")
    def _known_params(self) -> Population:
        unknown = sorted(set(self.params) - set(ChildParams.model_fields))
        if unknown:
            allowed = ", ".join(k for k in ChildParams.model_fields if k != "description")
            raise ValueError(f"unknown parameter(s) {unknown}; allowed: {allowed}")
        return self

    def z_scores(self, seed: int) -> dict[str, float]:
        """The child's standard normals, one per parameter in name order (one per seed)."""
        rng = np.random.default_rng(np.random.SeedSequence([seed, PARAMS_STREAM]))
        names = sorted(self.params)
        return dict(zip(names, rng.standard_normal(len(names)).tolist(), strict=True))

    def values(self, seed: int) -> dict[str, float]:
        """The varying parameters of the child a session with ``seed`` meets."""
        z = self.z_scores(seed)
        return {name: dist.value(z[name]) for name, dist in sorted(self.params.items())}

    def child(self, base: ChildParams, seed: int) -> ChildParams:
        """The base profile's numbers with this child's drawn values."""
        values: dict[str, Any] = self.values(seed)
        for name, v in values.items():
            if isinstance(ChildParams.model_fields[name].default, int) and not isinstance(
                ChildParams.model_fields[name].default, bool
            ):
                values[name] = round(v)
        data = {**base.model_dump(), **values, "description": self.description}
        return ChildParams.model_validate(data)


def shipped_populations() -> dict[str, Path]:
    return {p.stem: p for p in sorted(POPULATIONS_DIR.glob("*.toml"))}
