-- 002_auth_audit.sql — API keys (who may do what) and the audit log (who did what).
--
-- Applied by store/store.c when PRAGMA user_version < 2, in one transaction with the
-- user_version bump, like 001. The audit tables are append-only: triggers refuse every
-- UPDATE and DELETE, so neither the API nor a stray `sqlite3` session can rewrite the
-- chain of custody (dropping the table needs deliberate DDL on the file, which an
-- operator's file permissions and backups guard). Audit rows name skulls by id only and
-- have no foreign key to them: a deleted skull keeps its trail.

-- One API key. Only a salted hash of the key is stored (see store/apikeys.c); `prefix`
-- is the key's first characters after "swk_", random and not secret, so a request's key
-- is found with one indexed lookup. Keys are revoked, never deleted, and names are never
-- reused, so every audit row's key name stays unambiguous.
CREATE TABLE api_keys (
    id         INTEGER PRIMARY KEY,
    name       TEXT NOT NULL UNIQUE CHECK (length(name) BETWEEN 1 AND 48),
    role       TEXT NOT NULL CHECK (role IN ('reader', 'writer', 'admin')),
    prefix     TEXT NOT NULL UNIQUE,
    salt       TEXT NOT NULL CHECK (length(salt) = 32),   -- 16 bytes, hex
    hash       TEXT NOT NULL CHECK (length(hash) = 64),   -- SHA-256(salt || key), hex
    created_at TEXT NOT NULL,
    revoked_at TEXT
);

CREATE TRIGGER api_keys_no_delete BEFORE DELETE ON api_keys
BEGIN
    SELECT RAISE(ABORT, 'api keys are revoked, never deleted');
END;

-- The only change a key may undergo is its revocation, once.
CREATE TRIGGER api_keys_revoke_only BEFORE UPDATE ON api_keys
WHEN OLD.revoked_at IS NOT NULL OR NEW.revoked_at IS NULL
     OR NEW.id IS NOT OLD.id OR NEW.name IS NOT OLD.name OR NEW.role IS NOT OLD.role
     OR NEW.prefix IS NOT OLD.prefix OR NEW.salt IS NOT OLD.salt OR NEW.hash IS NOT OLD.hash
     OR NEW.created_at IS NOT OLD.created_at
BEGIN
    SELECT RAISE(ABORT, 'an api key can only be revoked');
END;

-- One audited action. id is the append order. key_name: the API key's name,
-- 'anonymous' (daemon run with --allow-anonymous) or 'local:USER' (the command line on
-- the database file). status: the HTTP status of the answer (201, 200, 204, 202 for
-- done; 4xx/5xx for refused or failed attempts). targets: the ids acted on (JSON array;
-- also one audit_targets row each, for the filter). Searches keep the SHA-256 of the
-- query (the uploaded mesh bytes, or the JSON body of an id or descriptor query) and the
-- ids returned, best first. Enrolments and exports keep the SHA-256 of the mesh that
-- came in or went out (the evidence hash, kept here after the record is deleted).
CREATE TABLE audit (
    id           INTEGER PRIMARY KEY,
    time         TEXT NOT NULL,
    key_name     TEXT NOT NULL,
    client       TEXT NOT NULL,
    action       TEXT NOT NULL CHECK (action IN ('enrol', 'patch', 'delete', 'search',
                                                 'compare', 'export', 'job_create',
                                                 'job_cancel', 'key_create', 'key_revoke')),
    targets      TEXT NOT NULL DEFAULT '[]'
                     CHECK (json_valid(targets) AND json_type(targets) = 'array'),
    case_number  TEXT,
    status       INTEGER NOT NULL,
    query_sha256 TEXT,
    mesh_sha256  TEXT,
    top_ids      TEXT CHECK (top_ids IS NULL OR (json_valid(top_ids)
                                                 AND json_type(top_ids) = 'array')),
    request_id   TEXT
);
CREATE INDEX audit_time ON audit (time);
CREATE INDEX audit_key ON audit (key_name, id);
CREATE INDEX audit_action ON audit (action, id);

CREATE TABLE audit_targets (
    target TEXT NOT NULL,
    audit  INTEGER NOT NULL REFERENCES audit (id),
    PRIMARY KEY (target, audit)
) WITHOUT ROWID;

CREATE TRIGGER audit_no_update BEFORE UPDATE ON audit
BEGIN
    SELECT RAISE(ABORT, 'the audit log is append-only');
END;
CREATE TRIGGER audit_no_delete BEFORE DELETE ON audit
BEGIN
    SELECT RAISE(ABORT, 'the audit log is append-only');
END;
CREATE TRIGGER audit_targets_no_update BEFORE UPDATE ON audit_targets
BEGIN
    SELECT RAISE(ABORT, 'the audit log is append-only');
END;
CREATE TRIGGER audit_targets_no_delete BEFORE DELETE ON audit_targets
BEGIN
    SELECT RAISE(ABORT, 'the audit log is append-only');
END;
