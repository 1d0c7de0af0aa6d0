"""Stress scaling and flow regimes of 3D frictional shear flow (Campbell 2002, "Granular shear flows at the elastic
limit", J. Fluid Mech. 465, 261-291; lecture 07, "Stress scaling"; REFERENCE.md "Soft-spring effects").

Set-up (SI units). Spheres of mean diameter d = 1 mm (diameters uniform in d (1 +- 0.05)), density
rho = 2500 kg/m^3, in a periodic cube under Lees-Edwards simple shear u_x = gamma (y - y_c), no gravity. Normal
contacts: damped linear spring ``LinearDashpot.from_restitution(k, 0.7, m'/2)``, k = 1e4 N/m; tangential:
Cundall-Strack spring k_t = (2/7) k (equal normal and tangential oscillation periods of a sphere, our choice)
with Coulomb friction mu = 0.5. The dimensionless stiffness k* = k / (rho d^3 gamma^2) is varied through the shear
rate at fixed k, gamma = sqrt(k / (rho d^3 k*)), so "independent of k*" at fixed solid fraction reads directly as
"independent of gamma" for tau d / k.

Scalings (lecture 07): inertial-collisional tau / (rho d^2 gamma^2) = f(nu, mu, e), elastic-quasistatic
tau / (k/d) = f(nu, mu, e), elastic-inertial: either depends on k*. Since tau d / k = (tau / (rho d^2 gamma^2)) / k*,
the local exponent s = d ln tau* / d ln k* at fixed solid fraction tells which scaling makes the stress independent
of the other parameter: s = 0 inertial, s = 1 elastic-quasistatic. Regime rule used here (Campbell 2002 defines
the regimes by which scaling collapses the stress; the thresholds are ours): |s| <= 0.25 inertial-collisional,
s >= 0.75 elastic-quasistatic, otherwise elastic-inertial (the stress depends on both elastic and inertial
properties, including soft dilute flows where overlapping contacts raise tau*). s is a central difference in
log k* over the neighbouring runs (one-sided at the ends of the range). The coordination number Z (contacts per
particle = collision rate x contact duration in a binary-collision flow) is recorded as the second indicator:
Z << 1 in collisional flow, Z of a few where force chains carry the stress.

Cost: dt = T/50, T = pi sqrt(m'/k): about 31 sqrt(k*) steps per unit strain, so the stiffest runs dominate.
Wall times on one core: "test" about 6 s, "default" about 30 s, "full" several hours.
"""
from __future__ import annotations

import math

import numpy as np

from . import (ProgressSplit, cached_compute, check_size, finish, make_check, new_figure, register, save_figure,
               with_overrides)
from ._tools import particle_mass, periodic_packing, sheared_run
from ..models import LinearDashpot

NAME = "stress_scaling"
VERSION = "2"

REGIMES = ("inertial-collisional", "elastic-inertial", "elastic-quasistatic")
REGIME_COLOURS = {"inertial-collisional": "C0", "elastic-inertial": "C2", "elastic-quasistatic": "C3"}

_COMMON = dict(dimension=3, diameter_m=1e-3, density_kg_m3=2500.0, polydispersity=0.05, stiffness_N_m=1e4,
               tangential_over_normal=2.0 / 7.0, friction=0.5, restitution=0.7, slope_inertial=0.25,
               slope_quasistatic=0.75, independence_tolerance=0.15, time_step_rule="T/50 (Simulation default)",
               samples=300, seed=23)

SIZE_PARAMS = {
    "test": dict(solid_fractions=[0.2, 0.62], stiffnesses=[1e1, 1e2, 1e4, 1e5], particles=100,
                 warm_strain=2.0, measure_strain=6.0),
    "default": dict(solid_fractions=[0.2, 0.4, 0.5, 0.55, 0.58, 0.6, 0.62], stiffnesses=[1e1, 1e2, 1e3, 1e4, 1e5],
                    particles=200, warm_strain=2.0, measure_strain=8.0),
    # about 7e10 particle-steps, several hours on one core
    "full": dict(solid_fractions=[0.1, 0.2, 0.3, 0.4, 0.45, 0.5, 0.53, 0.55, 0.57, 0.58, 0.59, 0.6, 0.61, 0.62, 0.63],
                 stiffnesses=[1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7], particles=1000, warm_strain=5.0,
                 measure_strain=30.0),
}


