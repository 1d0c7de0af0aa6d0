"""Memory per particle of the engine at 10^6 spheres, against the issue's budget of 1 KiB a particle.

Each case runs in its own process, so that the peak resident set (``ru_maxrss``) belongs to it alone. A case builds
a pressed lattice of N glass spheres (d = 1 mm) in a fully periodic box, every nearest neighbour overlapping by
1e-3 d, so every pair of neighbours is a contact with a history; damped linear springs with Cundall-Strack friction
(the state the chute carries: tangential spring, last overlap and force, 40 B a contact), or with ``--law
hysteretic`` Walton-Braun springs, whose contacts keep their unloading line too (56 B). It measures the peak RSS
before the Simulation exists (numpy, the input arrays) and after a few steps (the first neighbour build, contact
histories created, then carried through one more rebuild), and prints the difference per particle:

    simple cubic: 6 contacts a sphere (a random dense packing has about the same)
    fcc:          12 contacts a sphere (the most a monodisperse packing can have)

Usage: python bench/memory_per_particle.py [--particles N] [--threads T] [--law dashpot|hysteretic]. Not run in CI
(about 1 GB, a minute).
"""
from __future__ import annotations

import argparse
import json
import math
import resource
import subprocess
import sys

BUDGET = 1024  # bytes per particle (issue "DEM engine": under 1 KiB a particle at 10^6 particles)


def lattice(kind: str, particles: int, diameter: float):
    """Positions (m) of a pressed lattice with about ``particles`` sites, its box edge (m) and contacts per site."""
    import numpy as np

    spacing = diameter * (1.0 - 1e-3)  # nearest-neighbour distance: overlap 1e-3 d
    if kind == "sc":
        n = max(2, round(particles ** (1 / 3)))
        g = np.arange(n) * spacing
        x = np.stack(np.meshgrid(g, g, g, indexing="ij"), axis=-1).reshape(-1, 3)
        return x + 0.5 * spacing, n * spacing, 6
    if kind == "fcc":
        a = spacing * math.sqrt(2.0)  # cubic cell edge
        n = max(2, round((particles / 4) ** (1 / 3)))
        basis = np.array([[0, 0, 0], [0.5, 0.5, 0], [0.5, 0, 0.5], [0, 0.5, 0.5]])
        g = np.arange(n)
        cells = np.stack(np.meshgrid(g, g, g, indexing="ij"), axis=-1).reshape(-1, 1, 3)
        x = ((cells + basis[None]) * a).reshape(-1, 3)
        return x + 0.25 * a, n * a, 12
    raise ValueError(f"invalid lattice = {kind!r}: must be 'sc' or 'fcc'")


def peak_rss_bytes() -> int:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024  # Linux reports KiB


def one_case(kind: str, particles: int, threads: int, law: str) -> dict:
    import numpy as np

    import softsphere as ss

    d = 1e-3
    x, edge, z = lattice(kind, particles, d)
    n = len(x)
    glass = ss.Material.builtin("glass")
    mass = glass.density * math.pi / 6 * d**3
    radii = np.full(n, d / 2)
    model = (ss.models.LinearDashpot.from_restitution(1e5, 0.9, mass / 2) if law == "dashpot"
             else ss.models.HystereticLinearSpring(k_load=1e5, k_unload=1e5 / 0.81))
    before = peak_rss_bytes()
    sim = ss.Simulation(dimension=3, box=((0, 0, 0), (edge,) * 3), periodic=(True, True, True),
                        model=model, gravity=(0, 0, 0), threads=threads)
    sim.set_tangential(stiffness=2 / 7 * 1e5, friction=0.5)
    sim.add_particles(x, radii, glass, allow_overlap=True)
    del x, radii
    sim.run(steps=5, progress=False)
    # a rebuild that carries every history over (old and new lists side by side, the histories moved in place);
    # setting the skin invalidates the neighbour list, as a long enough run would
    builds = sim._engine.rebuilds
    sim._engine.skin = sim._engine.skin
    sim.run(steps=2, progress=False)
    assert sim._engine.rebuilds == builds + 1, "no rebuild with carried histories"
    observed = sim.observe()
    after = peak_rss_bytes()
    return {"lattice": kind, "particles": n, "contacts_per_particle": observed["coordination"],
            "expected_contacts_per_particle": z,
            "bytes_per_particle": (after - before) / n, "peak_rss_bytes": after}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--particles", type=int, default=1_000_000)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--law", choices=["dashpot", "hysteretic"], default="dashpot",
                    help="damped linear spring (no normal history) or Walton-Braun spring (its history kept)")
    ap.add_argument("--case", choices=["sc", "fcc"], help=argparse.SUPPRESS)  # one case, in this process
    args = ap.parse_args(argv)
    if args.case:
        print(json.dumps(one_case(args.case, args.particles, args.threads, args.law)))
        return 0
    worst = 0.0
    for kind in ("sc", "fcc"):
        out = subprocess.run([sys.executable, __file__, "--case", kind, "--particles", str(args.particles),
                              "--threads", str(args.threads), "--law", args.law], capture_output=True, text=True)
        if out.returncode != 0:
            print(out.stderr, file=sys.stderr)
            return 1
        r = json.loads(out.stdout.strip().splitlines()[-1])
        worst = max(worst, r["bytes_per_particle"])
        print(f"{kind:>3}: {r['particles']} spheres, {r['contacts_per_particle']:.2f} contacts a sphere "
              f"(lattice: {r['expected_contacts_per_particle']}): {r['bytes_per_particle']:.0f} B/particle "
              f"({r['bytes_per_particle'] / BUDGET:.2f} of {BUDGET} B)")
    return 0 if worst < BUDGET else 1


if __name__ == "__main__":
    sys.exit(main())
