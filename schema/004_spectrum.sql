-- 004_spectrum.sql — the spectrum variant, the default ranking from descriptor format 2 on.
--
-- Applied by store/store.c when PRAGMA user_version < 4, in one transaction with the
-- user_version bump, like the others. The spectrum vector (bins little-endian doubles,
-- like the other three) is a function of the record's eigenvalues (core/spectrum.c), so
-- rows enrolled before it exist are filled in from skull_spectra when a format-1
-- database is opened (store/registry.c, "upgrade"), every row including those enrolled
-- from a descriptor alone, and the database's parameters then say format 2. Until then
-- the column is NULL; the start-up scan refuses a NULL vector.
ALTER TABLE skull_vectors ADD COLUMN spectrum BLOB
    CHECK (spectrum IS NULL OR length(spectrum) = 8 * bins);
