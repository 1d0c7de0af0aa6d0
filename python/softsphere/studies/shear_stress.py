"""Stresses of 2D granular shear flow against spring stiffness (Ketterhagen, Curtis & Wassgren 2005, Phys. Rev. E
71, 061307; lecture 07, FIG. 10; REFERENCE.md "Soft-spring effects").

Set-up (SI units). Frictionless disks of thickness t = 1 m (the engine's per-unit-depth convention: masses
rho pi r^2 t, forces on the whole disk), mean diameter d = 1 mm, density rho = 2500 kg/m^3, diameters uniform in
d (1 +- 0.1) (a slight spread against crystallisation), in a periodic square under Lees-Edwards simple shear
u_x = gamma (y - y_c), gamma = 100 1/s, no gravity, e_N = 0.5 and 0.9. Contact law: Ketterhagen et al.'s
soft-particle model is Walton & Braun's hysteretic linear spring (FIG. 10 gives its *loading* stiffness), so the
default is ``HystereticLinearSpring.from_restitution(k_L, e_N)`` (k_U = k_L / e_N^2, always repulsive);
``model="linear_dashpot"`` runs ``LinearDashpot.from_restitution(k, e_N, m'/2)`` with the effective mass m/2 of two
mean disks instead (its "overlap" end rule lets long, shear-stretched contacts pull: a weak cohesion that lowers
the normal stress of soft dilute flows). The stiffness is varied at fixed gamma: k* = k / (rho d^2 gamma^2 t) (the
2D stiffness per unit depth k/t over rho d^2 gamma^2).

Stresses: ``observe()["stress"]`` is sum(f l + m v' v') / (A t), Pa, i.e. the 2D stress (N/m) per unit depth; the
dimensionless stresses are sigma* = sigma / (rho d^2 gamma^2), t-independent. The shear stress is the exact time
average from the shear work of the Lees-Edwards boundary; the normal stress is sigma_yy (gradient direction),
sampled. Each run starts from an overlap-free packing (jittered lattice relaxed by a soft, heavily damped law),
discards a warm-up strain and averages over the measured strain; errors are block standard errors.

Minimum stiffness: per (e_N, solid fraction) the smallest k* of the grid such that at it and every stiffer k* both
stresses lie within the tolerance (2.5 %, Ketterhagen et al.) of the stiffest run (``k_min_star``, the plain
criterion on the means; a log-interpolated value places the crossing between grid points). Dilute sheared flows
fluctuate strongly (clusters, slow temperature modes): with the run lengths of the smaller sizes their standard
errors exceed the tolerance, and the plain criterion then reads noise as softness error. The study therefore also
gives ``k_min_consistent_star``: the same rule with a deviation accepted when it is within the tolerance plus twice
its combined standard error (statistically consistent with the tolerance), and flags every series whose stiffest
run has a standard error above half the tolerance as not resolved. The trend check uses the consistent value and
says so; both are plotted.

Interpenetration: with k* of order 10-100 the disks of a dilute flow hit each other so hard that a pair's
overlap reaches a good part of a diameter (at k* = 10 the centres nearly meet) and the flow runs away: granular
temperature and shear stress grow tens to thousands of times (400 disks, e_N = 0.9, nu = 0.1, k* = 100:
T* = 4e4 against 37 for the stiff run). That is no longer a soft-sphere flow whose overlaps are small errors, so a
run is flagged ``interpenetrating`` when its largest sampled overlap reaches ``interpenetration_overlap`` (0.5 d:
some centres closer than a radius) and the trend checks compare the softest run from which on no stiffer run is
flagged (``softest_valid_*``) with the stiffest. Without that rule the dilute "softer raises the stresses" checks
read the runaway (or, at e_N = 0.9, its collapse of the normal stress at k* = 10) instead of Ketterhagen's trend.
In the valid range the dilute rise is small: at nu = 0.1 the softest valid run is 0-12 % above the stiffest
(default size, within two standard errors), while by nu = 0.2 softer springs already lower both stresses.

Cost: the time step is T/50 with T = pi sqrt(m'/k) (dt gamma ~ 0.04 / sqrt(k*)), so a run costs ~ 25 sqrt(k*) steps
per unit strain: the stiffest k* dominates (k* = 1e6: 2.5e4 steps per strain). Wall times on one core: "test"
about 5 s, "default" about 2 minutes (k* = 1e6 runs take 3-6 s each, 20-25 s at the dilute end's 400 disks),
"full" about half a day.
"""
from __future__ import annotations

