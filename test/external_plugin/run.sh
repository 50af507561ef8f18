#!/usr/bin/env bash
# Installs skyfix from BUILD_DIR into a fresh prefix, builds this directory's plugin against
# the installed package (find_package(skyfix)), loads it through SKYFIX_PLUGIN_PATH with the
# installed skyfix, and checks the pipeline's output.
set -euo pipefail
build_dir=$1
here=$(cd "$(dirname "$0")" && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cmake --install "$build_dir" --prefix "$work/prefix" >/dev/null
cmake -S "$here" -B "$work/build" -G Ninja -DCMAKE_PREFIX_PATH="$work/prefix" >/dev/null
cmake --build "$work/build" >/dev/null
cp "$here/pipeline.toml" "$work/"
SKYFIX_PLUGIN_PATH="$work/build/plugins" "$work/prefix/bin/skyfix" describe scale | grep -q "multiplies a scalar"
SKYFIX_PLUGIN_PATH="$work/build/plugins" "$work/prefix/bin/skyfix" run "$work/pipeline.toml"
expected=$'timestamp_ns,value\n0,0\n100000000,0.30000000000000004\n200000000,0.6000000000000001'
actual=$(head -4 "$work/out.csv")
if [[ "$actual" != "$expected" ]]; then
  echo "unexpected output:"; echo "$actual"; exit 1
fi
rows=$(($(wc -l < "$work/out.csv") - 1))
[[ $rows -eq 10 ]] || { echo "expected 10 rows, got $rows"; exit 1; }
echo "out-of-tree plugin: built against the installed package, loaded, ran: ok"
