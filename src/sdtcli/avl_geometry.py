"""An sdt aircraft document straight from an AVL geometry: AVL run through optvl (docs/avl.md).

:func:`run_avl` runs one AVL session (:mod:`sdtcli.avl_session`) in a child
process and returns what it found as an :class:`AvlRun`: the trim as a
body-axis :class:`sdtcli.avl.Listing` (the same numbers AVL would write to a
``.sb`` file, unrounded), AVL's apparent mass, and AVL's own eigenvalues
under three models.  :func:`import_geometry` maps it onto an sdt document
through the same code as a ``.sb`` listing (:func:`sdtcli.avl.import_listings`).

optvl (``pip install 'sdtcli[avl]'``) is needed only here, and only in the
child: importing this module does not import it.
"""

from __future__ import annotations

import importlib.util
import json
import os
import subprocess
import sys
import tempfile
from dataclasses import dataclass, field

import numpy as np

from .avl import LENGTH_UNITS, MASS_UNITS, TIME_UNITS, Imported, Listing, MassData, import_listings
from .errors import InputError, Problem, Verbatim

MODELS = ("rigid_trim_attitude", "apparent_mass_trim_attitude", "as_normally_run")
SESSION = ("-m", "sdtcli.avl_session")  # the child's arguments after the interpreter


@dataclass(frozen=True)
class AvlRun:
    """One trimmed AVL session.

    ``listing``: the trim and AVL's exact body-axis derivatives, in AVL's
    units (a ``.sb`` listing's content); ``apparent_mass`` and
    ``apparent_inertia``: AVL's MASS_R AMASS and AINER (3x3, AVL's units,
    geometry axes); ``attitude_deg``: the body Euler angles (phi, theta, psi)
    of the trim (deg); ``eigenvalues[model]``: AVL's own eigenvalues (1/s) for
    each of :data:`MODELS` -- rigid body at the trim attitude (the model sdt
    writes), with apparent mass at the trim attitude, and as AVL is normally
    run (apparent mass on, elevation and heading 0); ``map``: aileron,
    elevator, rudder -> AVL control name (or None); ``parameters``: AVL's run
    case parameters (velocity, density, ... in AVL's units); ``messages``:
    what AVL printed.
    """

    listing: Listing
    version: str
    apparent_mass: np.ndarray
    apparent_inertia: np.ndarray
    attitude_deg: tuple[float, float, float]
    eigenvalues: dict[str, np.ndarray]
    map: dict[str, str | None]
    parameters: dict[str, float]
    messages: str = ""
    request: dict = field(default_factory=dict)


def optvl_available() -> bool:
    return importlib.util.find_spec("optvl") is not None


def _to_avl(mass: MassData) -> dict[str, float]:
    """Factors from the written file's units (si, or english for a ft/slug mass file) to AVL's named units."""
    lname, mname, tname = mass.unit_names
    english = lname == "ft" and mname == "slug"
    fl, fm = (0.3048, 14.593902937206364) if english else (1.0, 1.0)
    L, M, T = LENGTH_UNITS[lname], MASS_UNITS[mname], TIME_UNITS[tname]
    return {"airspeed": fl / (L / T), "density": (fm / fl**3) / (M / L**3), "gravity": fl / (L / T**2)}


