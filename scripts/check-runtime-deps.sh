#!/bin/sh
# check-runtime-deps.sh BINARY [LIST] — does the runtime package list cover the binary?
#
# Every shared library the binary loads (ldd) is mapped to the Debian package that owns
# it (dpkg -S). A library the binary links directly (ELF NEEDED) must come from a package
# named in LIST (default docker/runtime-packages.txt); any other library must come from a
# package apt installs along with them (the Depends / Pre-Depends closure of LIST, read
# from the local dpkg database). Prints one line per library; exits 1 naming what is
# missing. Needs the packages installed here, as in the image's build stage.
set -eu
BIN=${1:?usage: check-runtime-deps.sh BINARY [LIST]}
LIST=${2:-$(dirname "$0")/../docker/runtime-packages.txt}
[ -x "$BIN" ] || { echo "check-runtime-deps: $BIN is not an executable" >&2; exit 1; }
[ -r "$LIST" ] || { echo "check-runtime-deps: cannot read $LIST" >&2; exit 1; }
W=$(mktemp -d)
trap 'rm -rf "$W"' EXIT

sed 's/#.*//' "$LIST" | tr -s ' \t' '\n' | sed '/^$/d' | sort -u >"$W/listed"

# Everything installed, once: package, status, provides, depends + pre-depends.
dpkg-query -W -f='${Package}\t${Status}\t${Provides}\t${Depends}, ${Pre-Depends}\n' >"$W/db"

# The closure of the listed packages under Depends and Pre-Depends ("a (>= 1) | b:any"
# keeps every installed alternative; a virtual name means the packages providing it).
awk -F '\t' -v listed="$W/listed" '
    function names(field, out,    n, i, parts, x) {
        gsub(/\([^)]*\)/, "", field); gsub(/:[a-z0-9]+/, "", field); gsub(/[ \t]/, "", field)
        gsub(/\|/, ",", field)
        n = split(field, parts, ",")
        for (i = 1; i <= n; i++) if (parts[i] != "") out[parts[i]] = 1
    }
    $2 ~ /install ok installed/ {
        inst[$1] = 1; deps[$1] = $4
        delete pv; names($3, pv)
        for (x in pv) prov[x] = prov[x] " " $1
    }
    END {
        while ((getline pkg < listed) > 0) { seen[pkg] = 1; queue[++q] = pkg }
        for (h = 1; h <= q; h++) {
            delete d; names(deps[queue[h]], d)
            for (x in d) {
                m = 0
                if (x in inst) cand[++m] = x
                if (x in prov) { k = split(prov[x], pp, " "); for (j = 1; j <= k; j++) cand[++m] = pp[j] }
                for (j = 1; j <= m; j++) if (!(cand[j] in seen)) { seen[cand[j]] = 1; queue[++q] = cand[j] }
            }
        }
        for (x in seen) print x
    }' "$W/db" | sort -u >"$W/closure"

objdump -p "$BIN" | awk '$1 == "NEEDED" { print $2 }' | sort -u >"$W/needed"
ldd "$BIN" >"$W/ldd" || { echo "check-runtime-deps: ldd $BIN failed" >&2; exit 1; }
missing=0
if grep -q "not found" "$W/ldd"; then
    grep "not found" "$W/ldd" | sed 's/^/MISSING here: /' >&2
    missing=1
fi
awk '$2 == "=>" && $3 ~ /^\// { print $1, $3 }' "$W/ldd" >"$W/libs"
# Candidate paths per library: dpkg records /lib or /usr/lib, whichever the package
# shipped, and ldd may show either (merged /usr) or an alternatives link.
while read -r soname path; do
    real=$(readlink -f "$path")
    for p in "$path" "$real" "${path#/usr}" "${real#/usr}" "/usr$path" "/usr$real"; do
        echo "$soname $p"
    done
done <"$W/libs" >"$W/candidates"
# shellcheck disable=SC2046 # one path per word on purpose
dpkg-query -S $(awk '{ print $2 }' "$W/candidates" | sort -u) 2>/dev/null |
    awk '{ i = index($0, ": /"); pk = substr($0, 1, i - 1); sub(/[:,].*/, "", pk);
           print substr($0, i + 2), pk }' >"$W/owners" || true
awk 'NR == FNR { own[$1] = $2; next } !($1 in pkg) && ($2 in own) { pkg[$1] = own[$2] }
     { if (!($1 in order)) order[$1] = ++n; names[n] = $1 }
     END { for (i = 1; i <= n; i++) print names[i], (names[i] in pkg) ? pkg[names[i]] : "-" }' \
    "$W/owners" "$W/candidates" >"$W/libpkg"
while read -r soname pkg; do
    if [ "$pkg" = "-" ]; then
        echo "UNKNOWN: $soname belongs to no installed package" >&2
        missing=1
    elif grep -qx "$soname" "$W/needed"; then
        if grep -qx "$pkg" "$W/listed"; then
            echo "ok  $soname  $pkg (listed)"
        else
            echo "MISSING: $soname is linked directly; add its package $pkg to $LIST" >&2
            missing=1
        fi
    elif grep -qx "$pkg" "$W/closure"; then
        echo "ok  $soname  $pkg (dependency)"
    else
        echo "MISSING: $soname comes from $pkg, which nothing in $LIST depends on" >&2
        missing=1
    fi
done <"$W/libpkg"
[ "$missing" -eq 0 ] || exit 1
echo "check-runtime-deps: $(wc -l <"$W/libs") libraries, all from $(wc -l <"$W/listed") listed packages and their dependencies"
