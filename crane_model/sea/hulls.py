"""The built-in RAO sets, computed with Capytaine (the `raos` extra): two simple box hulls.

Run ``python -m crane_model.sea.hulls --out crane_model/sea/data`` to recompute the shipped tables
crane_model/sea/data/psv.csv and crane_model/sea/data/crane_vessel.csv (the CSV format of docs/sea.md);
``--netcdf`` also writes Capytaine's own dataset beside each (not shipped: larger, and the tables hold
all the core reads).

The hulls (vessel axes: origin at midship on the centreline in the still waterline, x forward, y to
port, z up; the RAO reference point, about which the rotations are taken, is the centre of gravity):

``psv``, a platform supply vessel as a box 80 m x 18 m with 6 m draught: displacement rho V
(rho = 1025 kg/m^3, V = 8640 m^3, about 8.86e6 kg) is the mass, centre of gravity (0, 0, +0.5) m (KG
6.5 m, so GM about 1.0 m with KM = KB + BM = 3 + 4.5 m), radii of gyration roll 0.35 B = 6.3 m, pitch
0.25 L = 20 m, yaw 0.26 L = 20.8 m.

``crane_vessel``, a crane barge as a box 120 m x 40 m with 8 m draught: mass rho V (V = 38400 m^3,
about 3.94e7 kg), centre of gravity (0, 0, +4.0) m (KG 12 m, GM about 8.7 m), radii of gyration roll
0.35 B = 14 m, pitch 0.25 L = 30 m, yaw 0.26 L = 31.2 m.

Both: panels about 2 m (psv) and 3 m (crane_vessel), a lid on the
inner free surface against irregular frequencies; infinite depth, g = 9.81 m/s^2; 24 frequencies
0.2..2.0 rad/s, headings every 30 deg (0..330). Hydrostatic stiffness from Capytaine; rigid-body inertia
from the mass and radii above. Potential flow has no viscous roll damping, so an extra linear roll
damping of 5 % of critical (with the roll added mass taken as 20 % of the roll inertia) is added, a
common practice without which the roll resonance peak is unbounded.
"""

from __future__ import annotations

import argparse
import importlib
import time
from pathlib import Path

import numpy as np

from crane_model.sea.vessel import Raos, raos_from_capytaine, require_extra, write_raos_csv

RHO = 1025.0
G = 9.81
OMEGA = np.linspace(0.2, 2.0, 24)
HEADINGS_DEG = np.arange(0.0, 360.0, 30.0)
ROLL_DAMPING_RATIO = 0.05

CAPYTAINE_ORDER = ("Surge", "Sway", "Heave", "Roll", "Pitch", "Yaw")
HULLS = {
    # name: length, beam, draught, zg (above waterline), kxx, kyy, kzz, panel size
    "psv": dict(length=80.0, beam=18.0, draught=6.0, zg=0.5, radii=(6.3, 20.0, 20.8), panel=2.0),
    "crane_vessel": dict(length=120.0, beam=40.0, draught=8.0, zg=4.0, radii=(14.0, 30.0, 31.2), panel=3.0),
}


def _body(name: str, hull: dict):
    cpt = require_extra("capytaine")
    length, beam, draught, panel = hull["length"], hull["beam"], hull["draught"], hull["panel"]
    resolution = tuple(2 * max(1, int(round(d / panel / 2))) for d in (length, beam)) + (
        max(2, int(round(draught / panel))),)  # even along x and y for the two symmetry planes
    mesh = cpt.mesh_parallelepiped(size=(length, beam, draught), center=(0.0, 0.0, -draught / 2),
                                   resolution=resolution, missing_sides={"top"}, reflection_symmetry=True,
                                   name=f"{name}_hull")
    cog = np.array([0.0, 0.0, hull["zg"]])
    lid = cpt.mesh_rectangle(size=(length, beam), center=(0.0, 0.0, -0.01 * draught), resolution=resolution[:2],
                             reflection_symmetry=True, name=f"{name}_lid")
    body = cpt.FloatingBody(mesh=mesh, lid_mesh=lid,
                            dofs=cpt.rigid_body_dofs(rotation_center=cog), center_of_mass=cog, name=name)
    mass = RHO * length * beam * draught
    kxx, kyy, kzz = hull["radii"]
    inertia = np.diag([mass, mass, mass, mass * kxx**2, mass * kyy**2, mass * kzz**2])
    body.inertia_matrix = body.add_dofs_labels_to_matrix(inertia)
    body.hydrostatic_stiffness = body.compute_hydrostatic_stiffness(rho=RHO, g=G)
    return body, mass


