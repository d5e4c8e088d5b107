#!/bin/sh
# swkdd-keys-from-secrets DB [DIR] — stores the API keys found in secret files.
#
# Each file DIR/key.ROLE.NAME (DIR defaults to /run/secrets, where Docker mounts
# secrets) holds one key on its first line. It is stored with
#   swkdd keys create --name NAME --role ROLE --db DB --key-file FILE
# which keeps only a salted hash of it and does nothing when NAME already has this key,
# so running this at every start is safe. docker/compose.yaml runs it (the `keys`
# service) before the daemon starts. Keys are never printed.
# Removing a file does not revoke its key: `swkdd keys revoke` does (docs/operations.md).
set -eu
DB=${1:?usage: swkdd-keys-from-secrets DB [DIR]}
DIR=${2:-/run/secrets}
SWKDD=${SWKDD:-swkdd}
if ! "$SWKDD" keys create --help 2>&1 | grep -q -- "--key-file"; then
    echo "swkdd-keys-from-secrets: this swkdd cannot store a key from a file (keys create" \
        "--key-file); create keys with: swkdd keys create --name NAME --role ROLE --db $DB" >&2
    exit 1
fi
n=0
for f in "$DIR"/key.*.*; do
    [ -e "$f" ] || continue
    base=${f##*/}
    rest=${base#key.}
    role=${rest%%.*}
    name=${rest#*.}
    case $role in
    reader | writer | admin) ;;
    *)
        echo "swkdd-keys-from-secrets: $base: the role must be reader, writer or admin" >&2
        exit 2
        ;;
    esac
    "$SWKDD" keys create --name "$name" --role "$role" --db "$DB" --key-file "$f"
    n=$((n + 1))
done
if [ "$n" -eq 0 ]; then
    echo "swkdd-keys-from-secrets: no key files $DIR/key.ROLE.NAME: the daemon needs at least one key" >&2
    exit 1
fi
echo "swkdd-keys-from-secrets: $n keys stored in $DB"
