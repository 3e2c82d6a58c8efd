-- Schema version 4: object mesh versions (re-reconstruction of failed objects) and the mesh
-- version every object pose places.

-- A sample's object meshes, oldest first. Version 1 is the imported canonical mesh
-- (sample_assets.object_mesh, by path); later versions come from `hoi-store import-object`
-- (an external inpainting + image-to-3D tool) and keep their OBJ text in the store (mesh).
-- Append-only; "latest" means the highest version.
CREATE TABLE object_mesh_versions (
  id           INTEGER PRIMARY KEY,
  sample_id    INTEGER NOT NULL REFERENCES samples (id) ON DELETE CASCADE,
  version      INTEGER NOT NULL CHECK (version >= 1),
  source       TEXT NOT NULL CHECK (length(source) > 0),  -- "import", "reconstruction", ...
  path         TEXT,                                       -- relative to meta.dataset_root
  mesh         BLOB,                                       -- OBJ text (hoi::mesh::FormatObjText)
  content_hash TEXT NOT NULL,                              -- "fnv1a64:<16 hex>" of the mesh file; '' unknown
  source_file  TEXT,                                       -- the file it was read from (provenance)
  annotator_id INTEGER REFERENCES annotators (id),
  run_id       TEXT REFERENCES runs (id),
  created_at   TEXT NOT NULL,
  UNIQUE (sample_id, version),
  CHECK ((mesh IS NULL) <> (path IS NULL))
);

-- Existing stores: every sample's canonical mesh is version 1 (its hash is filled in when the
-- store is opened and the file is readable).
INSERT INTO object_mesh_versions (sample_id, version, source, path, content_hash, created_at)
  SELECT a.sample_id, 1, 'import', a.object_mesh, '', s.created_at
  FROM sample_assets a JOIN samples s ON s.id = a.sample_id
  WHERE a.object_mesh IS NOT NULL AND a.object_mesh <> '';

-- Every pose places one mesh version; old poses all place version 1.
ALTER TABLE object_poses ADD COLUMN mesh_version INTEGER NOT NULL DEFAULT 1 CHECK (mesh_version >= 1);
CREATE INDEX object_poses_sample_version ON object_poses (sample_id, mesh_version, stage, id);

-- Why a decision was revoked when it was not an undo (e.g. "new reconstruction": a new object
-- mesh version sent the sample back to the filter queue). NULL for undos.
ALTER TABLE decisions ADD COLUMN revoke_reason TEXT;
