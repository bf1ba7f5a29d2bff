"""A campaign file (hil/campaigns/*.toml): what varies, how it is drawn, how many samples, the
seed and the pass criteria; checked whole before anything runs, every error naming its key.

    [campaign]
    name = "paper_robustness"        # results go to <out>/<name>/
    scenario = "../scenarios/paper_section5.toml"   # relative to this file
    variant = "deadbeat"             # a run of `make demo` (hil.experiments.paper.DEMO_VARIANTS)
    samples = 1000                   # random draws (per grid point when a grid is given)
    seed = 1

    [[vary]]                         # one table per input; exactly one distribution key
    name = "arm.m1"
    scale = [0.7, 1.3]               # uniform factor on the scenario's value

    [pass]                           # optional: metric path = bound (metric <= bound);
    "force.settle_samples" = 15      # default: the paper task's bounds (issue 3)

Distributions: uniform = [lo, hi], scale = [lo, hi] (uniform factor on the nominal value),
normal = [mean, std], choice = [a, b, ...] (drawn), grid = [a, b, ...] (every value: the grid
is the cartesian product of all grid inputs, and each grid point gets the same `samples`
random draws, so tunings are compared on the same plants). Names: see hil.campaign.inputs."""
from __future__ import annotations

import itertools
import math
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from hil.experiments.task_bounds import PAPER_BOUNDS, Bound

DISTRIBUTIONS = ("uniform", "scale", "normal", "choice", "grid")
CAMPAIGNS_DIR = Path(__file__).resolve().parent.parent / "campaigns"
MAX_SAMPLES = 10_000_000


class CampaignError(ValueError):
    """The campaign file cannot be run; the message names the file and the key."""


@dataclass(frozen=True)
class Input:
    """One varied input: its name (hil.campaign.inputs) and how its value is drawn."""

    name: str
    distribution: str
    args: tuple[float, ...]

    @property
    def is_grid(self) -> bool:
        return self.distribution == "grid"

    def draw(self, rng: np.random.Generator, nominal: float) -> float:
        d, a = self.distribution, self.args
        if d == "uniform":
            return float(rng.uniform(a[0], a[1]))
        if d == "scale":
            return float(nominal * rng.uniform(a[0], a[1]))
        if d == "normal":
            return float(rng.normal(a[0], a[1]))
        if d == "choice":
            return float(a[int(rng.integers(len(a)))])
        raise AssertionError(f"{self.name}: a grid input is not drawn")


@dataclass(frozen=True)
class SamplePlan:
    """Where a sample sits: its grid point and its random draw (replicate)."""

    sample_id: int
    grid_index: int
    replicate: int


