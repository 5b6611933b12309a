"""Benchmark suites: the training distribution (``train``), the held-out ``test`` suite and users' own.

A suite is a list of :class:`Scenario` cases, each run for ``seeds`` episodes. ``train`` is built in
code (:func:`train_suite`, the distribution the shipped policy was trained on); ``test`` and any
user suite are YAML files in the format documented at the top of ``buv_gym/evaluation/data/test.yml``.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

SUITES_DIR = Path(__file__).resolve().parent / "data"  # the test suite and the stored references
REPO_ROOT = SUITES_DIR.parents[2]
SUITE_NAMES = ("train", "test", "selection")
DT = 1.0 / 18.0

# the train suite: setpoint steps of the training distribution (surface/1..5 m), currents, DR off/on
SCHEDULES: dict[str, tuple[tuple[float, float], ...]] = {
    "surface_to_1m": ((0.0, 1.0),),
    "surface_to_2m": ((0.0, 2.0),),
    "surface_to_3m": ((0.0, 3.0),),
    "surface_to_4m": ((0.0, 4.0),),
    "surface_to_5m": ((0.0, 5.0),),
    "2m_to_4m": ((0.0, 2.0), (30.0, 4.0)),
    "4m_to_1m": ((0.0, 4.0), (30.0, 1.0)),
    "1m_to_3m": ((0.0, 1.0), (30.0, 3.0)),
    "5m_to_2m": ((0.0, 5.0), (30.0, 2.0)),
}
CURRENTS = (0.0, 0.25, 0.5)
RANDOMISATION = {
    "buoyancy_margin_range": (9.0, 15.0),
    "thrust_scale_range": (0.85, 1.15),
    "added_mass_scale_range": (0.9, 1.1),
    "depth_noise_std": 0.005,
    "trim_noise_std": 0.002,
}
N_SEEDS = 5
BASE_SEED = 20_000


@dataclass(frozen=True)
class Scenario:
    """One case of a suite: a setpoint trajectory, a current, env kwargs and reset options, a seed.

    ``schedule`` holds (time, depth) points (empty when ``options`` carries a generator);
    ``options`` more reset options (``setpoint_generator``, ``setpoint_interpolation``,
    ``initial_state``); ``env_extra`` env kwargs on top of the suite's; ``duration`` in s.
    """

    name: str
    schedule: tuple[tuple[float, float], ...]
    current: float
    randomised: bool
    seed: int
    preset: str = "full"
    options: Mapping[str, Any] = field(default_factory=dict)
    env_extra: Mapping[str, Any] = field(default_factory=dict)
    duration: float = 60.0

    @property
    def key(self) -> str:
        return f"{self.name}|current={self.current}|dr={int(self.randomised)}"

    def env_kwargs(self) -> dict[str, Any]:
        kw: dict[str, Any] = {
            "scenario": "constant", "current_speed": self.current, "current_direction": None, "preset": self.preset
        }  # fmt: skip
        if self.randomised:
            kw.update(RANDOMISATION)
        kw.update(self.env_extra)
        steps = round(self.duration / DT)
        if steps != 1080:
            kw["max_episode_steps"] = steps
        return kw

    def reset_options(self) -> dict[str, Any]:
        opts = dict(self.options)
        if self.schedule:
            opts["setpoints"] = self.schedule
        return opts


@dataclass(frozen=True)
class Suite:
    name: str
    description: str
    scenarios: tuple[Scenario, ...]
    seeds: int
    source: str

    @property
    def groups(self) -> list[str]:
        return list(dict.fromkeys(sc.name for sc in self.scenarios))


def train_suite(n_seeds: int = N_SEEDS, schedules: Iterable[str] | None = None, preset: str = "full") -> Suite:
    """The training distribution's suite: each (schedule, current, randomisation) case ``n_seeds`` seeds."""
    names = list(schedules) if schedules is not None else list(SCHEDULES)
    out = []
    for g, (name, current, dr) in enumerate((n, c, d) for n in names for c in CURRENTS for d in (False, True)):
        out.append(Scenario(name, SCHEDULES[name], current, dr, BASE_SEED + 100 * g, preset))
    return Suite(
        "train", "the shipped policy's training distribution: setpoint steps from the surface and between 1..5 m, "
        "currents 0, 0.25 and 0.5 m/s, domain randomisation off and on", tuple(out), n_seeds,
        "buv_gym/evaluation/suites.py",
    )  # fmt: skip


SELECTION_SEED = 3_000_000  # the selection suite's seeds: disjoint from training (< 2**20 + n_envs) and the test suite
SELECTION_CURRENTS = (0.0, 0.25, 0.5)
SELECTION_SEEDS = 4


