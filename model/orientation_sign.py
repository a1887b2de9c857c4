"""The hemisphere of a skill's orientations: which of q and -q the encoder calls "plus".

q and -q are the same orientation and the recorded signs are arbitrary (docs/design.md 2: the
data are never sign-fixed; training doubles them). The encoder still needs one convention to send
q and -q to the two separate latent clusters of the paper: the sign of q . q_ref, with q_ref the
mean orientation of the demonstrations once their signs are made consistent. This module only
computes that reference and the labels; it never changes a dataset.
"""

from __future__ import annotations

import numpy as np

from model.dataset import DemoDataset


def consistent_signs(ds: DemoDataset) -> np.ndarray:
    """+-1 per row such that sign * q is continuous along each demo and each demo agrees with
    demo 0 at the same fraction of its duration."""
    q = ds.orientation
    s = np.ones(len(q))
    slices = ds.demo_slices()
    for rows in slices:
        steps = np.sign((q[rows][1:] * q[rows][:-1]).sum(-1))
        s[rows] = np.concatenate([[1.0], np.cumprod(np.where(steps == 0, 1.0, steps))])
    ref = s[slices[0], None] * q[slices[0]]
    for rows in slices[1:]:
        at = np.linspace(0, len(ref) - 1, len(rows)).round().astype(int)
        if ((s[rows, None] * q[rows]) * ref[at]).sum() < 0:
            s[rows] *= -1
    return s


def reference_orientation(ds: DemoDataset) -> np.ndarray:
    """q_ref (Q,): the normalised mean of the sign-consistent orientations."""
    m = (consistent_signs(ds)[:, None] * ds.orientation).mean(0)
    norm = float(np.linalg.norm(m))
    if norm < 1e-9:  # orientations spread evenly: any axis is as good as another
        return np.eye(ds.orientation.shape[1])[0]
    return m / norm