def parameters(size: str) -> dict:
    """Every parameter of the study at ``size`` (SI units; stiffnesses as k* = k / (rho d^3 gamma^2))."""
    return {**_COMMON, **SIZE_PARAMS[check_size(size)]}


def _simulate(prm: dict, progress) -> dict:
    d, rho, k = prm["diameter_m"], prm["density_kg_m3"], prm["stiffness_N_m"]
    mass = particle_mass(d, rho, 3)
    model = LinearDashpot.from_restitution(k, prm["restitution"], mass / 2)
    tangential = {"stiffness": prm["tangential_over_normal"] * k, "friction": prm["friction"]}
    jobs = [(phi, ks) for phi in prm["solid_fractions"] for ks in prm["stiffnesses"]]
    split = ProgressSplit(progress, [math.sqrt(ks) + 3 for _, ks in jobs])
    rows, packings = [], {}
    for index, (phi, ks) in enumerate(jobs):
        split.start(index, f"solid fraction {phi}, k* = {ks:.3g}")
        if phi not in packings:
            packings[phi] = periodic_packing(3, prm["particles"], phi, d, prm["polydispersity"], rho,
                                             seed=prm["seed"] + int(round(1000 * phi)))
        x, radii, lengths, _ = packings[phi]
        gamma = math.sqrt(k / (rho * d**3 * ks))  # 1/s
        r = sheared_run(3, x, radii, lengths, rho, model, gamma, prm["warm_strain"], prm["measure_strain"],
                        seed=prm["seed"] + index, tangential=tangential, samples=prm["samples"],
                        progress=lambda f: split(f, "shearing"))
        inertial = rho * d**2 * gamma**2  # Pa
        elastic = k / d  # Pa
        rows.append({
            "solid_fraction": phi, "stiffness_star": ks, "shear_rate_1_s": gamma,
            "shear_stress_Pa": r["shear_stress_Pa"],
            "tau_inertial": r["shear_stress_Pa"] / inertial, "tau_inertial_err": r["shear_stress_err_Pa"] / inertial,
            "tau_elastic": r["shear_stress_Pa"] / elastic, "tau_elastic_err": r["shear_stress_err_Pa"] / elastic,
            "normal_stress_inertial": r["normal_stress_yy_Pa"] / inertial,
            "coordination": r["coordination"], "mean_overlap_over_diameter": r["mean_overlap_over_diameter"],
            "max_overlap_over_diameter": r["max_overlap_over_diameter"],
            "contact_duration_times_gamma": r["contact_duration_s"] * gamma,
            "time_step_s": r["time_step_s"], "steps": r["steps"], "wall_s": r["wall_s"],
        })
    data = {key: [row[key] for row in rows] for key in rows[0]}
    return {"data": data}


def classify(data: dict, prm: dict) -> dict:
    """Local exponent s = d ln tau* / d ln k* per run and the regime it gives (rule in the module docstring)."""
    phi = np.asarray(data["solid_fraction"])
    ks = np.asarray(data["stiffness_star"])
    tau = np.asarray(data["tau_inertial"])
    slope = np.full(len(phi), np.nan)
    for f in sorted(set(phi.tolist())):
        sel = np.nonzero(phi == f)[0]
        sel = sel[np.argsort(ks[sel])]
        lk, lt = np.log(ks[sel]), np.log(np.abs(tau[sel]))
        if len(sel) > 1:
            slope[sel] = np.gradient(lt, lk)
    regime = np.where(np.abs(slope) <= prm["slope_inertial"], REGIMES[0],
                      np.where(slope >= prm["slope_quasistatic"], REGIMES[2], REGIMES[1]))
    return {"slope": slope, "regime": regime}


