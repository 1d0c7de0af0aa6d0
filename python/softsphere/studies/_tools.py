"""Shared pieces of the studies: initial packings, overlap geometry and a Lees-Edwards shear run (SI units).

Nothing here is physics the studies assert; these are the instruments. Particle diameters are drawn uniformly in
``d (1 +- polydispersity)`` (a slight spread keeps 2D disks and frictionless spheres from crystallising).
2D disks follow the engine's convention: thickness ``t = 1 m``, masses ``rho pi r^2 t``, forces on the whole disk.
"""
from __future__ import annotations

import math
import time

import numpy as np

from ..models import LinearDashpot
from ..simulation import Simulation
from .._core import Material


def particle_volume(radii, dim: int) -> np.ndarray:
    """Sphere volumes (m^3) or disk areas (m^2; times t = 1 m in the engine)."""
    r = np.asarray(radii, dtype=float)
    return math.pi * r**2 if dim == 2 else 4.0 / 3.0 * math.pi * r**3


def particle_mass(diameter: float, density: float, dim: int) -> float:
    """Mass of one particle of diameter d, kg (2D: a disk of thickness 1 m)."""
    return density * (math.pi * diameter**2 / 4 if dim == 2 else math.pi * diameter**3 / 6)


def study_material(density: float) -> Material:
    """A material carrying only the density that matters here (the linear laws ignore E and nu)."""
    return Material(1e9, 0.3, float(density), "study")


def draw_radii(n: int, diameter: float, polydispersity: float, rng) -> np.ndarray:
    """n radii, m, diameters uniform in d (1 +- polydispersity), rescaled so the mean diameter is exactly d."""
    dd = 1.0 + polydispersity * (2.0 * rng.random(n) - 1.0)
    return 0.5 * diameter * dd / dd.mean()


def random_sequential(radii, lengths, periodic, rng, max_tries: int = 20000) -> np.ndarray:
    """Random sequential addition (largest first) without overlaps in the box [0, lengths]; on non-periodic axes
    centres stay a radius from the faces. Returns (n, 3) positions, m (z = 0 in 2D)."""
    radii = np.asarray(radii, dtype=float)
    dim = len(lengths)
    lengths = np.asarray(lengths, dtype=float)
    per = np.asarray(periodic[:dim], dtype=bool)
    out = np.zeros((len(radii), 3))
    placed = np.zeros((len(radii), dim))
    placed_r = np.zeros(len(radii))
    count = 0
    for idx in np.argsort(-radii):
        r = radii[idx]
        lo = np.where(per, 0.0, r)
        hi = np.where(per, lengths, lengths - r)
        for _ in range(max_tries):
            p = lo + rng.random(dim) * (hi - lo)
            if count:
                dx = placed[:count] - p
                dx[:, per] -= lengths[per] * np.round(dx[:, per] / lengths[per])
                if np.any(np.einsum("ij,ij->i", dx, dx) < (placed_r[:count] + r) ** 2):
                    continue
            placed[count], placed_r[count] = p, r
            out[idx, :dim] = p
            count += 1
            break
        else:
            phi = particle_volume(placed_r[:count], dim).sum() / np.prod(lengths)
            raise ValueError(f"invalid packing: random sequential addition found no room at solid fraction {phi:.3f}")
    return out


def pair_overlaps(positions, radii, lengths, periodic, chunk: int = 512):
    """Every overlapping pair (brute force, minimum image on periodic axes; not for sheared images).

    Returns ``i, j, overlap (m), distance (m)`` arrays with i < j."""
    x = np.asarray(positions, dtype=float)[:, : len(lengths)]
    r = np.asarray(radii, dtype=float)
    lengths = np.asarray(lengths, dtype=float)
    per = np.asarray(periodic[: len(lengths)], dtype=bool)
    n = len(r)
    out_i, out_j, out_d = [], [], []
    for a in range(0, n, chunk):
        b = min(n, a + chunk)
        dx = x[None, :, :] - x[a:b, None, :]
        dx[..., per] -= lengths[per] * np.round(dx[..., per] / lengths[per])
        dist = np.sqrt(np.einsum("ijk,ijk->ij", dx, dx))
        ii, jj = np.nonzero(dist < r[a:b, None] + r[None, :])
        ii = ii + a
        keep = jj > ii
        out_i.append(ii[keep])
        out_j.append(jj[keep])
        out_d.append(dist[ii[keep] - a, jj[keep]])
    i = np.concatenate(out_i) if out_i else np.zeros(0, int)
    j = np.concatenate(out_j) if out_j else np.zeros(0, int)
    dist = np.concatenate(out_d) if out_d else np.zeros(0)
    return i, j, r[i] + r[j] - dist, dist


