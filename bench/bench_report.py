"""Reading and summarising the runs of the LAMMPS benchmarks (chute_vs_lammps.sh, hertz_packing_vs_lammps.sh).

Each script runs LAMMPS and softsphere into a run directory (NAME.out / NAME.json, NAME.fail when a run failed) and
then, in its own report, uses these helpers: the parts both reports have, read the same way.
"""
import json
import os
import re


def failure(run_dir, name):
    """Why run NAME failed (the text of NAME.fail), or None."""
    path = os.path.join(run_dir, name + ".fail")
    if os.path.exists(path):
        with open(path) as f:
            return f.read().strip() or "failed"
    return None


def lammps_loop(text):
    """LAMMPS' 'Loop time' line of a log: atoms, steps, wall_seconds, ranks, atom_steps_per_second (LAMMPS' count:
    all atoms, frozen ones included), or None when the line is missing."""
    loop = re.search(r"Loop time of (\S+) on (\d+) procs for (\d+) steps with (\d+) atoms", text)
    if not loop:
        return None
    seconds, procs, steps, atoms = float(loop[1]), int(loop[2]), int(loop[3]), int(loop[4])
    return {"atoms": atoms, "steps": steps, "wall_seconds": seconds, "ranks": procs,
            "atom_steps_per_second": atoms * steps / seconds if seconds > 0 else float("inf")}


def softsphere_json(run_dir, name):
    """(object, None) from `softsphere run --json`'s stdout in NAME.json, or (None, why)."""
    why = failure(run_dir, name)
    if why:
        return None, why
    text = open(os.path.join(run_dir, name + ".json")).read().strip()
    # The whole of stdout is one JSON object; should anything else have got there, the last object line counts.
    for candidate in [text] + [line for line in reversed(text.splitlines()) if line.strip().startswith("{")]:
        try:
            data = json.loads(candidate)
        except ValueError:
            continue
        if isinstance(data, dict):
            return data, None
    return None, f"stdout of softsphere is not one JSON object: {text[:200]!r}"


def print_timing(rows, steps, run_dir, what="the runs"):
    """The timing table; rows are (label, result or None) with atoms, steps, wall_seconds, atom_steps_per_second."""
    print(f"Timing ({steps} steps; load average before {what}: {os.environ.get('LOAD_BEFORE', '?')}, "
          f"on {os.cpu_count()} CPUs)")
    print("{:<26} {:>8} {:>7} {:>10} {:>18}".format("run", "atoms", "steps", "seconds", "Matom-steps/s"))
    for label, res in rows:
        if res is None:
            print(f"{label:<26} {'failed':>8}")
        else:
            print("{:<26} {:>8} {:>7} {:>10.3f} {:>18.3f}".format(
                label, res["atoms"], res["steps"], res["wall_seconds"], res["atom_steps_per_second"] / 1e6))
    print(f"(run directory with inputs, logs and outputs: {run_dir})")
    print()


def print_ratios(pairs):
    """The benchmark's last two lines, `N core(s): softsphere A, LAMMPS B Matom-steps/s, ratio R`; pairs are
    (cores, softsphere result, LAMMPS result), a failed run None."""
    for n, s, l in pairs:
        a = "failed" if s is None else f"{s['atom_steps_per_second'] / 1e6:.2f}"
        b = "failed" if l is None else f"{l['atom_steps_per_second'] / 1e6:.2f}"
        r = "n/a" if s is None or l is None else f"{s['atom_steps_per_second'] / l['atom_steps_per_second']:.2f}"
        print(f"{n} {'core' if n == 1 else 'cores'}: softsphere {a}, LAMMPS {b} Matom-steps/s, ratio {r}")
