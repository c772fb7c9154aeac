#!/usr/bin/env bash
# Builds the playground as a static site for any host (GitHub Pages, a university web space,
# nginx, Apache, Netlify): the page, the wasm package, and every JS, CSS, JSON, HTML, wasm, PNG
# and SVG file under www/ (the pretrained walker, the report's data), in the repo's own layout
# (OUT/index.html, OUT/www/...) so no path in the page changes. Beside each compressible file go a
# `gzip -9 -n` and a `brotli -q 11` copy (.gz, .br) for hosts that serve them as they are (nginx
# gzip_static / brotli_static, Apache MultiViews), and OUT/.nojekyll so GitHub Pages serves the
# tree untouched. OUT/sw.js (the service worker that isolates the page where the host sends no
# COOP/COEP headers) and OUT/_headers (the headers, for hosts that read that file) sit beside
# index.html. Cargo runs offline: once the crates are fetched (the first run does that, the
# only network step) the build needs no network.
# Usage: scripts/build-site.sh [OUT]   (default dist/; OUT is replaced as a whole)
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-dist}
out=${out%/}
start=$SECONDS
log() { printf '[build-site] %s\n' "$*" >&2; }

bash scripts/setup.sh
export PATH="$HOME/.cargo/bin:$PATH"

# Refuse to replace a directory this script did not write (its .nojekyll marks it).
if [[ -e "$out" && -n "$(ls -A "$out" 2>/dev/null)" && ! -e "$out/.nojekyll" ]]; then
  log "$out exists and is not a site this script wrote (no .nojekyll); not replacing it"
  exit 1
fi

export CARGO_NET_OFFLINE=true
# The crates of a wasm build and of its build scripts (the host's), not every platform's.
fetch=(cargo fetch --target wasm32-unknown-unknown --target "$(rustc -vV | sed -n 's/^host: //p')")
if ! "${fetch[@]}" --quiet 2>/dev/null; then
  log "fetching the crates once (the only step that needs the registry)"
  CARGO_NET_OFFLINE=false "${fetch[@]}"
fi
wasm-pack build --target web --release --out-dir www/pkg --no-pack

# Build beside OUT, then swap it in, so a server already serving OUT never sees half a site.
tmp=$(mktemp -d "$out.new.XXXXXX")
trap 'rm -rf "$tmp"' EXIT
cp index.html sw.js "$tmp/"
# Hosts that read a _headers file (Netlify, Cloudflare Pages) isolate the page with it; the rest
# get the same headers from sw.js (www/isolation.js).
printf '/*\n  Cross-Origin-Opener-Policy: same-origin\n  Cross-Origin-Embedder-Policy: require-corp\n  Cross-Origin-Resource-Policy: same-origin\n' > "$tmp/_headers"
find www -type f \( -name '*.js' -o -name '*.css' -o -name '*.json' -o -name '*.html' \
    -o -name '*.wasm' -o -name '*.png' -o -name '*.svg' \) \
  ! -path '*/.*' ! -path 'www/pkg/package.json' ! -name '*.test.*' ! -name '*.spec.*' -print0 \
  | xargs -0 cp --parents -t "$tmp"
touch "$tmp/.nojekyll"
chmod -R u=rwX,go=rX "$tmp"   # mktemp's 700 would follow the site through rsync -a / scp -p

# Precompressed copies; both cores, largest first, so the wasm's brotli starts at once.
find "$tmp" -type f \( -name '*.html' -o -name '*.js' -o -name '*.css' -o -name '*.json' \
    -o -name '*.wasm' -o -name '*.svg' \) -printf '%s %p\n' | sort -rn | cut -d' ' -f2- \
  | tr '\n' '\0' | xargs -0 -P 2 -n 1 sh -c 'gzip -9 -n -k -f "$1" && brotli -q 11 -w 24 -k -f "$1"' sh

if [[ -e "$out" ]]; then
  mv "$out" "$tmp.old"
  mv "$tmp" "$out"
  rm -rf "$tmp.old"
else
  mv "$tmp" "$out"
fi
trap - EXIT

# What was written: each file of the page with its compressed sizes, then the totals.
(
  cd "$out"
  find . -type f ! -name '*.gz' ! -name '*.br' ! -name .nojekyll -printf '%P\n' | sort | while read -r f; do
    gz=-; br=-
    [[ -e "$f.gz" ]] && gz=$(stat -c %s "$f.gz")
    [[ -e "$f.br" ]] && br=$(stat -c %s "$f.br")
    printf '%s %s %s %s\n' "$f" "$(stat -c %s "$f")" "$gz" "$br"
  done
) | awk -v out="$out/" -v secs=$((SECONDS - start)) '
  function mb(b) { return sprintf("%.2f MB", b / 1e6) }
  { printf "  %-40s %10s B raw %10s B gz %10s B br\n", $1, $2, $3, $4
    n++; raw += $2; gz += ($3 == "-" ? $2 : $3); br += ($4 == "-" ? $2 : $4)
    if ($3 != "-") c++
    if ($1 ~ /\.wasm$/) wasm = sprintf("%s: %s raw, %s gzip, %s brotli", $1, mb($2), mb($3), mb($4)) }
  END {
    printf "wrote %s: %d files of the page (%d with .gz and .br copies beside them, and .nojekyll)\n", out, n, c
    printf "  the page raw %s; as sent compressed %s with gzip, %s with brotli\n", mb(raw), mb(gz), mb(br)
    printf "  %s\n", wasm
    printf "  built in %d s\n", secs }'