import math

import numpy as np

from . import (ProgressSplit, cached_compute, check_size, finish, make_check, new_figure, register, save_figure,
               with_overrides)
from ._tools import particle_mass, periodic_packing, sheared_run
from ..models import HystereticLinearSpring, LinearDashpot

NAME = "shear_stress"
VERSION = "2"

_COMMON = dict(dimension=2, diameter_m=1e-3, density_kg_m3=2500.0, disk_thickness_m=1.0, polydispersity=0.1,
               shear_rate_1_s=100.0, friction=0.0, model="hysteretic", time_step_rule="T/50 (Simulation default)",
               samples=1000, significance_sigmas=2.0, interpenetration_overlap=0.5, seed=11)

SIZE_PARAMS = {
    # the test's statistics (N = 200, 20 strains) resolve the dense end to a few per cent, the dilute end to ~20 %
    "test": dict(restitutions=[0.5], solid_fractions=[0.1, 0.8], stiffnesses=[1e1, 1e2, 1e3, 1e4],
                 particles=200, warm_strain=3.0, measure_strain=20.0, tolerance=0.025),
    # the dilute end fluctuates most (clusters, T* ~ 20 at e_N = 0.9): its runs get more disks and strain, so that
    # the softest-vs-stiffest ratios there resolve about 15 % instead of 30 %
    "default": dict(restitutions=[0.5, 0.9], solid_fractions=[0.1, 0.3, 0.5, 0.7, 0.8],
                    stiffnesses=[1e1, 1e2, 1e3, 1e4, 1e5, 1e6], particles=150, warm_strain=3.0,
                    measure_strain=15.0, tolerance=0.025,
                    dilute={"solid_fraction": 0.1, "particles": 400, "measure_strain": 60.0}),
    # about 2e11 particle-steps, half a day on one core (k* = 1e7 alone needs 8e4 steps per strain)
    "full": dict(restitutions=[0.5, 0.9], solid_fractions=[0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.75, 0.8],
                 stiffnesses=[1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7], particles=1000, warm_strain=10.0,
                 measure_strain=100.0, tolerance=0.025),
}


def parameters(size: str) -> dict:
    """Every parameter of the study at ``size`` (SI units; stiffnesses as k* = k / (rho d^2 gamma^2 t))."""
    return {**_COMMON, **SIZE_PARAMS[check_size(size)]}


