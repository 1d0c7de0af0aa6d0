# Sourced by the LAMMPS benchmarks (chute_vs_lammps.sh, hertz_packing_vs_lammps.sh): the scratch virtual
# environment with the `lammps` and `mpich` PyPI wheels, installed the first time (about 100 MB; not in CI).
#
# Needs VENV (the scratch venv) and RUN_DIR (where pip.log goes); sets OMP_NUM_THREADS=1 (one thread per MPI rank:
# the wheel is built with OpenMP; no BLAS pools either), log(), lammps_ok (1 when lmp and mpirun are there) and PY
# (the venv's Python, else python3).

export OMP_NUM_THREADS=1

log() { printf '%s\n' "$*" >&2; }

lammps_ok=1
if [[ ! -x "$VENV/bin/lmp" || ! -x "$VENV/bin/mpirun" || ! -x "$VENV/bin/python" ]]; then
    log "installing lammps and mpich into $VENV (about 100 MB, once)"
    if ! { [[ -x "$VENV/bin/python" ]] || python3 -m venv "$VENV"; } ||
       ! "$VENV/bin/python" -m pip install --quiet --disable-pip-version-check lammps mpich >"$RUN_DIR/pip.log" 2>&1; then
        log "could not install lammps/mpich into $VENV; see $RUN_DIR/pip.log:"
        tail -n 5 "$RUN_DIR/pip.log" >&2 2>/dev/null
        lammps_ok=0
    fi
fi
PY=python3
[[ -x "$VENV/bin/python" ]] && PY="$VENV/bin/python"
