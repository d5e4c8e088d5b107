-- 009_descriptor_origin.sql — every record says how its descriptor was made.
--
-- Applied by store/store.c when PRAGMA user_version < 9, in one transaction with the
-- user_version bump, like the others. New column skulls.descriptor_origin:
--   'computed'           described from the mesh by this service (upload, job, enroll --db);
--   'imported_checked'   computed elsewhere (`swkdd describe --out` on a cluster), taken
--                        with its mesh, and described again here in the enrolment's random
--                        sample, agreeing within the stated tolerance (docs/operations.md);
--   'imported_unchecked' computed elsewhere and taken after the format checks alone (a
--                        descriptor-only upload, or a pair outside the sample).
-- Rows written before it: 'imported_unchecked' for those enrolled from a descriptor alone,
-- 'computed' for the rest, which is how they were made.
ALTER TABLE skulls ADD COLUMN descriptor_origin TEXT NOT NULL DEFAULT 'computed'
    CHECK (descriptor_origin IN ('computed', 'imported_checked', 'imported_unchecked'));
UPDATE skulls SET descriptor_origin = 'imported_unchecked' WHERE source = 'descriptor';
