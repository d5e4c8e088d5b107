-- 008_audit_redescribe.sql — the audit log records re-descriptions.
--
-- Applied by store/store.c when PRAGMA user_version < 8, in one transaction with the
-- user_version bump, like the others. New: the action 'redescribe', written by the
-- registry (store/registry_upgrade.c) in the transaction that moves a database's records
-- onto their new descriptors (format 2 -> 3), with the formats, both parameter sets and
-- the record count in `detail`. Everything else is as 003 left it.
--
-- A rebuild for the reason 003 gives (SQLite cannot change a CHECK constraint in place):
-- rows are copied with their ids and details, audit_targets with them, and the triggers
-- and indexes are created again unchanged. The copy costs time proportional to the audit
-- log, once.

CREATE TABLE audit_new (
    id           INTEGER PRIMARY KEY,
    time         TEXT NOT NULL,
    key_name     TEXT NOT NULL,
    client       TEXT NOT NULL,
    action       TEXT NOT NULL CHECK (action IN ('enrol', 'patch', 'delete', 'search',
                                                 'compare', 'export', 'job_create',
                                                 'job_cancel', 'key_create', 'key_revoke',
                                                 'restore', 'redescribe')),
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
                       query_sha256, mesh_sha256, top_ids, request_id, detail)
    SELECT id, time, key_name, client, action, targets, case_number, status,
           query_sha256, mesh_sha256, top_ids, request_id, detail FROM audit ORDER BY id;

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