def _simulate(prm: dict, progress) -> dict:
    d, rho, gamma, t = prm["diameter_m"], prm["density_kg_m3"], prm["shear_rate_1_s"], prm["disk_thickness_m"]
    scale = rho * d**2 * gamma**2  # Pa
    mass = particle_mass(d, rho, 2)
    jobs = [(e, phi, ks) for e in prm["restitutions"] for phi in prm["solid_fractions"] for ks in prm["stiffnesses"]]

    def boost_of(phi):
        dilute = prm.get("dilute") or {}
        return dilute if phi <= dilute.get("solid_fraction", -1.0) else {}

    def cost(phi, ks):  # ~ particles x strain x sqrt(k*) (steps per strain ~ sqrt(k*))
        b = boost_of(phi)
        return (b.get("particles", prm["particles"]) * b.get("measure_strain", prm["measure_strain"])
                / (prm["particles"] * prm["measure_strain"]) * (math.sqrt(ks) + 5))

    split = ProgressSplit(progress, [cost(phi, ks) for _, phi, ks in jobs])
    rows = []
    packings = {}
    for index, (e, phi, ks) in enumerate(jobs):
        split.start(index, f"e_N = {e}, solid fraction {phi}, k* = {ks:.3g}")
        boost = boost_of(phi)
        particles = boost.get("particles", prm["particles"])
        if phi not in packings:  # one initial packing per solid fraction: every stiffness starts alike
            packings[phi] = periodic_packing(2, particles, phi, d, prm["polydispersity"], rho,
                                             seed=prm["seed"] + int(round(1000 * phi)))
        x, radii, lengths, _ = packings[phi]
        k = ks * scale * t  # N/m for the 1 m thick disk
        if prm["model"] == "hysteretic":
            model = HystereticLinearSpring.from_restitution(k, e)
        elif prm["model"] == "linear_dashpot":
            model = LinearDashpot.from_restitution(k, e, mass / 2)
        else:
            raise ValueError(f"invalid model = {prm['model']!r}: must be 'hysteretic' or 'linear_dashpot'")
        r = sheared_run(2, x, radii, lengths, rho, model, gamma, prm["warm_strain"],
                        boost.get("measure_strain", prm["measure_strain"]),
                        seed=prm["seed"] + index, samples=prm["samples"], progress=lambda f: split(f, "shearing"))
        rows.append({
            "restitution": e, "solid_fraction": phi, "stiffness_star": ks, "stiffness_N_m": k,
            "shear_stress_star": r["shear_stress_Pa"] / scale,
            "shear_stress_err_star": r["shear_stress_err_Pa"] / scale,
            "shear_stress_sampled_star": r["shear_stress_sampled_Pa"] / scale,
            "normal_stress_star": r["normal_stress_yy_Pa"] / scale,
            "normal_stress_err_star": r["normal_stress_yy_err_Pa"] / scale,
            "pressure_star": r["pressure_Pa"] / scale,
            "coordination": r["coordination"], "mean_overlap_over_diameter": r["mean_overlap_over_diameter"],
            "max_overlap_over_diameter": r["max_overlap_over_diameter"],
            "interpenetrating": bool(r["max_overlap_over_diameter"] >= prm["interpenetration_overlap"]),
            "temperature_star": r["granular_temperature_m2_s2"] / (gamma * d) ** 2,
            "contact_duration_times_gamma": r["contact_duration_s"] * gamma,
            "time_step_s": r["time_step_s"], "steps": r["steps"], "wall_s": r["wall_s"],
        })
    data = {key: [row[key] for row in rows] for key in rows[0]}
    return {"data": data}


def _first_of_tail(ok) -> int:
    """Index of the first entry of the trailing run of True values (the last entry counts as True)."""
    first = len(ok) - 1
    while first > 0 and ok[first - 1]:
        first -= 1
    return first


