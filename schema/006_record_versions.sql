-- 006_record_versions.sql — records of a database upgraded from descriptor format 1 to 2
-- say format 2 themselves.
--
-- Applied by store/store.c when PRAGMA user_version < 6, in one transaction with the
-- user_version bump, like the others. Each record keeps its descriptor's format version
-- (skulls.descriptor_version and params.version), which reading its descriptor checks.
-- The format 1 -> 2 upgrade of the first format-2 binaries filled in every record's spectrum and set the
-- database's parameters to format 2 but left the records saying 1, so reading one back
-- (GET /v1/skulls/ID) failed with "descriptor format version 1". A record is format 2
-- exactly when the database is and its spectrum is filled in, which is what this sets;
-- a database still at format 1 is left alone here and its upgrade (store/registry.c)
-- sets the records' versions itself.
UPDATE skulls SET descriptor_version = 2, params = json_set(params, '$.version', 2)
 WHERE descriptor_version = 1
   AND (SELECT json_extract(value, '$.version') FROM meta WHERE key = 'params') = 2
   AND pk IN (SELECT skull FROM skull_vectors WHERE spectrum IS NOT NULL);
