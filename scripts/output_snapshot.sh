#!/usr/bin/env bash
# Byte-identity check for changes that must not change outputs (refactors).
#
#   scripts/output_snapshot.sh [--afm BIN] OUTDIR   run the CLI over the shipped data and the
#                                                  real instrument files into OUTDIR
#   scripts/output_snapshot.sh --compare A B       diff two snapshot folders; exit 1 on any
#                                                  difference (lists the differing cases)
#
# BIN defaults to build/bin/afm. Every case is run from the repository folder with relative
# paths, so a snapshot taken with another build (e.g. /work/main/build/bin/afm) is comparable.
# Each case stores stdout (.out), stderr (.err) and the exit code (.rc): an error message or
# exit code that changes is a difference too. Cases:
#   - every real file in ../shared/data/real (skipped with a note when absent):
#     inspect --json, pulloff --json (again with k and InvOLS given where the file lacks
#     them), fit --json, the NID file through friction loop;
#   - data/samples (the silica curve, the 8x8 force map): inspect, pulloff, fit;
#   - the thesis campaign: reproduce thesis, pulloff --group-by sample (and sample,file) --json,
#     table pulloff, hamaker --from-pulloff;
#   - friction on data/friction and data/examples: setpoint, loop (also the NID file), wedge,
#     load, macro, compare, table, generate;
#   - contact: hamaker, tabor, asperity, tip-radius on the shipped examples;
#   - the --help text of every command and subcommand;
#   - dem pulloff on data/dem (the thesis set-up), simulate (native and JPK text).
set -uo pipefail
cd "$(dirname "$0")/.."

