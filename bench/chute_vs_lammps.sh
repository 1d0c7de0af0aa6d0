#!/usr/bin/env bash
# Benchmark: softsphere against LAMMPS on LAMMPS' own granular chute-flow benchmark (bench/in.chute + data.chute:
# 32,000 unit spheres, 912 of them a frozen rough base, gran/hooke/history, gravity tilted 26 degrees, dt = 1e-4).
#
# Not run in CI: it pip-installs the LAMMPS and MPICH wheels (about 100 MB) into a scratch virtual environment.
#
#     bench/chute_vs_lammps.sh
#
# What it does, all in one run so that both codes are timed on the same (noisy) machine state:
#   1. creates or reuses a scratch venv ($SOFTSPHERE_LAMMPS_VENV, default /tmp/softsphere-lammps-venv) and
#      pip-installs `lammps mpich` there when its lmp or mpirun is missing;
#   2. copies the wheel's share/lammps/bench/in.chute and data.chute into a scratch run directory, and makes
#      two inputs from in.chute: `run 100` becomes `run $STEPS` preceded by computes of the kinetic energy and the
#      mean velocity of the non-frozen (type 1, group `active`) atoms; the 2-rank input also gets `processors * * 1`
#      (before read_data) so that the box is only split in x and y;
#   3. runs LAMMPS on 1 rank, softsphere on 1 thread, LAMMPS on 2 ranks (mpirun from the mpich wheel), softsphere
#      on 2 threads, that round $CHUTE_REPEATS times (default 3), and takes each code's fastest run of each (single
#      runs on a shared host are off by up to 15 %, more often for one code than the other); softsphere is `$REPO/.venv/bin/softsphere run examples/chute.toml --data <data.chute>
#      --steps $STEPS --threads N --json`, which prints one JSON object (atoms, steps, wall_seconds,
#      atom_steps_per_second, kinetic_energy_per_atom, mean_velocity);
#   4. prints the kinetic energy per non-frozen atom (translational, 1/2 m v^2 with m = density * pi d^3 / 6, the
#      data file's reduced units) and the mean velocity of both codes with their relative differences, a timing
#      table, and as its last two lines
#          1 core: softsphere A, LAMMPS B Matom-steps/s, ratio R
#          2 cores: softsphere A, LAMMPS B Matom-steps/s, ratio R
#      LAMMPS' rate is atoms * steps / loop time (all 32,000 atoms, frozen ones included, as LAMMPS counts them).
#
# Environment overrides:
#   SOFTSPHERE_LAMMPS_VENV  scratch venv for the LAMMPS and MPICH wheels (default /tmp/softsphere-lammps-venv)
#   SOFTSPHERE_BIN          softsphere executable (default $REPO/.venv/bin/softsphere)
#   CHUTE_RUN_DIR           scratch run directory, kept afterwards (default: a new mktemp -d under /tmp)
#   CHUTE_STEPS             steps per run (default 1000)
#   CHUTE_REPEATS           rounds of the four runs (default 3); every run's rate is printed, the fastest compared
#
# Exit status: 0 when all four runs gave numbers, 1 otherwise (the summary lines are printed either way).
set -u -o pipefail

REPO=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
VENV=${SOFTSPHERE_LAMMPS_VENV:-/tmp/softsphere-lammps-venv}
SOFTSPHERE=${SOFTSPHERE_BIN:-$REPO/.venv/bin/softsphere}
STEPS=${CHUTE_STEPS:-1000}
REPEATS=${CHUTE_REPEATS:-3}
RUN_DIR=${CHUTE_RUN_DIR:-$(mktemp -d /tmp/softsphere-chute.XXXXXX)}
mkdir -p "$RUN_DIR"
RUN_DIR=$(cd "$RUN_DIR" && pwd)

# ---------------------------------------------------------------------------------------------- 1. scratch venv
# shellcheck source=bench/lammps_venv.sh
source "$REPO/bench/lammps_venv.sh"

# ---------------------------------------------------------------------------------------------- 2. inputs
if (( lammps_ok )); then
    # Locate the package without importing it (importing lammps would load liblammps and need libmpi on the path).
    BENCH_DIR=$("$PY" -c 'import importlib.util, os; s = importlib.util.find_spec("lammps"); print(os.path.join(list(s.submodule_search_locations)[0], "share", "lammps", "bench"))' 2>/dev/null)
    if [[ -z "${BENCH_DIR:-}" || ! -f "$BENCH_DIR/in.chute" || ! -f "$BENCH_DIR/data.chute" ]]; then
        log "in.chute/data.chute not found in the lammps wheel (looked in '${BENCH_DIR:-?}')"
        lammps_ok=0
    fi
