#!/usr/bin/env bash
# Benchmark: softsphere against LAMMPS on a 3D Hertz dense packing: 20,000 glass beads (d = 1 mm) on an FCC lattice
# pressed to an overlap of 1e-3 d in a fully periodic box, vibrating (jittered positions, random velocities and
# spins), Tsuji-damped Hertz normal force, Cundall-Strack friction; LAMMPS `pair_style granular` with
# `hertz/material E e nu damping tsuji tangential linear_history kt 0.0 mu` against bench/hertz_packing.toml.
#
# Not run in CI: it pip-installs the LAMMPS and MPICH wheels (about 100 MB) into a scratch virtual environment.
#
#     bench/hertz_packing_vs_lammps.sh
#
# What it does, all in one run so that both codes are timed on the same (noisy) machine state:
#   1. creates or reuses a scratch venv ($SOFTSPHERE_LAMMPS_VENV, default /tmp/softsphere-lammps-venv) and
#      pip-installs `lammps mpich` there when its lmp or mpirun is missing;
#   2. bench/make_hertz_packing.py (run with softsphere's Python, which has numpy) checks that
#      bench/hertz_packing.toml holds its law (`--check`), writes the data files into a scratch run directory (the
#      packing, the same packing at rest, two two-sphere impacts) and the parameters (params.json), from which the
#      LAMMPS input in.hertz_packing is written: units si, atom_style sphere, boundary p p p, comm_modify vel yes,
#      pair_style granular with the pair_coeff above, neighbor SKIN bin, neigh_modify every 1 delay 0, timestep DT,
#      fix nve/sphere, and the translational (compute ke) and rotational (compute erotate/sphere) kinetic energies;
#   3. law checks on 1 rank / 1 thread, each a short run of both codes from the same data file: a head-on impact
#      (restitution), an oblique impact (friction, spin; the only contacts that open and close), the packing at rest
#      ($HERTZ_CHECK_STEPS steps: the laws alone) and the moving packing (the same steps: also the first force
#      evaluation, see below);
#   4. the timed runs, interleaved: LAMMPS on 1 rank, softsphere on 1 thread, LAMMPS on 2 ranks (mpirun from the
#      mpich wheel), softsphere on 2 threads, $HERTZ_STEPS steps of the moving packing each, that round
#      $HERTZ_REPEATS times (default 3), each code's fastest run of each kind compared; softsphere is
#      `$REPO/.venv/bin/softsphere run bench/hertz_packing.toml --data FILE --steps N --threads T --json`;
#   5. prints the checks and the state after the timed runs (kinetic energies per atom, relative differences), a
#      timing table, and as its last two lines
#          1 core: softsphere A, LAMMPS B Matom-steps/s, ratio R
#          2 cores: softsphere A, LAMMPS B Matom-steps/s, ratio R
#      (R = softsphere / LAMMPS; LAMMPS' rate is atoms * steps / loop time, softsphere's its atom_steps_per_second,
#      both the stepping alone).
#
# What to expect (LAMMPS 22 Jul 2025 against softsphere of this commit): the head-on restitution agrees to rounding
# (1e-15) and is 0.929, not the nominal 0.9 (LAMMPS' tsuji alpha is a polynomial fit, see make_hertz_packing.py);
# the oblique impact agrees to ~1e-5 and the packing at rest to ~1e-5 in the translational and ~1e-3 in the
# rotational energy: LAMMPS' torque lever arm is R - delta/2, softsphere's R (the only difference of the laws; with
# mu = 0 both agree to rounding). The moving packing agrees to ~1e-5 after 20 steps and ~1e-3 after the 500 timed
# steps. (Until softsphere's first force evaluation stopped stretching the tangential springs by dt v_t(0) -- LAMMPS'
# setup leaves them at zero, pair_granular.cpp: history_update = 0 while update->setupflag -- the moving packing
# differed by 5 %; an independent numpy implementation of both variants reproduced each code's energies after 1 and
# 20 steps to 12 digits.)
#
# Environment overrides:
#   SOFTSPHERE_LAMMPS_VENV  scratch venv for the LAMMPS and MPICH wheels (default /tmp/softsphere-lammps-venv)
#   SOFTSPHERE_BIN          softsphere executable (default $REPO/.venv/bin/softsphere)
#   SOFTSPHERE_PYTHON       Python with numpy for make_hertz_packing.py (default $REPO/.venv/bin/python)
#   HERTZ_RUN_DIR           scratch run directory, kept afterwards (default: a new mktemp -d under /tmp)
#   HERTZ_STEPS             steps of each timed run (default 500)
#   HERTZ_REPEATS           rounds of the four timed runs (default 3); every run printed, the fastest compared
#   HERTZ_CHECK_STEPS       steps of the packing checks (default 20)
#
# Exit status: 0 when every run gave numbers, 1 otherwise (the summary lines are printed either way).
set -u -o pipefail

