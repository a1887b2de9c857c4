"""Typed schema of a skill YAML (`configs/skills/<name>.yaml`).

A skill file has four parts: `scene` and `demos` belong to the simulation (validated by
`sim.demo_config`; the model never reads them), `model` and `training` belong to this package.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any

from pydantic import Field, PrivateAttr

from model.config_io import CONFIG_DIR, StrictModel, load_config

PosInt = Annotated[int, Field(ge=1)]
Pos = Annotated[float, Field(gt=0)]


class ModelConfig(StrictModel):
    """The VAE on R^P x S^Q (docs/design.md section 3)."""

    latent_dim: Annotated[int, Field(ge=1, le=8)] = 2
    hidden: tuple[PosInt, ...] = (200, 100)  # encoder widths; the decoder mirrors them
    rbf_centres: PosInt = 500  # k-means centres of the uncertainty RBF networks
    rbf_bandwidth_scale: Pos = 0.25  # narrow bandwidth h = scale * spread of the centres / 4
    rbf_wide_scale: Pos = 1.0  # wide bandwidth H, the same way (training.rbf_bandwidth)
    rbf_wide_weight: Annotated[float, Field(ge=0.0, le=1.0)] = 1e-5  # f, the wide kernel's weight
    eps_precision: Pos = 1e-12  # floor of the position precision 1/sigma^2 (normalised units)
    eps_kappa: Pos = 1e-2  # floor of the vMF concentration
    cluster_offset: Pos = 1.0  # the q and -q clusters keep |z_1| > this (latent units; vae.py)


class TrainingConfig(StrictModel):
    """The two training phases: means (ELBO with alpha, beta), then the RBF uncertainty."""

    epochs: PosInt = 300
    rbf_epochs: PosInt = 200
    batch_size: PosInt = 256
    learning_rate: Pos = 1e-3
    rbf_learning_rate: Pos = 1e-2  # phase 2 (Adam on the softplus-parametrised RBF weights)
    rbf_samples: PosInt = 2  # phase 2: draws z ~ q(z|x,q) per training row, decoded once
    phase1_sigma: Pos = 0.02  # fixed position std of phase 1 (normalised units)
    phase1_kappa: Pos = 1e4  # fixed vMF concentration of phase 1
    alpha: Pos = 1.0  # weight of log p(x|z)
    beta: Pos = 1.0  # weight of log p(q|z)
    seed: int = 0


class SkillConfig(StrictModel):
    name: str
    _source: str | None = PrivateAttr(default=None)  # the file it was read from (load_skill)

    def __eq__(self, other: object) -> bool:
        """Equal contents (where a skill was read from does not count)."""
        return type(other) is type(self) and self.__dict__ == other.__dict__

    def __hash__(self) -> int:
        return hash(self.name)

    description: str = ""
    position_dim: Annotated[int, Field(ge=1, le=3)] = 3  # P
    orientation_dim: Annotated[int, Field(ge=2, le=4)] = 4  # Q (unit vectors on S^{Q-1})
    scene: dict[str, Any] = Field(default_factory=dict)
    demos: dict[str, Any] = Field(default_factory=dict)
    model: ModelConfig = ModelConfig()
    training: TrainingConfig = TrainingConfig()


SKILL_DIR = CONFIG_DIR / "skills"


def skill_path(name_or_path: str) -> Path:
    """The file of a skill given by name (`configs/skills/<name>.yaml`) or by file path."""
    p = Path(name_or_path)
    if p.suffix not in (".yaml", ".yml") and not p.exists():
        p = SKILL_DIR / f"{name_or_path}.yaml"
    return p


def load_skill(name_or_path: str) -> SkillConfig:
    """A skill by name (`configs/skills/<name>.yaml`) or by file path (kept: later checks of
    its sections name that file)."""
    path = skill_path(name_or_path)
    skill = load_config(path, SkillConfig)
    skill._source = str(path)
    return skill
