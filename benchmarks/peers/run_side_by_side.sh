#!/usr/bin/env bash
# agglo's DEM throughput side by side with LAMMPS, LIGGGHTS and Yade (Debian's packages) on the peers' scenes
# A (loose cloud, no contacts), B0 (unbonded agglomerate between plates) and B (the same with bonds); the results
# are discussed in docs/benchmarks-peers.md. It installs the peers with apt-get, builds agglo's benchmarks (Release
# and -march=native), runs every case REPS times, one 20000-step run per invocation, interleaved round by round
# inside each scene block so that machine load hits every code alike, records `uptime` around each block, and
# prints the table: particle-steps per second (particles x steps / loop time), median and min-max of the runs.
#
# Usage (from anywhere, after scripts/install-deps.sh; as root or with sudo; 5 to 7 minutes of runs on 2 cores,
# plus the installation and the builds):
#   benchmarks/peers/run_side_by_side.sh
# Environment (defaults in brackets):
#   PEERS_DIR      the peers' decks and data, read only [shared/peers beside the repository]
#   WORK           scratch directory, emptied first [/tmp/agglo-peers]
#   BUILD_RELEASE  agglo Release build dir [<repo>/build/peers-release]
#   BUILD_NATIVE   agglo Release + AGGLO_NATIVE build dir [<repo>/build/peers-native]
#   STEPS [20000]  REPS [3]  JOBS [2]  SKIP_INSTALL [0] (1: the peers are installed already)
set -euo pipefail

repo=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
PEERS_DIR=${PEERS_DIR:-$repo/../shared/peers}
WORK=${WORK:-/tmp/agglo-peers}
BUILD_RELEASE=${BUILD_RELEASE:-$repo/build/peers-release}
BUILD_NATIVE=${BUILD_NATIVE:-$repo/build/peers-native}
STEPS=${STEPS:-20000}
REPS=${REPS:-3}
JOBS=${JOBS:-2}
SKIP_INSTALL=${SKIP_INSTALL:-0}

[ -f "$PEERS_DIR/bench.sh" ] || { echo "run_side_by_side: no bench.sh in PEERS_DIR=$PEERS_DIR" >&2; exit 1; }

if [ "$SKIP_INSTALL" != 1 ]; then
  SUDO=""
  [ "$(id -u)" -eq 0 ] || SUDO="sudo"
  $SUDO apt-get update -qq
  # python3-scipy: yade_bench.py finds scene B's bond pairs with cKDTree; time: bench.sh uses /usr/bin/time -v
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq lammps liggghts yade python3-numpy python3-scipy time
fi

cmake -S "$repo" -B "$BUILD_RELEASE" -DCMAKE_BUILD_TYPE=Release > /dev/null
cmake -S "$repo" -B "$BUILD_NATIVE" -DCMAKE_BUILD_TYPE=Release -DAGGLO_NATIVE=ON > /dev/null
for dir in "$BUILD_RELEASE" "$BUILD_NATIVE"; do
  cmake --build "$dir" --target bench_contacts bench_bonded_agglomerate -j"$JOBS" > /dev/null
done

# The shared folder is read only: work on a copy. Two fixes to the copy of bench.sh: it logs to runs/ without
# creating it (every case then fails to parse), and it hard-codes three repetitions per call, which would run each
# case three times back to back instead of interleaved with the other codes (BENCH_REPS selects the repetitions).
# And yade_bench.py looks for ../common next to __file__, which under `yade -x` is /usr/bin/yade: PEERS_COMMON
# (which the script reads) points it at the copy.
rm -rf "$WORK"
mkdir -p "$WORK/agglo"
cp -r "$PEERS_DIR" "$WORK/peers"
chmod -R u+w "$WORK/peers"
peers="$WORK/peers"
sed -i -e 's|^cd "$(dirname "$0")"$|cd "$(dirname "$0")" \&\& mkdir -p runs|' \
       -e 's|for rep in 1 2 3; do|for rep in ${BENCH_REPS:-1 2 3}; do|' "$peers/bench.sh"
grep -q 'mkdir -p runs' "$peers/bench.sh" && grep -q 'BENCH_REPS' "$peers/bench.sh" ||
  { echo "run_side_by_side: bench.sh is not the expected version; cannot patch it" >&2; exit 1; }
results="$peers/results.tsv"
load_log="$WORK/load.log"