fi
if (( lammps_ok )); then
    cp "$BENCH_DIR/in.chute" "$BENCH_DIR/data.chute" "$RUN_DIR/"
    {
        sed '/^[[:space:]]*run[[:space:]]/d' "$RUN_DIR/in.chute"
        cat <<EOF

# --- added by softsphere's bench/chute_vs_lammps.sh: KE and mean velocity of the non-frozen atoms
compute         keA active ke
compute         vA active reduce ave vx vy vz
variable        nA equal count(active)
variable        keper equal c_keA/v_nA
thermo_style    custom step atoms ke c_1 vol c_keA v_keper c_vA[1] c_vA[2] c_vA[3]
thermo_modify   norm no format float %.10g
run             $STEPS
print           "RESULT active_atoms \$(v_nA) ke_per_active_atom \$(v_keper:%.12g) mean_v \$(c_vA[1]:%.12g) \$(c_vA[2]:%.12g) \$(c_vA[3]:%.12g)"
EOF
    } >"$RUN_DIR/in.chute.np1"
    sed '/^[[:space:]]*read_data/i processors      * * 1' "$RUN_DIR/in.chute.np1" >"$RUN_DIR/in.chute.np2"
    if ! grep -q '^processors' "$RUN_DIR/in.chute.np2"; then
        log "could not insert 'processors * * 1' into the 2-rank input"
        lammps_ok=0
    fi
fi

# ---------------------------------------------------------------------------------------------- 3. runs
run_lammps() {  # $1 = ranks, $2 = round
    local n=$1 name="lammps.np$1.r$2"
    local out="$RUN_DIR/$name.out"
    if (( ! lammps_ok )); then echo "LAMMPS was not installed" >"$RUN_DIR/$name.fail"; return; fi
    log "LAMMPS, $n rank(s), $STEPS steps (round $2) ..."
    local rc
    ( cd "$RUN_DIR" &&
      if (( n == 1 )); then "$VENV/bin/lmp" -in in.chute.np1 -log "log.np1.r$2.lammps";
      else "$VENV/bin/mpirun" -np "$n" "$VENV/bin/lmp" -in in.chute.np2 -log "log.np$n.r$2.lammps"; fi ) >"$out" 2>&1
    rc=$?
    if (( rc != 0 )); then
        { echo "lmp exited with status $rc; last lines of $out:"; tail -n 5 "$out"; } >"$RUN_DIR/$name.fail"
    fi
}

run_softsphere() {  # $1 = threads, $2 = round
    local n=$1 name="softsphere.t$1.r$2"
    local out="$RUN_DIR/$name.json" err="$RUN_DIR/$name.err"
    if [[ ! -x "$SOFTSPHERE" ]]; then
        echo "no softsphere executable at $SOFTSPHERE (run 'make build' first)" >"$RUN_DIR/$name.fail"; return
    fi
    if [[ ! -f "$REPO/examples/chute.toml" ]]; then
        echo "no $REPO/examples/chute.toml" >"$RUN_DIR/$name.fail"; return
    fi
    if [[ ! -f "$RUN_DIR/data.chute" ]]; then
        echo "no data.chute (the LAMMPS wheel was not installed)" >"$RUN_DIR/$name.fail"; return
    fi
    log "softsphere, $n thread(s), $STEPS steps (round $2) ..."
    local rc
    ( cd "$REPO" && "$SOFTSPHERE" run examples/chute.toml --data "$RUN_DIR/data.chute" --steps "$STEPS" \
        --threads "$n" --json ) >"$out" 2>"$err"
    rc=$?
    if (( rc != 0 )); then
        { echo "softsphere exited with status $rc; last lines of its stderr:"; tail -n 5 "$err"; } \
            >"$RUN_DIR/$name.fail"
    fi
}