def _pair_slope(data, phi_value, which: str):
    """Exponent of tau* with k* between the two stiffest (``"stiff"``) or the two softest (``"soft"``) runs."""
    phi = np.asarray(data["solid_fraction"])
    ks = np.asarray(data["stiffness_star"])
    tau = np.asarray(data["tau_inertial"])
    sel = np.nonzero(phi == phi_value)[0]
    sel = sel[np.argsort(ks[sel])]
    a, b = (sel[-2], sel[-1]) if which == "stiff" else (sel[0], sel[1])
    return math.log(tau[b] / tau[a]) / math.log(ks[b] / ks[a]), ks[a], ks[b]


def _checks(data: dict, prm: dict) -> list:
    ref = "Campbell (2002), J. Fluid Mech. 465:261-291; lecture 07 'stress scaling'"
    lo, hi = min(prm["solid_fractions"]), max(prm["solid_fractions"])
    tol = prm["independence_tolerance"]
    s_lo, k1, k2 = _pair_slope(data, lo, "stiff")
    # elastic-quasistatic means slow shear against the contact time, i.e. the LARGE k* end at fixed k (a soft spring
    # or a fast shear lowers k* and leads into the elastic-inertial regime, never to the inertial one)
    s_hi, k3, k4 = _pair_slope(data, hi, "stiff")
    return [
        make_check(f"inertial_tau_star_independent_of_k_at_phi_{lo}", s_lo, f"|d ln tau* / d ln k*| < {tol}",
                   abs(s_lo) < tol, ref, tol,
                   f"stiff springs k* = {k1:.3g} -> {k2:.3g}: tau/(rho d^2 gamma^2) changes by a factor "
                   f"{(k2 / k1) ** s_lo:.3f} (elastic scaling would give {k2 / k1:.3g})"),
        make_check(f"quasistatic_tau_d_over_k_independent_of_gamma_at_phi_{hi}", s_hi - 1.0,
                   f"|d ln (tau d/k) / d ln k*| < {tol}", abs(s_hi - 1.0) < tol, ref, tol,
                   f"slowest shear k* = {k3:.3g} -> {k4:.3g} (shear rate down by {math.sqrt(k4 / k3):.3g}): tau d/k "
                   f"changes by a factor {(k4 / k3) ** (s_hi - 1):.3f} (inertial scaling would give {k3 / k4:.3g}); "
                   "above jamming the elastic-quasistatic regime lies at large k*, the softer or faster runs are "
                   "elastic-inertial (Campbell 2002: no path from quasi-static to inertial flow through the shear rate "
                   "at fixed concentration)"),
    ]


def _caption(prm: dict, data: dict, cls: dict) -> str:
    z = np.asarray(data["coordination"])
    reg = cls["regime"]
    counts = ", ".join(f"{r}: {int(np.sum(reg == r))}" for r in REGIMES)
    zs = "; ".join(f"{r}: Z {z[reg == r].min():.2g}-{z[reg == r].max():.2g}" for r in REGIMES if np.any(reg == r))
    return (
        "3D Lees-Edwards shear of frictional spheres (after Campbell 2002): mu = 0.5, e = 0.7, k_t = (2/7) k, "
        f"N = {prm['particles']}, warm-up {prm['warm_strain']:g} + averaging {prm['measure_strain']:g} strain units, "
        "dt = T/50; k* = k/(rho d^3 gamma^2) varied through gamma at fixed k. (a) Inertial scaling tau/(rho d^2 "
        "gamma^2), (b) elastic scaling tau d/k, against k*, one line per solid fraction; (c) the regime of each run. "
        "Regime rule: local exponent s = d ln[tau/(rho d^2 gamma^2)] / d ln k* at fixed solid fraction "
        f"(central differences): |s| <= {prm['slope_inertial']} inertial-collisional (tau* independent of k), "
        f"s >= {prm['slope_quasistatic']} elastic-quasistatic (tau d/k independent of gamma), otherwise "
        "elastic-inertial (both properties matter) - Campbell's criterion of which scaling collapses the stress, "
        "with our thresholds. Above jamming the elastic-quasistatic runs are those with large k* (slow shear against "
        "the contact time); lowering k* there gives elastic-inertial flow, never inertial (Campbell 2002). "
        f"Runs per regime: {counts}. Coordination numbers Z (contacts per particle) {zs}: below 1 in binary-collision "
        "flow, a few where persistent force chains carry the stress.")


