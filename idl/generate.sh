#!/usr/bin/env bash
# Generates C++ for rosidl-style IDL files with fastddsgen.
#   generate.sh <idl_root> <out_root> <stamp_file> <pkg/msg/Name.idl>...
# The code for idl_root/pkg/msg/Name.idl lands in out_root/pkg/msg/Name{,PubSubTypes}.{h,cxx}: a tree that
# mirrors the IDL tree, because generated code includes its dependencies as "pkg/msg/Name.h".
# fastddsgen writes the code of every included IDL next to the one it was asked for, so it is run only on
# the IDLs no other IDL includes (one JVM start each), in scratch folders, and every file it writes is
# moved to its package's folder. Files whose content did not change keep their timestamp.
set -euo pipefail
idl_root=$1; out_root=$2; stamp=$3; shift 3
scratch="$out_root/.scratch"
rm -rf "$scratch"; mkdir -p "$scratch"

declare -A pkg_of included
for rel in "$@"; do
  name=$(basename "$rel" .idl)
  [ -z "${pkg_of[$name]:-}" ] || { echo "IDL name $name is used twice" >&2; exit 1; }
  pkg_of[$name]=$(dirname "$rel")
  while read -r inc; do included[$inc]=1; done < <(sed -n 's/^#include "\(.*\)"/\1/p' "$idl_root/$rel")
done
roots=()
for rel in "$@"; do [ -n "${included[$rel]:-}" ] || roots+=("$rel"); done

gen_root() {
  local rel=$1 idl_root=$2 scratch=$3 work
  work="$scratch/$(echo "$rel" | tr '/' '_')"
  mkdir -p "$work"
  if ! fastddsgen -cs -typeros2 -replace -I "$idl_root" -d "$work" "$idl_root/$rel" >"$work.log" 2>&1 \
     || grep -qi "error" "$work.log"; then
    echo "fastddsgen failed on $rel:" >&2; cat "$work.log" >&2; return 1
  fi
}
export -f gen_root
jobs=$(nproc 2>/dev/null || echo 2)
printf '%s\n' "${roots[@]}" | xargs -P "$jobs" -I{} bash -c 'gen_root "$@"' _ {} "$idl_root" "$scratch"

for rel in "$@"; do
  name=$(basename "$rel" .idl); dir=$(dirname "$rel")
  mkdir -p "$out_root/$dir"
  for f in "$name.h" "$name.cxx" "${name}PubSubTypes.h" "${name}PubSubTypes.cxx"; do
    src=$(find "$scratch" -name "$f" -print -quit)
    [ -n "$src" ] || { echo "fastddsgen wrote no $f for $rel" >&2; exit 1; }
    cmp -s "$src" "$out_root/$dir/$f" || cp "$src" "$out_root/$dir/$f"
  done
done
rm -rf "$scratch"
touch "$stamp"
