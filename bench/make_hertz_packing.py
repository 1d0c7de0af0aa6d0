#!/usr/bin/env python3
"""Inputs of the 3D Hertz dense-packing benchmark (bench/hertz_packing_vs_lammps.sh): one set of constants, from
which come the LAMMPS data file that both codes read, the numbers of LAMMPS' input and a check that
bench/hertz_packing.toml (softsphere's side) holds the same law.

    python bench/make_hertz_packing.py DATA_FILE              # the 20,000-sphere packing (the timed runs)
    python bench/make_hertz_packing.py --at-rest FILE         # the same lattice, larger jitter, no velocities
    python bench/make_hertz_packing.py --collisions PREFIX    # PREFIX.head_on, PREFIX.oblique: two-sphere impacts
    python bench/make_hertz_packing.py --params               # the derived parameters, one JSON object
    python bench/make_hertz_packing.py --check bench/hertz_packing.toml   # exit 1 when the toml differs

The system: 20,000 monodisperse glass beads (d = 1 mm, 2500 kg/m^3, E = 71 GPa, nu = 0.22, softsphere's built-in
soda-lime glass) on an FCC lattice of 25 x 20 x 10 unit cells (4 spheres a cell) in a fully periodic box, the lattice
constant chosen so that the nearest-neighbour distance is d (1 - 1e-3): every sphere starts pressed against its 12
neighbours with an overlap of 1e-3 d (1 um). A seeded jitter of the positions and random translational and angular
velocities set it vibrating; they are small against that overlap, so the contacts stay closed through the run (the
benchmark times the contact loop of a dense packing, 6 contact pairs a sphere, not the neighbour-list rebuild).
Monodisperse on purpose: softsphere's Hertz laws take one stiffness k_Hz = (4/3) E' sqrt(R') for all pairs.
With mu = 0.1 (Foerster et al. 1994 measured 0.09 for glass beads) up to ~15 % of the contacts slide at a time.

The at-rest packing (--at-rest) starts from the same lattice with three times the position jitter and no velocity at
all: with no tangential contact velocity at t = 0 it checks the laws alone, whatever a first force evaluation does to
the tangential springs (LAMMPS' setup leaves them at zero, pair_granular.cpp: history_update = 0 while
update->setupflag; so does softsphere's, since it was found stretching them by dt v_t(0) here). The two-sphere impacts (--collisions) are the only contacts of the
benchmark that open and close: head-on (its restitution is the law's) and oblique with friction and spin.

The law, and where each number of LAMMPS' `pair_style granular` comes from (LAMMPS 22 Jul 2025, src/GRANULAR):

* `hertz/material E e nu`: GranSubModNormalHertzMaterial::coeffs_to_local sets
  k = FOURTHIRDS * mix_stiffnessE(E, E, nu, nu), with GranSubMod::mix_stiffnessE = 1 / ((1 - nu1^2)/E1 +
  (1 - nu2^2)/E2), i.e. E' = E / (2 (1 - nu^2)) for equal materials; GranSubModNormalHertz::calculate_forces returns
  k * contact_radius * delta with contact_radius = sqrt(delta R'), R' = R_i R_j / (R_i + R_j) = d/4 here. So
  F_elastic = (4/3) E' sqrt(R') delta^1.5 = k_Hz delta^1.5: softsphere's `stiffness` of tsuji_hertz.
* `damping tsuji`: GranSubModDampingTsuji::init turns the restitution e (the second coefficient of hertz/material)
  into alpha = 1.2728 - 4.2783 e + 11.087 e^2 - 22.348 e^3 + 27.467 e^4 - 18.022 e^5 + 4.8218 e^6 (the fit of
  Marshall 2009, Eq. 53); calculate_forces returns -alpha sqrt(m' F_elastic / delta) v_n, with v_n = (v_i - v_j).n
  (n from j to i, so -v_n > 0 while approaching) and m' = m_i m_j / (m_i + m_j). sqrt(m' k_Hz delta^1.5 / delta) =
  sqrt(m' k_Hz) delta^(1/4): exactly softsphere's tsuji_hertz F = k_Hz delta^1.5 + alpha sqrt(m' k_Hz) delta^(1/4)
  delta_dot, with alpha the polynomial above, not Tsuji's closed form (0.07495 at e = 0.9, against the fit's
  0.05290): a LAMMPS run at e = 0.9 rebounds with 0.929 (the benchmark's head-on check measures it). LAMMPS'
  development branch multiplies alpha by sqrt(2) in init ("multiply sqrt(2) for effective mass convention (as in
  Tsuji 1992)"), 0.0748; for such a LAMMPS set TSUJI_SQRT2 and the toml's alpha (--check then asks for it); the
  head-on check shows the mismatch.
* no `limit_damping`: GranularModel::calculate_forces sums Fntot = Fnormal + Fdamp and clips it at zero only under
  limit_damping, so the damped force turns attractive at the end of a contact, which lasts while delta > 0
  (GranSubModNormal::touch: rsq < radsum^2): softsphere's end = "overlap".
* `tangential linear_history kt 0.0 mu`: GranSubModTangentialLinearHistory::calculate_forces projects the history
  xi onto the tangent plane and rescales it to its old length (when |xi.n| kt > 1e-10 mu |F_n|), adds dt v_t,rel,
  F_t = -kt xi (damping xt = 0), and when |F_t| > mu Fncrit rescales F_t onto the cone and sets xi = -F_t / kt;
  GranSubModNormal::set_fncrit: Fncrit = |Fntot|, the damped normal force. v_t,rel = v_t - (R_i w_i + R_j w_j) x n
  with the full radii. softsphere's Cundall-Strack `[tangential]` is the same spring, projection, rescale and cone
  on |F_n| (damped), with stiffness = kt, friction = mu, no damping.
  One difference remains: LAMMPS' torque lever arm is R - delta/2 (GranularModel::calculate_forces,
  dist_to_contact = radi - 0.5 * delta), softsphere's is R; at delta/d ~ 1e-3 that is a 1e-3 relative difference of
  the friction torques.
* `fix nve/sphere` is velocity Verlet with half-step velocities in the forces: softsphere's
  predict_velocities = false; I = (2/5) m R^2 in both.
"""
from __future__ import annotations

