#!/usr/bin/env bash
# The real ParaView, headless: runs a 3D steady deck (serially; split over 2 MPI ranks,
# each writing its piece of the .pvti) and a 2D transient (on 2 ranks, in pieces), then pvbatch
# (under xvfb-run) checks the arrays, components, times and tr(P) = u that ParaView
# sees and that the rendered picture is not blank; the 2D run once more with --field and
# --time, which must pick the level nearest the time asked. Usage: check_paraview.sh ORDINATE ROOT
set -u
exe=$1 root=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
status=0
render() {  # run-dir [render.py options]: retry, as Xvfb on a loaded machine sometimes fails
  # to start or drops the connection (rc 134 "bad X server connection", GLX errors); a real
  # failure of the checks fails every attempt. Leaves pvbatch's output in $rendered.
  local dir=$1 out rc
  shift
  for attempt in 1 2 3; do
    out=$(xvfb-run -a -s "-screen 0 1280x1024x24" pvbatch "$root/scripts/paraview/render.py" "$dir" --out "$dir/picture.png" --check "$@" 2>&1)
    rc=$?
    if [ $rc -ne 0 ] && [ $attempt -lt 3 ]; then
      echo "attempt $attempt failed (rc $rc), retrying: $(echo "$out" | tail -2)"
      continue
    fi
    break
  done
  echo "$out" | tail -5
  rendered=$out
  [ $rc -eq 0 ] || { echo "FAIL render $dir $* (rc $rc)"; status=1; }
}
"$exe" run "$root/examples/benchmarks/kobayashi1_ii.toml" --set 'grid.cells=[20, 20, 20]' --set angles.n_mu=8 \
  --set angles.n_phi=16 --out "$work/kobayashi" --quiet || status=1
render "$work/kobayashi"
mpi=(mpirun --oversubscribe --bind-to none); [ "$(id -u)" -eq 0 ] && mpi+=(--allow-run-as-root)
"${mpi[@]}" -np 2 "$exe" run "$root/examples/benchmarks/kobayashi1_ii.toml" --set 'grid.cells=[20, 20, 20]' \
  --set angles.n_mu=8 --set angles.n_phi=16 --set solver.first_collision='"off"' --set output.pieces='"per_rank"' \
  --threads 1 --out "$work/ranks" --quiet || status=1
ls "$work/ranks"/kobayashi1_ii_0000_p0001.vti >/dev/null || { echo "FAIL: no pieces written"; status=1; }
render "$work/ranks"
"${mpi[@]}" -np 2 "$exe" run "$root/examples/benchmarks/line_source.toml" --set 'grid.cells=[48, 48]' --set angles.n_phi=16 \
  --set time.step=0.05 --set time.output_every=10 --set output.pieces='"per_rank"' --threads 1 --out "$work/line" \
  --quiet || status=1
grep -c "<DataSet" "$work/line/line_source.pvd" | grep -q '^3$' || { echo "FAIL: expected 3 time levels"; status=1; }
render "$work/line"
render "$work/line" --field incident_radiation --time 0.6
echo "$rendered" | grep -q "at t = 0.5, field incident_radiation," || { echo "FAIL: --time 0.6 did not pick t = 0.5"; status=1; }
exit $status
