"""Regenerate the peer reference numbers stored beside this script.

Run from the repository root with nolds 0.6.2 and pyunicorn installed:
    python tests/data/analysis/make_reference.py
Writes henon_x_2000.npy (the series) and peer_reference.json (the peers'
numbers on it, with the peers' versions and the exact calls). The tests only
read these files; they never import a peer.
"""
import json
from importlib.metadata import version
from pathlib import Path

import nolds
import numpy as np
from pyunicorn.timeseries import RecurrencePlot

from harness.analysis import systems

HERE = Path(__file__).parent


def pyunicorn_rqa(x, metric, **threshold):
    rp = RecurrencePlot(x, dim=2, tau=1, metric=metric, silence_level=2, **threshold)
    return {"RR": float(rp.recurrence_rate()), "DET": float(rp.determinism(l_min=2)),
            "L": float(rp.average_diaglength(l_min=2)), "Lmax": int(rp.max_diaglength()),
            "ENT_nats": float(rp.diag_entropy(l_min=2)), "LAM": float(rp.laminarity(v_min=2)),
            "TT": float(rp.trapping_time(v_min=2)), "Vmax": int(rp.max_vertlength()),
            "threshold": None if rp.threshold is None else float(rp.threshold)}


def main():
    x = systems.henon(2000)[:, 0]
    np.save(HERE / "henon_x_2000.npy", x)
    radii = 0.01 * 10 ** (np.arange(16) / 10)
    ref = {
        "series": "henon_x_2000.npy: Hénon (1.4, 0.3) x, 2000 iterates after 1000 transient",
        "versions": {"nolds": version("nolds"), "pyunicorn": version("pyunicorn")},
        "pyunicorn": {
            "call": "RecurrencePlot(x, dim=2, tau=1, metric=M, threshold=0.2 | "
                    "recurrence_rate=0.05); l_min = v_min = 2",
            "euclidean_threshold_0.2": pyunicorn_rqa(x, "euclidean", threshold=0.2),
            "supremum_threshold_0.2": pyunicorn_rqa(x, "supremum", threshold=0.2),
            "euclidean_rate_0.05": pyunicorn_rqa(x, "euclidean", recurrence_rate=0.05),
        },
        "nolds": {
            "lyap_r_call": "lyap_r(x, emb_dim=2, lag=1, min_tsep=10, trajectory_len=12, "
                           "fit='poly')",
            "lyap_r": float(nolds.lyap_r(x, emb_dim=2, lag=1, min_tsep=10, trajectory_len=12,
                                         fit="poly")),
            "corr_dim_call": "corr_dim(x, emb_dim=2, rvals=0.01*10**(arange(16)/10), fit='poly')",
            "corr_dim_rvals": radii.tolist(),
            "corr_dim": float(nolds.corr_dim(x, emb_dim=2, rvals=radii, fit="poly")),
        },
    }
    (HERE / "peer_reference.json").write_text(json.dumps(ref, indent=1) + "\n")


if __name__ == "__main__":
    main()
