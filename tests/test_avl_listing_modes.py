"""The .sb route reproduces AVL's own eigenvalues, same model: AVL listings against AVL's mode analysis.

All numbers come from tools/avl_listing_modes.py (one optvl child process,
about 5 s), which also prints them as the tables of docs/validation.md.

- AVL 3.52 machine-readable listings (avl352/b737.sb, avl352/supra.sb, 16
  significant digits): sdt's eigenvalues of the imported document against
  AVL's own mode analysis (apparent mass off, elevation = trim alpha) in an
  optvl session at the listing's trim.
- The older printed b737.sb (6 decimals) against the older AVL's own
  b737.eig (apparent mass on, elevation 0), through AVL's SYSMAT fed the old
  listing's derivatives; and the split of what separates sdt from b737.eig.
"""

import runpy

import numpy as np
import pytest

from conftest import ROOT

pytest.importorskip("optvl")

TOOL = runpy.run_path(str(ROOT / "tools" / "avl_listing_modes.py"))
# b737.eig's eigenvalues by mode (its order: Dutch roll, roll, spiral, short period, phugoid)
SHORT_PERIOD = [i for i, m in enumerate(TOOL["B737_EIG_MODES"]) if m == "short period"]
LATERAL = [i for i, m in enumerate(TOOL["B737_EIG_MODES"]) if m in ("Dutch roll", "roll", "spiral")]


@pytest.fixture(scope="module")
def measured():
    return TOOL["measure"]()


@pytest.mark.parametrize("name", ["b737", "supra"])
def test_the_session_is_the_listings_trim(measured, name):
    """The optvl session reproduces the listing: same alpha, deflections and 36 body-axis derivatives.

    The same AVL (3.52) on the same geometry at the same trim: only the
    listing's 16th digit separates them.  Its rounding is 5e-16 relative,
    4e-14 absolute on the largest derivative (b737's Cmq = -84.9); measured
    2.8e-14 (b737) and 3.8e-14 (supra).  1e-12 is 25 times that, and 1e6
    below the smallest real difference here (the printed listings' 1e-6).
    """
    r = measured[name]
    assert r["alpha_session"] == pytest.approx(r["alpha_listing"], rel=1e-12)
    for control, value in r["deflections_listing"].items():
        assert r["deflections_session"][control] == pytest.approx(value, abs=1e-12)
    assert r["derivatives_max_abs_difference"] < 1e-12 * r["derivatives_max_abs"]


def test_avl352_b737_sb_reproduces_avls_own_modes(measured):
    """avl352/b737.sb through import_listings: sdt's eight eigenvalues equal AVL's own, same model.

    Tolerance: the listing's 16 digits can move sdt's eigenvalues by at most
    ``rounding_bound`` (first order: sum over the 36 derivatives, CLtot and
    Alpha of |d lambda / d value| |value| 5e-16), measured 3.8e-15.  The rest
    is two eigen-solvers' round-off on differently assembled matrices, of
    order cond * 1e-16 (measured 3.1e-15 here, 1e-15 to 1e-13 on five
    geometries in test_avl_geometry.py).  1e-12 is 300 times the measured
    agreement and still 1e6 below the effect of printing the listing with 6
    decimals (the b737.eig test below).
    """
    r = measured["b737"]
    assert not r["moved_to_cg"]
    assert r["rounding_bound"] < 1e-14
    assert r["agreement"] < 1e-12


def test_avl352_supra_sb_moved_to_the_cg_reproduces_avls_own_modes(measured):
    """avl352/supra.sb is about Xref, Zref = 3.75, 0 in, not supra.mass's CG: moved, and then AVL's own modes.

    AVL 3.52 adds its profile-drag parameter CDo (0.015 here, all of the
    listing's CDvis) to the forces only (aero.f: CFTOT, CFTOT_U; no moment, no
    rate terms): it acts at AVL's reference point, which EXEC sets to the run
    case's CG.  So AVL about the mass CG has that drag at the CG, while a rigid
    transfer of the listing's moments keeps it at the listing's point, 1.6 in
    below: Cm differs by CDo cos(alpha) dz / c = 3.2e-3 and the phugoid by
    2.5%.  import_listings leaves the CDo part at the CG (AVL's convention),
    and the file reproduces AVL's eigenvalues to the same 1e-12 as b737.sb
    (measured 5.7e-14; 16-digit bound 3.9e-15).
    """
    r = measured["supra"]
    assert r["moved_to_cg"]
    assert r["cg"][2] == pytest.approx(1.6035644585, rel=1e-9) and r["reference"][2] == 0.0
    assert r["alpha_after_modes"] == pytest.approx(r["alpha_listing"], rel=1e-12)  # AVL kept the listing's state
    assert r["rounding_bound"] < 1e-14
    assert r["agreement"] < 1e-12


