"""Checkpoints of a trained GeoVAE: weights, skill config, normalisation, RBF centres, report.

One `torch.save` file of plain tensors, dicts, lists, strings and numbers (loaded with
`weights_only=True`, so loading never runs pickled code). Layout:

    format: "geoskill-vae", format_version: int,
    arch: {position_dim, orientation_dim, latent_dim, hidden, eps_precision, eps_kappa, n_centres},
    state_dict: {name: tensor}  (encoder, decoder, RBF weights; buffers pos_mean, pos_scale,
                                 rbf_centres, rbf_bandwidth, ...),
    skill_config: dict (SkillConfig.model_dump), report: dict.

Writes are atomic (temporary file in the same folder, then os.replace).
"""

from __future__ import annotations

import zipfile
from pathlib import Path
from typing import Any

import torch

from model.atomic_file import atomic_target
from model.skill_config import SkillConfig
from model.vae import GeoVAE

FORMAT = "geoskill-vae"
FORMAT_VERSION = 3  # 2: the encoder's hemisphere; 3: the two-scale RBF (wide bandwidth, weight)
REQUIRED_KEYS = ("format", "format_version", "arch", "state_dict", "skill_config", "report")
ARCH_KEYS = (
    "position_dim", "orientation_dim", "latent_dim", "hidden", "eps_precision", "eps_kappa",
    "n_centres", "cluster_offset",
)  # fmt: skip
REQUIRED_STATE = (
    "pos_mean", "pos_scale", "orientation_ref", "rbf_centres", "rbf_bandwidth",
    "rbf_wide_bandwidth", "rbf_wide_weight",
)  # fmt: skip


class CheckpointError(ValueError):
    """A checkpoint file is unusable; the one-line message names the file and the reason."""


def _plain(value: Any) -> Any:
    """Report values as plain Python (numpy scalars -> float/int), for weights_only loading."""
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if value is None or isinstance(value, str):
        return str(value) if value is not None else None
    if isinstance(value, bool):
        return bool(value)
    if isinstance(value, int):
        return int(value)
    if isinstance(value, float):  # also numpy float64, a float subclass
        return float(value)
    if hasattr(value, "item"):  # numpy / torch scalars
        return value.item()
    return str(value)


def save_checkpoint(
    path: Path | str, model: GeoVAE, skill_cfg: SkillConfig, report: dict[str, Any]
) -> None:
    """Write the checkpoint atomically; the model must have its RBF networks fitted."""
    path = Path(path)
    if not model.rbf_fitted:
        raise ValueError("save_checkpoint: the model has no RBF networks yet (train it first)")
    payload = {
        "format": FORMAT,
        "format_version": FORMAT_VERSION,
        "arch": {
            "position_dim": model.position_dim,
            "orientation_dim": model.orientation_dim,
            "latent_dim": model.latent_dim,
            "hidden": list(model.hidden),
            "eps_precision": model.eps_precision,
            "eps_kappa": model.eps_kappa,
            "n_centres": model.n_centres,
            "cluster_offset": model.cluster_offset,
        },
        "state_dict": {k: v.detach().clone() for k, v in model.state_dict().items()},
        "skill_config": skill_cfg.model_dump(mode="json"),
        "report": _plain(report),
    }
    with atomic_target(path) as tmp:
        torch.save(payload, tmp)


def _first_line(exc: BaseException, limit: int = 160) -> str:
    """The exception's text on one line (lines joined), cut to `limit` characters."""
    text = " ".join(part.strip() for part in str(exc).splitlines() if part.strip())
    text = text or type(exc).__name__
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _read(path: Path) -> dict[str, Any]:
    try:
        with open(path, "rb") as f:
            head = f.read(4)
    except FileNotFoundError:
        raise CheckpointError(f"{path}: file not found") from None
    except OSError as exc:
        raise CheckpointError(f"{path}: cannot read ({exc.strerror})") from None
    if len(head) < 4:
        raise CheckpointError(f"{path}: truncated or empty checkpoint ({len(head)} bytes)")
    if head != b"PK\x03\x04":  # torch.save writes a zip archive
        raise CheckpointError(f"{path}: not a torch checkpoint (no zip archive header)")
    try:
        with zipfile.ZipFile(path) as z:
            names = z.namelist()
    except (zipfile.BadZipFile, OSError, ValueError):
        raise CheckpointError(
            f"{path}: truncated or corrupt checkpoint (zip archive incomplete)"
        ) from None
    if not any(n.endswith("/data.pkl") for n in names):
        raise CheckpointError(
            f"{path}: not a geoskill checkpoint (a zip archive but no torch.save file)"
        )
    try:
        data = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:
        reason = _first_line(exc)
        if "central directory" in reason or "zip archive" in reason:
            raise CheckpointError(f"{path}: truncated or corrupt checkpoint ({reason})") from None
        raise CheckpointError(f"{path}: not a geoskill checkpoint ({reason})") from None
    if not isinstance(data, dict):
        raise CheckpointError(f"{path}: not a geoskill checkpoint (holds {type(data).__name__})")
    return data


def load_checkpoint(path: Path | str) -> tuple[GeoVAE, SkillConfig, dict[str, Any]]:
    """Read and check a checkpoint; raise CheckpointError naming the file and the reason."""
    path = Path(path)
    data = _read(path)
    missing = [k for k in REQUIRED_KEYS if k not in data]
    if missing or data.get("format") != FORMAT:
        what = f"missing key {missing[0]!r}" if missing else f"format {data.get('format')!r}"
        raise CheckpointError(f"{path}: not a geoskill checkpoint ({what})")
    version = data["format_version"]
    if version != FORMAT_VERSION:
        raise CheckpointError(
            f"{path}: incompatible checkpoint format_version {version!r} "
            f"(this code reads version {FORMAT_VERSION}); retrain or convert it"
        )
    for key in ("arch", "state_dict", "skill_config", "report"):
        if not isinstance(data[key], dict):
            raise CheckpointError(
                f"{path}: damaged checkpoint ({key} is a {type(data[key]).__name__}, not a dict)"
            )
    arch, state = data["arch"], data["state_dict"]
    bad_arch = [k for k in ARCH_KEYS if k not in arch]
    bad_state = [k for k in REQUIRED_STATE if k not in state]
    if bad_arch or bad_state:
        what = f"arch.{bad_arch[0]}" if bad_arch else f"state_dict.{bad_state[0]}"
        raise CheckpointError(f"{path}: damaged checkpoint (missing {what})")
    try:
        skill_cfg = SkillConfig.model_validate(data["skill_config"])
        model = GeoVAE(
            arch["position_dim"],
            arch["orientation_dim"],
            arch["latent_dim"],
            tuple(arch["hidden"]),
            arch["eps_precision"],
            arch["eps_kappa"],
            n_centres=arch["n_centres"],
            cluster_offset=arch["cluster_offset"],
        )
        model.load_state_dict(state, strict=True)
    except Exception as exc:
        raise CheckpointError(f"{path}: damaged checkpoint ({_first_line(exc)})") from None
    bad = next((k for k, v in model.state_dict().items() if not torch.isfinite(v).all()), None)
    if bad is not None:
        raise CheckpointError(f"{path}: damaged checkpoint (state_dict.{bad} is not finite)")
    for p in model.parameters():
        p.requires_grad_(False)
    model.eval()
    return model, skill_cfg, dict(data["report"])
