#!/usr/bin/env bash
# Fuzzes the readers with libFuzzer (clang, address + undefined sanitizers): the case reader and
# scene validation, the mesh readers, the checkpoint reader and the result reader.
#
#   scripts/fuzz.sh [SECONDS_PER_TARGET] [TARGETS...]     (default 600 s each; all four targets)
#
# Builds the preset `fuzz` (build/fuzz), makes seed corpora from the project's own files (the
# case files, meshes written here, a checkpoint and a result of a small run of the release build),
# runs each target for the given time and prints a line per target: executions, coverage and
# findings. A finding is a file in build/fuzz/findings/<target>/ (crash-*, leak-*, timeout-*): turn
# each into a regression test. Exit status 1 when any target has a finding.
set -euo pipefail
cd "$(dirname "$0")/.."
secs=${1:-600}
shift || true
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=(case mesh checkpoint result)

cmake --preset fuzz >/dev/null
cmake --build --preset fuzz
[ -x build/release/apps/shapestudy ] || { cmake --preset release >/dev/null; cmake --build --preset release --target shapestudy; }

root=build/fuzz/corpus
mkdir -p "$root"/{case,mesh,checkpoint,result}
# Cases: the built-in and example case files.
cp cases/*.toml "$root/case/"
# Meshes: a cube in each format (first byte: format 0 obj, 1 off, 2 stl; +4: closed surface needed).
/usr/bin/python3 - "$root/mesh" <<'PY'
import struct, sys
d = sys.argv[1]
v = [(x, y, z) for z in (0, 1) for y in (0, 1) for x in (0, 1)]
f = [(0, 2, 3, 1), (4, 5, 7, 6), (0, 1, 5, 4), (2, 6, 7, 3), (0, 4, 6, 2), (1, 3, 7, 5)]
obj = "".join(f"v {a} {b} {c}\n" for a, b, c in v) + "".join("f " + " ".join(str(i + 1) for i in q) + "\n" for q in f)
off = f"OFF\n{len(v)} {len(f)} 0\n" + "".join(f"{a} {b} {c}\n" for a, b, c in v) + "".join("4 " + " ".join(map(str, q)) + "\n" for q in f)
tris = [(q[0], q[1], q[2]) for q in f] + [(q[0], q[2], q[3]) for q in f]
stl = "solid cube\n" + "".join("facet normal 0 0 0\nouter loop\n" + "".join(f"vertex {a} {b} {c}\n" for a, b, c in (v[i] for i in t)) + "endloop\nendfacet\n" for t in tris) + "endsolid cube\n"
binstl = b" " * 80 + struct.pack("<I", len(tris)) + b"".join(struct.pack("<12fH", 0, 0, 0, *[c for i in t for c in v[i]], 0) for t in tris)
for name, tag, data in [("cube.obj", 4, obj.encode()), ("cube.off", 5, off.encode()),
                        ("cube.stl", 6, stl.encode()), ("cube_bin.stl", 6, binstl), ("open.obj", 0, obj.encode())]:
    open(f"{d}/{name}", "wb").write(bytes([tag]) + data)
PY
# A checkpoint (its payload, with the raw file too) and a result of a small run.
tmp=$(mktemp -d)
app=build/release/apps/shapestudy
"$app" --device II --particles 30 --seed 1 --threads 1 --quiet --stop-after 400 --checkpoint "$tmp/c.ckpt" --out "$tmp/r.h5" >/dev/null || true
"$app" --device II --particles 30 --seed 1 --threads 1 --quiet --out "$tmp/r.h5" >/dev/null
/usr/bin/python3 - "$tmp/c.ckpt" "$root/checkpoint" <<'PY'
import sys
b = open(sys.argv[1], "rb").read()
open(sys.argv[2] + "/payload", "wb").write(b"\x00" + b[16:-8])
open(sys.argv[2] + "/raw", "wb").write(b"\x01" + b)
PY
cp "$tmp/r.h5" "$root/result/r.h5"
rm -rf "$tmp"

status=0
for t in "${targets[@]}"; do
  out=build/fuzz/findings/$t
  mkdir -p "$out" "build/fuzz/work/$t"
  log=build/fuzz/$t.log
  echo "fuzz_$t: $secs s ..."
  build/fuzz/fuzz/fuzz_$t "build/fuzz/work/$t" "$root/$t" -max_total_time="$secs" -timeout=20 \
    -rss_limit_mb=4096 -artifact_prefix="$out/" -print_final_stats=1 >"$log" 2>&1 || true
  execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' || echo 0)
  cov=$(grep -o 'cov: [0-9]*' "$log" | tail -1 | grep -o '[0-9]*' || echo 0)
  found=$(ls "$out" 2>/dev/null | wc -l)
  echo "fuzz_$t: $execs executions in $secs s, coverage $cov edges, $found findings (log $log)"
  [ "$found" -eq 0 ] || status=1
done
exit $status