def run_avl(geometry: str, mass_path: str, mass: MassData, *, cl: float | None = None,
            airspeed: float | None = None, bank: float = 0.0, density: float | None = None,
            gravity: float | None = None, mach: float | None = None, aileron: str | None = None,
            elevator: str | None = None, rudder: str | None = None,
            models: tuple[str, ...] = ("rigid_trim_attitude",)) -> AvlRun:
    """Trim ``geometry`` with ``mass_path`` in AVL (C1) and collect the session (see :class:`AvlRun`).

    Exactly one of ``cl`` (lift coefficient) and ``airspeed`` (m/s, or ft/s
    for a ft/slug mass file); ``bank`` deg; ``density``, ``gravity`` in the
    same units (default: the mass file's rho and g); ``mach`` (default: the
    geometry file's); ``models``: which of :data:`MODELS` AVL's eigenvalues
    are wanted for (each costs one AVL mode analysis).  AVL runs in the geometry file's directory, where its
    airfoil and body files are looked up.  Raises InputError naming the
    input for what AVL cannot read or trim.
    """
    if not optvl_available():
        raise InputError([Problem("sdt import avl GEOMETRY.avl", "", Verbatim("optvl is not installed"),
                                  "the optional extra: pip install 'sdtcli[avl]' (or pip install optvl); "
                                  "listings (.st, .sb) import without it")])
    if (cl is None) == (airspeed is None):
        raise InputError([Problem("--cl/--airspeed", "", "both" if cl is not None else "neither",
                                  "exactly one of --cl CL and --airspeed V for a geometry file")])
    missing = missing_files(geometry)
    if missing:
        raise InputError(missing)
    factors = _to_avl(mass)
    request = {
        "geometry": os.path.abspath(geometry), "geometry_name": geometry, "mass": os.path.abspath(mass_path),
        "directory": os.path.dirname(os.path.abspath(geometry)),
        "cl": cl, "airspeed": None if airspeed is None else airspeed * factors["airspeed"],
        "bank": bank, "mach": mach,
        "density": None if density is None else density * factors["density"],
        "gravity": None if gravity is None else gravity * factors["gravity"],
        "map": {"aileron": aileron, "elevator": elevator, "rudder": rudder},
        "models": list(models),
    }
    env = dict(os.environ, PYTHONDONTWRITEBYTECODE="1")
    # the child's temporary files live here; removed by us, also when we are interrupted (the child
    # is then killed by subprocess.run and cannot clean up)
    with tempfile.TemporaryDirectory(prefix="sdt-optvl-") as private:
        process = subprocess.run([sys.executable, *SESSION], input=json.dumps({**request, "private": private}),
                                 capture_output=True, text=True, env=env, check=False)
    messages = process.stderr
    try:
        answer = json.loads(process.stdout)
    except ValueError:
        answer = None
    if not isinstance(answer, dict) or not ({"ok", "error"} & set(answer)):
        said = _last_lines(messages)
        raise InputError([Problem(geometry, "", Verbatim(f"AVL stopped (exit status {process.returncode})"
                                                         + (f"; it said: {said}" if said else "")),
                                  "an AVL geometry and mass file AVL can load and trim")])
    if "error" in answer:
        where, key, value, expected = answer["error"]
        said = _last_lines(messages)
        raise InputError([Problem(where, key, Verbatim(value) if not key else value,
                                  expected + (f" (AVL said: {said})" if said else ""))])
    ok = answer["ok"]
    values = ok["values"]
    derivatives = {(row, name): value for row, name, value in ok["control_derivatives"]}
    listing = Listing(source=geometry, kind="sb", form="optvl",
                      version=f"AVL {ok['version']:g} run through optvl", configuration=ok["title"],
                      run_case="C1 trim by sdt import avl", axes="standard", values=values,
                      controls=list(ok["controls"]), deflections=ok["deflections"],
                      control_derivatives=derivatives)
    eigen = {k: np.array([complex(a, b) for a, b in v]) for k, v in ok["eigenvalues"].items()}
    return AvlRun(listing, f"{ok['version']:g}", np.array(ok["apparent_mass"]), np.array(ok["apparent_inertia"]),
                  tuple(ok["attitude_deg"]), eigen, ok["map"], ok["parameters"], messages, request)


def missing_files(geometry: str) -> list[Problem]:
    """The airfoil and body files (AFILE, BFILE) the geometry names that do not exist.

    AVL looks them up from its working directory, which sdt makes the
    geometry file's folder; a missing one makes AVL stop with a misleading
    "array overflow", so they are checked first.
    """
    folder = os.path.dirname(os.path.abspath(geometry))
    with open(geometry, encoding="utf-8", errors="replace") as f:
        lines = f.read().splitlines()
    problems = []
    expect_file = None
    for number, raw in enumerate(lines, 1):
        text = raw.split("!", 1)[0].split("#", 1)[0].strip()
        if not text:
            continue
        if expect_file is not None:
            name = text.split()[0]
            if not os.path.isfile(os.path.join(folder, name)):
                problems.append(Problem(geometry, f"line {number}: {expect_file}", name,
                                        f"an existing file; AVL looks it up from {folder} (the geometry file's "
                                        "folder, sdt's working directory for AVL)"))
            expect_file = None
            continue
        keyword = text.split()[0].upper()[:4]
        if keyword in ("AFIL", "BFIL"):  # AVL reads keywords by their first four letters
            expect_file = keyword + "E"
    return problems


