#!/usr/bin/env bash
# Ordinate under mpirun (ranks oversubscribed on the 2 cores): what is distributed today
# and what is refused. Usage: mpi_ranks.sh ORDINATE SOURCE_DIR
set -u
exe=$1 root=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
status=0
reed="$root/examples/benchmarks/reed.toml"
# Steady runs split across ranks equal the serial run cell by cell (to 1e-10 relative in
# G) and take as many iterations: source iteration, source iteration + DSA (step: the
# cell form of the diffusion correction) and GMRES + DSA (diamond: the vertex form), whose
# diffusion solves span the ranks, Kobayashi's problem 1 (case ii, 10^3 cells, traced
# source off, source iteration + DSA) whose reflective faces x = 0, y = 0, z = 0 are
# split between ranks, boxes with periodic faces and reflective ones on both sides of an
# axis (inflow lagged a pass), on axes split across ranks and not, Reed's 1D slab (whose void and source-free blocks scatter nothing
# while others do), a 2D transient in 8 bins coupled by time refraction (every bin of
# the last time level), and a 3D graded index (the index bump of ordinate-bench).
compare="$root/tests/regression/compare_vti.py"
scattering="$root/tests/regression/decks/mpi_scattering_3d.toml"
kobayashi=("$root/examples/benchmarks/kobayashi1_ii.toml" --set 'grid.cells=[10,10,10]' --set solver.first_collision='"off"'
  --set solver.tolerance=1e-11 --set solver.acceleration='"dsa"')
