-- Schema 11: the rest of the store owning its data (issue 12).
--
-- Meshes kept compactly: a blob may hold its file transformed before compression; transform
-- 'obj-columns' is OBJ text as integer columns (hoi::mesh::PackObjText), which gives back the
-- file byte for byte (the SHA-256 is still that of the file's bytes, checked after unpacking).
-- NULL: the bytes themselves. Blobs written before keep NULL and read as before.
ALTER TABLE blobs ADD COLUMN transform TEXT CHECK (transform IS NULL OR transform = 'obj-columns');

-- A template assigned for re-reconstruction is kept in the store too: its file's bytes as a blob
-- (AssignTemplate reads the file once). NULL for an assignment whose file could not be read when
-- the store was migrated (the sample is flagged in samples.missing_files).
ALTER TABLE template_assignments ADD COLUMN template_sha256 TEXT REFERENCES blobs (sha256);

-- Runs that tell the truth across machines: each process working on a run writes its heartbeat
-- here (RunHeartbeat, every fifth of the stale limit). A process of another host whose beat is
-- older than the stale limit (HOI_RUN_STALE_SECONDS, default 600) counts as gone: its run reads
-- 'interrupted' and its sample claims are taken over. A process of this host is checked by its
-- PID as before; one of another host without a beat cannot be checked and counts as alive.
CREATE TABLE run_heartbeats (
  run_id     TEXT NOT NULL REFERENCES runs (id),
  owner_host TEXT NOT NULL,
  owner_pid  INTEGER NOT NULL,
  beat_at    TEXT NOT NULL,
  PRIMARY KEY (run_id, owner_host, owner_pid)
);