REPO=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
VENV=${SOFTSPHERE_LAMMPS_VENV:-/tmp/softsphere-lammps-venv}
SOFTSPHERE=${SOFTSPHERE_BIN:-$REPO/.venv/bin/softsphere}
GENPY=${SOFTSPHERE_PYTHON:-$REPO/.venv/bin/python}
STEPS=${HERTZ_STEPS:-500}
REPEATS=${HERTZ_REPEATS:-3}
CHECK_STEPS=${HERTZ_CHECK_STEPS:-20}
RUN_DIR=${HERTZ_RUN_DIR:-$(mktemp -d /tmp/softsphere-hertz.XXXXXX)}
mkdir -p "$RUN_DIR"
RUN_DIR=$(cd "$RUN_DIR" && pwd)
SCENARIO="$REPO/bench/hertz_packing.toml"

# ---------------------------------------------------------------------------------------------- 1. scratch venv
# shellcheck source=bench/lammps_venv.sh
source "$REPO/bench/lammps_venv.sh"

# ---------------------------------------------------------------------------------------------- 2. inputs
rm -f "$RUN_DIR"/*.fail
inputs_ok=1
if [[ ! -x "$GENPY" ]]; then
    log "no Python at $GENPY for bench/make_hertz_packing.py (set SOFTSPHERE_PYTHON or run 'make build')"
    inputs_ok=0
elif ! "$GENPY" "$REPO/bench/make_hertz_packing.py" --check "$SCENARIO" 2>"$RUN_DIR/check_toml.err"; then
    log "bench/hertz_packing.toml does not hold the law of bench/make_hertz_packing.py:"
    cat "$RUN_DIR/check_toml.err" >&2
    inputs_ok=0
elif ! ( cd "$RUN_DIR" && "$GENPY" "$REPO/bench/make_hertz_packing.py" data.hertz_packing \
             --at-rest data.hertz_packing_at_rest --collisions data.collision --params >params.json ); then
    log "bench/make_hertz_packing.py failed to write the data files into $RUN_DIR"
    inputs_ok=0
fi
if (( inputs_ok )); then
    # E e nu kt mu skin dt, exactly as the toml's numbers (make_hertz_packing.py --check compared them)
    read -r P_E P_COR P_NU P_KT P_MU P_SKIN P_DT <<<"$("$GENPY" -c '
import json, sys
p = json.load(open(sys.argv[1]))
print(*(repr(float(p[k])) for k in ("youngs_modulus", "restitution", "poisson_ratio", "tangential_stiffness",
                                    "friction", "skin", "time_step")))' "$RUN_DIR/params.json")"
    cat >"$RUN_DIR/in.hertz_packing" <<EOF
# written by softsphere's bench/hertz_packing_vs_lammps.sh: the same physics as bench/hertz_packing.toml
# run as: lmp -in in.hertz_packing -var data FILE -var steps N
units           si
atom_style      sphere
boundary        p p p
comm_modify     vel yes

read_data       \${data}

# Hertz k = 4/3 E/(2(1-nu^2)) sqrt(R'), Tsuji damping from e, Cundall-Strack spring kt, no tangential damping, mu
pair_style      granular
pair_coeff      * * hertz/material $P_E $P_COR $P_NU damping tsuji tangential linear_history $P_KT 0.0 $P_MU

neighbor        $P_SKIN bin
neigh_modify    every 1 delay 0

timestep        $P_DT
fix             1 all nve/sphere

compute         rot all erotate/sphere
compute         ket all ke
thermo_style    custom step atoms c_ket c_rot
thermo_modify   norm no format float %.15g
thermo          \${steps}
run             \${steps}
print           "RESULT atoms \$(atoms) ke \$(c_ket:%.15g) erot \$(c_rot:%.15g)"
EOF
fi

# ---------------------------------------------------------------------------------------------- 3./4. runs
run_lammps() {  # $1 = name, $2 = ranks, $3 = data file, $4 = steps
    local name=$1 n=$2 data=$3 steps=$4 out="$RUN_DIR/lammps.$1.out"
    if (( ! lammps_ok )); then echo "LAMMPS was not installed" >"$RUN_DIR/lammps.$name.fail"; return; fi
    if (( ! inputs_ok )); then echo "no inputs (see above)" >"$RUN_DIR/lammps.$name.fail"; return; fi
    log "LAMMPS, $name: $n rank(s), $steps steps of $data ..."
    local rc
    ( cd "$RUN_DIR" &&
      if (( n == 1 )); then "$VENV/bin/lmp" -in in.hertz_packing -var data "$data" -var steps "$steps" \
                                -log "log.$name.lammps";
      else "$VENV/bin/mpirun" -np "$n" "$VENV/bin/lmp" -in in.hertz_packing -var data "$data" \
                                -var steps "$steps" -log "log.$name.lammps"; fi ) >"$out" 2>&1
    rc=$?
    if (( rc != 0 )); then
        { echo "lmp exited with status $rc; last lines of $out:"; tail -n 5 "$out"; } >"$RUN_DIR/lammps.$name.fail"
    fi
}

run_softsphere() {  # $1 = name, $2 = threads, $3 = data file, $4 = steps
    local name=$1 n=$2 data=$3 steps=$4 out="$RUN_DIR/softsphere.$1.json" err="$RUN_DIR/softsphere.$1.err"
    if [[ ! -x "$SOFTSPHERE" ]]; then
        echo "no softsphere executable at $SOFTSPHERE (run 'make build' first)" >"$RUN_DIR/softsphere.$name.fail"
        return
    fi
    if (( ! inputs_ok )); then echo "no inputs (see above)" >"$RUN_DIR/softsphere.$name.fail"; return; fi
    log "softsphere, $name: $n thread(s), $steps steps of $data ..."
    local rc
    ( cd "$REPO" && "$SOFTSPHERE" run "$SCENARIO" --data "$RUN_DIR/$data" --steps "$steps" --threads "$n" \
        --out "$RUN_DIR/softsphere-out.$name" --json ) >"$out" 2>"$err"
    rc=$?
    if (( rc != 0 )); then
        { echo "softsphere exited with status $rc; last lines of its stderr:"; tail -n 5 "$err"; } \
            >"$RUN_DIR/softsphere.$name.fail"
    fi
}

# contact duration at the characteristic speed is ~50 steps; 150 leave the impacts well separated
IMPACT_STEPS=150
for c in head_on oblique; do
    run_lammps "$c" 1 "data.collision.$c" "$IMPACT_STEPS"
    run_softsphere "$c" 1 "data.collision.$c" "$IMPACT_STEPS"
done
run_lammps at_rest 1 data.hertz_packing_at_rest "$CHECK_STEPS"
run_softsphere at_rest 1 data.hertz_packing_at_rest "$CHECK_STEPS"
run_lammps moving 1 data.hertz_packing "$CHECK_STEPS"
run_softsphere moving 1 data.hertz_packing "$CHECK_STEPS"

# The law's own restitution at the impact speed (continuous time), from softsphere's impact analyser.
if (( inputs_ok )) && [[ -x "$SOFTSPHERE" ]]; then
    read -r P_K P_ALPHA P_MEFF P_VC <<<"$("$GENPY" -c '
import json, sys
p = json.load(open(sys.argv[1]))
print(*(repr(float(p[k])) for k in ("stiffness", "alpha", "effective_mass", "characteristic_velocity")))' \
        "$RUN_DIR/params.json")"
    "$SOFTSPHERE" impact tsuji_hertz stiffness="$P_K" alpha="$P_ALPHA" end=overlap --mass "$P_MEFF" \
        --velocity "$P_VC" --json >"$RUN_DIR/impact.json" 2>"$RUN_DIR/impact.err" || rm -f "$RUN_DIR/impact.json"
fi

# Another job on the machine skews both codes' rates (and their ratio less): say how busy it was.
LOAD_BEFORE=$(cut -d" " -f1-3 /proc/loadavg 2>/dev/null || echo "?")
export LOAD_BEFORE
# Interleaved, so that a slow phase of the machine hits both codes alike.
for (( round = 1; round <= REPEATS; round++ )); do
    run_lammps "np1.r$round" 1 data.hertz_packing "$STEPS"
    run_softsphere "t1.r$round" 1 data.hertz_packing "$STEPS"
    run_lammps "np2.r$round" 2 data.hertz_packing "$STEPS"
    run_softsphere "t2.r$round" 2 data.hertz_packing "$STEPS"
done

# ---------------------------------------------------------------------------------------------- 5. report
"$PY" - "$RUN_DIR" "$STEPS" "$CHECK_STEPS" "$IMPACT_STEPS" "$REPO/bench" "$REPEATS" <<'PYEOF'
import json, math, os, re, sys

run_dir, steps, check_steps, impact_steps = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), int(sys.argv[4])
sys.path.insert(0, sys.argv[5])
from bench_report import failure, lammps_loop, print_ratios, print_timing, softsphere_json


def lammps(name):
    why = failure(run_dir, f"lammps.{name}")
    if why:
        return None, why
    text = open(os.path.join(run_dir, f"lammps.{name}.out")).read()
    loop = lammps_loop(text)
    res = re.search(r"RESULT atoms (\S+) ke (\S+) erot (\S+)", text)
    if not loop or not res:
        return None, f"no 'Loop time' or RESULT line in lammps.{name}.out"
    return {**loop, "ke": float(res[2]), "erot": float(res[3])}, None


def softsphere(name):
    data, why = softsphere_json(run_dir, f"softsphere.{name}")
    if why:
        return None, why
    try:
        return {"atoms": int(data["atoms"]), "steps": int(data["steps"]),
                "wall_seconds": float(data["wall_seconds"]),
                "atom_steps_per_second": float(data["atom_steps_per_second"]),
                "ke": float(data["energy"]["kinetic"]), "erot": float(data["energy"]["rotational"]),
                "dissipated_tangential": float(data["energy"].get("dissipated_tangential", math.nan))}, None
    except (KeyError, TypeError, ValueError) as e:
        return None, f"softsphere's JSON lacks or mistypes a field ({e!r})"


def rel(a, b):
    if a is None or b is None:
        return None
    return (a - b) / abs(b) if b != 0 else (0.0 if a == b else math.inf)


def fmt(x, spec="{:.10g}"):
    return "n/a" if x is None else spec.format(x)


params = {}
try:
    params = json.load(open(os.path.join(run_dir, "params.json")))
except (OSError, ValueError):
    pass
law_e = None
try:
    law_e = float(json.load(open(os.path.join(run_dir, "impact.json")))["restitution"])
except (OSError, ValueError, KeyError, TypeError):
    pass

ok = True
problems = []
runs = {}
for name in ("head_on", "oblique", "at_rest", "moving"):
    runs[("lammps", name)] = lammps(name)
    runs[("softsphere", name)] = softsphere(name)
# The timed runs: every round kept for the table; each code's fastest of each kind is the one compared.
repeats = int(sys.argv[6])
rounds = {}
for code, names, read in (("lammps", ("np1", "np2"), lammps), ("softsphere", ("t1", "t2"), softsphere)):
    for name in names:
        rounds[(code, name)] = [read(f"{name}.r{r}") for r in range(1, repeats + 1)]
        good = [res for res, _ in rounds[(code, name)] if res is not None]
        runs[(code, name)] = (max(good, key=lambda res: res["atom_steps_per_second"]), None) if good else rounds[(code, name)][0]
for (code, name), (res, why) in runs.items():
    if why:
        ok = False
        problems.append(f"{code} run '{name}' failed: {why}")
for line in problems:
    print(line)

get = lambda code, name: runs[(code, name)][0]

# ---- law checks
print()
print(f"Law checks, 1 LAMMPS rank against 1 softsphere thread (relative difference = softsphere / LAMMPS - 1)")
print("{:<34} {:>6} {:<8} {:>20} {:>20} {:>11}".format("check", "steps", "quantity", "LAMMPS", "softsphere",
                                                       "rel diff"))
m = params.get("mass")
v_c = params.get("characteristic_velocity")
ke0 = None if m is None or v_c is None else 2 * 0.5 * m * (0.5 * v_c) ** 2
L, S = get("lammps", "head_on"), get("softsphere", "head_on")
e_l = None if L is None or ke0 is None else math.sqrt(L["ke"] / ke0)
e_s = None if S is None or ke0 is None else math.sqrt(S["ke"] / ke0)
print("{:<34} {:>6} {:<8} {:>20} {:>20} {:>11}".format(
    "head-on impact", impact_steps, "e", fmt(e_l), fmt(e_s), fmt(rel(e_s, e_l), "{:+.2e}")))
rows = [("oblique impact b/d = 0.3", "oblique", impact_steps),
        ("packing at rest (laws alone)", "at_rest", check_steps),
        ("packing moving (+ first evaluation)", "moving", check_steps)]
for label, name, n in rows:
    L, S = get("lammps", name), get("softsphere", name)
    for i, (q, key) in enumerate((("KE", "ke"), ("KE_rot", "erot"))):
        l = None if L is None else L[key]
        s = None if S is None else S[key]
        print("{:<34} {:>6} {:<8} {:>20} {:>20} {:>11}".format(
            label if i == 0 else "", n if i == 0 else "", q, fmt(l, "{:.12e}"), fmt(s, "{:.12e}"),
            fmt(rel(s, l), "{:+.2e}")))
if law_e is not None:
    print(f"(restitution of the law itself at {v_c:.4g} m/s, softsphere impact, continuous time: {law_e:.6f}; "
          f"nominal e of hertz/material: {params.get('restitution')}; alpha = {params.get('alpha'):.6g}, "
          f"Tsuji's closed form for e = {params.get('restitution')} would be "
          f"{params.get('alpha_tsuji_closed_form'):.6g})")
print("KE = translational sum 1/2 m v^2, KE_rot = sum 1/2 I w^2 (I = 2/5 m R^2), J, all atoms. Expected with LAMMPS "
      "22 Jul 2025: head-on to rounding; oblique and at rest |KE| ~1e-5, KE_rot ~1e-3 (torque lever arm: LAMMPS "
      "R - delta/2, softsphere R); moving likewise ~1e-5 (KE) / ~1e-3 (KE_rot).")

# ---- the timed runs
L1, L2 = get("lammps", "np1"), get("lammps", "np2")
S1, S2 = get("softsphere", "t1"), get("softsphere", "t2")
atoms = (L1 or L2 or S1 or S2 or {}).get("atoms")
print()
print(f"State after {steps} steps of the moving packing ({atoms} atoms; energies per atom, J)")
head = ("quantity", "LAMMPS np1", "LAMMPS np2", "softsphere t1", "softsphere t2", "rel diff 1", "rel diff 2")
print("{:<14} {:>19} {:>19} {:>19} {:>19} {:>11} {:>11}".format(*head))
for label, key in (("KE", "ke"), ("KE_rot", "erot")):
    vals = [None if r is None else r[key] / r["atoms"] for r in (L1, L2, S1, S2)]
    print("{:<14} {:>19} {:>19} {:>19} {:>19} {:>11} {:>11}".format(
        label, *(fmt(v, "{:.12e}") for v in vals), fmt(rel(vals[2], vals[0]), "{:+.2e}"),
        fmt(rel(vals[3], vals[1]), "{:+.2e}")))
for r, n in ((S1, 1), (S2, 2)):
    if r is not None and L1 is not None and r["atoms"] != L1["atoms"]:
        print(f"warning: softsphere on {n} counts {r['atoms']} atoms, LAMMPS {L1['atoms']}")
for (code, name), (res, _) in runs.items():
    if res is not None and name in ("np1", "np2", "t1", "t2") and res["steps"] != steps:
        print(f"warning: {code} '{name}' ran {res['steps']} steps, not {steps}")

print()
labels = {("lammps", "np1"): "LAMMPS 1 rank", ("softsphere", "t1"): "softsphere 1 thread",
          ("lammps", "np2"): "LAMMPS 2 ranks", ("softsphere", "t2"): "softsphere 2 threads"}
print_timing([(f"{labels[key]} r{r + 1}", res) for key in labels for r, (res, _) in enumerate(rounds[key])],
             steps, run_dir, "the timed runs")
print(f"Compared below: each code's fastest of its {repeats} run(s) of each kind.")
print_ratios([(1, S1, L1), (2, S2, L2)])
sys.exit(0 if ok else 1)
PYEOF