def selection_suite(env_kwargs: Mapping[str, Any] | None = None, n_seeds: int = SELECTION_SEEDS) -> Suite:
    """Fixed held-out episodes of a training distribution (default: the registered training task,
    ``buv_gym.envs.config.TASKS["train"]``, which every shipped hyperparameter file trains on), on which learned
    policies are selected during training and PID/SMC are tuned: one case per mission kind (one case when
    the scenario is not "mission") and current speed (0, 0.25, 0.5 m/s, seeded directions), each
    ``n_seeds`` episodes. Everything else (randomisation, noise, vertical current, starts) is drawn as in
    training, from seeds SELECTION_SEED + 100 k + i that no training run or test case uses."""
    from buv_gym.envs.config import TASKS
    from buv_gym.envs.missions import MissionSpec

    kw = dict(TASKS["train"] if env_kwargs is None else env_kwargs)
    steps = kw.pop("max_episode_steps", None)
    duration = (int(steps) if steps is not None else round(60.0 / DT)) * DT
    spec = MissionSpec.from_value(kw.get("mission")) if kw.get("scenario") == "mission" else None
    kinds: list[str | None] = [k for k, w in spec.kinds if w > 0] if spec is not None else [None]
    out = []
    for g, (kind, current) in enumerate((k, c) for k in kinds for c in SELECTION_CURRENTS):
        extra = {**kw, "current_speed": current, "current_direction": None}
        if spec is not None and kind is not None:
            extra["mission"] = {**spec.as_dict(), "kinds": {kind: 1.0}}
        name = kind if kind is not None else str(kw.get("scenario", "paper"))
        out.append(Scenario(name, (), current, False, SELECTION_SEED + 100 * g, str(kw.get("preset") or "full"),
                            {}, extra, round(duration, 9)))  # fmt: skip
    return Suite(
        "selection", "fixed held-out episodes of the training distribution: one case per mission kind and current "
        "(0, 0.25, 0.5 m/s), the rest drawn as in training", tuple(out), n_seeds, "buv_gym/evaluation/suites.py",
    )  # fmt: skip


class SuiteError(ValueError):
    """A suite file that cannot be used; the message names the file, the group and the key."""


def _validated(model: Any, value: Any, where: str) -> Any:
    from buv_gym.schema import validate

    return validate(model, value, where, SuiteError)


def load_suite(path: str | Path, preset: str = "full", n_seeds: int | None = None) -> Suite:
    """Read and check a suite file (the ``test.yml`` format). Every case is built once (env config and
    reset options) so that a bad value fails here, naming the group, not halfway through a benchmark."""
    import yaml

    from buv_gym.yaml_io import yaml_loader

    path = Path(path)
    if not path.is_file():
        raise SuiteError(f"suite file not found: {path}")
    try:
        data = yaml.load(path.read_text(), Loader=yaml_loader())
    except (yaml.YAMLError, UnicodeDecodeError) as exc:
        raise SuiteError(f"{path}: not a YAML file: {str(exc).splitlines()[0]}") from None
    from buv_gym.evaluation.suite_schema import Group, SuiteFile

    if not isinstance(data, Mapping):
        raise SuiteError(f"{path}: a suite file is a mapping with {', '.join(SuiteFile.model_fields)}")
    top = _validated(SuiteFile, data, str(path))
    seeds = n_seeds if n_seeds is not None else top.seeds
    defaults = top.defaults or {}
    out: list[Scenario] = []
    names: set[str] = set()
    for gi, raw in enumerate(top.groups):
        named = isinstance(raw, Mapping) and isinstance(raw.get("name"), str) and raw["name"]
        where = f"{path}: group {raw['name']!r}" if named else f"{path}: groups[{gi}]"
        g = _validated(Group, raw, where)
        if g.name in names:
            raise SuiteError(f"{where} appears twice")
        names.add(g.name)
        options: dict[str, Any] = {}
        schedule: tuple[tuple[float, float], ...] = ()
        if g.setpoints is not None:
            schedule = tuple(tuple(p) if isinstance(p, list) else p for p in g.setpoints)
            if g.interpolation is not None:
                options["setpoint_interpolation"] = g.interpolation
        else:
            options["setpoint_generator"] = dict(g.generator)
        if g.initial_state is not None:
            options["initial_state"] = (
                dict(g.initial_state) if isinstance(g.initial_state, Mapping) else g.initial_state
            )
        currents = g.current if isinstance(g.current, list) else [g.current]
        extra = {**defaults, **(g.env_kwargs or {})}
        for speed in currents:
            sc = Scenario(g.name, schedule, speed, False, top.base_seed + 100 * len(out), preset, options, extra,
                          g.duration)  # fmt: skip
            _check_case(where, sc)
            out.append(sc)
    root = REPO_ROOT
    shown = str(path.resolve().relative_to(root)) if path.resolve().is_relative_to(root) else str(path)
    return Suite(top.suite or path.stem, top.description.strip(), tuple(out), seeds, shown)


def suite_by_name(
    name: str, preset: str = "full", n_seeds: int | None = None, schedules: Iterable[str] | None = None
) -> Suite:
    """``train``, ``test``, or the path of a suite file."""
    if name == "train":
        return train_suite(n_seeds if n_seeds is not None else N_SEEDS, schedules, preset)
    if name == "test":
        return load_suite(SUITES_DIR / "test.yml", preset, n_seeds)
    if name == "selection":
        return selection_suite(None, n_seeds if n_seeds is not None else SELECTION_SEEDS)
    return load_suite(name, preset, n_seeds)


def _check_case(where: str, sc: Scenario) -> None:
    """Build the case as a benchmark runs it (the vector env with its kwargs, ``max_episode_steps``
    included, and its reset options checked), so that a case that would fail at run time fails here."""
    import gymnasium as gym

    from buv_gym import ENV_ID
    from buv_gym.envs.config import class_defaults

    try:
        kwargs = class_defaults(sc.env_kwargs())
        venv = gym.make_vec(ENV_ID, num_envs=1, vectorization_mode="vector_entry_point", **kwargs)
        try:
            venv.unwrapped.task.reset_plan(sc.reset_options())  # type: ignore[attr-defined]
        finally:
            venv.close()
    except (TypeError, ValueError, OverflowError, MemoryError) as exc:
        raise SuiteError(f"{where}: {exc}") from None
