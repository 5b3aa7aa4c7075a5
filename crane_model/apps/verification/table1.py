"""The equivalent pedestal's Table 1 (paper section 4) reproduced from its FEM columns by eqs. (35)-(37)."""

from __future__ import annotations

import math

from ...api.compile import pedestal_section
from ...api.equivalent_pedestal import PAPER_TABLE1, PAPER_TABLE1_PRINTED, equivalent_pedestal
from ...api.spec import load_spec
from .core import CheckResult, table

L10_TOLERANCE = 0.5e-2  # rows 5-20: the printed l(1,0) to 0.5 % (it is printed to 1 mm of ~20 m, dU_z to 0.01 mm)
HALF_UNIT_DU_Z = 0.005e-3  # m: dU_z is printed to 0.01 mm


def _sig3(x: float) -> float:
    return float(f"{x:.3g}")


def table1_reproduced() -> CheckResult:
    """phi_k, l(1,0) and c of Table 1 from M_k, dU_y, dU_z (eqs. 35-37) against the printed columns."""
    spec = load_spec()
    p = spec.pedestal
    rows = equivalent_pedestal(PAPER_TABLE1, height=p.height, flange_radius=p.flange_radius)
    phi_ok, c_ok, l10_ok, rounding_ok = [], [], [], []
    lines, worst_l10 = [], 0.0
    for no, (row, printed) in enumerate(zip(rows, PAPER_TABLE1_PRINTED, strict=True), start=1):
        phi_printed, l10_printed_mm, c_printed = printed
        phi_ok.append(row.phi_deg_rounded == phi_printed and abs(math.degrees(row.phi) - phi_printed) <= 0.005 + 1e-12)
        c_ok.append(math.isclose(_sig3(row.stiffness_as_printed), c_printed * 1e3, rel_tol=1e-12))
        dev = row.l10 / (l10_printed_mm / 1e3) - 1
        if no >= 5:
            l10_ok.append(abs(dev) <= L10_TOLERANCE)
            worst_l10 = max(worst_l10, abs(dev))
        else:  # rows 1-4: the printed l(1,0) lies inside what dU_z's rounding allows (l(1,0) grows with dU_z)
            m, du_y, du_z = PAPER_TABLE1[no - 1]
            low, high = (equivalent_pedestal([(m, du_y, z)], height=p.height, flange_radius=p.flange_radius)[0].l10
                         for z in (du_z - HALF_UNIT_DU_Z, du_z + HALF_UNIT_DU_Z))
            rounding_ok.append(low < l10_printed_mm / 1e3 < high)
        lines.append((no, f"{row.moment / 1e3:.0f}", f"{math.degrees(row.phi):.4f}", f"{phi_printed:.2f}",
                      f"{row.l10 * 1e3:.0f}", f"{l10_printed_mm:.0f}", f"{dev:+.2%}",
                      f"{row.stiffness_as_printed / 1e3:.3g}", f"{c_printed:.3g}"))
    # the last row's exact secant stiffness against beam theory of the tube, EI / H
    _, second_moment, _ = pedestal_section(spec)
    beam = p.youngs_modulus * second_moment / p.height
    beam_error = rows[-1].stiffness / beam - 1
    ok = all(phi_ok) and all(c_ok) and all(l10_ok) and all(rounding_ok) and abs(beam_error) <= 1.5e-2
    return CheckResult(
        title="Table 1 of the paper (equivalent pedestal, eqs. 35-37)",
        checked="phi_k, l(1,0) and c_k of all 20 rows of Table 1 computed from its FEM columns M_k, dU_y, dU_z",
        reference="Table 1 as printed in the paper; and beam theory of the pedestal tube, EI/H, for the last row's "
                  "stiffness",
        tolerance="phi_k equal to the printed 0.01 deg; c_k (from the rounded phi_k) equal to its 3 printed figures; "
                  "l(1,0) within 0.5 % for rows 5-20 and, rows 1-4, inside what the 0.01 mm rounding of dU_z allows; "
                  "the last row's c within 1.5 % of EI/H (the FEM's flange and shell effects)",
        measured=f"phi {sum(phi_ok)}/20, c {sum(c_ok)}/20, l(1,0) rows 5-20 {sum(l10_ok)}/16 (worst "
                 f"{worst_l10:.2%}), rows 1-4 {sum(rounding_ok)}/4 in their rounding interval; last c vs EI/H "
                 f"{beam_error:+.2%}",
        passed=ok,
        values={"phi_rows": float(sum(phi_ok)), "c_rows": float(sum(c_ok)), "l10_rows": float(sum(l10_ok)),
                "rounding_rows": float(sum(rounding_ok)), "worst_l10": worst_l10, "beam_error": beam_error},
        details=table(("No.", "M_k (kN m)", "phi_k (deg)", "printed", "l(1,0) (mm)", "printed", "deviation",
                       "c (kN m/rad)", "printed"), lines),
    )
