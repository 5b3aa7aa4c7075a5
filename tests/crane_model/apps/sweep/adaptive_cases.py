"""A cheap deterministic stand-in for crane_model.apps.sweep.case.run_case whose cells decide at different
seed counts (importable by Dask worker processes: tests/crane_model/sea on their path).

With the default criteria (confidence 0.9, max_event_probability 0.1), an event gate passes with no
event in n lifts only when 1 - 0.1^(1/n) <= 0.1, i.e. n >= 22 (closed form):

- hs 1: no event in any lift, eta far below the limit: every criterion decided (pass) at 30 seeds
  (20 leave C, S, O, L undecided: upper bound 0.109);
- hs 2: a re-contact in every lift: C a decided failure at 10 seeds (lower bound 0.1^(1/10) = 0.79),
  the other event gates decided (pass) at 30;
- hs 3: a re-contact every 10th lift (P = 0.1, the limit itself): C never decided, the cell runs to max.
"""

from __future__ import annotations

import os

import numpy as np


def run_case(case) -> dict:
    rng = np.random.default_rng([case.seed, round(case.hs * 1000), round(case.tp * 1000)])
    recontacted = {1.0: False, 2.0: True}.get(case.hs, case.seed % 10 == 0)
    return {"hs": case.hs, "tp": case.tp, "heading_deg": case.heading_deg, "load_mass": case.load_mass,
            "hook_speed": case.hook_speed, "seed": case.seed, "error": None,
            "peak_eta": float(rng.gumbel(1.1, 0.01)), "lift_off_time": 5.0 + float(rng.random()),
            "recontacted": bool(recontacted), "recontacts": int(recontacted), "slacked": False, "slack_events": 0,
            "min_tension_fraction": 0.5, "max_offlead_deg": 1.0, "max_sidelead_deg": 0.5,
            "v_hook_required_en13852": 0.2, "worker_pid": os.getpid(), "wall_time": 0.0}
