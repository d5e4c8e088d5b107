-- 007_redescribe.sql — the staging area of a re-description (store/store_upgrade.c).
--
-- Applied by store/store.c when PRAGMA user_version < 7, in one transaction with the
-- user_version bump, like the others. When a change of default moves the descriptor
-- format on (format 2 -> 3: holes = capped and spectrum_mass = mixed), the registry
-- (store/registry_upgrade.c) describes every record again from its stored original, one
-- row here per record, each written in its own transaction so that a stopped upgrade
-- resumes where it was. The columns are the record's own, in the form skulls,
-- skull_vectors and skull_spectra keep them. Only when every record has its row are they
-- moved over, with the database's parameters, in one transaction; until then the live
-- tables are untouched and the database reads as it did. Rows made for other parameters
-- than the upgrade's target are discarded when it starts. Empty outside an upgrade.
CREATE TABLE redescribe_staging (
    skull              INTEGER PRIMARY KEY REFERENCES skulls (pk) ON DELETE CASCADE,
    mesh_stats         TEXT NOT NULL CHECK (json_valid(mesh_stats)),
    params             TEXT NOT NULL CHECK (json_valid(params)),
    descriptor_version INTEGER NOT NULL,
    descriptor_sha256  TEXT NOT NULL,
    timings            TEXT CHECK (timings IS NULL OR json_valid(timings)),
    bins               INTEGER NOT NULL CHECK (bins > 0),
    swkdd              BLOB NOT NULL CHECK (length(swkdd) = 8 * bins),
    wkdd_cdf           BLOB NOT NULL CHECK (length(wkdd_cdf) = 8 * bins),
    wkdd_svd           BLOB NOT NULL CHECK (length(wkdd_svd) = 8 * bins),
    spectrum           BLOB NOT NULL CHECK (length(spectrum) = 8 * bins),
    eigenvalues        BLOB NOT NULL CHECK (length(eigenvalues) % 8 = 0)
);