def minimum_stiffness(data: dict, tolerance: float, sigmas: float = 2.0) -> dict:
    """Per (restitution, solid fraction): the minimum k* keeping both stresses within ``tolerance`` of the stiffest
    run (grid value and log-interpolated crossing), the same with deviations accepted up to ``tolerance`` plus
    ``sigmas`` combined standard errors, the stiffest run's relative standard errors and whether they resolve the
    tolerance."""
    e = np.asarray(data["restitution"])
    phi = np.asarray(data["solid_fraction"])
    ks = np.asarray(data["stiffness_star"])
    tau = np.asarray(data["shear_stress_star"])
    sig = np.asarray(data["normal_stress_star"])
    tau_err = np.asarray(data["shear_stress_err_star"])
    sig_err = np.asarray(data["normal_stress_err_star"])
    out = {k: [] for k in ("restitution", "solid_fraction", "k_min_star", "k_min_interpolated_star",
                           "k_min_consistent_star", "at_stiffest", "reference_stiffness_star", "reference_rel_err",
                           "resolved", "softest_shear_ratio", "softest_shear_ratio_err", "softest_normal_ratio",
                           "softest_normal_ratio_err", "softest_valid_stiffness_star", "softest_valid_shear_ratio",
                           "softest_valid_shear_ratio_err", "softest_valid_normal_ratio",
                           "softest_valid_normal_ratio_err", "interpenetrating_stiffnesses_star")}
    through = np.asarray(data["interpenetrating"], dtype=bool)
    for ee in sorted(set(e.tolist())):
        for ff in sorted(set(phi.tolist())):
            sel = np.nonzero((e == ee) & (phi == ff))[0]
            sel = sel[np.argsort(ks[sel])]
            ref = sel[-1]
            dev_t, dev_s = np.abs(tau[sel] / tau[ref] - 1), np.abs(sig[sel] / sig[ref] - 1)
            dev = np.maximum(dev_t, dev_s)
            # relative standard error of each ratio to the stiffest run (independent runs)
            err_t = np.abs(tau[sel] / tau[ref]) * np.hypot(tau_err[sel] / tau[sel], tau_err[ref] / tau[ref])
            err_s = np.abs(sig[sel] / sig[ref]) * np.hypot(sig_err[sel] / sig[sel], sig_err[ref] / sig[ref])
            consistent = (dev_t <= tolerance + sigmas * err_t) & (dev_s <= tolerance + sigmas * err_s)
            first = _first_of_tail(dev <= tolerance)
            k_min = ks[sel][first]
            k_int = k_min
            if first > 0:  # the crossing of the tolerance between the failing grid point and k_min
                d0, d1 = dev[first - 1], dev[first]
                l0, l1 = math.log10(ks[sel][first - 1]), math.log10(k_min)
                w = (d0 - tolerance) / (d0 - d1) if d0 != d1 else 1.0
                k_int = 10 ** (l0 + min(max(w, 0.0), 1.0) * (l1 - l0))
            rel_err = max(tau_err[ref] / abs(tau[ref]), sig_err[ref] / abs(sig[ref]))
            out["restitution"].append(ee)
            out["solid_fraction"].append(ff)
            out["k_min_star"].append(float(k_min))
            out["k_min_interpolated_star"].append(float(k_int))
            out["k_min_consistent_star"].append(float(ks[sel][_first_of_tail(consistent)]))
            out["at_stiffest"].append(bool(first == len(sel) - 1))
            out["reference_stiffness_star"].append(float(ks[ref]))
            out["reference_rel_err"].append(float(rel_err))
            out["resolved"].append(bool(rel_err <= 0.5 * tolerance))
            out["softest_shear_ratio"].append(float(tau[sel[0]] / tau[ref]))
            out["softest_shear_ratio_err"].append(float(err_t[0]))
            out["softest_normal_ratio"].append(float(sig[sel[0]] / sig[ref]))
            out["softest_normal_ratio_err"].append(float(err_s[0]))
            # the softest run from which on no stiffer run lets particles pass through each other
            valid = _first_of_tail(~through[sel])
            out["softest_valid_stiffness_star"].append(float(ks[sel][valid]))
            out["softest_valid_shear_ratio"].append(float(tau[sel[valid]] / tau[ref]))
            out["softest_valid_shear_ratio_err"].append(float(err_t[valid]))
            out["softest_valid_normal_ratio"].append(float(sig[sel[valid]] / sig[ref]))
            out["softest_valid_normal_ratio_err"].append(float(err_s[valid]))
            out["interpenetrating_stiffnesses_star"].append(" ".join(f"{k:g}" for k in ks[sel][through[sel]]))
    return out