def lens_measure(r1, r2, s, dim: int) -> np.ndarray:
    """Volume (3D, m^3) or area (2D, m^2) shared by two spheres/disks of radii r1, r2 at centre distance s
    (exact; 0 when apart). Small-overlap limits for equal sizes d: (pi/4) d delta^2 and (2^(3/2)/3) d^(1/2) delta^(3/2)."""
    r1, r2, s = (np.asarray(v, dtype=float) for v in (r1, r2, s))
    out = np.zeros(np.broadcast(r1, r2, s).shape)
    inside = s <= np.abs(r1 - r2)
    touching = (s < r1 + r2) & ~inside
    small = np.minimum(r1, r2)
    if dim == 3:
        out = np.where(inside, 4.0 / 3.0 * np.pi * small**3, out)
        ss = np.where(touching, s, 1.0)
        v = np.pi * (r1 + r2 - ss) ** 2 * (ss**2 + 2 * ss * r2 - 3 * r2**2 + 2 * ss * r1 + 6 * r1 * r2 - 3 * r1**2) / (12 * ss)
    else:
        out = np.where(inside, np.pi * small**2, out)
        ss = np.where(touching, s, 1.0)
        c1 = np.clip((ss**2 + r1**2 - r2**2) / (2 * ss * r1), -1, 1)
        c2 = np.clip((ss**2 + r2**2 - r1**2) / (2 * ss * r2), -1, 1)
        k = np.clip((-ss + r1 + r2) * (ss + r1 - r2) * (ss - r1 + r2) * (ss + r1 + r2), 0, None)
        v = r1**2 * np.arccos(c1) + r2**2 * np.arccos(c2) - 0.5 * np.sqrt(k)
    return np.where(touching, v, out)


def cap_measure(r, overlap, dim: int) -> np.ndarray:
    """Volume (3D) or area (2D) of a sphere/disk of radius r beyond a plane it overlaps by ``overlap`` (m)."""
    r = np.asarray(r, dtype=float)
    h = np.clip(np.asarray(overlap, dtype=float), 0.0, 2 * r)
    if dim == 3:
        return np.pi * h**2 * (3 * r - h) / 3
    return r**2 * np.arccos(np.clip((r - h) / r, -1, 1)) - (r - h) * np.sqrt(np.clip(2 * r * h - h * h, 0, None))


def periodic_packing(dim: int, n: int, solid_fraction: float, diameter: float, polydispersity: float, density: float,
                     seed: int, tolerance: float = 1e-3, max_steps: int = 200_000):
    """n particles at ``solid_fraction`` in a fully periodic cube/square, with (almost) no overlaps.

    Jittered lattice sites with random radii, then a strongly damped soft relaxation (e = 0.1, frictionless) until
    the largest overlap is below ``tolerance`` d (the residue, if any, is left to the caller's run). Returns
    ``positions (n, 3) m, radii (n,) m, box lengths (dim,) m, relaxation steps``."""
    rng = np.random.default_rng(seed)
    radii = draw_radii(n, diameter, polydispersity, rng)
    side = (particle_volume(radii, dim).sum() / solid_fraction) ** (1.0 / dim)
    lengths = np.full(dim, side)
    per_axis = int(math.ceil(n ** (1.0 / dim)))
    grid = np.stack(np.meshgrid(*[np.arange(per_axis)] * dim, indexing="ij"), -1).reshape(-1, dim)
    sites = (grid[rng.permutation(len(grid))[:n]] + 0.5 + 0.3 * (rng.random((n, dim)) - 0.5)) * side / per_axis
    positions = np.zeros((n, 3))
    positions[:, :dim] = sites % side
    i, _, _, _ = pair_overlaps(positions, radii, lengths, [True] * dim)
    if len(i) == 0:
        return positions, radii, lengths, 0
    mass = particle_mass(diameter, density, dim)
    model = LinearDashpot.from_restitution(1.0, 0.1, mass / 2)  # unit stiffness: only the time unit sqrt(m/k) matters
    sim = Simulation(dimension=dim, box=((0,) * dim, tuple(lengths)), periodic=(True,) * 3, model=model,
                     gravity=(0,) * 3)
    sim.add_particles(positions, radii, study_material(density), allow_overlap=True)
    steps = 0
    while steps < max_steps:
        sim.run(steps=500, progress=False)
        steps += 500
        if sim.observe()["max_overlap_over_diameter"] < tolerance:
            break
    return sim.positions, radii, lengths, steps