def _last_lines(text: str, n: int = 3) -> str:
    """AVL's last few non-blank lines, joined: what it said before failing."""
    lines = [" ".join(x.split()) for x in text.splitlines() if x.strip() and "Warning" not in x[:12]]
    lines = [x for x in lines if not x.startswith(("Exception ignored", "Traceback", "File "))]
    return " / ".join(lines[-n:])


def import_geometry(run: AvlRun, mass: MassData, *, density: float | None = None, gravity: float | None = None,
                    apparent_mass: bool = False, sources_note: str = "") -> Imported:
    """The sdt document of an AVL session: :func:`sdtcli.avl.import_listings` on its exact body-axis listing.

    The condition is AVL's trim: V, bank, rho and g as AVL used them
    (checked against each other: V = sqrt(2 m g / (rho S CL cos(bank)))).
    With ``apparent_mass``, AVL's apparent mass and inertia of the air are
    added (:func:`sdtcli.avl_apparent.apparent_mass_terms`: added inertia,
    hat and rate derivatives; AVL's gravity on the apparent mass is left out).
    Either way the rigid-body file is first checked against AVL's own
    eigenvalues in the same session (:data:`AGREEMENT`).
    """
    request = run.request
    common: dict = {
        "density": density, "gravity": gravity, "bank": request.get("bank") or 0.0,
        "aileron": run.map.get("aileron"), "elevator": run.map.get("elevator"), "rudder": run.map.get("rudder"),
        "sources_note": sources_note,
        "sources": f"geometry {run.listing.source} ({run.listing.version}, configuration "
                   f"'{run.listing.configuration}')",
        "derivation": "AVL's exact body-axis derivatives at the trim (the content of a .sb listing, unrounded), "
                      "rotated by alpha into stability axes",
        "trim": _trim_line(run),
        "model": APPARENT_MODEL if apparent_mass else None,
    }
    result = import_listings([run.listing], mass, **common)
    V = result.document["condition"]["airspeed"]
    factors = _to_avl(mass)
    V_avl = run.parameters.get("velocity")
    if V_avl is not None and abs(V * factors["airspeed"] - V_avl) > 1e-6 * V_avl:
        raise InputError([Problem(mass.source, "units", Verbatim(
            f"AVL trimmed at V = {V_avl:.9g} in its units, sdt computes {V * factors['airspeed']:.9g}"),
            "consistent Lunit, Munit, Tunit, g and rho (please report this with the files)")])
    ours = dynamic_eigenvalues(result.document)
    agreement = relative_difference(ours, run.eigenvalues["rigid_trim_attitude"])
    checked = (f"Checked: sdt's eigenvalues of the rigid-body file equal AVL's own (rigid body at the trim "
               f"attitude, same session) to {agreement:.2g} relative.")
    warnings = []
    if not agreement < AGREEMENT:
        warnings.append(f"sdt's eigenvalues of the file written differ from AVL's own (same model: rigid "
                        f"body, trim attitude) by {agreement:.3g} relative; expected below {AGREEMENT:g}. "
                        "Please report this with the geometry and mass files")
    if apparent_mass:
        document, notes = _with_apparent_mass(result.document, run, mass)
        result.document = document
        result.header += "\n" + "\n".join(notes)
        if "apparent_mass_trim_attitude" in run.eigenvalues:
            left = relative_difference(dynamic_eigenvalues(document), run.eigenvalues["apparent_mass_trim_attitude"])
            checked += (f"\nAVL's own with its apparent mass (trim attitude) differs from this file by {left:.2g} "
                        "relative, all of it AVL's gravity on the apparent mass (docs/avl.md).")
    result.avl_agreement = agreement
    result.warnings.extend(warnings)
    result.header += "\n" + checked
    return result