@dataclass(frozen=True)
class Campaign:
    name: str
    title: str
    source: Path
    scenario: Path
    variant: str
    samples: int
    seed: int
    inputs: tuple[Input, ...]
    bounds: tuple[Bound, ...]

    @property
    def grid_inputs(self) -> tuple[Input, ...]:
        return tuple(i for i in self.inputs if i.is_grid)

    @property
    def random_inputs(self) -> tuple[Input, ...]:
        return tuple(i for i in self.inputs if not i.is_grid)

    @property
    def grid_points(self) -> list[tuple[float, ...]]:
        return list(itertools.product(*(i.args for i in self.grid_inputs))) or [()]

    @property
    def total_samples(self) -> int:
        return len(self.grid_points) * self.samples

    def plan(self, sample_id: int) -> SamplePlan:
        if not 0 <= sample_id < self.total_samples:
            raise CampaignError(f"{self.source}: sample {sample_id} does not exist: the campaign "
                                f"has samples 0 to {self.total_samples - 1}")
        return SamplePlan(sample_id, sample_id // self.samples, sample_id % self.samples)

    def draw(self, plan: SamplePlan, nominal: dict[str, float]) -> dict[str, float]:
        """The input values of one sample. The random draws depend on (seed, replicate) only:
        each is reproducible on its own (resume, replay) and the same at every grid point."""
        values = dict(zip((i.name for i in self.grid_inputs), self.grid_points[plan.grid_index]))
        rng = np.random.default_rng([self.seed, plan.replicate])
        for i in self.random_inputs:
            values[i.name] = i.draw(rng, nominal[i.name])
        return {i.name: values[i.name] for i in self.inputs}

    def sample_seed(self, plan: SamplePlan) -> int:
        """The seed of the sample's sensor noise and wire faults (same plant, same seed)."""
        return int(np.random.default_rng([self.seed, plan.replicate, 1]).integers(2**62))


def _fail(source: Path, msg: str) -> CampaignError:
    return CampaignError(f"{source}: {msg}")


def _numbers(source: Path, where: str, value: Any, n: int | None) -> tuple[float, ...]:
    if not isinstance(value, list) or not value or (n is not None and len(value) != n):
        want = f"a list of {n} numbers" if n else "a non-empty list of numbers"
        raise _fail(source, f"{where} = {value!r} must be {want}")
    out = []
    for x in value:
        if isinstance(x, bool) or not isinstance(x, int | float) or not math.isfinite(x):
            raise _fail(source, f"{where}: {x!r} is not a finite number")
        out.append(float(x))
    return tuple(out)


def _input(source: Path, k: int, table: Any) -> Input:
    where = f"[[vary]] #{k + 1}"
    if not isinstance(table, dict) or not isinstance(table.get("name"), str):
        raise _fail(source, f"{where} needs name = \"<input>\" (e.g. \"arm.m1\")")
    name = table["name"]
    dists = [d for d in table if d != "name"]
    unknown = [d for d in dists if d not in DISTRIBUTIONS]
    if unknown or len(dists) != 1:
        raise _fail(source, f"{where} ({name}): give exactly one of {', '.join(DISTRIBUTIONS)}"
                    + (f"; unknown key {unknown[0]!r}" if unknown else ""))
    d = dists[0]
    args = _numbers(source, f"{where} ({name}) {d}", table[d],
                    2 if d in ("uniform", "scale", "normal") else None)
    if d in ("uniform", "scale") and not args[0] <= args[1]:
        raise _fail(source, f"{where} ({name}) {d} = {list(args)}: low must not exceed high")
    if d == "normal" and args[1] < 0:
        raise _fail(source, f"{where} ({name}) normal = {list(args)}: std must be >= 0")
    if d == "grid" and len(set(args)) != len(args):
        raise _fail(source, f"{where} ({name}) grid = {list(args)} repeats a value")
    return Input(name, d, args)


def _bounds(source: Path, table: Any) -> tuple[Bound, ...]:
    if table is None:
        return PAPER_BOUNDS
    if not isinstance(table, dict) or not table:
        raise _fail(source, "[pass] must map metric paths to bounds, e.g. \"force.rms_error_N\" = 1.6")
    out = []
    for path, bound in table.items():
        out.append((path, _numbers(source, f"[pass] {path!r}", [bound], 1)[0]))
    return tuple(out)


def parse_campaign(doc: dict[str, Any], source: Path) -> Campaign:
    from hil.campaign.inputs import check_input_name   # the names the sample builder knows
    from hil.experiments.paper import DEMO_VARIANTS as VARIANTS

    unknown = [k for k in doc if k not in ("campaign", "vary", "pass")]
    if unknown:
        raise _fail(source, f"unknown section {unknown[0]!r}; a campaign has [campaign], [[vary]] "
                    "and an optional [pass]")
    c = doc.get("campaign")
    if not isinstance(c, dict):
        raise _fail(source, "missing [campaign] (name, scenario, samples, seed)")
    known = {"name", "title", "scenario", "variant", "samples", "seed"}
    extra = sorted(set(c) - known)
    if extra:
        raise _fail(source, f"[campaign] unknown key {extra[0]!r}; keys: {', '.join(sorted(known))}")
    name = c.get("name")
    if not isinstance(name, str) or not name or not all(ch.isalnum() or ch in "-_" for ch in name):
        raise _fail(source, f"[campaign] name = {name!r} must be a non-empty word of letters, "
                    "digits, - and _ (it names the results directory)")
    variants = [v.name for v in VARIANTS]
    variant = c.get("variant", "deadbeat")
    if variant not in variants:
        raise _fail(source, f"[campaign] variant = {variant!r}; one of {', '.join(variants)}")
    for key in ("samples", "seed"):
        v = c.get(key)
        if isinstance(v, bool) or not isinstance(v, int) or v < (1 if key == "samples" else 0):
            raise _fail(source, f"[campaign] {key} = {v!r} must be a whole number "
                        + (">= 1" if key == "samples" else ">= 0"))
    scenario = c.get("scenario", "../scenarios/paper_section5.toml")
    if not isinstance(scenario, str):
        raise _fail(source, f"[campaign] scenario = {scenario!r} must be a path")
    scenario_path = (source.parent / scenario).resolve()
    vary = doc.get("vary", [])
    if not isinstance(vary, list) or not vary:
        raise _fail(source, "a campaign needs at least one [[vary]] table")
    inputs = tuple(_input(source, k, t) for k, t in enumerate(vary))
    seen: set[str] = set()
    for i in inputs:
        if i.name in seen:
            raise _fail(source, f"[[vary]] {i.name!r} is given twice")
        seen.add(i.name)
        try:
            check_input_name(i.name)
        except ValueError as e:
            raise _fail(source, f"[[vary]] {e}") from None
    camp = Campaign(name=name, title=str(c.get("title", name)), source=source,
                    scenario=scenario_path, variant=variant, samples=c["samples"],
                    seed=c["seed"], inputs=inputs, bounds=_bounds(source, doc.get("pass")))
    if camp.total_samples > MAX_SAMPLES:
        raise _fail(source, f"{camp.total_samples:,} samples; at most {MAX_SAMPLES:,}")
    return camp


def load_campaign(path: str | Path) -> Campaign:
    """Read and check a campaign file; CampaignError says what to fix."""
    path = Path(path).resolve()
    try:
        doc = tomllib.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        names = ", ".join(p.name for p in sorted(CAMPAIGNS_DIR.glob("*.toml")))
        raise CampaignError(f"campaign file {str(path)!r} not found (shipped: {names})") from None
    except (OSError, UnicodeDecodeError) as e:
        raise CampaignError(f"{path}: cannot be read ({e})") from None
    except tomllib.TOMLDecodeError as e:
        raise CampaignError(f"{path}: not valid TOML: {e}") from None
    return parse_campaign(doc, path)
