#!/usr/bin/env bash
# ordinate run on bad decks: non-zero exit, file and line in the message, nothing written.
# Usage: cli_errors.sh ORDINATE DECK_DIR
set -u
exe=$1 decks=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
status=0
expect() {  # deck expected-substring
  local deck=$decks/$1 want=$2 out rc
  out=$(cd "$work" && "$exe" run "$deck" --out "$work/out_$1" 2>&1); rc=$?
  if [ $rc -eq 0 ]; then echo "FAIL $1: exit 0"; status=1; fi
  if [[ "$out" != *"$want"* ]]; then echo "FAIL $1: message lacks '$want': $out"; status=1; fi
  if [ -e "$work/out_$1" ] || [ -e "$work/runs" ]; then echo "FAIL $1: output written"; status=1; fi
  echo "ok $1 (exit $rc): $out"
}
expect unknown_key.toml "unknown_key.toml:8: key 'solver.tolerence': unknown key; did you mean 'solver.tolerance'?"
expect type_error.toml "type_error.toml:8: key 'angles.n_mu': expected an integer, got string"
expect bad_expression.toml "bad_expression.toml:8: key 'region.sigma_a': bad expression"
expect negative_sigma.toml "negative_sigma.toml:8 (region 1, sigma_a): value"
expect petsc_options.toml "petsc_options.toml:8: key 'solver.petsc_options': must be PETSc options, each starting with '-'"
expect first_collision_1d.toml "first_collision_1d.toml:9: key 'solver.first_collision' = \"on\": not possible for this scene: a 1D grid"
# check validates without solving and prints the size and effects.
out=$("$exe" check "$decks/../../../examples/benchmarks/reed.toml" 2>&1) || { echo "FAIL check: $out"; status=1; }
for want in "valid" "800 cells x 64 ordinates x 1 bins = 51200 unknowns" "on  scattering" "off refraction"; do
  [[ "$out" == *"$want"* ]] || { echo "FAIL check output lacks '$want'"; status=1; }
done
# A run that cannot converge exits non-zero and labels its output.
out=$("$exe" run "$decks/../../../examples/benchmarks/reed.toml" --set solver.max_iterations=3 --out "$work/unconverged" --quiet 2>&1); rc=$?
[ $rc -eq 2 ] || { echo "FAIL unconverged: exit $rc"; status=1; }
grep -q '"converged": false' "$work/unconverged/summary.json" || { echo "FAIL unconverged: summary not labelled"; status=1; }
[[ "$out" == *"not converged after 3 iterations"* ]] || { echo "FAIL unconverged message: $out"; status=1; }
# --version names the version and the commit built (a hex id, or "unknown" off git).
out=$("$exe" --version 2>&1) || { echo "FAIL --version: exit $?"; status=1; }
[[ "$out" =~ ^ordinate\ [0-9]+\.[0-9]+\.[0-9]+\ \(commit\ ([0-9a-f]{7,}(-dirty)?|unknown)\)$ ]] ||
  { echo "FAIL --version: '$out'"; status=1; }
# Command-line errors exit 1 with a message; too many threads are clamped with a warning.
for bad in "run" "run --bogus $decks/../../../examples/benchmarks/reed.toml" "run $work/no_such_deck.toml" "frobnicate"; do
  "$exe" $bad >/dev/null 2>&1; rc=$?
  [ $rc -eq 1 ] || { echo "FAIL command line '$bad': exit $rc"; status=1; }