def _with_apparent_mass(document: dict, run: AvlRun, mass: MassData) -> tuple[dict, list[str]]:
    """The document plus AVL's apparent mass (:func:`sdtcli.avl_apparent.apparent_mass_terms`), and its notes."""
    import math

    from .aircraft_file import flight_condition, parse_aircraft
    from .avl_apparent import apparent_mass_terms
    from .trim import equilibrium

    lname, mname, _ = mass.unit_names
    english = lname == "ft" and mname == "slug"
    fl, fm = (0.3048, 14.593902937206364) if english else (1.0, 1.0)
    rho_avl = run.parameters["density"]  # AVL's named units: rho AMASS is then in the named mass unit
    Ma = rho_avl * run.apparent_mass * MASS_UNITS[mname] / fm
    Ia = rho_avl * run.apparent_inertia * MASS_UNITS[mname] * LENGTH_UNITS[lname] ** 2 / (fm * fl**2)
    aircraft = parse_aircraft(document, "(sdt import avl)")
    rates = np.ravel(equilibrium(aircraft, flight_condition(aircraft)).rates)
    cond, ref = document["condition"], document["reference"]
    terms = apparent_mass_terms(Ma, Ia, alpha=math.radians(run.listing.values["Alpha"]), airspeed=cond["airspeed"],
                                density=cond["density"], area=ref["area"], span=ref["span"], chord=ref["chord"],
                                rates=tuple(rates))
    out = {**document, "mass": dict(document["mass"]), "derivatives": dict(document["derivatives"])}
    m = out["mass"]
    J = np.array([[m["Ixx"], -m.get("Ixy", 0.0), -m.get("Ixz", 0.0)],
                  [-m.get("Ixy", 0.0), m["Iyy"], -m.get("Iyz", 0.0)],
                  [-m.get("Ixz", 0.0), -m.get("Iyz", 0.0), m["Izz"]]]) + terms.inertia
    m.update(Ixx=float(J[0, 0]), Iyy=float(J[1, 1]), Izz=float(J[2, 2]))
    for key, (i, j) in (("Ixy", (0, 1)), ("Ixz", (0, 2)), ("Iyz", (1, 2))):
        value = float(-J[i, j])
        if abs(value) > 1e-12 * float(np.trace(J)):
            m[key] = value
        else:
            m.pop(key, None)
    for key, value in terms.derivatives.items():
        out["derivatives"][key] = out["derivatives"].get(key, 0.0) + value
    return out, terms.notes


APPARENT_MODEL = ("rigid body plus AVL's apparent mass of the air (added inertia, hat and rate derivatives), "
                  "quasi-steady aerodynamics")
AGREEMENT = 1e-9  # the bound; measured 1e-15..1e-13 on the public examples (docs/validation.md)
_DYNAMIC = (0, 1, 2, 3, 4, 5, 9, 10)  # u v w p q r phi theta: AVL's eight non-trivial modes


def dynamic_eigenvalues(document: dict) -> np.ndarray:
    """sdt's eigenvalues (1/s) of an imported document over u v w p q r phi theta (AVL's eight)."""
    from .aircraft_file import flight_condition, parse_aircraft
    from .linear import linearize

    aircraft = parse_aircraft(document, "(sdt import avl)")
    A = linearize(aircraft, flight_condition(aircraft)).A
    return np.linalg.eigvals(A[np.ix_(_DYNAMIC, _DYNAMIC)])


def paired(ours: np.ndarray, theirs: np.ndarray) -> list[tuple[complex, complex]]:
    """(AVL's, sdt's) eigenvalue pairs: the assignment with the least total relative difference."""
    from scipy.optimize import linear_sum_assignment

    theirs, ours = np.asarray(theirs), np.asarray(ours)
    cost = np.abs(theirs[:, None] - ours[None, :]) / np.maximum(np.abs(theirs), 1e-300)[:, None]
    rows, cols = linear_sum_assignment(cost)
    return [(complex(theirs[i]), complex(ours[j])) for i, j in zip(rows, cols)]


def relative_difference(ours: np.ndarray, theirs: np.ndarray) -> float:
    """max over AVL's eigenvalues of |sdt's - AVL's| / |AVL's|, eigenvalues paired one to one (:func:`paired`)."""
    if len(ours) != len(theirs) or not len(theirs):
        return float("inf")
    return max(abs(a - b) / max(abs(a), 1e-300) for a, b in paired(ours, theirs))


def _trim_line(run: AvlRun) -> str:
    p = run.parameters
    request = run.request
    given = f"CL = {request['cl']:g}" if request.get("cl") is not None else f"V = {request['airspeed']:g}"
    phi, theta, psi = run.attitude_deg
    return (f"AVL C1 trim at {given}, bank {request.get('bank') or 0:g} deg"
            + (f", Mach {request['mach']:g}" if request.get("mach") is not None else "")
            + f": V = {p.get('velocity', float('nan')):.9g}, load factor {p.get('load fac.', float('nan')):.6g}; "
            "trimmed " + (", ".join(f"{k} ({v})" for k, v in run.map.items() if v) or "nothing but alpha")
            + f"; body Euler angles phi, theta, psi = {phi:.6g}, {theta:.6g}, {psi:.6g} deg")
