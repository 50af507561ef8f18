#!/usr/bin/env bash
# Installs skyfix from BUILD_DIR into a fresh prefix, builds this directory's plugins against
# the installed package (find_package(skyfix)), loads them through SKYFIX_PLUGIN_PATH with the
# installed skyfix, and checks: the scale pipeline's output; the kaze feature plugin in
# `skyfix bench` beside SIFT; a map database of kaze features, localized against with kaze
# frames and refused to SIFT frames.
set -euo pipefail
build_dir=$1
here=$(cd "$(dirname "$0")" && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cmake --install "$build_dir" --prefix "$work/prefix" >/dev/null
cmake -S "$here" -B "$work/build" -G Ninja -DCMAKE_PREFIX_PATH="$work/prefix" >/dev/null
cmake --build "$work/build" >/dev/null
cp "$here/pipeline.toml" "$here/bench.toml" "$here/world.toml" "$work/"
export SKYFIX_PLUGIN_PATH="$work/build/plugins"
skyfix="$work/prefix/bin/skyfix"
"$skyfix" describe scale | grep -q "multiplies a scalar"
"$skyfix" run "$work/pipeline.toml"
expected=$'timestamp_ns,value\n0,0\n100000000,0.30000000000000004\n200000000,0.6000000000000001'
actual=$(head -4 "$work/out.csv")
if [[ "$actual" != "$expected" ]]; then
  echo "unexpected output:"; echo "$actual"; exit 1
fi
rows=$(($(wc -l < "$work/out.csv") - 1))
[[ $rows -eq 10 ]] || { echo "expected 10 rows, got $rows"; exit 1; }
echo "out-of-tree plugin: built against the installed package, loaded, ran: ok"

# The kaze plugin in the bench, beside SIFT, ORB and AKAZE, through the installed skyfix; found
# through the bench config's [plugins] path.
env -u SKYFIX_PLUGIN_PATH "$skyfix" bench "$work/bench.toml" -q
csv="$work/bench_out/results.csv"
for cell in 'kaze,bf,ransac' 'kaze,naive,ransac' 'sift,bf,ransac' 'orb,bf,ransac' 'akaze,bf,ransac'; do
  grep -q "^\"small\",$cell," "$csv" || { echo "no row $cell in results.csv:"; cat "$csv"; exit 1; }
done
grep -q "kaze + bf + ransac" "$work/bench_out/results.md" || { echo "no kaze row in results.md"; exit 1; }
grep -q '^"small",kaze,' "$work/bench_out/rotation.csv" || { echo "no kaze rows in rotation.csv"; exit 1; }
for p in rate error time rotation; do
  [[ -s "$work/bench_out/plots/$p.png" ]] || { echo "no plots/$p.png"; exit 1; }
done
# KAZE localizes the simulator's frames (rate column 7), with no false fix (column 8).
awk -F, '$2 == "kaze" && $3 == "bf" { if ($7 < 0.8 || $8 != 0) { print "kaze: rate " $7 ", false " $8; exit 1 } }' "$csv"
echo "out-of-tree feature plugin in skyfix bench: ok"

# A map of kaze features; kaze frames localize on it, SIFT frames are refused.
(cd "$work" && "$skyfix" simulate -q world.toml)
"$skyfix" db build -q --map "$work/ds/world.tif" --tile 512 --features kaze --set threshold=0.001 --out "$work/kaze.db"
"$skyfix" db info "$work/kaze.db" | grep -q "^features: kaze$" || { "$skyfix" db info "$work/kaze.db"; exit 1; }
"$skyfix" queries --map "$work/ds/world.tif" --out "$work/q" --count 4 --size 320 --scale-min 0.9 --scale-max 1.1 2>/dev/null
"$skyfix" locate --map "$work/kaze.db" --images "$work/q" --out "$work/kaze.csv" --set features.type=kaze 2>/dev/null
ok=$(grep -c ',ok,' "$work/kaze.csv" || true)
[[ $ok -ge 3 ]] || { echo "kaze map: $ok of 4 frames localized"; cat "$work/kaze.csv"; exit 1; }
if out=$("$skyfix" locate --map "$work/kaze.db" --images "$work/q" --out "$work/sift.csv" 2>&1); then
  echo "SIFT frames on a kaze map were not refused"; exit 1
fi
grep -q "the map holds kaze (extended=false upright=false) features but the frames. are sift" <<<"$out" || { echo "unexpected refusal: $out"; exit 1; }
echo "out-of-tree feature plugin in skyfix db build and tile_matcher: ok"
