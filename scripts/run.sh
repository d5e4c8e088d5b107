#!/bin/sh
# run.sh BINARY — `make run`: the daemon on 127.0.0.1:8080 with ./var/swkdd.db, in the
# foreground (Ctrl-C stops it gracefully). Extra arguments go to `swkdd serve`.
#
# The daemon requires API keys (secure by default, also on loopback). When the database
# holds no valid key yet — a fresh clone — an admin key is created and printed here,
# once: it is stored nowhere in clear (the database keeps a salted hash), so copy it.
# Lost it? Make another with `swkdd keys create` and revoke the old one. Passing
# --allow-anonymous skips all this (loopback only; the daemon refuses it elsewhere).
set -eu
BIN=${1:-build/swkdd}
[ $# -gt 0 ] && shift
mkdir -p var
DB=./var/swkdd.db
case " $* " in
*" --allow-anonymous "*) anonymous=1 ;;
*) anonymous=0 ;;
esac
if [ "$anonymous" = 0 ] &&
    ! "$BIN" keys list --db "$DB" --json 2>/dev/null | grep -q '"revoked_at": null'; then
    name="admin-$(date -u +%Y%m%d-%H%M%S)"
    key=$("$BIN" keys create --name "$name" --role admin --db "$DB" 2>/dev/null)
    cat <<EOF

swkdd: $DB has no API key yet, so an admin key named "$name" was made:

    export SWKDD_API_KEY=$key

It is shown only this once. Send it as "Authorization: Bearer \$SWKDD_API_KEY" (the
swkdd command line reads \$SWKDD_API_KEY), or paste it into the intranet page at
http://127.0.0.1:8080/. Keys for people and programs:
    $BIN keys create --name NAME --role reader|writer|admin --db $DB

EOF
fi
exec "$BIN" serve --listen 127.0.0.1:8080 --db "$DB" "$@"
