"""Each component alone as a cantilever (pedestal K, frame W, boom J) against Euler-Bernoulli
bending and St Venant torsion: tip deflection under a tip force, tip rotation under an end moment,
first frequencies, the division converging as the number of sdes grows."""

import math

import numpy as np
import pytest

import crane_model as cm
from crane_model import dynamics as D
from crane_model.compile import pedestal_section
from crane_model.discretization import divide_beam

# gravity nearly off: beam theory has no self-weight (P-delta) term
SPEC = cm.load_spec(overrides={"environment": {"gravity": 1e-9}})
BETA1 = 1.8751  # beta_1 L of a cantilever's first bending mode (cos b cosh b = -1)
DIVISIONS = (2, 5, 10)


def _pedestal():
    area, second_moment, polar = pedestal_section(SPEC)
    p = SPEC.pedestal
    ei = p.youngs_modulus * second_moment
    return p.height, p.density * area, {"x": ei, "y": ei}, p.shear_modulus * polar, p.density * polar


# length, mass per length, bending stiffness about each bending axis, torsion GJ and rho I_p (None: no torsion)
BEAMS = {
    "pedestal": _pedestal(),  # vertical (z), bends about x and y (the same tube), twists about z
    "frame": (SPEC.frame.height, SPEC.frame.mass_per_length, {"y": SPEC.frame.bending_stiffness}, None, None),
    "boom": (SPEC.boom.length, SPEC.boom.mass_per_length,  # horizontal (x), twists about x
             {"y": SPEC.boom.bending_stiffness_luffing, "z": SPEC.boom.bending_stiffness_slewing},
             SPEC.boom.torsional_stiffness, SPEC.boom.mass_per_length * SPEC.boom.radius_of_gyration_polar ** 2),
}
AXIS = {"pedestal": 2, "frame": 2, "boom": 0}  # the beam's own axis
TWIST = {"pedestal": "z", "boom": "x"}
UNIT = {"x": np.array([1.0, 0.0, 0.0]), "y": np.array([0.0, 1.0, 0.0]), "z": np.array([0.0, 0.0, 1.0])}


def _cantilever(structure, n):
    name = {"pedestal": f"K{n}W0J0", "frame": f"K0W{n}J0", "boom": f"K0W0J{n}"}[structure]
    model = cm.compile_model(SPEC, name, structure=structure)
    return model, cm.Simulator(model, base_motion="none", internal_step=0.0)


def _tip(model, data):
    """The tip element and the tip point in {0} (the far end of the last element)."""
    b = len(model.bodies) - 1
    structure = model.structure
    n = getattr(model.discretization, structure)
    local = np.zeros(3)
    local[AXIS[structure]] = divide_beam(BEAMS[structure][0], n)[0][-1].length
    return b, data.pos[b] + data.R[b] @ local


NO_LOAD = np.zeros(3)
NO_LOAD.setflags(write=False)


def _static_tip(model, sim, force=NO_LOAD, moment=NO_LOAD):
    """The static state under a tip force and an end moment (fixed in {0}): Newton on F(q) + J^T w = 0
    with a finite-difference stiffness; returns the tip element's rotation matrix and the tip point."""
    data = sim.data
    y = sim.y
    data.drv[:] = 0.0
    ns = model.n_struct

    def generalized_force(q):
        y[:ns] = q
        D.mass_and_rhs(model.kernel, data, 0.0, y)
        b, tip = _tip(model, data)
        r = tip - data.pos[b]
        jw = data.Jw[b, :, :ns]
        jp = data.Jo[b, :, :ns] + np.cross(jw.T, r).T  # the tip point's velocity Jacobian, Jo + Jw x r
        return data.F[:ns].copy() + jp.T @ force + jw.T @ moment  # the loads' virtual work

    q = np.zeros(ns)
    for _ in range(6):
        r = generalized_force(q)
        K = np.column_stack([(generalized_force(q + 1e-7 * e) - r) / 1e-7 for e in np.eye(ns)])
        q -= np.linalg.solve(K, r)
    generalized_force(q)
    b, tip = _tip(model, data)
    return data.R[b].copy(), tip


def _first_frequencies(model, sim):
    """The lowest undamped frequency (rad/s) of each family of modes, named by the sde axis (x, y, z)
    of its coordinates: eq. (32) linearised at the straight rest state, A q'' + C q = 0 (gravity
    off), over each family's coordinates. The families decouple there (a straight beam's bending
    planes and its torsion do not share kinetic energy), which the mass matrix is checked for."""
    ns = model.n_struct
    A = sim.mass_matrix()
    C = np.diag(sim.data.stiffness[:ns])
    names = model.coordinate_names[:ns]
    lowest: dict[str, float] = {}
    for family in "xyz":
        idx = [i for i, n in enumerate(names) if n.endswith("_" + family)]
        if not idx:
            continue
        rest = [i for i in range(ns) if i not in idx]
        assert np.abs(A[np.ix_(idx, rest)]).max(initial=0.0) < 1e-12 * np.abs(A).max()  # decoupled
        w2 = np.linalg.eigvals(np.linalg.solve(A[np.ix_(idx, idx)], C[np.ix_(idx, idx)]))
        lowest[family] = math.sqrt(w2.real.min())
    return lowest


