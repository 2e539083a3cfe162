"""The headline numbers of a scored sequence: one row of ``summary.csv``, one cell per metric."""

from __future__ import annotations

import numpy as np

from mhbench.metrics.axis_errors import AxisErrors
from mhbench.metrics.clear import ClearResult
from mhbench.metrics.hota import HotaResult
from mhbench.metrics.identity import IdentityResult

__all__ = ["headline"]


def headline(
    c: ClearResult, i: IdentityResult, h: HotaResult, e: AxisErrors | dict[str, float]
) -> dict[str, float]:
    """MOTA, MOTP (metres), IDSW, Frag, MT/PT/ML, IDF1/IDP/IDR, HOTA/DetA/AssA/LocA (means
    over alpha) and the RMSE of each axis (metres; from ``e``, or ``e`` maps x/y/z to it)."""
    rmse = e if isinstance(e, dict) else {a: e.overall[a].rmse for a in ("x", "y", "z")}
    return {
        "MOTA": c.mota,
        "MOTP_m": c.motp_m,
        "IDSW": c.idsw,
        "Frag": c.frag,
        "MT": c.mt,
        "PT": c.pt,
        "ML": c.ml,
        "IDF1": i.idf1,
        "IDP": i.idp,
        "IDR": i.idr,
        "HOTA": h.hota,
        "DetA": float(np.mean(h.det_a)),
        "AssA": float(np.mean(h.ass_a)),
        "LocA": float(np.mean(h.loc_a)),
        **{f"RMSE_{a}": rmse[a] for a in ("x", "y", "z")},
    }