import argparse
import json
import math
import sys

# ------------------------------------------------------------------------------------------------ the constants
DIAMETER = 1.0e-3          # m
DENSITY = 2500.0           # kg/m^3
YOUNGS_MODULUS = 7.1e10    # Pa (softsphere's built-in soda-lime glass)
POISSON_RATIO = 0.22
RESTITUTION = 0.9          # the e of LAMMPS' hertz/material with damping tsuji
FRICTION = 0.1             # Coulomb mu (glass beads: 0.09, Foerster et al. 1994)
CELLS = (25, 20, 10)       # FCC unit cells in x, y, z: 4 * 25 * 20 * 10 = 20,000 spheres
OVERLAP = 1.0e-3           # initial overlap / d: nearest-neighbour distance d (1 - OVERLAP)
POSITION_JITTER = 0.05     # standard deviation of each position component / initial overlap
POSITION_JITTER_AT_REST = 0.15   # the same for the at-rest packing (no velocities: the jitter is all its energy)
SPEED_STD = 0.1            # m/s, standard deviation of each velocity component (net momentum removed)
SPIN_STD = 200.0           # rad/s, standard deviation of each angular velocity component
SEED = 20250722            # numpy default_rng seed of the jitter and the velocities
STEPS_PER_CONTACT = 50     # time step = Hertz contact duration at the characteristic speed / this
SKIN_OVER_DIAMETER = 0.1   # Verlet skin / d, in both codes (LAMMPS `neighbor SKIN bin`)
TSUJI_SQRT2 = False        # True for a LAMMPS whose damping tsuji multiplies the fit by sqrt(2) (development branch)

# The two-sphere checks (--collisions): impacts at the characteristic speed, head-on and with impact parameter b.
COLLISION_IMPACT_PARAMETER = 0.3   # b / d of the oblique one
COLLISION_BOX = 0.02               # m, the periodic box edge (the spheres meet once)