# One agglo invocation = one timed run (--repeats 1), so its runs interleave with the peers' like theirs do.
# Rows go to the peers' results.tsv in its format (proc_wall_s, maxrss_kB: NA).
agglo_contacts() { # variant build_dir rep
  local out="$WORK/agglo/contacts_$1_r$3"
  "$2/benchmarks/bench_contacts" --steps "$STEPS" --repeats 1 --out "$out" \
    --loose "$peers/common/loose_cloud.txt" --dense "$peers/common/agglomerate425.txt" > "$out.log"
  /usr/bin/python3 - "$out/contacts.csv" "$1" "$3" >> "$results" << 'EOF'
import csv, sys
wanted = {('A', 'full (Hertz+damping+Mindlin+rolling A)'): 'A',
          ('B0', 'Hertz+damping+Mindlin, rolling none'): 'B0',
          ('B0', 'full (Hertz+damping+Mindlin+rolling A)'): 'B0+rolling'}
for r in csv.DictReader(open(sys.argv[1])):
    scene = wanted.get((r['scene'], r['law']))
    if scene:
        print('\t'.join(['agglo-' + sys.argv[2], scene, r['steps'], sys.argv[3], r['particles'], r['seconds'],
                         '%.4e' % float(r['particle_steps_per_s']), 'NA', 'NA', '%.3f' % float(r['contacts_per_particle'])]))
EOF
}
agglo_bonded() { # variant build_dir rep
  local out="$WORK/agglo/bonded_$1_r$3"
  "$2/benchmarks/bench_bonded_agglomerate" --steps "$STEPS" --repeats 1 --out "$out" \
    --data "$peers/common/agglomerate425" > "$out.log"
  /usr/bin/python3 - "$out/bonded_agglomerate.csv" "$1" "$3" >> "$results" << 'EOF'
import csv, sys
for r in csv.DictReader(open(sys.argv[1])):
    print('\t'.join(['agglo-' + sys.argv[2], 'B', r['steps'], sys.argv[3], r['particles'], r['seconds'],
                     '%.4e' % float(r['particle_steps_per_s']), 'NA', 'NA', 'broken_bonds=' + r['broken_bonds']]))
EOF
}
peer() { # "peer scene" rep; bench.sh carries on after a failed run, so check that the row it wrote has a rate
  BENCH_REPS=$2 PEERS_COMMON="$peers/common" bash "$peers/bench.sh" "$1 $STEPS" > /dev/null 2>&1
  tail -1 "$results" | awk -F'\t' '$7 == "" || $7 == "NA" {exit 1}' ||
    { echo "run_side_by_side: '$1' run $2 failed, see $peers/runs" >&2; exit 1; }
}
mark() { echo "$1 $(uptime)" | tee -a "$load_log"; }

echo -e "peer\tscene\tsteps\trep\tN\tloop_s\tparticle_steps_per_s\tproc_wall_s\tmaxrss_kB\tcontacts_per_particle" > "$results"
mark "before block A+B0:"
for rep in $(seq 1 "$REPS"); do
  agglo_contacts release "$BUILD_RELEASE" "$rep"
  agglo_contacts native "$BUILD_NATIVE" "$rep"
  for p in "lammps A" "liggghts A" "yade A" "lammps B0" "liggghts B0" "yade B0"; do peer "$p" "$rep"; done
  mark "  after round $rep of A+B0:"
done
mark "after block A+B0:"
mark "before block B:"
for rep in $(seq 1 "$REPS"); do
  agglo_bonded release "$BUILD_RELEASE" "$rep"
  agglo_bonded native "$BUILD_NATIVE" "$rep"
  for p in "lammps B" "yade B"; do peer "$p" "$rep"; done
  mark "  after round $rep of B:"
done
mark "after block B:"

echo
echo "machine: $(lscpu | sed -n 's/^Model name: *//p'), $(nproc) cores; $(g++ --version | head -1)"
echo "peers: $(dpkg-query -W -f='${Package} ${Version}; ' lammps liggghts yade)"
echo "raw runs: $results; agglo logs: $WORK/agglo; peer logs: $peers/runs; load: $load_log"
echo
/usr/bin/python3 - "$results" << 'EOF'
import csv, statistics, sys
runs = {}
for r in csv.DictReader(open(sys.argv[1]), delimiter='\t'):
    runs.setdefault((r['scene'], r['peer']), []).append(float(r['particle_steps_per_s']))
order = ['A', 'B0', 'B0+rolling', 'B']
codes = ['agglo-release', 'agglo-native', 'lammps', 'liggghts', 'yade']
print('| scene | code | runs | median particle-steps/s | min - max |')
print('| --- | --- | --- | --- | --- |')
for scene in order:
    for code in codes:
        v = runs.get((scene, code))
        if v:
            print('| %s | %s | %d | %.3g | %.3g - %.3g |' % (scene, code, len(v), statistics.median(v), min(v), max(v)))
EOF