def block_error(samples, blocks: int = 8) -> float:
    """Standard error of the mean of a correlated series from ``blocks`` consecutive block means."""
    x = np.asarray(samples, dtype=float)
    m = len(x) // blocks
    if m < 1:
        return float("nan")
    b = x[: m * blocks].reshape(blocks, m).mean(axis=1)
    return float(b.std(ddof=1) / math.sqrt(blocks))


def sheared_run(dim: int, positions, radii, lengths, density: float, model, shear_rate: float, warm_strain: float,
                measure_strain: float, seed: int, tangential=None, samples: int = 400, progress=None) -> dict:
    """Homogeneous simple shear u_x = shear_rate (y - y_c) with Lees-Edwards boundaries, zero gravity.

    Starts from ``positions`` with the streaming velocity plus Gaussian fluctuations of 0.5 shear_rate d, runs
    ``warm_strain`` (discarded transient) and ``measure_strain`` with ``samples`` observations. Time step: the
    Simulation's automatic T/50 of the stiffest (smallest-mass) pair. The mean shear stress is the exact time
    average from the shear work W of the Lees-Edwards boundary, tau = dW / (shear_rate V dt) (every step counts);
    normal stresses, coordination and mean overlaps are averages over the samples, the largest overlap is the
    largest seen in any sample. Stresses in Pa (2D: per 1 m of disk thickness, i.e. the 2D stress in N/m per unit
    depth). Errors: block standard errors (8 blocks)."""
    rng = np.random.default_rng(seed)
    d = 2.0 * float(np.mean(radii))
    n = len(radii)
    sim = Simulation(dimension=dim, box=((0,) * dim, tuple(lengths)), periodic=(True,) * 3, model=model,
                     gravity=(0,) * 3)
    if tangential is not None:
        sim.set_tangential(**tangential)
    v = np.zeros((n, 3))
    v[:, 0] = shear_rate * (positions[:, 1] - 0.5 * lengths[1])
    v[:, :dim] += 0.5 * shear_rate * d * rng.normal(size=(n, dim))
    sim.add_particles(positions, radii, study_material(density), velocities=v, allow_overlap=True)
    sim.lees_edwards(shear_rate)
    dt = sim.time_step
    warm_steps = int(math.ceil(warm_strain / (shear_rate * dt)))
    measure_steps = int(math.ceil(measure_strain / (shear_rate * dt)))
    chunk = max(1, measure_steps // samples)
    t0 = time.perf_counter()
    sim.run(steps=warm_steps, progress=False)
    o = sim.observe()
    w0, time0 = o["boundary_work"], o["time"]
    volume = float(np.prod(lengths))
    tau_s, sxx, syy, szz, coord, overlap, largest, kin = [], [], [], [], [], [], [], []
    done = 0
    while done < measure_steps:
        step = min(chunk, measure_steps - done)
        sim.run(steps=step, progress=False)
        done += step
        o = sim.observe()
        s = np.asarray(o["stress"])
        # compression-positive stress: for u_x = gamma y the shear component is -tau
        tau_s.append(-s[0, 1] * math.copysign(1.0, shear_rate))
        sxx.append(s[0, 0])
        syy.append(s[1, 1])
        szz.append(s[2, 2] if dim == 3 else 0.0)
        coord.append(o["coordination"])
        overlap.append(o["mean_overlap_over_diameter"])
        largest.append(o["max_overlap_over_diameter"])
        vel = sim.velocities
        vel[:, 0] -= shear_rate * (sim.positions[:, 1] - 0.5 * lengths[1])  # fluctuation about the mean flow
        kin.append(float(np.mean(np.einsum("ij,ij->i", vel, vel))) / dim)
        if progress is not None:
            progress(done / measure_steps)
    tau_work = (o["boundary_work"] - w0) / (shear_rate * volume * (o["time"] - time0))
    wall = time.perf_counter() - t0
    return {
        "shear_stress_Pa": float(tau_work),
        "shear_stress_sampled_Pa": float(np.mean(tau_s)),
        "shear_stress_err_Pa": block_error(tau_s),
        "normal_stress_yy_Pa": float(np.mean(syy)),
        "normal_stress_yy_err_Pa": block_error(syy),
        "normal_stress_xx_Pa": float(np.mean(sxx)),
        "normal_stress_zz_Pa": float(np.mean(szz)),
        "pressure_Pa": float(np.mean(np.add(np.add(sxx, syy), szz)) / dim),
        "coordination": float(np.mean(coord)),
        "mean_overlap_over_diameter": float(np.mean(overlap)),
        "max_overlap_over_diameter": float(np.max(largest)),
        "granular_temperature_m2_s2": float(np.mean(kin)),
        "time_step_s": float(dt),
        "contact_duration_s": float(sim.contact_duration()),
        "steps": int(warm_steps + measure_steps),
        "wall_s": float(wall),
    }
