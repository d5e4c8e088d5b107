-- 001_init.sql — skull records, their descriptors and original uploads, bulk jobs.
--
-- Applied once by store/store.c when PRAGMA user_version < 1, inside one transaction
-- together with setting user_version = 1. Later changes go into 002_*.sql and so on;
-- never edit a migration that has shipped.

-- Database-wide settings: the descriptor parameters every record of this database is
-- computed with (JSON), the creation time.
CREATE TABLE meta (
    key   TEXT PRIMARY KEY,
    value TEXT NOT NULL
) WITHOUT ROWID;

-- One enrolled skull. pk is internal (row order = enrolment order); id is what the API
-- shows. The vectors and the original bytes live in their own tables so that the
-- start-up scan of the vectors reads no metadata and no mesh bytes.
CREATE TABLE skulls (
    pk                 INTEGER PRIMARY KEY,
    id                 TEXT NOT NULL UNIQUE,
    label              TEXT,
    case_number        TEXT,
    sex                TEXT CHECK (sex IN ('female', 'male', 'unknown')),
    age                REAL CHECK (age >= 0 AND age <= 150),
    population         TEXT,
    notes              TEXT,
    tags               TEXT NOT NULL DEFAULT '[]'
                           CHECK (json_valid(tags) AND json_type(tags) = 'array'),
    created_at         TEXT NOT NULL,
    updated_at         TEXT NOT NULL,
    source             TEXT NOT NULL CHECK (source IN ('upload', 'descriptor', 'job', 'cli')),
    -- the evidence file: NULL sha256/format/size when enrolled from a descriptor only
    mesh_sha256        TEXT UNIQUE,
    mesh_name          TEXT,
    mesh_format        TEXT,
    mesh_size          INTEGER,
    has_original       INTEGER NOT NULL CHECK (has_original IN (0, 1)),
    mesh_stats         TEXT NOT NULL CHECK (json_valid(mesh_stats)),
    -- the descriptor: parameters (JSON), format version, hash of the vectors (duplicate
    -- check for descriptor-only enrolment), stage timings (JSON)
    params             TEXT NOT NULL CHECK (json_valid(params)),
    descriptor_version INTEGER NOT NULL,
    descriptor_sha256  TEXT NOT NULL,
    timings            TEXT CHECK (timings IS NULL OR json_valid(timings))
);
CREATE INDEX skulls_descriptor_sha256 ON skulls (descriptor_sha256);
CREATE INDEX skulls_label ON skulls (label);
CREATE INDEX skulls_sex ON skulls (sex);

-- The three descriptor vectors as little-endian IEEE doubles: exactly what the
-- start-up scan reads, nothing more (a million of them must load in seconds).
CREATE TABLE skull_vectors (
    skull       INTEGER PRIMARY KEY REFERENCES skulls (pk) ON DELETE CASCADE,
    bins        INTEGER NOT NULL CHECK (bins > 0),
    swkdd       BLOB NOT NULL CHECK (length(swkdd) = 8 * bins),
    wkdd_cdf    BLOB NOT NULL CHECK (length(wkdd_cdf) = 8 * bins),
    wkdd_svd    BLOB NOT NULL CHECK (length(wkdd_svd) = 8 * bins)
);

-- The eigenvalues (little-endian doubles), part of the stored descriptor but not of the
-- search.
CREATE TABLE skull_spectra (
    skull       INTEGER PRIMARY KEY REFERENCES skulls (pk) ON DELETE CASCADE,
    eigenvalues BLOB NOT NULL CHECK (length(eigenvalues) % 8 = 0)
);

-- The original upload, byte for byte.
CREATE TABLE skull_meshes (
    skull INTEGER PRIMARY KEY REFERENCES skulls (pk) ON DELETE CASCADE,
    bytes BLOB NOT NULL
);

-- Bulk enrolment jobs. The archive is kept until the job ends so that a restarted
-- daemon can resume; every entry's outcome is written in the same transaction as the
-- skull it enrols, so a restart knows exactly what was done.
CREATE TABLE jobs (
    pk             INTEGER PRIMARY KEY,
    id             TEXT NOT NULL UNIQUE,
    status         TEXT NOT NULL
                       CHECK (status IN ('queued', 'running', 'done', 'cancelled', 'failed')),
    archive_name   TEXT,
    archive_format TEXT NOT NULL,
    archive_size   INTEGER NOT NULL,
    archive_sha256 TEXT NOT NULL,
    manifest       TEXT,
    total          INTEGER NOT NULL,
    created_at     TEXT NOT NULL,
    started_at     TEXT,
    finished_at    TEXT,
    error          TEXT
);
CREATE INDEX jobs_status ON jobs (status);

CREATE TABLE job_entries (
    job           INTEGER NOT NULL REFERENCES jobs (pk) ON DELETE CASCADE,
    seq           INTEGER NOT NULL,
    name          TEXT NOT NULL,
    size          INTEGER NOT NULL,
    metadata      TEXT CHECK (metadata IS NULL OR json_valid(metadata)),
    status        TEXT NOT NULL
                      CHECK (status IN ('pending', 'done', 'duplicate', 'failed', 'cancelled')),
    skull_id      TEXT,
    error_code    TEXT,
    error_message TEXT,
    compute_ms    REAL,
    finished_at   TEXT,
    PRIMARY KEY (job, seq)
) WITHOUT ROWID;

CREATE TABLE job_archives (
    job   INTEGER PRIMARY KEY REFERENCES jobs (pk) ON DELETE CASCADE,
    bytes BLOB NOT NULL
);
