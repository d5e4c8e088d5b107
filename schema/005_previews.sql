-- 005_previews.sql — the intranet page's previews of enrolled skulls (server/preview.h).
--
-- Applied by store/store.c when PRAGMA user_version < 5, in one transaction with the
-- user_version bump. A cache, not evidence: one row per record, made on the first
-- request for the record's preview or thumbnail from its stored original (so never for
-- a descriptor-only record), and removed with the record (ON DELETE CASCADE). Deleting
-- rows by hand is harmless: they are made again on the next request.
--   ply        the simplified mesh (binary little-endian PLY, at most `max_faces`)
--   png        the thumbnail rendered from it
--   vertices, faces   of the preview

CREATE TABLE skull_previews (
    skull      INTEGER PRIMARY KEY REFERENCES skulls (pk) ON DELETE CASCADE,
    max_faces  INTEGER NOT NULL,
    vertices   INTEGER NOT NULL,
    faces      INTEGER NOT NULL,
    ply        BLOB NOT NULL,
    png        BLOB NOT NULL,
    created_at TEXT NOT NULL
);