def _draw(path, data: dict, cls: dict, prm: dict, caption: str):
    from matplotlib import colormaps
    from matplotlib.lines import Line2D

    fig, axes = new_figure(12.5, 4.8, 1, 3)
    phi = np.asarray(data["solid_fraction"])
    ks = np.asarray(data["stiffness_star"])
    fr = sorted(set(phi.tolist()))
    grey = {f: colormaps["Greys"](0.35 + 0.6 * i / max(1, len(fr) - 1)) for i, f in enumerate(fr)}
    reg = cls["regime"]
    for ax, key, label in ((axes[0, 0], "tau_inertial", "τ/(ρ d² γ²)  [-]"), (axes[0, 1], "tau_elastic", "τ d/k  [-]")):
        y, err = np.asarray(data[key]), np.asarray(data[f"{key}_err"])
        for f in fr:
            sel = np.nonzero(phi == f)[0]
            sel = sel[np.argsort(ks[sel])]
            ax.errorbar(ks[sel], y[sel], yerr=err[sel], color=grey[f], lw=1, capsize=2, zorder=1)
            ax.annotate(f"ν={f:g}", (ks[sel][-1], y[sel][-1]), fontsize=7, xytext=(3, 0), textcoords="offset points")
        for r in REGIMES:
            sel = reg == r
            ax.scatter(ks[sel], y[sel], color=REGIME_COLOURS[r], s=22, zorder=2, label=r)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("k* = k/(ρ d³ γ²)  [-]")
        ax.set_ylabel(label)
    axes[0, 0].set_title("(a) inertial scaling")
    axes[0, 1].set_title("(b) elastic scaling")
    axes[0, 0].legend(fontsize=7)
    ax = axes[0, 2]
    z = np.asarray(data["coordination"])
    row = {f: i for i, f in enumerate(fr)}  # evenly spaced rows: the dense solid fractions lie close together
    y = np.array([row[f] for f in phi])
    for r in REGIMES:
        sel = reg == r
        ax.scatter(ks[sel], y[sel], color=REGIME_COLOURS[r], s=90, marker="s")
    for x, yy, zz in zip(ks, y, z):
        ax.annotate(f"{zz:.2g}", (x, yy), fontsize=6, ha="center", va="bottom", xytext=(0, 6), textcoords="offset points")
    ax.set_yticks(range(len(fr)), [f"{f:g}" for f in fr])
    ax.set_xscale("log")
    ax.set_xlabel("k* = k/(ρ d³ γ²)  [-]")
    ax.set_ylabel("solid fraction  ν  [-] (rows not to scale)")
    ax.set_title("(c) regime map (labels: coordination Z)")
    ax.margins(x=0.12, y=0.1)
    ax.legend(handles=[Line2D([], [], color=REGIME_COLOURS[r], marker="s", ls="", label=r) for r in REGIMES],
              fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=3, frameon=False)
    save_figure(fig, path, caption)


@register(NAME)
def run_stress_scaling(out_dir, size: str = "default", progress=None, use_cache: bool = True, overrides=None):
    """Campbell's stress scalings and regimes over solid fraction and k* (see the module docstring). Writes
    ``<out_dir>/stress_scaling/`` and returns the StudyResult.
    ``overrides`` replaces entries of :func:`parameters` (e.g. ``{"friction": 0.1}``);
    the cache hash includes them.
    """
    prm = with_overrides(parameters(size), overrides)
    results, elapsed, cached = cached_compute(NAME, VERSION, prm, out_dir, lambda: _simulate(prm, progress), use_cache)
    data = results["data"]
    cls = classify(data, prm)
    data = {**data, "slope": cls["slope"].tolist(), "regime": cls["regime"].tolist()}
    results["data"] = data
    checks = _checks(data, prm)
    caption = _caption(prm, data, cls)
    return finish(NAME, size, prm, results, out_dir, elapsed, cached, checks, caption,
                  lambda path: _draw(path, data, cls, prm, caption))