def _exact_frequencies(structure):
    length, mu, bending, gj, rho_ip = BEAMS[structure]
    out = {a: BETA1**2 * math.sqrt(ei / (mu * length**4)) for a, ei in bending.items()}  # Euler-Bernoulli
    if gj is not None:
        out[TWIST[structure]] = math.pi / 2 * math.sqrt(gj / (rho_ip * length**2))  # St Venant shaft
    return out


@pytest.mark.parametrize("structure", ["pedestal", "frame", "boom"])
def test_first_frequencies_converge_to_beam_theory(structure):
    """Bending in every plane the component bends in (the frame: the boom plane only, eq. 21) and
    torsion. The elements carry their rotary inertia m r_g^2, which beam theory leaves out: it lowers
    f1 by about (beta_1 r_g / L)^2 / 2 ... 0.26 % for the frame (r_g / L = 1/30), less for the
    others, so 1 % at n = 10 is the division's error plus that."""
    exact = _exact_frequencies(structure)
    errors = {n: {a: w / exact[a] - 1 for a, w in _first_frequencies(*_cantilever(structure, n)).items()}
              for n in DIVISIONS}
    for family in exact:
        e = [abs(errors[n][family]) for n in DIVISIONS]
        assert e[2] < 0.01, (family, errors)
        assert e[2] < e[1] < e[0], (family, errors)  # converges


@pytest.mark.parametrize("structure", ["pedestal", "frame", "boom"])
def test_tip_deflection_under_a_tip_force(structure):
    """Euler-Bernoulli: P L^3 / (3 E I). The classical division's springs (EI n / L at the middle of
    each of n segments) give P L^3 / (3 E I) (1 - 1 / (4 n^2)) exactly in the linear limit (the
    sum of (k + 1/2)^2 over k < n is n^3 / 3 - n / 12): -6.25 %, -1 %, -0.25 % for n = 2, 5, 10.
    The load turns the tip by 1e-4 rad, so geometric nonlinearity stays below 1e-7 relative."""
    length, _, bending, _, _ = BEAMS[structure]
    for axis, ei in bending.items():
        # a bending rotation about `axis` moves the tip along axis x beam axis
        direction = np.cross(UNIT[axis], UNIT["xyz"[AXIS[structure]]])
        load = 1e-4 * 2.0 * ei / length**2  # tip rotation P L^2 / (2 E I) = 1e-4 rad
        exact = load * length**3 / (3.0 * ei)
        errors = []
        for n in DIVISIONS:
            model, sim = _cantilever(structure, n)
            _, before = _tip(model, sim.data)
            _, tip = _static_tip(model, sim, force=load * direction)
            measured = (tip - before) @ direction
            errors.append(measured / exact - 1)
            assert measured / exact == pytest.approx(1 - 1 / (4 * n * n), abs=1e-6), (axis, n)
        assert abs(errors[2]) < abs(errors[1]) < abs(errors[0])  # converges to beam theory


@pytest.mark.parametrize("structure", ["pedestal", "frame", "boom"])
def test_tip_rotation_under_an_end_moment(structure):
    """Bending M L / (E I) and St Venant torsion T L / (G J): the division's springs are in series, so
    the rotation is exact for every n; 1e-4 rad keeps the rotations' non-commutativity (~1e-8) out."""
    length, _, bending, gj, _ = BEAMS[structure]
    rigidities = dict(bending)
    if gj is not None:
        rigidities[TWIST[structure]] = gj
    model, sim = _cantilever(structure, 5)
    for axis, rigidity in rigidities.items():
        moment = 1e-4 * rigidity / length
        R, _ = _static_tip(model, sim, moment=moment * UNIT[axis])
        rotation = 0.5 * np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])  # small angles
        assert rotation @ UNIT[axis] == pytest.approx(moment * length / rigidity, rel=1e-6), axis
        other = [a for a in "xyz" if a != axis]
        assert max(abs(rotation @ UNIT[a]) for a in other) < 1e-9  # no coupling into the other axes


def test_a_component_alone_is_checked_when_compiled():
    with pytest.raises(cm.InputError, match=r"^`structure`: unknown structure, got 'mast'; expected one of: crane, "
                                            r"pedestal, frame, boom$"):
        cm.compile_model(SPEC, "K0W2J0", structure="mast")
    with pytest.raises(cm.InputError, match=r"^`pedestal_model`: the frame alone stands on a rigid pedestal"):
        cm.compile_model(SPEC, "K0W2J0", "equivalent", structure="frame")
    boom = cm.compile_model(SPEC, "K3W2J4", structure="boom")  # the other counts do not apply
    assert boom.name == "K0W0J4" and boom.n_struct == 12 and "psi" not in boom.coordinate_names


def test_verify_reports_the_pedestal_frequency_converging():
    """`crane-sim verify`'s pedestal checks (crane_model/verification/beam.py) agree with the above."""
    from crane_model.verification import result

    check = result("pedestal_bending_frequency")
    assert check.passed, check.failure()
    errors = {n: check.values[f"error_{n}"] for n in (2, 5, 10)}
    assert abs(errors[10]) < 0.01
    assert abs(errors[10]) < abs(errors[5]) < abs(errors[2])  # converges


def test_verify_reports_the_pedestal_tip_rotation():
    from crane_model.verification import result

    check = result("pedestal_tip_rotation")
    assert check.passed, check.failure()
    assert abs(check.values["tilt"] / check.values["exact"] - 1) <= 1e-4
