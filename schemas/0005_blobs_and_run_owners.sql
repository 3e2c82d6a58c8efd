-- Schema 5: the store owns its assets. Every file a sample was imported from is kept in the
-- store as a content-addressed blob (SHA-256 of the file's bytes, zlib-compressed when that
-- is smaller); sample_files maps the file's path (relative to dataset_root, as the asset
-- columns name it) to its blob. AnnotationStore::Resolve hands out a verified copy, so no
-- tool reads the dataset folder after import. A schema-4 store migrates by pulling the files
-- from its dataset root; a sample with a missing file keeps its rows and is flagged in
-- samples.missing_files (hoi-store verify reports it).

CREATE TABLE blobs (
  sha256 TEXT PRIMARY KEY,   -- of the uncompressed bytes, 64 lowercase hex digits
  size   INTEGER NOT NULL,   -- uncompressed bytes
  codec  TEXT NOT NULL CHECK (codec IN ('zlib', 'none')),
  data   BLOB NOT NULL
);

CREATE TABLE sample_files (
  path      TEXT PRIMARY KEY,                        -- relative to dataset_root, generic '/'
  sample_id INTEGER NOT NULL REFERENCES samples(id),
  sha256    TEXT NOT NULL REFERENCES blobs(sha256)
);
CREATE INDEX sample_files_sample ON sample_files (sample_id);

ALTER TABLE samples ADD COLUMN missing_files TEXT;   -- JSON list of files absent at migration

-- Runs that tell the truth: the process that owns a run (host name and PID). A run still
-- 'running' whose owner process is gone from this host reads as 'interrupted'; continuing it
-- (hoi-optimize with the same configuration) takes it over.
ALTER TABLE runs ADD COLUMN owner_host TEXT;
ALTER TABLE runs ADD COLUMN owner_pid INTEGER;

-- Samples claimed by a process for a run, so that two processes continuing the same run split
-- the samples instead of doing each twice. A claim of a process gone from this host is taken over.
CREATE TABLE run_claims (
  run_id     TEXT NOT NULL REFERENCES runs(id),
  sample_id  INTEGER NOT NULL REFERENCES samples(id),
  owner_host TEXT NOT NULL,
  owner_pid  INTEGER NOT NULL,
  claimed_at TEXT NOT NULL,
  PRIMARY KEY (run_id, sample_id)
);
