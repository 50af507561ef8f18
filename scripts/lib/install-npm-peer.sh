# install_npm_peer NAME SRC DEST PACKAGE FILE...: installs a test peer's pinned npm packages
# (SRC/package.json and SRC/package-lock.json, with `npm ci`) and its scripts (FILE..., from SRC)
# into DEST, from the npm registry; nothing is vendored. Returns at once when DEST was already
# installed from this lock file. NAME prefixes the messages; PACKAGE is the one whose version the
# last line reports. Sourced by scripts/mavlink/install.sh and scripts/mcap/install.sh.
install_npm_peer() {
  local name=$1 src=$2 dest=$3 package=$4
  shift 4
  command -v npm >/dev/null || { echo "$name: npm is not installed (scripts/install-deps.sh installs nodejs)"; return 1; }
  mkdir -p "$dest"
  local f
  for f in package.json package-lock.json "$@"; do cp "$src/$f" "$dest/"; done
  if [[ -f $dest/node_modules/.package-lock.json ]] && cmp -s "$src/package-lock.json" "$dest/.installed-lock.json"; then
    return 0  # already installed from this lock file
  fi
  (cd "$dest" && npm ci --no-audit --no-fund --loglevel=error)
  cp "$src/package-lock.json" "$dest/.installed-lock.json"
  echo "$name: $package $(cd "$dest" && node -p "require('./node_modules/$package/package.json').version") in $dest"
}
