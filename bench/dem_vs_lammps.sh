#!/bin/sh
# The same pull-off run in afm's DEM and in LAMMPS, wall times side by side.
# The thesis time step (2.5 ns) and piezo speed (1 um/s) and the thesis travel (approach
# 30 nm, retract to 76.1 nm past the start: the 5.4e7 steps of the thesis run), on the
# case both engines share: ideal cantilever spring, smooth DMT cohesion. LAMMPS' DMT is
# smooth, so the cantilever is 3.1 N/m to keep the smooth pull-off (21.9 nm) within that
# travel. SPEED=10um/s (any unit) shortens the run proportionally.
#   usage: bench/dem_vs_lammps.sh [BUILD_DIR]
set -eu
BUILD=${1:-build}
AFM="$BUILD/bin/afm"
SPEED=${SPEED:-1um/s}
echo "afm DEM, thesis three-particle run (dt 2.5 ns, $SPEED):"
"$AFM" dem pulloff --speed "$SPEED"
echo
echo "Same run in afm and LAMMPS (ideal spring, smooth DMT, k = 3.1 N/m, dt 2.5 ns, $SPEED):"
"$AFM" dem export-lammps --run --model ideal_spring --cantilever-stiffness 3.1 \
  --retract-beyond 76.1nm --speed "$SPEED" --time-step 2.5ns