def lammps_tsuji_alpha(e: float, sqrt2: bool = TSUJI_SQRT2) -> float:
    """alpha of LAMMPS' `damping tsuji` for restitution e: GranSubModDampingTsuji::init (src/GRANULAR/
    gran_sub_mod_damping.cpp), the polynomial fit of Marshall (2009), Eq. 53; times sqrt(2) in LAMMPS' development
    branch (not in the 22 Jul 2025 release)."""
    def powint(x: float, n: int) -> float:  # LAMMPS' MathSpecial::powint, operation for operation
        y, w = 1.0, x
        while n:
            if n & 1:
                y *= w
            n >>= 1
            w *= w
        return y

    a = 1.2728 - 4.2783 * e + 11.087 * (e * e)
    a += -22.348 * (e * e * e) + 27.467 * powint(e, 4)
    a += -18.022 * powint(e, 5) + 4.8218 * powint(e, 6)
    return a * math.sqrt(2.0) if sqrt2 else a   # LAMMPS: damp *= MY_SQRT2


def hertz_duration(k: float, m_eff: float, v: float) -> float:
    """Duration of an undamped Hertz impact, s: T = 2.9432 delta_max / v with delta_max = (5 m' v^2 / (4 k))^(2/5)
    (2.9433 = 2 * integral_0^1 dx / sqrt(1 - x^(5/2)) = 2 sqrt(pi) Gamma(7/5) / Gamma(9/10))."""
    delta_max = (5.0 * m_eff * v * v / (4.0 * k)) ** 0.4
    return 2.0 * math.sqrt(math.pi) * math.gamma(1.4) / math.gamma(0.9) * delta_max / v


def _round(x: float, digits: int = 2) -> float:
    """x to `digits` significant digits, so that both inputs carry a short exact decimal."""
    return float(f"{x:.{digits - 1}e}")


def params() -> dict:
    d, rho, E, nu = DIAMETER, DENSITY, YOUNGS_MODULUS, POISSON_RATIO
    e_eff = 1.0 / ((1 - nu * nu) / E + (1 - nu * nu) / E)     # LAMMPS mix_stiffnessE(E, E, nu, nu)
    r_eff = 0.25 * d                                          # R_i R_j / (R_i + R_j), equal spheres
    k_hz = 4.0 / 3.0 * e_eff * math.sqrt(r_eff)               # N/m^1.5
    mass = rho * math.pi * d ** 3 / 6.0                       # LAMMPS' density * pi d^3 / 6
    m_eff = 0.5 * mass
    delta0 = OVERLAP * d
    k_lin = 1.5 * k_hz * math.sqrt(delta0)                    # dF/d delta at the initial overlap, N/m
    kt = _round(2.0 / 7.0 * k_lin, 3)                         # tangential spring, N/m
    # characteristic speed: the rms relative velocity of two neighbours' centres, sqrt(2) * sqrt(3) * SPEED_STD
    v_c = math.sqrt(6.0) * SPEED_STD
    t_contact = hertz_duration(k_hz, m_eff, v_c)
    dt = _round(t_contact / STEPS_PER_CONTACT)
    # the period of a pressed pair's normal vibration (linearised at delta0), against which dt is also small
    t_vibration = 2.0 * math.pi * math.sqrt(m_eff / k_lin)
    nn = d * (1.0 - OVERLAP)
    a = math.sqrt(2.0) * nn                                   # FCC lattice constant
    return {
        "atoms": 4 * CELLS[0] * CELLS[1] * CELLS[2],
        "diameter": d, "density": rho, "youngs_modulus": E, "poisson_ratio": nu, "restitution": RESTITUTION,
        "friction": FRICTION, "effective_modulus": e_eff, "effective_radius": r_eff, "mass": mass,
        "effective_mass": m_eff, "stiffness": k_hz, "alpha": lammps_tsuji_alpha(RESTITUTION),
        "alpha_tsuji_closed_form": math.sqrt(5.0) * -math.log(RESTITUTION)
        / math.sqrt(math.pi ** 2 + math.log(RESTITUTION) ** 2),
        "tsuji_sqrt2": TSUJI_SQRT2, "tangential_stiffness": kt, "initial_overlap": delta0,
        "linear_stiffness_at_initial_overlap": k_lin, "characteristic_velocity": v_c,
        "hertz_contact_duration": t_contact, "time_step": dt, "steps_per_contact": t_contact / dt,
        "vibration_period": t_vibration, "steps_per_vibration_period": t_vibration / dt,
        "skin": SKIN_OVER_DIAMETER * d, "cells": list(CELLS), "lattice_constant": a, "nearest_neighbour": nn,
        "box": [[0.0, 0.0, 0.0], [CELLS[0] * a, CELLS[1] * a, CELLS[2] * a]],
        "position_jitter": POSITION_JITTER * delta0, "speed_std": SPEED_STD, "spin_std": SPIN_STD, "seed": SEED,
    }


