-- Schema version 10: another method's predictions beyond its object poses, kept per stage by
-- `hoi-store import-predictions` (hoi::store::StagePrediction) so hoi-eval scores the stage
-- from the store exactly as from the file: the predicted human as its SMPL-X parameters (the
-- entry's "smplx" object as given, in the dataset's key layout, with the frame of the file),
-- the predicted 34-part contact set, and per-vertex contact labels as the sorted indices of the
-- vertices labelled contact out of contact_vertex_count (the human mesh's vertex count when
-- imported). One row per sample and import; append-only, never revoked; the latest (highest id)
-- of a (sample, stage) is the stage's prediction. Written by a run only (a method's output is
-- never an annotation). The poses of the stage stay in object_poses.
CREATE TABLE stage_predictions (
  id                    INTEGER PRIMARY KEY,
  sample_id             INTEGER NOT NULL REFERENCES samples (id) ON DELETE CASCADE,
  stage                 TEXT NOT NULL CHECK (length(stage) > 0),
  human_frame           TEXT CHECK (human_frame IN ('body', 'camera')),
  smplx_json            TEXT,
  contact_parts_json    TEXT,
  contact_vertex_count  INTEGER CHECK (contact_vertex_count > 0),
  contact_vertices_json TEXT,
  run_id                TEXT NOT NULL REFERENCES runs (id),
  created_at            TEXT NOT NULL,
  CHECK ((smplx_json IS NULL) = (human_frame IS NULL)),
  CHECK ((contact_vertices_json IS NULL) = (contact_vertex_count IS NULL)),
  CHECK (smplx_json IS NOT NULL OR contact_parts_json IS NOT NULL OR contact_vertices_json IS NOT NULL)
);
CREATE INDEX stage_predictions_sample_stage ON stage_predictions (sample_id, stage, id);
