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
  mkdir -p "$work/out"
  # Each run reads its own copy of the IDL tree, so nothing it writes beside an IDL is shared.
  cp -r "$idl_root" "$work/idl"
  if ! (cd "$work" && fastddsgen -cs -typeros2 -replace -I "$work/idl" -d "$work/out" "$work/idl/$rel") >"$work.log" 2>&1 \
     || grep -qi "error" "$work.log"; then
    echo "fastddsgen failed on $rel:" >&2; cat "$work.log" >&2; return 1
  fi
}
export -f gen_root
# One run at a time: parallel fastddsgen runs that include the same IDL fail now and then even in
# separate folders (a shared temporary file; "mismatched input '<EOF>'" on the included IDL).
jobs=1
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