rm -f "$RUN_DIR"/*.fail
# Another job on the machine skews both codes' rates (and their ratio less): say how busy it was.
LOAD_BEFORE=$(cut -d" " -f1-3 /proc/loadavg 2>/dev/null || echo "?")
export LOAD_BEFORE
# Interleaved, so that a slow phase of the machine hits both codes alike.
for (( round = 1; round <= REPEATS; round++ )); do
    run_lammps 1 "$round"
    run_softsphere 1 "$round"
    run_lammps 2 "$round"
    run_softsphere 2 "$round"
done

# ---------------------------------------------------------------------------------------------- 4. report
"$PY" - "$RUN_DIR" "$STEPS" "$REPO/bench" "$REPEATS" <<'PYEOF'
import math, os, re, sys

run_dir, steps, repeats = sys.argv[1], int(sys.argv[2]), int(sys.argv[4])
sys.path.insert(0, sys.argv[3])
from bench_report import failure, lammps_loop, print_ratios, print_timing, softsphere_json


def lammps(n, r):
    name = f"lammps.np{n}.r{r}"
    why = failure(run_dir, name)
    if why:
        return None, why
    text = open(os.path.join(run_dir, name + ".out")).read()
    loop = lammps_loop(text)
    res = re.search(r"RESULT active_atoms (\S+) ke_per_active_atom (\S+) mean_v (\S+) (\S+) (\S+)", text)
    if not loop or not res:
        return None, f"no 'Loop time' or RESULT line in {name}.out"
    return {**loop, "active_atoms": int(float(res[1])), "kinetic_energy_per_atom": float(res[2]),
            "mean_velocity": [float(res[3]), float(res[4]), float(res[5])]}, None


def softsphere(n, r):
    data, why = softsphere_json(run_dir, f"softsphere.t{n}.r{r}")
    if why:
        return None, why
    try:
        out = {
            "atoms": int(data["atoms"]), "steps": int(data["steps"]),
            "wall_seconds": float(data["wall_seconds"]),
            "atom_steps_per_second": float(data["atom_steps_per_second"]),
            "kinetic_energy_per_atom": float(data["kinetic_energy_per_atom"]),
            "mean_velocity": [float(v) for v in data["mean_velocity"]],
        }
    except (KeyError, TypeError, ValueError) as e:
        return None, f"softsphere's JSON lacks or mistypes a field ({e!r})"
    if len(out["mean_velocity"]) != 3:
        return None, "softsphere's mean_velocity is not 3 numbers"
    return out, None


# Every round's result; each code's fastest run of each kind is the one compared (and whose state is shown).
rounds = {}
for r in range(1, repeats + 1):
    for n in (1, 2):
        rounds.setdefault(("lammps", n), []).append(lammps(n, r))
        rounds.setdefault(("softsphere", n), []).append(softsphere(n, r))
runs = {}
for key, results in rounds.items():
    good = [res for res, _ in results if res is not None]
    runs[key] = (max(good, key=lambda res: res["atom_steps_per_second"]), None) if good else results[0]

for (code, n), (res, why) in runs.items():
    if why:
        unit = "rank" if code == "lammps" else "thread"
        print(f"{code} on {n} {unit}{'s' if n > 1 else ''} failed: {why}")
    elif res["steps"] != steps:
        print(f"warning: {code} on {n} ran {res['steps']} steps, not {steps}")


def fmt(x, spec="{:.6g}"):
    return "n/a" if x is None else spec.format(x)


def rel(a, b):
    if a is None or b is None:
        return None
    return abs(a - b) / abs(b) if b != 0 else (0.0 if a == b else math.inf)


def value(key, res, i=None):
    if res is None:
        return None
    v = res[key]
    return v if i is None else v[i]


L1, L2 = runs[("lammps", 1)][0], runs[("lammps", 2)][0]
S1, S2 = runs[("softsphere", 1)][0], runs[("softsphere", 2)][0]
active = (L1 or L2 or {}).get("active_atoms")

print()
print(f"State after {steps} steps (non-frozen atoms{'' if active is None else f', {active} of them'}; "
      "KE = translational 1/2 m v^2 per atom, reduced units)")
head = ("quantity", "LAMMPS np1", "LAMMPS np2", "softsphere t1", "softsphere t2", "rel diff 1", "rel diff 2")
print("{:<14} {:>15} {:>15} {:>15} {:>15} {:>11} {:>11}".format(*head))
rows = [("KE per atom", "kinetic_energy_per_atom", None)] + [
    (f"mean v{c}", "mean_velocity", i) for i, c in enumerate("xyz")]
for label, key, i in rows:
    l1, l2, s1, s2 = (value(key, r, i) for r in (L1, L2, S1, S2))
    print("{:<14} {:>15} {:>15} {:>15} {:>15} {:>11} {:>11}".format(
        label, fmt(l1, "{:.8g}"), fmt(l2, "{:.8g}"), fmt(s1, "{:.8g}"), fmt(s2, "{:.8g}"),
        fmt(rel(s1, l1), "{:.2e}"), fmt(rel(s2, l2), "{:.2e}")))


def speed_norm(r):
    return None if r is None else math.sqrt(sum(v * v for v in r["mean_velocity"]))


# vy and vz are near zero, so their component-wise relative difference says little: also relative to |v|.
for n, (s, l) in ((1, (S1, L1)), (2, (S2, L2))):
    if s is not None and l is not None:
        dv = math.sqrt(sum((a - b) ** 2 for a, b in zip(s["mean_velocity"], l["mean_velocity"])))
        print(f"|v_softsphere - v_LAMMPS| / |v_LAMMPS| on {n}: {dv / speed_norm(l):.2e}")
        if s["atoms"] != l["atoms"]:
            print(f"warning: softsphere counts {s['atoms']} atoms, LAMMPS {l['atoms']}")

print()
print_timing([(f"LAMMPS {n} rank{'s' if n > 1 else ''} r{r + 1}" if code == "lammps"
               else f"softsphere {n} thread{'s' if n > 1 else ''} r{r + 1}", res)
              for (code, n), results in rounds.items() for r, (res, _) in enumerate(results)], steps, run_dir)
print(f"Compared below: each code's fastest of its {repeats} run(s) of each kind.")
ok = all(res is not None for res, _ in runs.values())
print_ratios([(n, runs[("softsphere", n)][0], runs[("lammps", n)][0]) for n in (1, 2)])
sys.exit(0 if ok else 1)
PYEOF