if [ "${1:-}" = "--compare" ]; then
  [ $# -eq 3 ] || { echo "usage: $0 --compare A B" >&2; exit 2; }
  for d in "$2" "$3"; do [ -d "$d" ] || { echo "$0: no snapshot folder $d" >&2; exit 2; }; done
  if diff -r -q "$2" "$3"; then
    echo "identical: $(find "$2" -type f | wc -l) files"
    exit 0
  fi
  echo "DIFFERENT (first lines of each diff follow)" >&2
  diff -r "$2" "$3" | head -60 >&2
  exit 1
fi

afm=build/bin/afm
if [ "${1:-}" = "--afm" ]; then afm=$2; shift 2; fi
[ $# -eq 1 ] || { echo "usage: $0 [--afm BIN] OUTDIR | --compare A B" >&2; exit 2; }
out=$1
[ -x "$afm" ] || { echo "$0: no afm binary at $afm" >&2; exit 2; }
mkdir -p "$out"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

n=0
# run NAME ARGS...: one case; NAME becomes the file stem (slashes and spaces made safe).
run() {
  local name=${1//[\/ ]/_}; shift
  "$afm" "$@" >"$out/$name.out" 2>"$out/$name.err"
  echo $? >"$out/$name.rc"
  n=$((n + 1))
}

# --- real instrument files -------------------------------------------------------------
real=../shared/data/real
if [ -d "$real" ]; then
  while IFS= read -r f; do
    rel=${f#"$real"/}
    run "real_inspect_$rel" inspect --json "$f"
    run "real_pulloff_$rel" pulloff --json -q --threads 1 "$f"
    run "real_fit_$rel" fit --json --tip-radius 5um "$f"
    # files without a spring constant or sensitivity: once more with both given
    if grep -q 'missing metadata' "$out/real_pulloff_${rel//[\/ ]/_}.err"; then
      run "real_pulloff_given_$rel" pulloff --json -q --threads 1 --spring-constant 0.1N/m \
        --sensitivity 50nm/V "$f"
    fi
  done < <(find "$real" -type f ! -name '*.md' ! -path '*/fdc_data_*/*' | LC_ALL=C sort)
  # the Igor force-map export: one curve from its Defl/ZSnsr pair files
  run real_pulloff_ibw_forcemap_point0 pulloff --json -q --threads 1 \
    "$real/ibw-forcemap-export/fdc_data_2/Line0000/Line0000Point0000Defl.ibw"
  run real_loop_nid friction loop --nid "$real/nanosurf-nid/SBS-PMMA.nid" --json
  run real_loop_nid_lines friction loop --nid "$real/nanosurf-nid/SBS-PMMA.nid" --line 3 --lines 4
else
  echo "note: $real absent, real instrument files skipped" >&2
fi

# --- shipped samples --------------------------------------------------------------------
s=data/samples/silica-sample.csv
run sample_inspect inspect "$s"
run sample_inspect_json inspect --json "$s"
run sample_pulloff pulloff -q "$s"
run sample_pulloff_json pulloff --json -q "$s"
run sample_pulloff_csv pulloff --csv --per-curve -q "$s"
run sample_fit fit "$s"
run sample_fit_json fit --json "$s"
run sample_fit_auto fit --json --model auto "$s"
run sample_fit_jkr fit --json --model jkr "$s"
run sample_convert convert "$s" -o "$tmp/convert.csv"
cp "$tmp/convert.csv" "$out/sample_convert.csv" 2>/dev/null
# the generic delimited reader on the same table (by name, by position, without a segment column)
dl=(--format delimited --spring-constant 0.485N/m)
run sample_delimited_name pulloff --json -q "${dl[@]}" --columns segment:segment,z_nm:z:nm,deflection_nm:deflection:nm "$s"
grep -v '^#' "$s" | cut -d, -f2,3 >"$tmp/noseg.csv"
run sample_delimited_pos inspect --json "${dl[@]}" --columns z:nm,deflection:nm "$tmp/noseg.csv"
run sample_delimited_missing inspect "${dl[@]}" --columns z_nm:z:nm,nope:deflection:nm "$tmp/noseg.csv"
run sample_delimited_noseg inspect --json "${dl[@]}" --columns z_nm:z:nm,deflection_nm:deflection:nm "$tmp/noseg.csv"
run sample_delimited_bad inspect "${dl[@]}" --columns z_nm:z:nm,nope:deflection:nm "$s"
run map_inspect inspect --json data/samples/force-map-8x8/*.csv.gz
run map_pulloff pulloff --json -q --group-by file data/samples/force-map-8x8/*.csv.gz

# --- thesis campaign --------------------------------------------------------------------
run reproduce_thesis reproduce thesis
camp=(data/thesis-campaign/*.csv.gz)
run campaign_pulloff pulloff --json -q --group-by sample "${camp[@]}"
cp "$out/campaign_pulloff.out" "$tmp/campaign.json"
run campaign_pulloff_text pulloff -q --group-by sample "${camp[@]}"
run campaign_pulloff_csv pulloff --csv -q --group-by sample,environment "${camp[@]}"
run campaign_pulloff_fixed pulloff --json -q --group-by sample --baseline fixed \
  --contact-method piecewise --coverage z --populations 1 "${camp[@]}"
run campaign_table table pulloff --input "$tmp/campaign.json"
run campaign_table_latex table pulloff --input "$tmp/campaign.json" --format latex
run campaign_hamaker hamaker --from-pulloff "$tmp/campaign.json" --assume-typical-u --json

# --- friction ---------------------------------------------------------------------------
fd=data/friction
run fr_setpoint friction setpoint "$fd/pc_pc_dry_air.csv"
run fr_setpoint_json friction setpoint "$fd"/*_dry_air.csv --json
friction_json="$tmp/setpoint.json"
cp "$out/fr_setpoint_json.out" "$friction_json"
run fr_loop friction loop data/examples/lateral_line.csv --calibration 25nN/V
run fr_loop_json friction loop data/examples/lateral_line.csv --calibration 25nN/V --json
run fr_wedge friction wedge --flat data/examples/wedge_flat.csv --slope data/examples/wedge_slope.csv \
  --angle 54.74deg --load 40nN --adhesion 12nN
run fr_wedge_json friction wedge --flat data/examples/wedge_flat.csv --slope data/examples/wedge_slope.csv \
  --angle 54.74deg --load 40nN --adhesion 12nN --json
run fr_load friction load "$fd/load_jkr.csv"
run fr_load_json friction load "$fd/load_jkr.csv" --json
run fr_macro friction macro "$fd/shear_pc100.csv"
run fr_macro_json friction macro "$fd/shear_pc100.csv" --json
run fr_compare friction compare --micro "$fd/table_a2_friction_particle_pairs.csv" \
  --macro "$fd/table_b7_macro_friction.csv" --alias FA=CFA
run fr_compare_json friction compare --micro "$fd/table_a2_friction_particle_pairs.csv" \
  --macro "$fd/table_b7_macro_friction.csv" --alias FA=CFA --json
run fr_table friction table --input "$fd/pc_pc_dry_air.csv" "$fd/cfa_cfa_dry_air.csv" "$fd/pc_ggbfs_dry_air.csv"
run fr_table_a2 friction table --input "$fd/table_a2_friction_particle_pairs.csv" --format csv
run fr_table_json table friction --input "$friction_json" --json
run fr_gen_setpoint friction generate setpoint --mu 0.05 --seed 7 -o "$tmp/series.csv"
cp "$tmp/series.csv" "$out/fr_gen_setpoint.csv" 2>/dev/null
run fr_gen_load friction generate load --seed 4
run fr_gen_shear friction generate shear --mu 0.75 --seed 6

# --- contact ----------------------------------------------------------------------------
run ct_hamaker hamaker --deflection 104.54nm --deflection-u 1.40nm --spring-constant 0.485N/m \
  --tip-radius 19.7nm
run ct_hamaker_json hamaker --deflection 104.54nm --deflection-u 1.40nm --spring-constant 0.485N/m \
  --spring-constant-u 0.006N/m --tip-radius 76.98nm --tip-radius-u 10.39nm --json --mc-draws 20000
run ct_hamaker_auto hamaker --force 50.7nN --force-u 0.68nN --tip-radius 35nm --model auto \
  --E1 70.7GPa --nu1 0.17 --E2 280GPa --nu2 0.27 --no-mc --json
run ct_tabor tabor --hamaker 12.8e-20J --tip-radius 35nm --E1 70.7GPa --nu1 0.17 --E2 280GPa --nu2 0.27
run ct_tabor_json tabor --hamaker 12.8e-20J --tip-radius 35nm --E1 70.7GPa --nu1 0.17 --E2 280GPa \
  --nu2 0.27 --convention work-of-adhesion --json
run ct_asperity asperity --radii 30nm,25nm
run ct_asperity_u asperity --radii 30nm,25nm --radii-u 3nm,2nm --json
run ct_asperity_scan asperity --scan data/examples/probe_scan.txt
run ct_asperity_scan_json asperity --scan data/examples/probe_scan.txt --json
run ct_tip_radius tip-radius data/examples/grating_profile.txt
run ct_tip_radius_json tip-radius data/examples/grating_profile.txt --json --apex-height 5nm

# --- help texts (every command and subcommand) -------------------------------------------
run help --help
for c in inspect convert plot report pulloff fit dem simulate hamaker tabor asperity tip-radius table \
         reproduce friction diagnose; do
  run "help_$c" "$c" --help
done
for c in setpoint loop wedge load macro compare table generate; do run "help_friction_$c" friction "$c" --help; done
for c in pulloff convergence export-lammps; do run "help_dem_$c" dem "$c" --help; done

# --- DEM and simulator ------------------------------------------------------------------
run dem_pulloff dem pulloff --config data/dem/thesis_pc_air.toml
run dem_pulloff_json dem pulloff --config data/dem/thesis_pc_air.toml --json
run simulate simulate -o "$tmp/sim.csv" --json --noise 0.2 --seed 3 --ionic-strength 0.01
cp "$tmp/sim.csv" "$out/simulate.csv" 2>/dev/null
run simulate_text simulate -o "$tmp/sim.txt" --asperity
cp "$tmp/sim.txt" "$out/simulate.txt" 2>/dev/null
run simulate_inspect inspect --json "$tmp/sim.txt"

# Scratch and output folder names differ between runs: replace them in the stored text.
find "$out" -type f -exec sed -i -e "s|$tmp|TMP|g" -e "s|$out|OUT|g" -e "s|$afm|AFM|g" {} +
# Timings (wall and CPU time of the DEM and the simulator) change from run to run: mask them.
find "$out" -type f -name '*.out' -exec sed -i -E \
  's/"(cpu_ns_per_step|cpu_s|ns_per_step|wall_s|wall_ms)": [0-9.eE+-]+/"\1": TIME/g' {} +
sed -i -E 's/[0-9.]+ (s|ms|ns\/step)([ ,)]|$)/TIME \1\2/g' "$out"/dem_pulloff.out "$out"/simulate_text.out
echo "$n cases written to $out"
