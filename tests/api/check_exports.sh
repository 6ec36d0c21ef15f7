#!/usr/bin/env bash
# libinterplay.so exports the API and nothing else: every defined dynamic symbol (nm -D) must be a
# C function of interplay_c.h, a member of interplay::Engine, interplay::version or
# interplay::toString, or the typeinfo/vtable of one of the public exception classes; and the API
# must be there. Usage: check_exports.sh PATH_TO_LIBINTERPLAY_SO
set -euo pipefail
lib="$1"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
nm -D --defined-only "$lib" | awk '{ $1 = ""; $2 = ""; sub(/^  /, ""); print }' | c++filt > "$tmp/all.txt"
allowed='^(interplay_[a-z_]+|interplay::Engine::.*|interplay::version\(\)|interplay::toString\(interplay::Influence\)|(typeinfo|typeinfo name|vtable) for interplay::(Error|MapError|InputError|GeometryError))$'
# The version nodes the linker adds are not code.
grep -v -E '^(_init|_fini)$' "$tmp/all.txt" > "$tmp/symbols.txt" || true
if grep -v -E "$allowed" "$tmp/symbols.txt" > "$tmp/internal.txt"; then
  echo "FAIL: $(wc -l < "$tmp/internal.txt") internal symbol(s) exported by $lib, e.g.:" >&2
  head -20 "$tmp/internal.txt" >&2
  exit 1
fi
status=0
for want in interplay_create interplay_destroy interplay_update interplay_predict interplay_last_error \
            'interplay::Engine::update(double, std::span<interplay::Measurement const, 18446744073709551615ul>)' \
            'interplay::version()' 'typeinfo for interplay::InputError'; do
  if ! grep -qxF "$want" "$tmp/symbols.txt"; then echo "FAIL: $lib does not export $want" >&2; status=1; fi
done
[ "$status" -eq 0 ] && echo "exports: $(wc -l < "$tmp/symbols.txt") symbols, all of the API"
exit "$status"