done
out=$("$exe" check "$decks/../../../examples/benchmarks/reed.toml" --threads 100000 2>&1) || { echo "FAIL threads: exit $?"; status=1; }
[[ "$out" == *"exceeds the"*"hardware threads"* ]] || { echo "FAIL threads: no warning: $out"; status=1; }
# A write that fails (here a file-size limit, as on a full disk) exits 3 naming the file
# and leaves neither a truncated file under the final name nor a temporary behind.
out=$( (ulimit -f 16; trap '' XFSZ; "$exe" run "$decks/../../../examples/benchmarks/reed.toml" --out "$work/full" --quiet) 2>&1); rc=$?
[ $rc -eq 3 ] || { echo "FAIL full disk: exit $rc"; status=1; }
[[ "$out" == *"cannot write"*"reed_0000.vti"* ]] || { echo "FAIL full disk message: $out"; status=1; }
[ -z "$(ls "$work/full")" ] || { echo "FAIL full disk: left $(ls "$work/full")"; status=1; }
# A run whose memory estimate (Krylov basis included) exceeds the memory available is
# refused with the numbers, by check and by run, before it solves.
big="$decks/../../bench/grind_3d.toml"
for cmd in check run; do
  where=(); [ $cmd = run ] && where=(--out "$work/big_$cmd")
  out=$("$exe" $cmd "$big" --set 'grid.cells=[64,64,64]' --set frequency.bins=64 --set solver.krylov_restart=500 \
    "${where[@]}" 2>&1); rc=$?
  [ $rc -eq 1 ] || { echo "FAIL memory $cmd: exit $rc"; status=1; }
  [[ "$out" == *"GiB are available"* ]] || { echo "FAIL memory $cmd message: $out"; status=1; }
  [ ! -e "$work/big_$cmd" ] || { echo "FAIL memory $cmd: output written"; status=1; }
done
# A study whose finest level would be an invalid deck is refused before its first run.
out=$("$exe" study "$decks/../../../examples/benchmarks/reed.toml" --refine space --levels 12 --out "$work/study" 2>&1); rc=$?
[ $rc -eq 1 ] || { echo "FAIL study levels: exit $rc"; status=1; }
[[ "$out" == *"level 11"*"grid.cells"* ]] || { echo "FAIL study levels message: $out"; status=1; }
[ ! -e "$work/study" ] || { echo "FAIL study levels: output written"; status=1; }
# SIGINT stops a run at its next iteration: output written, labelled interrupted, exit 2.
"$exe" run "$decks/../../bench/refraction_bump_2d.toml" --set angles.n_mu=32 --set angles.n_phi=64 \
  --set solver.max_iterations=100000 --out "$work/interrupted" --quiet >/dev/null 2>&1 &
pid=$!
sleep 3
kill -INT $pid
wait $pid; rc=$?
[ $rc -eq 2 ] || { echo "FAIL interrupt: exit $rc"; status=1; }
grep -q '"interrupted": true' "$work/interrupted/summary.json" || { echo "FAIL interrupt: summary not labelled"; status=1; }
# A field that turns negative between the times sampled before the run: exit 1 naming
# deck line, key and time; the steps before it written, the summary labelled partial.
out=$("$exe" run "$decks/negative_mid_run.toml" --out "$work/mid_run" --quiet 2>&1); rc=$?
[ $rc -eq 1 ] || { echo "FAIL negative mid-run: exit $rc"; status=1; }
[[ "$out" == *"negative_mid_run.toml:17 (region 1, sigma_a): value -"*"at t = 0.503 (step 503 of 600)"* ]] ||
  { echo "FAIL negative mid-run message: $out"; status=1; }
grep -q '"input_invalid": true' "$work/mid_run/summary.json" &&
  grep -q '"converged": false' "$work/mid_run/summary.json" &&
  [ -e "$work/mid_run/negative_mid_run_0005.vti" ] || { echo "FAIL negative mid-run: partial output not labelled"; status=1; }
# check of a scene whose fields outgrow what it keeps: validated slab by slab in bounded
# memory (a 300 MB address space; the fields alone take 440 MiB), the invalid value in
# the last slab found with the same message as a full check, memory given as bounds.
out=$(ulimit -v 300000; "$exe" check "$decks/large_fields.toml" --field-memory 64 2>&1); rc=$?
[ $rc -eq 0 ] && [[ "$out" == *"checked slab by slab without being kept"* ]] ||
  { echo "FAIL large check: exit $rc: $out"; status=1; }
out=$(ulimit -v 300000; "$exe" check "$decks/large_fields_bad.toml" --field-memory 64 2>&1); rc=$?
[ $rc -eq 1 ] && [[ "$out" == *"large_fields_bad.toml:25 (region 2, sigma_s): value -0.000179 at (0.500179, 0.999571"* ]] ||
  { echo "FAIL large check of an invalid deck: exit $rc: $out"; status=1; }
