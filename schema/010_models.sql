-- 010_models.sql — the estimator's trained models, and the audit log records training
-- and estimates.
--
-- Applied by store/store.c when PRAGMA user_version < 10, in one transaction with the
-- user_version bump, like the others. New:
--   - models: one row per trained model of an attribute (sex, population), its version
--     counting up from 1 per attribute; the reading, C and gamma the nested
--     cross-validation chose, the classifier itself (model/model_json.c: standardisation,
--     support vectors, coefficients, Platt's sigmoid, typicality references), the
--     evaluation (ROC points, AUC with its bootstrap interval, confusion matrix per
--     reading), the counts per class, the records it was trained on with their versions
--     (updated_at) and the signature of that set (SHA-256), when, and the seed.
--   - the audit actions 'model_train' (a model stored: attribute, version, counts) and
--     'estimate' (every estimate, naming the model version that answered).
-- The audit table is rebuilt for the reason 003 gives (SQLite cannot change a CHECK
-- constraint in place), as 008 did: rows copied with their ids, triggers and indexes made
-- again unchanged. The models table is made only where absent, so that the migrations can
-- run again over a database whose user_version was set back (tests/test_storage.c does).

CREATE TABLE IF NOT EXISTS models (
    attribute   TEXT NOT NULL,
    version     INTEGER NOT NULL CHECK (version >= 1),
    reading     TEXT NOT NULL,
    c           REAL NOT NULL,
    gamma       REAL NOT NULL,
    classifier  TEXT NOT NULL CHECK (json_valid(classifier)),
    evaluation  TEXT NOT NULL CHECK (json_valid(evaluation)),
    auc         REAL NOT NULL,
    auc_lo      REAL NOT NULL,
    auc_hi      REAL NOT NULL,
    counts      TEXT NOT NULL CHECK (json_valid(counts) AND json_type(counts) = 'object'),
    records     TEXT NOT NULL CHECK (json_valid(records) AND json_type(records) = 'array'),
    signature   TEXT NOT NULL,
    trained_at  TEXT NOT NULL,
    seed        INTEGER NOT NULL,
    PRIMARY KEY (attribute, version)
) WITHOUT ROWID;

CREATE TABLE audit_new (
    id           INTEGER PRIMARY KEY,
    time         TEXT NOT NULL,
    key_name     TEXT NOT NULL,
    client       TEXT NOT NULL,
    action       TEXT NOT NULL CHECK (action IN ('enrol', 'patch', 'delete', 'search',
                                                 'compare', 'export', 'job_create',
                                                 'job_cancel', 'key_create', 'key_revoke',
                                                 'restore', 'redescribe', 'model_train',
                                                 'estimate')),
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
