"""mrsfd's multi-DOF rotor against ROSS (ross-rotordynamics, the `ross` extra) on ROSS's own
example rotor, ``ross.rotor_example()``: six steel elements, two discs, two linear anisotropic
bearings (docs/theory/multi-dof.md §14). Imported through its assembled matrices and rebuilt
from its element data; natural frequencies, damped frequencies and critical speeds within 10⁻⁹
(they agree to about 10⁻¹¹, docs/theory/multi-dof.md §14), the steady unbalance response within
10⁻¹¹ (it agrees to 2·10⁻¹³; issue 12). Each test prints its table (``pytest -s``). ROSS is in
the test extra: a failing ``import ross`` fails the suite (it is not skipped)."""

from __future__ import annotations

import contextlib
import io
import warnings

import mrsfd.shaft as sh
import numpy as np
import pytest

with warnings.catch_warnings(), contextlib.redirect_stdout(io.StringIO()):
    warnings.simplefilter("ignore")
    # ROSS prints REFPROP notices on import. It breaks on import with plotly ≥ 6 (the extra
    # pins plotly < 6): that must fail the suite, so the import is not guarded.
    import ross as rs

# Every frequency within 10⁻⁹ of ROSS's (docs/theory/multi-dof.md §14); measured: 8.7e-12 for
# the natural frequencies, 6.5e-12 for the damped ones, 2.6e-11 for the critical speeds.
RTOL = 1e-9
# Our forward critical speeds of rotor_example() (rad/s), to the printed digits (§14).
FORWARD_CRITICAL_SPEEDS = [96.29553, 300.35151, 866.82716, 1117.24648]

SPEEDS = np.array([30.0, 80.0, 150.0, 250.0, 450.0, 900.0])


def _lateral_fraction(modal, ndof: int) -> np.ndarray:
    """Share of each ROSS mode's displacement in the lateral DOFs (x, y, α, β of 6 per node)."""
    ev = modal.evectors[:ndof]
    lateral = [i for i in range(ndof) if i % 6 in (0, 1, 3, 4)]
    return (np.abs(ev[lateral]) ** 2).sum(0) / (np.abs(ev) ** 2).sum(0)


def _lateral_wd(rotor, speed: float, count: int) -> np.ndarray:
    modal = rotor.run_modal(speed, num_modes=4 * count)
    wd = np.asarray(modal.wd)
    keep = _lateral_fraction(modal, rotor.ndof)[: len(wd)] > 0.99  # evectors align with wd
    return wd[keep][:count]


def _first(value):
    return float(np.atleast_1d(value)[0])


def _from_elements(rotor) -> sh.ShaftRotor:
    """The same rotor described in mrsfd: ROSS's element, disc and bearing data."""
    elements = []
    for e in rotor.shaft_elements:
        assert e.idl == e.idr and e.odl == e.odr, "tapered elements are not mapped"
        material = sh.Material(e.material.rho, e.material.E, shear_modulus_pa=e.material.G_s)
        elements.append(sh.ShaftElement(e.L, e.odl, e.idl, material))
    discs = [sh.Disc(int(d.n), d.m, d.Ip, d.Id) for d in rotor.disk_elements]
    bearings = [
        sh.Bearing(
            int(b.n),
            _first(b.kxx),
            _first(b.kyy),
            _first(b.cxx),
            _first(b.cyy),
            k_yz_n_per_m=_first(b.kxy),
            k_zy_n_per_m=_first(b.kyx),
            c_yz_n_s_per_m=_first(b.cxy),
            c_zy_n_s_per_m=_first(b.cyx),
        )
        for b in rotor.bearing_elements
    ]
    return sh.ShaftRotor(elements=elements, discs=discs, bearings=bearings)


@pytest.fixture(scope="module")
def example():
    return rs.rotor_example()


@pytest.fixture(scope="module")
def damped(example):
    """The example with damping in its bearings, so the response is finite at resonance."""
    bearings = [
        rs.BearingElement(n=b.n, kxx=1e6, kyy=8e5, cxx=300.0, cyy=200.0)
        for b in example.bearing_elements
    ]
    return rs.Rotor(example.shaft_elements, example.disk_elements, bearings)


def test_imported_matrices_equal_ours_entry_by_entry(example, damped):
    """ROSS's (x, y, α, β) are our (y, z, θ_y, θ_z), signs and all (§14): the rotor rebuilt
    from ROSS's elements assembles to ROSS's matrices."""
    for rotor in (example, damped):
        imported = sh.ShaftRotor.from_ross(rotor).matrices
        ours = sh._core.shaft_matrices(_from_elements(rotor).to_dict())
        print(f"{'matrix':>6} {'max |ROSS|':>12} {'max |diff|':>12}")
        for name in "mkcg":
            a, b = ours[name], getattr(imported, name)
            scale = max(np.abs(b).max(), 1e-300)
            diff = np.abs(a - b).max()
            print(f"{name:>6} {np.abs(b).max():>12.4e} {diff:>12.3e}")
            assert diff <= 1e-12 * scale or (scale == 1e-300 and diff == 0.0), name