# A run ends with one line: converged, the method that ran, its cost, the error against
# the deck's references; a transient names its steps and final time.
last=$("$exe" run "$decks/../../../examples/benchmarks/reed.toml" --out "$work/last_line" 2>/dev/null | tail -1)
[[ "$last" == "converged: GMRES(30) + DSA"*" iterations, "*" sweeps, "*" s (set-up "*", sweeps "*", DSA "*", other "*", output "*"); references: worst "*" at "*" of 10 within "* ]] ||
  { echo "FAIL last line of a steady run: $last"; status=1; }
last=$("$exe" run "$decks/../../../examples/benchmarks/dispersive_pulse.toml" --out "$work/last_line_t" 2>/dev/null | tail -1)
[[ "$last" == "converged: "*"; 40 of 40 steps to t = 4, "* ]] || { echo "FAIL last line of a transient: $last"; status=1; }
# check estimates the run's time from a pilot of the scene, and what the scattering order costs.
out=$("$exe" check "$decks/../../../examples/benchmarks/slab_hg.toml" 2>&1)
[[ "$out" == *"time estimate: ~"*" sweeps (whole-solve time per unknown and sweep, measured on a 1000-cell pilot"* ]] ||
  { echo "FAIL check time estimate: $out"; status=1; }
[[ "$out" == *"scattering order cost (time per unknown and sweep): P16 "*" ns (chosen) P8 "*" ns isotropic "* ]] ||
  { echo "FAIL check scattering order cost: $out"; status=1; }
# The output step removes only what an earlier run of the deck wrote, and refuses to
# write over a NAME_NNNN.vti that no run listed.
reed="$decks/../../../examples/benchmarks/reed.toml"
mkdir -p "$work/mine"
echo user > "$work/mine/reed_0000.vti"
out=$("$exe" run "$reed" --out "$work/mine" --quiet 2>&1); rc=$?
[ $rc -eq 1 ] || { echo "FAIL foreign vti: exit $rc"; status=1; }
[[ "$out" == *"reed_0000.vti exists and no earlier run of this deck listed it"* ]] || { echo "FAIL foreign vti message: $out"; status=1; }
[ "$(cat "$work/mine/reed_0000.vti")" = user ] || { echo "FAIL foreign vti: the user's file changed"; status=1; }
mkdir -p "$work/again"
echo user > "$work/again/reed_input.vti"
echo user > "$work/again/other_0000.vti"
for run in 1 2; do
  "$exe" run "$reed" --out "$work/again" --quiet >/dev/null 2>&1 || { echo "FAIL rerun $run: exit $?"; status=1; }
done
[ -e "$work/again/reed_0000.vti" ] && [ -e "$work/again/summary.json" ] || { echo "FAIL rerun: output missing"; status=1; }
[ "$(cat "$work/again/reed_input.vti")" = user ] && [ "$(cat "$work/again/other_0000.vti")" = user ] ||
  { echo "FAIL rerun: a file the run did not write was touched"; status=1; }
# solver.petsc_options reach PETSc's solvers under their prefixes.
out=$("$exe" run "$decks/../../stability/thick_diffusive_3d.toml" --out "$work/petsc" --quiet \
  --set 'solver.petsc_options="-transport_ksp_converged_reason -diffusion_ksp_converged_reason"' 2>&1); rc=$?
[ $rc -eq 0 ] || { echo "FAIL petsc_options: exit $rc"; status=1; }
[[ "$out" == *"Linear transport_ solve converged due to CONVERGED_RTOL"* ]] ||
  { echo "FAIL petsc_options: no transport report: $out"; status=1; }
[[ "$out" == *"Linear diffusion_ solve converged"* ]] || { echo "FAIL petsc_options: no diffusion report"; status=1; }
# -log_view from the deck (after PETSc started) prints PETSc's log at exit, not an error.
out=$("$exe" run "$reed" --out "$work/log_view" --quiet --set 'solver.petsc_options="-log_view"' 2>&1); rc=$?
[ $rc -eq 0 ] || { echo "FAIL log_view: exit $rc: $out"; status=1; }
[[ "$out" == *"PETSc Performance Summary"* && "$out" != *"PETSC ERROR"* ]] ||
  { echo "FAIL log_view: no log or an error: $out"; status=1; }
exit $status