def _checks(summary: dict, prm: dict) -> list:
    ref = "Ketterhagen et al. (2005), Phys. Rev. E 71, 061307; lecture 07 (2D shear simulations, FIG. 10)"
    checks = []
    e = np.asarray(summary["restitution"])
    phi = np.asarray(summary["solid_fraction"])
    lo, hi = phi.min(), phi.max()
    stiff = max(prm["stiffnesses"])
    limit = prm["interpenetration_overlap"]

    def compared(i):
        soft = summary["softest_valid_stiffness_star"][i]
        through = summary["interpenetrating_stiffnesses_star"][i]
        return (f"k* = {soft:.3g} vs {stiff:.3g}" +
                (f" (softer k* = {through.replace(' ', ', ')} left out: a pair's overlap reached {limit:g} d, the "
                 "particles pass through each other)" if through else ""))

    for ee in sorted(set(e.tolist())):
        i_lo = np.nonzero((e == ee) & (phi == lo))[0][0]
        i_hi = np.nonzero((e == ee) & (phi == hi))[0][0]
        for which in ("shear", "normal"):
            r_hi = summary[f"softest_valid_{which}_ratio"][i_hi]
            s_hi = summary[f"softest_valid_{which}_ratio_err"][i_hi]
            r_lo = summary[f"softest_valid_{which}_ratio"][i_lo]
            s_lo = summary[f"softest_valid_{which}_ratio_err"][i_lo]
            checks.append(make_check(
                f"e{ee}_{which}_stress_lower_for_soft_at_phi_{hi:g}", r_hi, "< 1 (softest / stiffest)", r_hi < 1, ref,
                1.0, f"{compared(i_hi)}: ratio {r_hi:.3g} +- {s_hi:.2g}"))
            checks.append(make_check(
                f"e{ee}_{which}_stress_higher_for_soft_at_phi_{lo:g}", r_lo, "> 1 (softest / stiffest)", r_lo > 1, ref,
                1.0, f"{compared(i_lo)}: ratio {r_lo:.3g} +- {s_lo:.2g}"
                     + ("" if abs(r_lo - 1) > 2 * s_lo else " (within 2 standard errors of 1: not significant)")))
        sel = e == ee
        consistent = np.asarray(summary["k_min_consistent_star"])[sel]
        strict = np.asarray(summary["k_min_star"])[sel]
        res = np.asarray(summary["resolved"])[sel]
        grows = consistent[-1] > consistent[0]
        checks.append(make_check(
            f"e{ee}_minimum_stiffness_grows_with_solid_fraction", float(consistent[-1] / consistent[0]),
            f"k_min(phi = {hi:g}) / k_min(phi = {lo:g}) > 1", grows, ref, 1.0,
            f"statistically consistent k_min* = {', '.join(f'{v:.3g}' for v in consistent)}; plain criterion "
            f"{', '.join(f'{v:.3g}' for v in strict)}; solid fractions {', '.join(f'{v:g}' for v in phi[sel])}; "
            f"tolerance {100 * prm['tolerance']:g} %; resolved by the statistics: "
            f"{', '.join('yes' if v else 'no' for v in res)}; monotone: {bool(np.all(np.diff(consistent) >= 0))}"))
    return checks


