"""The sweep file: a base scenario (or several) and what varies between its runs.

Plain data validated into a frozen object, like a scenario, and refused with every problem named
by its path. What varies is given in `--set` paths of the scenario (`mocap.latency_s`,
`robots.r1.sensing.peak`), so a sweep can vary anything a scenario holds without a line of code.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml
from pydantic import Field, ValidationError, field_validator, model_validator

from ..scenario.loader import format_loc
from ..scenario.schema import _Frozen, describe_error  # a sweep file reads and fails like a scenario


class SweepError(ValueError):
    """A sweep file that cannot be used; the message lists every problem under its path."""


class SeedRange(_Frozen):
    """`count` consecutive seeds from `start`."""

    start: int = Field(1, ge=0, lt=2**32, description="First seed.")
    count: int = Field(gt=0, le=100_000, description="How many seeds.")


class Draw(_Frozen):
    """One randomly drawn parameter: exactly one of the distributions."""

    uniform: tuple[float, float] | None = Field(None, description="[low, high): a float drawn uniformly.")
    loguniform: tuple[float, float] | None = Field(None, description="[low, high), both > 0: uniform in log space.")
    integers: tuple[int, int] | None = Field(None, description="[low, high]: an integer, both ends included.")
    choice: list[Any] | None = Field(None, min_length=1, description="One of these values, each equally likely.")

    @model_validator(mode="after")
    def _one(self):
        given = [k for k in ("uniform", "loguniform", "integers", "choice") if getattr(self, k) is not None]
        if len(given) != 1:
            raise ValueError(f"give exactly one of uniform, loguniform, integers, choice (got {given or 'none'})")
        for k in ("uniform", "loguniform", "integers"):
            lo_hi = getattr(self, k)
            if lo_hi is not None and not lo_hi[0] < lo_hi[1] and not (k == "integers" and lo_hi[0] == lo_hi[1]):
                raise ValueError(f"{k}: low ({lo_hi[0]}) must be below high ({lo_hi[1]})")
        if self.loguniform is not None and self.loguniform[0] <= 0:
            raise ValueError(f"loguniform: low must be > 0, got {self.loguniform[0]}")
        return self


class RandomDraws(_Frozen):
    """`count` points drawn from `params`, reproducibly from `seed`."""

    count: int = Field(gt=0, le=100_000, description="How many points to draw.")
    seed: int = Field(0, ge=0, description="Seed of the draws (not of the runs: those take `seeds`).")
    params: dict[str, Draw] = Field(min_length=1, description="`--set` path -> distribution.")


class SweepSpec(_Frozen):
    """A sweep: every combination of the scenarios, the grid, the zipped lists and the random
    draws, each run once per seed."""

    scenario: Path | None = Field(None, description="The base scenario, relative to the sweep file.")
    scenarios: list[Path] | None = Field(None, min_length=1, description="Several base scenarios (each is a value of the `scenario` parameter).")
    set: dict[str, Any] = Field(default_factory=dict, description="`--set` path -> value applied to every run (e.g. duration_s).")
    seeds: list[int] | SeedRange = Field(default_factory=lambda: [1], description="The seeds each point runs with: a list or {start, count}.")
    grid: dict[str, list[Any]] = Field(default_factory=dict, description="`--set` path -> values; every combination is a point.")
    zip: dict[str, list[Any]] = Field(default_factory=dict, description="`--set` path -> values, all lists of one length: the i-th values go together.")
    random: RandomDraws | None = Field(None, description="Random points, combined with every grid and zip point.")
    metrics: list[str] | None = Field(None, description="Dotted metrics.json paths to tabulate (`*` matches one segment); default every scalar.")
    recording: bool = Field(True, description="Keep each run's recording.rrd (off: faster, smaller).")

    @field_validator("grid", "zip")
    @classmethod
    def _non_empty(cls, v: dict[str, list]) -> dict[str, list]:
        for path, values in v.items():
            if not values:
                raise ValueError(f"{path}: no values")
        return v

    @model_validator(mode="after")
    def _consistent(self):
        if (self.scenario is None) == (self.scenarios is None):
            raise ValueError("give exactly one of `scenario` (a file) and `scenarios` (a list of files)")
        lengths = {p: len(v) for p, v in self.zip.items()}
        if len(set(lengths.values())) > 1:
            raise ValueError(f"zip: the lists must have one length, got {lengths}")
        varied = list(self.grid) + list(self.zip) + (list(self.random.params) if self.random else [])
        twice = sorted({p for p in varied if varied.count(p) > 1} | (set(varied) & set(self.set)))
        if twice:
            raise ValueError(f"{', '.join(twice)}: varied in more than one place (set, grid, zip, random)")
        if "seed" in varied or "seed" in self.set:
            raise ValueError("seed: give the seeds under `seeds`, not as a parameter")
        seeds = self.seed_list()
        if len(set(seeds)) != len(seeds):
            raise ValueError(f"seeds: repeated ({seeds})")
        return self

    def seed_list(self) -> list[int]:
        if isinstance(self.seeds, SeedRange):
            return list(range(self.seeds.start, self.seeds.start + self.seeds.count))
        return list(self.seeds)

    def varied(self) -> list[str]:
        """The parameters that vary, in the order points list them."""
        names = ["scenario"] if self.scenarios else []
        return names + list(self.grid) + list(self.zip) + (list(self.random.params) if self.random else [])


def load_sweep(path: str | Path) -> SweepSpec:
    """Read and validate a sweep file; SweepError lists every problem by its path."""
    spec, problems = read_sweep(path)
    if problems:
        lines = [f"  {loc}: {msg}" for loc, msg in problems]
        raise SweepError(f"{path}: {len(lines)} problem(s)\n" + "\n".join(lines))
    return spec


#: Keys whose problems leave a sweep's runs as they are: with them left out, the runs can still
#: be planned and checked, so one pass reports their problems too. (A bad `scenario`, `set`,
#: `seeds`, grid, zip or draw would change which runs there are.)
_ASIDE = frozenset({"metrics", "recording"})


def read_sweep(path: str | Path) -> tuple[SweepSpec | None, list[tuple[str, str]]]:
    """The sweep file's spec and its problems as (path, message). With problems, the spec is
    the file validated without the keys that have them when all of those are keys that leave
    the runs as they are (unknown keys, `metrics`, `recording`), else None. SweepError when
    the file cannot be read as a mapping at all."""
    path = Path(path)
    try:
        data = yaml.safe_load(path.read_text())
    except OSError as exc:
        raise SweepError(f"{path}: cannot read ({exc.strerror})") from None
    except yaml.YAMLError as exc:
        raise SweepError(f"{path}: not valid YAML ({exc})") from None
    if not isinstance(data, dict):
        raise SweepError(f"{path}: expected a mapping at the top level, got {type(data).__name__}")
    try:
        return SweepSpec.model_validate(data), []
    except ValidationError as exc:
        errors = exc.errors()
    problems = [(format_loc(e["loc"]) or "(top level)", describe_error(e)) for e in errors]
    keys = {e["loc"][0] if e["loc"] else None for e in errors}
    if not all(k in _ASIDE or k is not None and k not in SweepSpec.model_fields for k in keys):
        return None, problems
    try:
        return SweepSpec.model_validate({k: v for k, v in data.items() if k not in keys}), problems
    except ValidationError:
        return None, problems


def scenario_files(spec: SweepSpec, sweep_file: Path) -> list[Path]:
    """The base scenario files, resolved against the sweep file's folder."""
    files = spec.scenarios if spec.scenarios is not None else [spec.scenario]
    return [f if f.is_absolute() else (sweep_file.parent / f) for f in files]