def compute(name: str, n_jobs: int = 1):
    """The Capytaine dataset (with its ``RAO`` variable) of the hull ``name``."""
    cpt = require_extra("capytaine")
    xr = require_extra("xarray")
    hull = HULLS[name]
    body, mass = _body(name, hull)
    test_matrix = xr.Dataset(coords={
        "omega": OMEGA, "wave_direction": np.radians(HEADINGS_DEG),
        "radiating_dof": list(body.dofs), "water_depth": [np.inf], "rho": [RHO], "g": [G]})
    dataset = cpt.BEMSolver().fill_dataset(test_matrix, body, n_jobs=n_jobs, progress_bar=False)
    dataset["inertia_matrix"] = body.inertia_matrix
    dataset["hydrostatic_stiffness"] = body.hydrostatic_stiffness
    c44 = float(body.hydrostatic_stiffness.sel(influenced_dof="Roll", radiating_dof="Roll"))
    i44 = mass * hull["radii"][0] ** 2
    b44 = ROLL_DAMPING_RATIO * 2.0 * np.sqrt(c44 * 1.2 * i44)
    dissipation = body.add_dofs_labels_to_matrix(np.diag([0, 0, 0, b44, 0, 0]).astype(float))
    rao = importlib.import_module("capytaine.post_pro.rao").rao(dataset, dissipation=dissipation)
    dataset["RAO"] = rao.transpose("omega", "wave_direction", "radiating_dof")
    dataset.attrs.update(hull=name, roll_damping_ratio=ROLL_DAMPING_RATIO, mass=mass,
                         reference_point=[0.0, 0.0, hull["zg"]])
    return dataset


def radiation(name: str, n_jobs: int = 1):
    """Capytaine's radiation coefficients of the hull ``name`` about its centre of gravity: added mass
    and radiation damping (6 x 6) at omega = infinity (A_inf) and on OMEGA, and the hydrostatic
    stiffness, as the time-domain vessel (crane_model.sea.vessel_motion) reads them."""
    cpt = require_extra("capytaine")
    xr = require_extra("xarray")
    body, _ = _body(name, HULLS[name])
    omegas = np.concatenate([OMEGA, [np.inf]])
    test_matrix = xr.Dataset(coords={"omega": omegas, "radiating_dof": list(body.dofs), "water_depth": [np.inf],
                                     "rho": [RHO], "g": [G]})
    dataset = cpt.BEMSolver().fill_dataset(test_matrix, body, n_jobs=n_jobs, progress_bar=False)
    order = list(CAPYTAINE_ORDER)

    def matrix(da):
        return np.asarray(da.sel(radiating_dof=order, influenced_dof=order).transpose(
            "omega", "influenced_dof", "radiating_dof").values, dtype=float)

    added, damping = matrix(dataset["added_mass"]), matrix(dataset["radiation_damping"])
    stiffness = np.asarray(body.hydrostatic_stiffness.sel(radiating_dof=order, influenced_dof=order)
                           .transpose("influenced_dof", "radiating_dof").values, dtype=float)
    return omegas, added, damping, stiffness


def write_radiation_toml(name: str, path: Path, n_jobs: int = 1) -> None:
    """Write ``radiation(name)`` as TOML (matrices row by row: influenced dof, radiating dof)."""
    omegas, added, damping, stiffness = radiation(name, n_jobs)
    hull = HULLS[name]

    def rows(m):
        return "[\n" + "".join("  [" + ", ".join(f"{v:.6e}" for v in row) + "],\n" for row in m) + "]"

    lines = [f"# {name}: radiation coefficients about the centre of gravity (0, 0, {hull['zg']:g}) m, computed with",
             "# Capytaine by `python -m crane_model.sea.hulls --radiation` (crane_model/sea/hulls.py); SI units,",
             "# rows the influenced dof, columns the radiating dof, order surge, sway, heave, roll, pitch, yaw",
             f'name = "{name}"', f"omega = [{', '.join(f'{w:.6g}' for w in omegas[:-1])}]",
             f"hydrostatic_stiffness = {rows(stiffness)}", f"added_mass_infinite = {rows(added[-1])}"]
    for i, w in enumerate(omegas[:-1]):
        lines += ["[[frequency]]", f"omega = {w:.6g}", f"added_mass = {rows(added[i])}",
                  f"radiation_damping = {rows(damping[i])}"]
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m crane_model.sea.hulls", description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path(__file__).with_name("data"))
    parser.add_argument("--hulls", nargs="*", default=list(HULLS), choices=list(HULLS))
    parser.add_argument("--netcdf", action="store_true", help="also write Capytaine's dataset (NAME.nc)")
    parser.add_argument("--jobs", type=int, default=1)
    parser.add_argument("--radiation", action="store_true",
                        help="write the radiation coefficients (NAME_radiation.toml) instead of the RAOs")
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    if args.radiation:
        for name in args.hulls:
            start = time.perf_counter()
            try:
                write_radiation_toml(name, args.out / f"{name}_radiation.toml", args.jobs)
            except ImportError as error:
                parser.error(str(error))
            print(f"{name}: {time.perf_counter() - start:.1f} s -> {args.out / (name + '_radiation.toml')}")
        return 0
    for name in args.hulls:
        start = time.perf_counter()
        try:
            dataset = compute(name, n_jobs=args.jobs)
        except ImportError as error:  # the `raos` extra, named by require_extra
            parser.error(str(error))
        raos: Raos = raos_from_capytaine(dataset, name=name)
        hull = HULLS[name]
        header = (f"{name}: box {hull['length']:g} m x {hull['beam']:g} m, draught {hull['draught']:g} m; "
                  f"computed with Capytaine by crane_model/sea/hulls.py (see its docstring)")
        write_raos_csv(raos, args.out / f"{name}.csv", comment=header)
        if args.netcdf:
            separate = importlib.import_module("capytaine.io.xarray").separate_complex_values
            separate(dataset).to_netcdf(args.out / f"{name}.nc", engine="scipy")  # NetCDF3, no h5py needed
        print(f"{name}: {time.perf_counter() - start:.1f} s -> {args.out / (name + '.csv')}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