def _caption(prm: dict, summary: dict) -> str:
    law = ("hysteretic linear spring (Walton & Braun; k* is the loading stiffness, k_U = k_L/e_N^2)"
           if prm["model"] == "hysteretic" else "linear spring-dashpot (e_N from the pair's effective mass)")
    parts = [
        "2D Lees-Edwards shear of frictionless, slightly polydisperse disks (after Ketterhagen et al. 2005), "
        f"{law}: N = {prm['particles']} per run, warm-up {prm['warm_strain']:g} and averaging over "
        f"{prm['measure_strain']:g} strain units"
        + (f" (solid fractions up to {prm['dilute']['solid_fraction']:g}: N = {prm['dilute']['particles']}, "
           f"{prm['dilute']['measure_strain']:g} strain units)" if prm.get("dilute") else "")
        + ", time step T/50. Runs in which a pair's overlap reached "
        f"{prm['interpenetration_overlap']:g} d (the disks pass through each other: no longer a soft-sphere flow) "
        "are drawn open and left out of the trend checks, which compare the softest remaining run with the stiffest."
        " Stresses sigma* = sigma/(rho d^2 gamma^2) with sigma "
        "the engine's stress per unit depth (disks of thickness t = 1 m), stiffness k* = k/(rho d^2 gamma^2 t). "
        "(a, b) Shear stress and normal stress sigma_yy against solid fraction per stiffness, e_N = 0.5 (solid) and "
        "0.9 (dashed); bars: block standard errors. (c) Minimum k* keeping both stresses within "
        f"{100 * prm['tolerance']:g} % of the stiffest run (k* = {max(prm['stiffnesses']):.3g}): filled line = plain "
        "criterion on the means (log-interpolated between grid points), open symbols = statistically consistent "
        f"criterion (deviation within the tolerance + {prm['significance_sigmas']:g} standard errors); grey crosses: "
        "series whose stiffest run has a standard error above half the tolerance (not resolved; the plain value "
        "there measures noise). (d) Largest relative deviation of the two stresses from the stiffest run."]
    e = np.asarray(summary["restitution"])
    for ee in sorted(set(e.tolist())):
        sel = e == ee
        f = np.asarray(summary["solid_fraction"])[sel]
        kc = np.asarray(summary["k_min_consistent_star"])[sel]
        ki = np.asarray(summary["k_min_interpolated_star"])[sel]
        rs = np.asarray(summary["resolved"])[sel]
        vals = ", ".join(f"{a:g}: {b:.2g} / {c:.2g}{'' if r else ' (n.r.)'}" for a, b, c, r in zip(f, ki, kc, rs))
        parts.append(f"e_N = {ee}, k_min* plain / consistent: {vals}.")
    lo, hi = min(summary["solid_fraction"]), max(summary["solid_fraction"])
    rows = list(enumerate(zip(summary["restitution"], summary["solid_fraction"])))
    valid = {(ee, f, w): (summary[f"softest_valid_{w}_ratio"][i], summary[f"softest_valid_{w}_ratio_err"][i],
                          summary["softest_valid_stiffness_star"][i]) for i, (ee, f) in rows for w in ("shear", "normal")}
    softest = {(ee, f, w): summary[f"softest_{w}_ratio"][i] for i, (ee, f) in rows for w in ("shear", "normal")}
    es = sorted(set(e.tolist()))

    def fmt(f, w):
        return ", ".join(f"x{valid[(ee, f, w)][0]:.2g} +- {valid[(ee, f, w)][1]:.1g} (e_N = {ee}, k* = "
                         f"{valid[(ee, f, w)][2]:.0e})" for ee in es)

    parts.append(f"Softest run without interpenetration over the stiffest: at nu = {hi:g} shear stress "
                 f"{fmt(hi, 'shear')}, normal stress {fmt(hi, 'normal')} (the overlaps shrink the effective "
                 f"particles); at nu = {lo:g} shear stress {fmt(lo, 'shear')}, normal stress {fmt(lo, 'normal')}. "
                 f"The softest runs themselves (k* = {min(prm['stiffnesses']):.3g}) give at nu = {lo:g} shear stress "
                 + ", ".join(f"x{softest[(ee, lo, 'shear')]:.2g}" for ee in es) + " and normal stress "
                 + ", ".join(f"x{softest[(ee, lo, 'normal')]:.2g}" for ee in es)
                 + " (e_N = " + ", ".join(f"{ee}" for ee in es) + "): the breakdown of an interpenetrating flow, "
                 "not a soft-spring error.")
    return " ".join(parts)


