"""The schema of a suite file (the format documented at the top of ``buv_gym/evaluation/data/test.yml``)
on pydantic; :func:`buv_gym.evaluation.suites.load_suite` validates against it, then builds every case
with the env's own checks."""

from __future__ import annotations

from typing import Annotated, Any

from pydantic import Field, model_validator

from buv_gym.schema import Model, either, fail, real, whole

FILE_SEEDS = 5  # episodes per case unless the file or the command line says otherwise
BASE_SEED = 500_000
Speed = real(0.0, 0.5)
UNSET: Any = None  # a key the group leaves out (defaults are not validated; a given null is refused)


class SuiteFile(Model):
    """A suite file's top level."""

    suite: str = ""
    description: str = ""
    seeds: whole(1, 1000) = FILE_SEEDS
    base_seed: whole(0, 2**31) = BASE_SEED
    defaults: Annotated[dict[str, Any] | None, Field(description="env kwargs")] = None
    groups: Annotated[list[Any], Field(min_length=1, description="groups")]


class Group(Model):
    """One group: its cases share a setpoint trajectory (fixed points or a generator) and run at each of
    its current speeds, in m/s."""

    name: Annotated[str, Field(min_length=1)]
    duration: real(1.0, 3600.0) = 60.0
    setpoints: Annotated[list[Any], Field(min_length=1, description="[time, depth] pairs")] = UNSET
    interpolation: Any = None
    generator: Annotated[dict[str, Any], Field(description="with a name")] = UNSET
    initial_state: Any = None
    current: either(
        {"one": Speed, "many": Annotated[list[Speed], Field(min_length=1)]},
        lambda v: "many" if isinstance(v, list) else "one",
    ) = 0.0
    env_kwargs: Annotated[dict[str, Any] | None, Field(description="env kwargs")] = None

    @model_validator(mode="after")
    def _one_trajectory(self) -> Group:
        if ("setpoints" in self.model_fields_set) == ("generator" in self.model_fields_set):
            raise fail("give exactly one of setpoints and generator")
        return self