def test_natural_frequencies_match_ross(example):
    ross_wn = _lateral_wd(example, 0.0, 8)  # undamped: wd = wn
    ours = sh.ShaftRotor.from_ross(example).natural_frequencies()[:8]
    built = _from_elements(example).natural_frequencies()[:8]
    print("\nundamped natural frequencies, rotor_example (rad/s)")
    print(f"{'ROSS':>12} {'from_ross':>12} {'elements':>12} {'error %':>9}")
    for r, o, b in zip(ross_wn, ours, built, strict=True):
        print(f"{r:>12.5f} {o:>12.5f} {b:>12.5f} {100 * (o / r - 1):>9.2e}")
    np.testing.assert_allclose(ours, ross_wn, rtol=RTOL)
    np.testing.assert_allclose(built, ross_wn, rtol=RTOL)


def test_damped_frequencies_at_speed_match_ross(damped):
    rotor = sh.ShaftRotor.from_ross(damped)
    print("\ndamped natural frequencies (bearings damped), rad/s")
    print(f"{'speed':>8} {'ROSS':>12} {'mrsfd':>12} {'error %':>9}")
    for speed in (0.0, 500.0, 1500.0):
        ross_wd = _lateral_wd(damped, speed, 8)
        ours = rotor.damped_modes(speed, 8).frequency_rad_s[0]
        for r, o in zip(ross_wd, ours, strict=True):
            print(f"{speed:>8.0f} {r:>12.5f} {o:>12.5f} {100 * (o / r - 1):>9.2e}")
        np.testing.assert_allclose(ours, ross_wd, rtol=RTOL)


def test_critical_speeds_match_ross(example):
    """ROSS lists every crossing of the synchronous line (both whirls) with a label that
    changes with its num_modes; ours are the forward ones (§11). So: each of our forward
    critical speeds below 1200 rad/s is one of ROSS's crossings, and at each ROSS lateral
    crossing one of our modes has the frequency of the speed, both within 10⁻⁹; and ours are
    pinned to their printed digits."""
    crit = example.run_critical_speed(num_modes=24, rtol=1e-9)
    wn, whirl = np.asarray(crit._wn), [str(d) for d in crit.whirl_direction]
    rotor = sh.ShaftRotor.from_ross(example)
    ours = [c.speed_rad_s for c in rotor.critical_speeds(np.linspace(0, 1200, 241), count=12)]
    print("\ncritical speeds, rotor_example (rad/s)")
    print(f"{'ROSS':>12} {'ROSS whirl':>10} {'mrsfd mode':>12} {'its whirl':>9} {'error %':>9}")
    for r, d in zip(wn, whirl, strict=True):
        if d == "None" or r > 1200:  # torsional/axial, or beyond our grid
            continue
        modes = rotor.damped_modes(r, 12)
        f = modes.frequency_rad_s[0]
        k = int(np.argmin(np.abs(f - r)))
        error = 100 * (f[k] / r - 1)
        print(f"{r:>12.5f} {d:>10} {f[k]:>12.5f} {modes.whirl[0][k]:>9} {error:>9.2e}")
        assert abs(f[k] / r - 1) < RTOL, (r, f[k])
    print("mrsfd forward critical speeds:", np.round(ours, 5))
    np.testing.assert_allclose(ours, FORWARD_CRITICAL_SPEEDS, rtol=0, atol=5e-6)
    for o in ours:
        assert np.min(np.abs(wn / o - 1)) < RTOL, o


@pytest.mark.parametrize("which", ["example", "damped"])
def test_unbalance_response_matches_ross(which, example, damped):
    rotor = example if which == "example" else damped
    nodes, magnitudes, phases = [2, 4], [1e-3, 5e-4], [0.0, np.pi / 2]
    speeds = SPEEDS if which == "damped" else SPEEDS[[0, 2, 4, 5]]  # off the undamped peaks
    ross = rotor.run_unbalance_response(nodes, magnitudes, phases, frequency=speeds)
    unbalances = [
        sh.Unbalance(n, m, np.degrees(p)) for n, m, p in zip(nodes, magnitudes, phases, strict=True)
    ]
    ours = sh.ShaftRotor.from_ross(rotor, unbalances=unbalances).unbalance_response(speeds)
    print(f"\nunbalance response, {which}: |x|, |y| (ROSS) vs |Y|, |Z| (mrsfd), μm")
    print(f"{'node':>4} {'speed':>8} {'ROSS x':>10} {'mrsfd Y':>10} {'ROSS y':>10} {'mrsfd Z':>10}")
    for probe in (3, 4):
        rx = np.abs(ross.forced_resp[6 * probe])
        ry = np.abs(ross.forced_resp[6 * probe + 1])
        oy, oz = ours.magnitude_m(probe, "y"), ours.magnitude_m(probe, "z")
        for i, w in enumerate(speeds):
            print(
                f"{probe:>4} {w:>8.0f} {1e6 * rx[i]:>10.4f} {1e6 * oy[i]:>10.4f} "
                f"{1e6 * ry[i]:>10.4f} {1e6 * oz[i]:>10.4f}"
            )
        # Measured: 4.7e-14 (example), 1.7e-13 (damped), magnitudes and complex amplitudes.
        np.testing.assert_allclose(oy, rx, rtol=1e-11)
        np.testing.assert_allclose(oz, ry, rtol=1e-11)
        # The complex amplitudes too (same sign and phase convention, §13).
        y, z = ours.node(probe)
        np.testing.assert_allclose(y, ross.forced_resp[6 * probe], rtol=1e-11)
        np.testing.assert_allclose(z, ross.forced_resp[6 * probe + 1], rtol=1e-11)
