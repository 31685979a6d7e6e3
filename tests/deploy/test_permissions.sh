#!/usr/bin/env bash
# Every pipeline topic (common/dds/topics.hpp) may be published by some DDS Security identity
# (the publishes() table of deploy/security/make-pki.sh): a topic added without its permission
# makes its writer fail to start under DDS Security.
#   test_permissions.sh
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
topics=$(sed -n '/^namespace topics {/,/^}  \/\/ namespace topics/p' "$root/common/dds/topics.hpp" |
         grep -oE '\{"[a-z_/]+", QosProfile' | sed -E 's/^\{"([^"]+)".*/\1/')
[ -n "$topics" ] || { echo "FAIL: no topics read from common/dds/topics.hpp" >&2; exit 1; }
table=$(sed -n '/^publishes() {/,/^}/p' "$root/deploy/security/make-pki.sh")
missing=()
for t in $topics; do
  [ "$t" = diagnostics ] && continue  # every identity publishes its own diagnostics
  grep -qE "[\" ]$t[\" ]" <<< "$table" || missing+=("$t")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "FAIL: no identity may publish: ${missing[*]} (add them to publishes() in deploy/security/make-pki.sh)" >&2
  exit 1
fi
echo "every one of $(wc -w <<< "$topics") pipeline topics has an identity that may publish it"
