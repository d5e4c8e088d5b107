-- 003_audit_detail.sql — the audit log records restores, and each row may carry a detail.
--
-- Applied by store/store.c when PRAGMA user_version < 3, in one transaction with the
-- user_version bump, like 001 and 002. New: the action 'restore' (written by
-- `swkdd restore` into the database it puts in place) and the column `detail`, a JSON
-- object or NULL: for a restore the backup's path, size, SHA-256 and audit head and the
-- replaced database's; for a request through a trusted reverse proxy the proxy's address
-- (the client column then holds the address the proxy forwarded).
--
-- Why a rebuild and not ALTER TABLE: SQLite cannot change a CHECK constraint in place,
-- and the action list is one. Rows are copied with their ids, so the append order and
-- every audit_targets reference stay as they were. audit_targets is rebuilt with it
-- because its foreign key names audit: every swkdd connection runs with foreign_keys=ON
-- (which cannot be switched off inside the migration's transaction), and dropping a
-- parent table still referenced would run an implicit DELETE that fails on its children.
-- Dropping a table drops its triggers and indexes; both are created again unchanged. The
-- copy costs time proportional to the audit log, once.

CREATE TABLE audit_new (
    id           INTEGER PRIMARY KEY,
    time         TEXT NOT NULL,
    key_name     TEXT NOT NULL,
    client       TEXT NOT NULL,
    action       TEXT NOT NULL CHECK (action IN ('enrol', 'patch', 'delete', 'search',
                                                 'compare', 'export', 'job_create',
                                                 'job_cancel', 'key_create', 'key_revoke',
                                                 'restore')),
    targets      TEXT NOT NULL DEFAULT '[]'
                     CHECK (json_valid(targets) AND json_type(targets) = 'array'),
    case_number  TEXT,
    status       INTEGER NOT NULL,
    query_sha256 TEXT,
    mesh_sha256  TEXT,
    top_ids      TEXT CHECK (top_ids IS NULL OR (json_valid(top_ids)
                                                 AND json_type(top_ids) = 'array')),
    request_id   TEXT,
    detail       TEXT CHECK (detail IS NULL OR (json_valid(detail)
                                                AND json_type(detail) = 'object'))
);
INSERT INTO audit_new (id, time, key_name, client, action, targets, case_number, status,
                       query_sha256, mesh_sha256, top_ids, request_id)
    SELECT id, time, key_name, client, action, targets, case_number, status,
           query_sha256, mesh_sha256, top_ids, request_id FROM audit ORDER BY id;

CREATE TABLE audit_targets_new (
    target TEXT NOT NULL,
    audit  INTEGER NOT NULL REFERENCES audit_new (id),
    PRIMARY KEY (target, audit)
) WITHOUT ROWID;
INSERT INTO audit_targets_new (target, audit) SELECT target, audit FROM audit_targets;

DROP TABLE audit_targets;
DROP TABLE audit;
-- Renaming also rewrites audit_targets_new's REFERENCES audit_new into REFERENCES audit.
ALTER TABLE audit_new RENAME TO audit;
ALTER TABLE audit_targets_new RENAME TO audit_targets;

CREATE INDEX audit_time ON audit (time);
CREATE INDEX audit_key ON audit (key_name, id);
CREATE INDEX audit_action ON audit (action, id);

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
