"""Run every shipped config and save (or compare) the trajectories, to show two versions agree.

Usage::

    PYTHONPATH=/path/old python scripts/compare_shipped_runs.py save old.npz
    PYTHONPATH=/path/new python scripts/compare_shipped_runs.py save new.npz
    python scripts/compare_shipped_runs.py compare old.npz new.npz

``save`` runs ``ipb.load_experiment(name).run()`` for each of
``impactpb.shipped.shipped_configs()`` and stores ``q`` and the impact times; ``compare``
prints the largest difference per config (0.0: bit for bit the same).
"""

from __future__ import annotations

import sys

import numpy as np


def save(path: str) -> None:
    """Run the shipped configs; store q and the impact times of each."""
    import impactpb as ipb
    from impactpb.shipped import shipped_configs

    out: dict[str, np.ndarray] = {}
    for name in shipped_configs():
        traj = ipb.load_experiment(name).run()
        out[name] = np.asarray(traj.q)
        out[f"{name}__impact_t"] = np.asarray(traj.impact_t)
    np.savez(path, **out)
    print(f"{len(out) // 2} configs saved to {path} (impactpb from {ipb.__file__})")


def compare(a_path: str, b_path: str) -> None:
    """Print the largest |difference| of every stored array."""
    a, b = np.load(a_path), np.load(b_path)
    for key in sorted(set(a.files) | set(b.files)):
        if key not in a.files or key not in b.files or a[key].shape != b[key].shape:
            print(f"{key}: missing or of another shape")
            continue
        print(f"{key}: max |difference| {float(np.max(np.abs(a[key] - b[key]), initial=0.0))}")


if __name__ == "__main__":
    if len(sys.argv) == 3 and sys.argv[1] == "save":
        save(sys.argv[2])
    elif len(sys.argv) == 4 and sys.argv[1] == "compare":
        compare(sys.argv[2], sys.argv[3])
    else:
        sys.exit(__doc__)
