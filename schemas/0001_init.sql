-- hoikit annotation store, schema version 1.
-- Times are ISO 8601 UTC text with milliseconds; lease expiry also as Unix milliseconds.
-- Append-only tables (object_poses, decisions, mask_versions, contact_parts, template_assignments)
-- are never updated except decisions.revoked_*; "latest" means highest id.

CREATE TABLE meta (
  key   TEXT PRIMARY KEY,
  value TEXT NOT NULL
);

CREATE TABLE annotators (
  id         INTEGER PRIMARY KEY,
  name       TEXT NOT NULL UNIQUE CHECK (length(name) > 0),
  created_at TEXT NOT NULL
);

CREATE TABLE samples (
  id         INTEGER PRIMARY KEY,
  name       TEXT NOT NULL UNIQUE,            -- "<category>/<sample_id>"
  category   TEXT NOT NULL CHECK (length(category) > 0),
  sample_id  TEXT NOT NULL CHECK (length(sample_id) > 0),
  created_at TEXT NOT NULL
);
CREATE INDEX samples_category ON samples (category, name);

-- Paths relative to meta.dataset_root; NULL when absent.
CREATE TABLE sample_assets (
  sample_id             INTEGER PRIMARY KEY REFERENCES samples (id) ON DELETE CASCADE,
  image                 TEXT,
  person_mask           TEXT,
  object_mask           TEXT,
  object_mask_refine    TEXT,
  depth                 TEXT,
  human_mesh            TEXT,
  object_mesh           TEXT,                 -- canonical object mesh (poses map it)
  smplx_parameters_file TEXT,
  image_width           INTEGER NOT NULL CHECK (image_width >= 0),
  image_height          INTEGER NOT NULL CHECK (image_height >= 0),
  camera_json           TEXT,                 -- hoi::camera::CameraToJson
  smplx_json            TEXT,                 -- smplx_parameters.json as read
  object_box_json       TEXT,                 -- [x1, y1, x2, y2] pixels
  human_box_json        TEXT,
  content_hash          TEXT NOT NULL
);

CREATE TABLE runs (
  id          TEXT PRIMARY KEY,
  tool        TEXT NOT NULL,
  config_json TEXT NOT NULL,
  version     TEXT NOT NULL,
  started_at  TEXT NOT NULL,
  finished_at TEXT,
  status      TEXT NOT NULL
);

-- posed = scale * R * canonical + t (metres, body frame of the dataset). R row-major.
CREATE TABLE object_poses (
  id           INTEGER PRIMARY KEY,
  sample_id    INTEGER NOT NULL REFERENCES samples (id) ON DELETE CASCADE,
  stage        TEXT NOT NULL CHECK (length(stage) > 0),
  r00 REAL NOT NULL, r01 REAL NOT NULL, r02 REAL NOT NULL,
  r10 REAL NOT NULL, r11 REAL NOT NULL, r12 REAL NOT NULL,
  r20 REAL NOT NULL, r21 REAL NOT NULL, r22 REAL NOT NULL,
  tx  REAL NOT NULL, ty  REAL NOT NULL, tz  REAL NOT NULL,
  scale        REAL NOT NULL CHECK (scale > 0),
  annotator_id INTEGER REFERENCES annotators (id),
  run_id       TEXT REFERENCES runs (id),
  created_at   TEXT NOT NULL
);
CREATE INDEX object_poses_sample_stage ON object_poses (sample_id, stage, id);

CREATE TABLE decisions (
  id           INTEGER PRIMARY KEY,
  sample_id    INTEGER NOT NULL REFERENCES samples (id) ON DELETE CASCADE,
  target       TEXT NOT NULL CHECK (target IN ('human', 'object')),
  decision     TEXT NOT NULL CHECK (decision IN ('pass', 'delete', 'needs_reconstruction')),
  annotator_id INTEGER NOT NULL REFERENCES annotators (id),
  created_at   TEXT NOT NULL,
  revoked_at   TEXT,
  revoked_by   INTEGER REFERENCES annotators (id)
);

CREATE TABLE template_assignments (
  id            INTEGER PRIMARY KEY,
  sample_id     INTEGER NOT NULL REFERENCES samples (id) ON DELETE CASCADE,
  template_path TEXT NOT NULL,
  annotator_id  INTEGER NOT NULL REFERENCES annotators (id),
  created_at    TEXT NOT NULL
);

CREATE TABLE mask_versions (
  id           INTEGER PRIMARY KEY,
  sample_id    INTEGER NOT NULL REFERENCES samples (id) ON DELETE CASCADE,
  kind         TEXT NOT NULL CHECK (kind IN ('object', 'person')),
  version      INTEGER NOT NULL CHECK (version >= 1),
  png          BLOB,
  path         TEXT,
  annotator_id INTEGER NOT NULL REFERENCES annotators (id),
  created_at   TEXT NOT NULL,
  UNIQUE (sample_id, kind, version),
  CHECK ((png IS NULL) <> (path IS NULL))
);

CREATE TABLE contact_parts (
  id               INTEGER PRIMARY KEY,
  sample_id        INTEGER NOT NULL REFERENCES samples (id) ON DELETE CASCADE,
  parts_json       TEXT NOT NULL,            -- sorted unique 34-part ids
  part_map_version TEXT NOT NULL,
  annotator_id     INTEGER REFERENCES annotators (id),
  run_id           TEXT REFERENCES runs (id),
  created_at       TEXT NOT NULL
);

CREATE TABLE hoi_triplets (
  id           INTEGER PRIMARY KEY,
  sample_id    INTEGER NOT NULL REFERENCES samples (id) ON DELETE CASCADE,
  verb         TEXT NOT NULL CHECK (length(verb) > 0),
  object       TEXT NOT NULL CHECK (length(object) > 0),
  annotator_id INTEGER NOT NULL REFERENCES annotators (id),
  created_at   TEXT NOT NULL,
  UNIQUE (sample_id, verb, object)
);

CREATE TABLE leases (
  sample_id     INTEGER NOT NULL REFERENCES samples (id) ON DELETE CASCADE,
  task          TEXT NOT NULL CHECK (length(task) > 0),
  annotator_id  INTEGER NOT NULL REFERENCES annotators (id),
  claimed_at    TEXT NOT NULL,
  expires_at    TEXT NOT NULL,
  expires_at_ms INTEGER NOT NULL,
  PRIMARY KEY (sample_id, task)
);

CREATE TABLE metrics (
  run_id    TEXT NOT NULL REFERENCES runs (id),
  sample_id INTEGER NOT NULL REFERENCES samples (id) ON DELETE CASCADE,
  method    TEXT NOT NULL,
  metric    TEXT NOT NULL,
  value     REAL NOT NULL,
  PRIMARY KEY (run_id, sample_id, method, metric)
);

CREATE TABLE audit_log (
  id           INTEGER PRIMARY KEY,
  time         TEXT NOT NULL,
  actor        TEXT NOT NULL,
  action       TEXT NOT NULL,
  sample_id    INTEGER REFERENCES samples (id) ON DELETE SET NULL,
  details_json TEXT NOT NULL
);