def _draw(path, data: dict, summary: dict, prm: dict, caption: str):
    from matplotlib import colormaps

    fig, axes = new_figure(11.0, 7.8, 2, 2)
    e = np.asarray(data["restitution"])
    phi = np.asarray(data["solid_fraction"])
    ks = np.asarray(data["stiffness_star"])
    through = np.asarray(data["interpenetrating"], dtype=bool)
    grid = sorted(set(ks.tolist()))
    cmap = colormaps["viridis"]
    colour = {k: cmap(i / max(1, len(grid) - 1)) for i, k in enumerate(grid)}
    style = {0.5: "-", 0.9: "--"}
    for ax, key, label in ((axes[0, 0], "shear_stress", "shear stress  τ/(ρ d² γ²)  [-]"),
                           (axes[0, 1], "normal_stress", "normal stress  σ_yy/(ρ d² γ²)  [-]")):
        y, err = np.asarray(data[f"{key}_star"]), np.asarray(data[f"{key}_err_star"])
        for ee in sorted(set(e.tolist())):
            for k in grid:
                sel = (e == ee) & (ks == k)
                order = np.argsort(phi[sel])
                ax.errorbar(phi[sel][order], y[sel][order], yerr=err[sel][order], color=colour[k],
                            ls=style.get(ee, ":"), marker="o", ms=3, capsize=2,
                            label=f"k* = {k:.0e}" if ee == min(e) else None)
                gone = sel & through
                ax.plot(phi[gone], y[gone], ls="", marker="o", ms=6, mfc="white", mec=colour[k], zorder=3)
        ax.set_yscale("log")
        ax.set_xlabel("solid fraction  ν  [-]")
        ax.set_ylabel(label)
    axes[0, 0].set_title("(a) shear stress (solid e_N = 0.5, dashed 0.9; open: pass through)")
    axes[0, 1].set_title("(b) normal stress")
    axes[0, 0].legend(fontsize=7, ncol=2)
    ax = axes[1, 0]
    se = np.asarray(summary["restitution"])
    for ee, marker in zip(sorted(set(se.tolist())), ("o", "s", "^")):
        sel = se == ee
        f = np.asarray(summary["solid_fraction"])[sel]
        colour = "k" if ee == min(se) else "C3"
        ax.plot(f, np.asarray(summary["k_min_interpolated_star"])[sel], ls=style.get(ee, ":"), marker=marker,
                color=colour, label=f"e_N = {ee}, plain")
        ax.plot(f, np.asarray(summary["k_min_consistent_star"])[sel], ls="", marker=marker, mfc="none",
                ms=13 if ee == min(se) else 8, mew=1.5, color=colour, label=f"e_N = {ee}, consistent", zorder=3)
        bad = ~np.asarray(summary["resolved"])[sel]
        ax.plot(f[bad], np.asarray(summary["k_min_interpolated_star"])[sel][bad], "x", color="0.5", ms=10)
    ax.axhline(max(grid), color="0.6", lw=0.8, ls=":")
    ax.set_yscale("log")
    ax.set_xlabel("solid fraction  ν  [-]")
    ax.set_ylabel("minimum stiffness  k/(ρ d² γ² t)  [-]")
    ax.set_title(f"(c) minimum k* for ±{100 * prm['tolerance']:g} % (cf. FIG. 10)")
    ax.legend(fontsize=7)
    ax = axes[1, 1]
    tau, sig = np.asarray(data["shear_stress_star"]), np.asarray(data["normal_stress_star"])
    fr = sorted(set(phi.tolist()))
    pc = {f: colormaps["plasma"](i / max(1, len(fr) - 1) * 0.85) for i, f in enumerate(fr)}
    for ee in sorted(set(e.tolist())):
        for f in fr:
            sel = np.nonzero((e == ee) & (phi == f))[0]
            sel = sel[np.argsort(ks[sel])]
            ref = sel[-1]
            dev = np.maximum(np.abs(tau[sel] / tau[ref] - 1), np.abs(sig[sel] / sig[ref] - 1))
            ax.plot(ks[sel][:-1], dev[:-1], ls=style.get(ee, ":"), marker="o", ms=3, color=pc[f],
                    label=f"ν = {f:g}" if ee == min(e) else None)
    ax.axhline(prm["tolerance"], color="k", lw=0.8)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("stiffness  k* = k/(ρ d² γ² t)  [-]")
    ax.set_ylabel("max relative deviation from stiffest  [-]")
    ax.set_title("(d) deviation from the stiffest run")
    ax.legend(fontsize=7, ncol=2)
    save_figure(fig, path, caption)


@register(NAME)
def run_shear_stress(out_dir, size: str = "default", progress=None, use_cache: bool = True, overrides=None):
    """Ketterhagen et al.'s 2D shear stresses against stiffness and the minimum stiffness (see the module
    docstring). Writes ``<out_dir>/shear_stress/`` and returns the StudyResult.
    ``overrides`` replaces entries of :func:`parameters` (e.g. ``{"model": "linear_dashpot"}``);
    the cache hash includes them.
    """
    prm = with_overrides(parameters(size), overrides)
    results, elapsed, cached = cached_compute(NAME, VERSION, prm, out_dir, lambda: _simulate(prm, progress), use_cache)
    data = results["data"]
    summary = minimum_stiffness(data, prm["tolerance"], prm["significance_sigmas"])
    results["summary"] = summary
    checks = _checks(summary, prm)
    caption = _caption(prm, summary)
    return finish(NAME, size, prm, results, out_dir, elapsed, cached, checks, caption,
                  lambda path: _draw(path, data, summary, prm, caption))