def test_sysmat_alone_is_avls_mode_analysis(measured):
    """The tool's route into AVL is exact: SYSMAT alone = AVL's whole analysis; CFTOT_U, CMTOT_U print as the .sb.

    Same 12x12 matrix, LAPACK instead of AVL's EISPACK RG: round-off only
    (measured 2.1e-15 relative).  The DERMATB formulas applied to the arrays
    EXEC left give avl352/b737.sb to 1.4e-14 absolute (16 digits of values
    up to 85: 4e-14).
    """
    o = measured["b737_old"]
    assert o["sysmat_route_check"] < 1e-13
    assert o["dermatb_mapping_check"] < 1e-12


def test_avls_own_model_on_the_old_printed_b737_sb_reproduces_b737_eig(measured):
    """AVL's SYSMAT on the older printed b737.sb's derivatives reproduces the older AVL's b737.eig.

    b737.eig is AVL as normally run (apparent mass on, elevation 0).  AVL
    3.52's own derivatives give its longitudinal modes (3e-7) but not its
    lateral ones (0.2-15%): the old AVL's lateral derivatives differ (Clv
    12%, Cnp 21%, CYp in sign).  Fed the old listing's 36 derivatives, AVL's
    own model gives b737.eig to 3.2e-6 (spiral) and better.  The bound is
    what the printed file allows: the first-order effect of half a unit of
    the 6th decimal on each derivative and of the 5th on alpha, plus
    b737.eig's 8 digits.  All eigenvalues are within it except the short
    period (1.6e-6 against 1.9e-7): the listing's Cmw, CZq and Cmq differ
    from 3.52's about the mass CG by 5e-6 to 2e-5 (10-40 rounding units),
    and from 3.52's about b737.run's printed CG (X_cg 65.2686, 9.4e-6 ft
    from the mass file's 65.26859) by only 1-2e-6; moved rigidly from that
    point to the mass CG, all eight are within the bound (short period
    2.8e-8).
    """
    o = measured["b737_old"]
    bound = np.array(o["printed_precision_bound"])
    assert bound.max() < 1.1e-5
    old = np.array(o["avl_old_as_normally_run"])
    moved = np.array(o["avl_old_moved_as_normally_run"])
    assert np.all(moved <= bound)
    others = [i for i in range(8) if i not in SHORT_PERIOD]
    assert np.all(old[others] <= bound[others])
    assert np.all(old[SHORT_PERIOD] < 2e-6)
    at_mass_cg, at_run_cg = o["longitudinal_vs_mass_cg"], o["longitudinal_vs_run_cg"]
    assert min(abs(at_mass_cg[k]) for k in ("Cmw", "CZq", "Cmq")) > 10 * 5e-7
    assert max(abs(x) for x in at_run_cg.values()) < 2e-6
    avl352 = np.array(o["avl352_as_normally_run"])
    assert np.all(avl352[LATERAL] > 1e-3)  # the other AVL's lateral aerodynamics
    assert np.all(avl352[SHORT_PERIOD] < 1e-6)


def test_what_separates_sdt_from_b737_eig(measured):
    """sdt from the old b737.sb (climb = -alpha) against b737.eig: the 0.02-7% is the apparent mass.

    (c) sdt at AVL's attitude against AVL's SYSMAT on the same derivatives
    without apparent mass: within the first-order effect of the printed
    header's CLtot (0.54444 for 0.544438, sets V) and Alpha, measured
    1.8e-6.  (a) the apparent mass (AVL on the old derivatives, elevation 0,
    with against without it) is then all of the rest: Dutch roll 5.4%,
    short period 7.4%, roll 2.0%, spiral 0.39%, phugoid 0.016%.  (b) the
    attitude does not enter at climb = -alpha (AVL's elevation 0); at sdt's
    own climb 0 it adds 5.8% on the spiral, 1.1% on the phugoid, and sdt
    then equals AVL's rigid model at the trim attitude, again to the header
    bound.
    """
    o = measured["b737_old"]
    total = np.array(o["sdt_climb_minus_alpha_vs_eig"])
    a, b, c = (np.array(o[k]) for k in ("apparent_mass", "attitude", "sdt_vs_avl_old_rigid_elevation_0"))
    assert np.all(c <= np.array(o["header_bound"]))
    assert np.all(np.array(o["sdt_default_vs_avl_old_rigid_trim_attitude"]) <= np.array(o["header_bound_climb_0"]))
    # the triangle inequality, with AVL's SYSMAT on the old listing vs b737.eig as the remaining term
    # (c is relative to AVL's rigid eigenvalue, within 8% of b737.eig's: hence the factor 1.1)
    assert np.all(np.abs(total - a) <= 1.1 * c + np.array(o["avl_old_as_normally_run"]))
    modes = TOOL["B737_EIG_MODES"]
    expected = {"Dutch roll": 0.054, "short period": 0.074, "roll": 0.020, "spiral": 0.0039, "phugoid": 1.6e-4}
    for i, mode in enumerate(modes):
        assert a[i] == pytest.approx(expected[mode], rel=0.03), mode
    assert b[modes.index("spiral")] == pytest.approx(0.058, rel=0.03)
    assert b[modes.index("phugoid")] == pytest.approx(0.011, rel=0.05)
