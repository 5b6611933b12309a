"""Whole trajectories (single env and vector env, the training task, the full model and the paper preset)
match the digests stored before the step's path was made faster: not one bit moved
(``tests/trajectory_reference.py`` writes them)."""

from __future__ import annotations

import json

import pytest
import trajectory_reference as ref

STORED = json.loads(ref.PATH.read_text())


@pytest.mark.parametrize("name", sorted(ref.SINGLE))
def test_single_env_trajectories_match_their_stored_digest(name):
    assert ref.single_digest(ref.SINGLE[name]) == STORED[f"single_{name}"]


@pytest.mark.parametrize("name", sorted(ref.VECTOR))
def test_vector_env_trajectories_match_their_stored_digest(name):
    assert ref.vector_digest(*ref.VECTOR[name]) == STORED[f"vector_{name}"]


def test_the_digest_sees_one_action_moved_by_one_ulp():
    kwargs = ref.SINGLE["paper"]
    assert ref.single_digest(kwargs, episodes=1, steps=60) == ref.single_digest(kwargs, episodes=1, steps=60)
    assert ref.single_digest(kwargs, episodes=1, steps=60) != ref.single_digest(kwargs, episodes=1, steps=60, nudge=30)
