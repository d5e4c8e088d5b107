#!/bin/sh
# docs_links.test.sh — every relative link of the documentation leads somewhere.
#
# For README.md, CHANGES.md and docs/*.md: each Markdown link or image `](TARGET)` outside
# code blocks that is not a URL (http:, https:, mailto:) must name a file or folder that
# exists, relative to the linking file, and a `#anchor` must be the id of a heading of the
# target file (or of the linking file, for `](#anchor)`), by GitHub's rule: lower case,
# punctuation dropped, spaces to hyphens, a repeated heading's id suffixed -1, -2, ...
# First the checker itself is run on a page with one good and two broken links, so that a
# checker that can no longer fail fails here.
# Runs from the repo root.
pass=0; fail=0
ok()  { pass=$((pass + 1)); }
bad() { fail=$((fail + 1)); echo "FAIL: $*" >&2; }
T=$(mktemp -d) || exit 1
trap 'rm -rf "$T"' EXIT

# FILE: the id of each of its headings, one a line.
heading_ids() {
    awk '/^(```|~~~)/ { code = !code; next } !code && /^#+ / { sub(/^#+ +/, ""); print }' "$1" |
        sed -e 's/`//g' | tr 'A-Z' 'a-z' |
        sed -e 's/–//g; s/—//g; s/→//g; s/≤//g; s/≥//g; s/×//g; s/·//g; s/²//g' \
            -e "s/[][!\"#\$%&'()*+,./:;<=>?@\\\\^{|}~]//g" -e 's/ /-/g' |
        awk '{ n = seen[$0]++; if (n) print $0 "-" n; else print }'
}

# FILE: "LINE TARGET" for each link outside code blocks and code spans.
links_of() {
    awk '/^(```|~~~)/ { code = !code; next }
         !code {
             line = $0; gsub(/`[^`]*`/, "", line)
             while (match(line, /\]\([^) ]*/)) {
                 print NR, substr(line, RSTART + 2, RLENGTH - 2)
                 line = substr(line, RSTART + RLENGTH)
             }
         }' "$1"
}

# FILE: checks its links; prints one FAIL line per broken one; returns how many broke.
check_links() {
    file=$1; dir=$(dirname "$file"); broken=0
    links_of "$file" >"$T/links"
    while read -r line target; do
        case $target in http:* | https:* | mailto:* | "") continue ;; esac
        path=${target%%#*}; anchor=
        case $target in *"#"*) anchor=${target#*#} ;; esac
        if [ -z "$path" ]; then dest=$file; else dest=$dir/$path; fi
        if [ ! -e "$dest" ]; then
            echo "FAIL: $file:$line: $target: no such file" >&2; broken=$((broken + 1)); continue
        fi
        if [ -n "$anchor" ]; then
            case $dest in
            *.md) if ! heading_ids "$dest" | grep -qxF -- "$anchor"; then
                      echo "FAIL: $file:$line: $target: no heading with that id" >&2
                      broken=$((broken + 1)); continue
                  fi ;;
            esac
        fi
        pass=$((pass + 1))
    done <"$T/links"
    return "$broken"
}

# ---- the checker catches a broken link ------------------------------------------------
mkdir -p "$T/page"
cat >"$T/page/a.md" <<'EOF'
# A page

## Its second part (2026-12-24)

[good](#its-second-part-2026-12-24), [gone](missing.md), [no anchor](a.md#nowhere),
`[in code](missing-too.md)`, [web](https://example.org/x)
EOF
saved=$pass
check_links "$T/page/a.md" 2>"$T/self.err"; n=$?
pass=$saved
if [ "$n" -eq 2 ] && grep -q "missing.md: no such file" "$T/self.err" &&
    grep -q "a.md#nowhere: no heading" "$T/self.err"; then ok; else
    bad "the checker finds the 2 broken links of a test page (found $n: $(cat "$T/self.err"))"
fi

# ---- the documentation ------------------------------------------------------------------
for f in README.md CHANGES.md docs/*.md; do
    [ -f "$f" ] || { bad "$f: missing"; continue; }
    check_links "$f" || fail=$((fail + $?))
done

echo "docs_links: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