def _write_data(path: str, title: str, box, x, v, w, p: dict) -> None:
    n = len(x)
    with open(path, "w") as fh:
        fh.write(title + "\n\n")
        fh.write(f"{n} atoms\n1 atom types\n\n")
        for axis, name in enumerate("xyz"):
            fh.write(f"{box[0][axis]!r} {box[1][axis]!r} {name}lo {name}hi\n")
        fh.write("\nAtoms # sphere\n\n")
        d, rho = repr(p["diameter"]), repr(p["density"])
        # repr: the shortest decimal that reads back as the same double, in Rust and in LAMMPS' strtod alike
        for i in range(n):
            fh.write(f"{i + 1} 1 {d} {rho} {float(x[i][0])!r} {float(x[i][1])!r} {float(x[i][2])!r}\n")
        fh.write("\nVelocities\n\n")
        for i in range(n):
            fh.write(f"{i + 1} {float(v[i][0])!r} {float(v[i][1])!r} {float(v[i][2])!r} "
                     f"{float(w[i][0])!r} {float(w[i][1])!r} {float(w[i][2])!r}\n")


def write_packing(path: str, at_rest: bool = False) -> dict:
    """The FCC packing, jittered and moving (at_rest: jittered more, no velocities)."""
    import numpy as np

    p = params()
    a = p["lattice_constant"]
    basis = np.array([[0.0, 0.0, 0.0], [0.5, 0.5, 0.0], [0.5, 0.0, 0.5], [0.0, 0.5, 0.5]])
    nx, ny, nz = CELLS
    # x fastest, then the basis site, y, z; a quarter cell in from the box faces so that no jitter crosses one
    cells = np.array([(i, j, k) for k in range(nz) for j in range(ny) for i in range(nx)], dtype=float)
    sites = (cells[:, None, :] + basis[None, :, :] + 0.25).reshape(-1, 3) * a
    rng = np.random.default_rng(SEED)
    jitter = POSITION_JITTER_AT_REST * p["initial_overlap"] if at_rest else p["position_jitter"]
    x = sites + rng.normal(0.0, jitter, sites.shape)
    v = rng.normal(0.0, SPEED_STD, sites.shape)
    v -= v.mean(axis=0)                       # equal masses: no net momentum
    w = rng.normal(0.0, SPIN_STD, sites.shape)
    if at_rest:
        v[:] = 0.0
        w[:] = 0.0
    hi = np.array(p["box"][1])
    x = np.mod(x, hi)                         # periodic: inside [0, L) (a no-op: the jitter is << a/4)
    title = (f"softsphere bench/make_hertz_packing.py: {len(x)} spheres d = {DIAMETER:g} m, FCC {nx}x{ny}x{nz}, "
             f"nearest neighbours d (1 - {OVERLAP:g}), jitter {jitter:g} m, "
             f"{'at rest' if at_rest else f'velocities {SPEED_STD:g} m/s, spins {SPIN_STD:g} rad/s'}, seed {SEED}")
    _write_data(path, title, p["box"], x, v, w, p)
    return p


