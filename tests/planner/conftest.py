"""The shipped pour and grasp models and their latent graphs (built once per session)."""

from __future__ import annotations

from pathlib import Path

import pytest

from model.checkpoint import load_checkpoint
from planner.graph_search import warm_up
from planner.latent_graph import LatentGraph
from planner.numpy_vae import NumpyVAE

PRETRAINED = Path(__file__).resolve().parents[2] / "model" / "pretrained"


def _graph(model, half: int = 1) -> LatentGraph:
    warm_up()
    return LatentGraph(NumpyVAE(model), size=100, half=half)


@pytest.fixture(scope="session")
def pour_model():
    return load_checkpoint(PRETRAINED / "pour.pt")[0]


@pytest.fixture(scope="session")
def pour_graph(pour_model) -> LatentGraph:
    return _graph(pour_model)


@pytest.fixture(scope="session")
def grasp_model():
    return load_checkpoint(PRETRAINED / "grasp.pt")[0]


@pytest.fixture(scope="session")
def grasp_graph(grasp_model) -> LatentGraph:
    return _graph(grasp_model)


@pytest.fixture(scope="session")
def grasp_mirror(grasp_model) -> LatentGraph:
    """The grasp graph over the other half-plane (GeodesicPlanner's mirror)."""
    return _graph(grasp_model, half=-1)


@pytest.fixture(scope="session")
def pour_mirror(pour_model) -> LatentGraph:
    return _graph(pour_model, half=-1)