same_as_serial() {  # label, then the deck and its options
  local label=$1; shift
  "$exe" run "$@" --out "$work/${label}_1" --quiet >/dev/null 2>&1 || { echo "FAIL $label serial: exit $?"; status=1; return; }
  for np in 2 4; do
    out=$("${mpi[@]}" -np $np "$exe" run "$@" --out "$work/${label}_$np" --quiet --threads 1 2>&1); rc=$?
    [ $rc -eq 0 ] || { echo "FAIL $label on $np ranks: exit $rc: $out"; status=1; continue; }
    # Every time level written (one for a steady run), the last compared.
    [ "$(ls "$work/${label}_$np"/*.vti | wc -l)" -eq "$(ls "$work/${label}_1"/*.vti | wc -l)" ] ||
      { echo "FAIL $label on $np ranks: not as many .vti as the serial run"; status=1; }
    last=$(basename "$(ls "$work/${label}_1"/*.vti | tail -1)")
    "$compare" "$work/${label}_1/$last" "$work/${label}_$np/$last" 1e-10 ||
      { echo "FAIL $label on $np ranks: G differs from the serial run"; status=1; }
    grep -q "\"ranks\": $np" "$work/${label}_$np/summary.json" || { echo "FAIL $label on $np ranks: summary lacks ranks"; status=1; }
    for count in iterations diffusion_iterations; do
      [ "$(grep -o "\"$count\": [0-9]*" "$work/${label}_$np/summary.json")" = \
        "$(grep -o "\"$count\": [0-9]*" "$work/${label}_1/summary.json")" ] ||
        { echo "FAIL $label on $np ranks: $count differ from the serial run"; status=1; }
    done
  done
}
mpi=(mpirun --oversubscribe --bind-to none); [ "$(id -u)" -eq 0 ] && mpi+=(--allow-run-as-root)
# One more split of a deck already run serially (label): ranks, threads, then options.
also_as_serial() {
  local label=$1 np=$2 threads=$3 name=$1_$2_$3_$RANDOM; shift 3
  out=$("${mpi[@]}" -np "$np" "$exe" run "$@" --out "$work/$name" --quiet --threads "$threads" 2>&1) ||
    { echo "FAIL $label on $np ranks ($*): exit $?: $out"; status=1; return; }
  "$compare" "$work/${label}_1/$(basename "$(ls "$work/${label}_1"/*.vti | tail -1)")" \
    "$work/$name/$(basename "$(ls "$work/${label}_1"/*.vti | tail -1)")" 1e-10 ||
    { echo "FAIL $label on $np ranks ($*): G differs from the serial run"; status=1; }
}
same_as_serial source_iteration "$scattering"
same_as_serial dsa "$scattering" --set solver.acceleration='"dsa"' --set solver.scheme='"step"'
same_as_serial gmres_dsa "$scattering" --set solver.acceleration='"gmres"'
# The pipeline's shapes (these decks are too small for the chosen one to cut the groups):
# tasks of one item swept in 2 slabs of z, with y split, z split too (the whole z faces
# pass between ranks after a block's last slab) and z alone; 2 threads per rank (tasks of
# 2 items); and the coarse pipeline (one message per direction group, no slabs).
fine=(--set parallel.pipeline_items=1 --set parallel.pipeline_slabs=2)
also_as_serial source_iteration 2 1 "$scattering" "${fine[@]}" --set 'parallel.ranks=[1,2,1]'
also_as_serial source_iteration 4 1 "$scattering" "${fine[@]}" --set 'parallel.ranks=[1,2,2]'
also_as_serial source_iteration 2 1 "$scattering" "${fine[@]}" --set 'parallel.ranks=[1,1,2]'
also_as_serial source_iteration 2 2 "$scattering" --set parallel.pipeline_slabs=2
also_as_serial source_iteration 4 1 "$scattering" --set parallel.pipeline_items=0 --set parallel.pipeline_slabs=1
also_as_serial dsa 4 1 "$scattering" "${fine[@]}" --set solver.acceleration='"dsa"' --set solver.scheme='"step"'
same_as_serial kobayashi "${kobayashi[@]}"
# The first-collision source: the whole scene traced on every rank, each block solving
# its cells' collided part, rank 0 adding the uncollided one (Kobayashi 1 ii, GMRES + DSA).
same_as_serial kobayashi_traced "$root/examples/benchmarks/kobayashi1_ii.toml" --set 'grid.cells=[10,10,10]' \
  --set solver.first_collision='"on"' --set solver.tolerance=1e-11
# Lagged faces on an axis each block holds whole (the default decomposition keeps z
# whole): z periodic, source iteration + DSA (diamond: the vertex form wraps along z).
periodic=(--set 'boundary.zmin="periodic"' --set 'boundary.zmax="periodic"')
same_as_serial periodic "$scattering" "${periodic[@]}" --set solver.acceleration='"dsa"'
# Lagged faces on axes split across ranks (the default splits y, then x too): periodic x and
# y, whose inflow the rank at the axis's other end sends a pass late, with source
# iteration, and with GMRES (no scattering: the wrapped faces are its only unknowns
# besides psi), z periodic too when z is split; reflective on both sides of x, each end
# rank's own face, with source iteration + DSA and GMRES + DSA.
wrapped=(--set 'boundary.xmin="periodic"' --set 'boundary.xmax="periodic"' --set 'boundary.ymin="periodic"'
  --set 'boundary.ymax="periodic"')
same_as_serial periodic_split "$scattering" "${wrapped[@]}"
also_as_serial periodic_split 2 1 "$scattering" "${wrapped[@]}" --set 'parallel.ranks=[1,1,2]'
same_as_serial periodic_gmres "$scattering" "${wrapped[@]}" "${periodic[@]}" --set 'region.1.sigma_s=0' \
  --set 'region.1.sigma_a=0.05' --set solver.acceleration='"gmres"'
also_as_serial periodic_gmres 4 1 "$scattering" "${wrapped[@]}" "${periodic[@]}" --set 'region.1.sigma_s=0' \
  --set 'region.1.sigma_a=0.05' --set solver.acceleration='"gmres"' --set 'parallel.ranks=[1,2,2]'
# DSA around a split periodic axis: the diffusion solve's DMDA wraps there, its grown
# blocks reaching past the domain's ends (step: the cell form; diamond: the vertex form).
same_as_serial periodic_dsa "$scattering" "${wrapped[@]}" --set solver.acceleration='"dsa"' --set solver.scheme='"step"'
also_as_serial periodic_dsa 4 1 "$scattering" "${wrapped[@]}" --set solver.acceleration='"dsa"' --set solver.scheme='"step"' \
  --set 'parallel.ranks=[2,1,2]'
same_as_serial periodic_gmres_dsa "$scattering" "${wrapped[@]}" --set solver.acceleration='"gmres"'
mirrored=(--set 'boundary.xmin="reflective"' --set 'boundary.xmax="reflective"')
same_as_serial reflective_dsa "$scattering" "${mirrored[@]}" --set solver.acceleration='"dsa"' --set solver.scheme='"step"'
same_as_serial reflective_gmres "$scattering" "${mirrored[@]}" --set solver.acceleration='"gmres"'
same_as_serial reed "$reed" --set solver.acceleration='"none"' --set solver.tolerance=1e-12
same_as_serial time_refraction "$root/tests/regression/decks/mpi_time_refraction_2d.toml"
# A graded index that moves: the faces between blocks take the two cells' mean eta^2 at
# every time level (with the first level's kept they miss by 8e-3).
same_as_serial graded_transient "$root/tests/regression/decks/mpi_time_refraction_2d.toml" \
  --set 'region.1.eta="(1 + t) * (1 + 0.3 * x * y)"'
# An index graded in some blocks only (uniform where y < 1, split along y; uniform where
# x < 0.6 in the moving 2D one, split along x): every block bends rays, since its cells
# next to another's see that block's eta^2 on their shared faces.
same_as_serial index_in_part "$scattering" --set 'region.1.eta="y < 1 ? 1 : 1 + 0.3 * (y - 1) * x"' \
  --set solver.acceleration='"gmres"'
same_as_serial moving_index_in_part "$root/tests/regression/decks/mpi_time_refraction_2d.toml" \
  --set 'region.1.eta="(1 + t) * (x < 0.6 ? 1 : 1 + 0.3 * (x - 0.6) * y)"'
same_as_serial graded_index "$root/tests/bench/refraction_bump_3d.toml" --set 'grid.cells=[12,12,12]' --set angles.n_mu=4 \
  --set angles.n_phi=8 --set solver.tolerance=1e-12 --set output.vtk=true
# Gauss-Seidel sweeps handed over to GMRES from their last sweep (no sweep for b or the
# first residual), every rank the same way: the Luneburg lens, coarse, with first-order
# angles (the reconstructed ones are nonlinear and mix sweeps instead: graded_index above).
same_as_serial handover "$root/examples/benchmarks/luneburg_lens.toml" --set 'grid.cells=[30,30]' \
  --set angles.n_phi=16 --set output.vtk=true --set solver.angular_scheme='"upwind"'
grep -q '"method": "source iteration, then GMRES(30)"' "$work/handover_2/summary.json" ||
  { echo "FAIL handover: the lens did not hand over to GMRES"; status=1; }
# Output in pieces (output.pieces = "per_rank"): each rank writes its block as a piece of
# NAME_NNNN.pvti; read whole, it equals the serial run (a steady box on 4 ranks, every
# level of the 2D transient on 2). A later run into the same directory removes the pieces
# the earlier one listed (gathered now: no piece left), and a piece no run listed is the
# user's: refused, nothing overwritten.
pieces=(--set output.pieces='"per_rank"' --quiet --threads 1)
"${mpi[@]}" -np 4 "$exe" run "$scattering" "${pieces[@]}" --out "$work/pieces" >/dev/null 2>&1 || { echo "FAIL pieces on 4 ranks"; status=1; }
[ "$(ls "$work/pieces"/mpi_scattering_3d_0000_p*.vti | wc -l)" -eq 4 ] || { echo "FAIL pieces: not 4 pieces"; status=1; }
"$compare" "$work/source_iteration_1/mpi_scattering_3d_0000.vti" "$work/pieces/mpi_scattering_3d_0000.pvti" 1e-10 ||
  { echo "FAIL pieces: G differs from the serial run"; status=1; }
"${mpi[@]}" -np 2 "$exe" run "$scattering" --set output.pieces='"gathered"' --quiet --threads 1 --out "$work/pieces" >/dev/null 2>&1 ||
  { echo "FAIL gathered over pieces"; status=1; }
[ "$(ls "$work/pieces" | grep -c '_p0')" -eq 0 ] && [ -e "$work/pieces/mpi_scattering_3d_0000.vti" ] ||
  { echo "FAIL gathered over pieces: $(ls "$work/pieces")"; status=1; }
mkdir -p "$work/stray" && echo mine >"$work/stray/mpi_scattering_3d_0000_p0003.vti"
out=$("${mpi[@]}" -np 2 "$exe" run "$scattering" "${pieces[@]}" --out "$work/stray" 2>&1) &&
  { echo "FAIL stray piece: not refused"; status=1; }
[ "$(cat "$work/stray/mpi_scattering_3d_0000_p0003.vti")" = mine ] && [ "$(ls "$work/stray" | wc -l)" -eq 1 ] ||
  { echo "FAIL stray piece: overwritten or output written: $out"; status=1; }
"${mpi[@]}" -np 2 "$exe" run "$root/tests/regression/decks/mpi_time_refraction_2d.toml" "${pieces[@]}" --out "$work/pieces_2d" \
  >/dev/null 2>&1 || { echo "FAIL transient pieces on 2 ranks"; status=1; }
for level in "$work"/time_refraction_1/*.vti; do
  "$compare" "$level" "$work/pieces_2d/$(basename "${level%.vti}").pvti" 1e-10 >/dev/null ||
    { echo "FAIL transient pieces: $(basename "$level") differs"; status=1; }
done
grep -c 'pvti' "$work/pieces_2d/mpi_time_refraction_2d.pvd" | grep -qx "$(ls "$work"/time_refraction_1/*.vti | wc -l)" ||
  { echo "FAIL transient pieces: the .pvd does not list every level"; status=1; }
# Checkpoints across ranks hold the whole grid's radiance: a run on 2 ranks continued on 2
# ranks from its step-2 checkpoint (its later time levels deleted) writes them again
# bitwise; continued on 4 ranks, or a serial run's continued on 2, equal to 1e-10.
transient="$root/tests/regression/decks/mpi_time_refraction_2d.toml"
ck=(--set output.checkpoint_every=2 --quiet --threads 1)
last=mpi_time_refraction_2d_0004.vti
"${mpi[@]}" -np 2 "$exe" run "$transient" "${ck[@]}" --out "$work/ck_2" >/dev/null 2>&1 || { echo "FAIL checkpoint run on 2 ranks"; status=1; }
"$exe" run "$transient" "${ck[@]}" --out "$work/ck_1" >/dev/null 2>&1 || { echo "FAIL checkpoint run serial"; status=1; }
for spec in "ck_2:2:bitwise" "ck_2:4:close" "ck_1:2:close"; do
  IFS=: read -r from np how <<<"$spec"
  copy="$work/${from}_on_$np"
  cp -r "$work/$from" "$copy" && rm -f "$copy"/*_0003.vti "$copy"/*_0004.vti
  out=$("${mpi[@]}" -np "$np" "$exe" run "$transient" "${ck[@]}" --restart "$copy" 2>&1) ||
    { echo "FAIL restart of $from on $np ranks: $out"; status=1; continue; }
  if [ "$how" = bitwise ]; then
    cmp -s "$work/$from/$last" "$copy/$last" || { echo "FAIL restart of $from on $np ranks: not bitwise"; status=1; }
  else
    "$compare" "$work/$from/$last" "$copy/$last" 1e-10 || { echo "FAIL restart of $from on $np ranks: G differs"; status=1; }
  fi
done
# The same in pieces: the restart keeps the levels its checkpoint lists with their pieces,
# and writes the later ones again, piece by piece, byte for byte.
"${mpi[@]}" -np 2 "$exe" run "$transient" "${ck[@]}" --set output.pieces='"per_rank"' --out "$work/ckp_2" >/dev/null 2>&1 ||
  { echo "FAIL checkpoint run in pieces"; status=1; }
cp -r "$work/ckp_2" "$work/ckp_again" && rm -f "$work/ckp_again"/*_0003* "$work/ckp_again"/*_0004*
out=$("${mpi[@]}" -np 2 "$exe" run "$transient" "${ck[@]}" --set output.pieces='"per_rank"' --restart "$work/ckp_again" 2>&1) ||
  { echo "FAIL restart in pieces: $out"; status=1; }
for f in "$work/ckp_2"/*_000[0-4]*; do
  cmp -s "$f" "$work/ckp_again/$(basename "$f")" || { echo "FAIL restart in pieces: $(basename "$f") not bitwise"; status=1; }
done
# A refinement study splits every level across the ranks: the same errors as serially.
"$exe" study "$scattering" --refine space --levels 3 --threads 1 --quiet --out "$work/study_1" >/dev/null 2>&1 ||
  { echo "FAIL study serial"; status=1; }
"${mpi[@]}" -np 2 "$exe" study "$scattering" --refine space --levels 3 --threads 1 --quiet --out "$work/study_2" >/dev/null 2>&1 ||
  { echo "FAIL study on 2 ranks"; status=1; }
/usr/bin/python3 - "$work/study_1/study.csv" "$work/study_2/study.csv" <<'PY' || { echo "FAIL study on 2 ranks: errors differ"; status=1; }
import csv, sys
one, two = ([float(r["error"]) for r in csv.DictReader(open(f))] for f in sys.argv[1:3])
ok = len(one) == len(two) == 3 and all(abs(a - b) <= 1e-8 * abs(a) for a, b in zip(one, two))
print("study errors serial", one, "on 2 ranks", two)
sys.exit(0 if ok else 1)
PY
# What is not distributed yet is refused on every rank with one message, nothing written.
for refused in "study:study:a study of a transient deck is not yet distributed"; do
  IFS=: read -r label deck want <<<"$refused"
  if [ "$deck" = study ]; then cmd=(study "$transient" --refine time)
  else cmd=(run "$deck"); fi
  out=$("${mpi[@]}" -np 2 "$exe" "${cmd[@]}" --out "$work/refused_$label" 2>&1); rc=$?
  [ $rc -ne 0 ] || { echo "FAIL $label on 2 ranks: exit 0"; status=1; }
  [ "$(grep -c "$want" <<<"$out")" -eq 1 ] || { echo "FAIL $label on 2 ranks: not one message '$want': $out"; status=1; }
  [ ! -e "$work/refused_$label" ] || { echo "FAIL $label on 2 ranks: output written"; status=1; }
done
# check under mpirun prints the decomposition PETSc's DMDA chooses (or parallel.ranks
# asks for), once, from rank 0; a request that does not fit the ranks is refused.
small=("$root/tests/bench/grind_3d.toml" --set 'grid.cells=[8,8,8]' --set frequency.bins=1)
out=$("${mpi[@]}" -np 4 "$exe" check "${small[@]}" 2>&1); rc=$?
[ $rc -eq 0 ] || { echo "FAIL check on 4 ranks: exit $rc: $out"; status=1; }
[[ "$out" == *"4 MPI ranks as a 2 x 2 x 1 process grid (chosen by PETSc's DMDA, the last axis kept whole); cells per rank x: 4 4; y: 4 4; z: 8"* ]] ||
  { echo "FAIL check on 4 ranks: no decomposition: $out"; status=1; }
[ "$(grep -c ": valid" <<<"$out")" -eq 1 ] || { echo "FAIL check on 4 ranks: not rank 0 alone: $out"; status=1; }
out=$("${mpi[@]}" -np 4 "$exe" check "${small[@]}" --set output.vtk=true 2>&1)
[[ "$out" == *"output: each time level as one .vti, gathered on rank 0"* ]] || { echo "FAIL check: no output line: $out"; status=1; }
out=$("${mpi[@]}" -np 4 "$exe" check "${small[@]}" --set 'grid.cells=[66,66,66]' --set output.vtk=true 2>&1)
[[ "$out" == *"output: each time level as NAME_NNNN.pvti, one .vti piece written by each rank"* ]] ||
  { echo "FAIL check above 64^3: not in pieces: $out"; status=1; }
out=$("${mpi[@]}" -np 4 "$exe" check "${small[@]}" --set 'parallel.ranks=[4,1,1]' 2>&1)
[[ "$out" == *"process grid (parallel.ranks); cells per rank x: 2 2 2 2; y: 8; z: 8"* ]] ||
  { echo "FAIL parallel.ranks: $out"; status=1; }
out=$("${mpi[@]}" -np 4 "$exe" check "${small[@]}" --set 'parallel.ranks=[1,1,2]' 2>&1); rc=$?
[ $rc -ne 0 ] || { echo "FAIL parallel.ranks mismatch: exit 0"; status=1; }
[ "$(grep -c "key 'parallel.ranks': asks for 2 ranks but the run has 4" <<<"$out")" -eq 1 ] ||
  { echo "FAIL parallel.ranks mismatch message: $out"; status=1; }
out=$("${mpi[@]}" -np 2 "$exe" run "${small[@]}" --set 'parallel.ranks=[1,1,4]' --out "$work/misfit" 2>&1); rc=$?
[ $rc -eq 1 ] && [ "$(grep -c "key 'parallel.ranks': asks for 4 ranks but the run has 2" <<<"$out")" -eq 1 ] ||
  { echo "FAIL run parallel.ranks mismatch: exit $rc: $out"; status=1; }
[ ! -e "$work/misfit" ] || { echo "FAIL run parallel.ranks mismatch: output written"; status=1; }
out=$("$exe" check "${small[@]}" --set 'parallel.ranks=[1,2]' 2>&1); rc=$?
[ $rc -eq 1 ] && [[ "$out" == *"key 'parallel.ranks': expected an array of 3 integer(s), one per grid axis"* ]] ||
  { echo "FAIL parallel.ranks shape: exit $rc: $out"; status=1; }
"${mpi[@]}" -np 1 "$exe" run "$reed" --out "$work/ranks1" --quiet >/dev/null 2>&1 || { echo "FAIL 1 rank: exit $?"; status=1; }
[ -e "$work/ranks1/summary.json" ] || { echo "FAIL 1 rank: no summary"; status=1; }
exit $status