def write_collision(path: str, impact_parameter: float) -> dict:
    """Two spheres about to touch, closing at the characteristic speed along x with impact parameter b (m) in y, no
    spin: they touch within the first step."""
    p = params()
    d, v_c, L = DIAMETER, p["characteristic_velocity"], COLLISION_BOX
    b = impact_parameter
    gap_x = math.sqrt(d * d - b * b) + 0.5 * v_c * p["time_step"]
    c = 0.5 * L
    x = [[c - 0.5 * gap_x, c - 0.5 * b, c], [c + 0.5 * gap_x, c + 0.5 * b, c]]
    v = [[0.5 * v_c, 0.0, 0.0], [-0.5 * v_c, 0.0, 0.0]]
    w = [[0.0, 0.0, 0.0], [0.0, 0.0, 0.0]]
    title = f"softsphere bench/make_hertz_packing.py --collisions: two spheres d = {d:g} m, v = {v_c:.6g} m/s, b/d = " \
            f"{b / d:g}"
    _write_data(path, title, [[0.0, 0.0, 0.0], [L, L, L]], x, v, w, p)
    return p


def check_toml(path: str) -> list[str]:
    """Differences between the scenario file and the derived parameters (empty: they agree)."""
    try:
        import tomllib
    except ImportError:  # Python < 3.11
        import tomli as tomllib
    with open(path, "rb") as fh:
        sc = tomllib.load(fh)
    p = params()
    want = [
        ("model", "model", "tsuji_hertz"), ("model", "stiffness", p["stiffness"]), ("model", "alpha", p["alpha"]),
        ("model", "end", "overlap"),
        ("tangential", "stiffness", p["tangential_stiffness"]), ("tangential", "friction", p["friction"]),
        ("tangential", "damping", 0.0), ("tangential", "damping_per_mass", 0.0),
        ("simulation", "time_step", p["time_step"]), ("simulation", "skin", p["skin"]),
        ("simulation", "characteristic_velocity", p["characteristic_velocity"]),
        ("simulation", "periodic", [True, True, True]), ("simulation", "gravity", [0.0, 0.0, 0.0]),
        ("simulation", "predict_velocities", False),
    ]
    problems = []
    for table, key, value in want:
        got = sc.get(table, {}).get(key)
        # floats exactly: the toml carries repr(value), the very double LAMMPS' input gets
        same = got == value and type(got) is type(value)
        if not same:
            problems.append(f"[{table}] {key} = {got!r}, expected {value!r}")
    blocks = [b for b in sc.get("particles", []) if b.get("generator") == "lammps"]
    if len(blocks) != 1 or len(sc.get("particles", [])) != 1:
        problems.append("expected exactly one [[particles]] block, with generator = \"lammps\"")
    return problems


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("data_file", nargs="?", help="write the 20,000-sphere packing here")
    ap.add_argument("--at-rest", metavar="FILE", help="write the at-rest packing here")
    ap.add_argument("--collisions", metavar="PREFIX", help="write PREFIX.head_on and PREFIX.oblique")
    ap.add_argument("--params", action="store_true", help="print the derived parameters as one JSON object")
    ap.add_argument("--check", metavar="TOML", help="compare a softsphere scenario with the derived law")
    args = ap.parse_args(argv)
    if not (args.data_file or args.at_rest or args.collisions or args.params or args.check):
        ap.error("nothing to do: give DATA_FILE, --at-rest FILE, --collisions PREFIX, --params or --check TOML")
    status = 0
    if args.check:
        problems = check_toml(args.check)
        for line in problems:
            print(f"{args.check}: {line}", file=sys.stderr)
        status = 1 if problems else 0
    if args.data_file:
        write_packing(args.data_file)
    if args.at_rest:
        write_packing(args.at_rest, at_rest=True)
    if args.collisions:
        write_collision(args.collisions + ".head_on", 0.0)
        write_collision(args.collisions + ".oblique", COLLISION_IMPACT_PARAMETER * DIAMETER)
    if args.params:
        print(json.dumps(params(), indent=1))
    return status


if __name__ == "__main__":
    sys.exit(main())
