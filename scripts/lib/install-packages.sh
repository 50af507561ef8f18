# install_packages NAME [--check] PACKAGE...: installs the Debian packages that are missing, as
# root or through sudo; returns at once when none is. NAME prefixes the messages. With
# --check, lists the missing ones and returns 1 if any. Sourced by scripts/install-deps.sh and
# scripts/slurm/install-slurm.sh.
install_packages() {
  local name=$1
  shift
  local check=0
  if [[ ${1:-} == --check ]]; then check=1; shift; fi
  local missing=() p
  for p in "$@"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  if ((check)); then
    if ((${#missing[@]})); then printf 'missing: %s\n' "${missing[*]}"; return 1; fi
    echo "all dependencies installed"
    return 0
  fi
  if ((${#missing[@]} == 0)); then
    echo "$name: all $# packages present"
    return 0
  fi
  local sudo=""
  if [[ $(id -u) -ne 0 ]]; then
    if command -v sudo >/dev/null; then sudo=sudo; else
      echo "$name: need root to install: ${missing[*]}" >&2
      return 1
    fi
  fi
  echo "$name: installing ${#missing[@]} packages: ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  $sudo apt-get update -qq  # a fresh machine has no package list
  $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
  echo "$name: done"
}
