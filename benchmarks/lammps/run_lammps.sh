#!/bin/sh
# Time LAMMPS (Debian's package: apt-get install -y lammps) on bench_dem_step's settled bed,
# at one process and at two. From the build directory of the release preset:
#   ../../benchmarks/lammps/run_lammps.sh [tiles [steps]]
# prints particle-steps per second for each. Needs lammps_export_bed (built with the
# benchmarks) in benchmarks/ of the build tree.
set -e
here=$(cd "$(dirname "$0")" && pwd)
tiles=${1:-1}
steps=${2:-2000}
work=lammps_settled_bed_$tiles
mkdir -p "$work" && cd "$work"
[ -f ../bedload_settled_bed_30x10.bin ] && cp ../bedload_settled_bed_30x10.bin .
../lammps_export_bed "$tiles"
for np in 1 2; do
  if [ "$np" = 1 ]; then lmp -var steps "$steps" -in "$here/in.settled_bed" -log log.$np > out.$np
  else mpirun --allow-run-as-root --oversubscribe -np "$np" lmp -var steps "$steps" -in "$here/in.settled_bed" -log log.$np > out.$np; fi
  grains=$(awk '/variable grains equal/ {print $4}' settled_bed.params)
  awk -v n="$grains" -v np="$np" '/^Loop time of/ {t = $4; s = $9}
    END {printf "%d process(es): %.3g s for %d steps of %d grains, %.3g M particle-steps/s\n", np, t, s, n, n * s / t / 1e6}' out.$np
done
