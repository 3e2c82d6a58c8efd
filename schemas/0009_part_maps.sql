-- Schema version 9: the 34-part maps derived from SMPL-X models (body::BuildPartMap), kept in
-- the store by the model's fingerprint (body::SmplxModel::Fingerprint: a hash of the model's
-- arrays), so that every machine of a team working on one store derives a model's map once
-- (about a second on the real 10,475-vertex model) and all of them pick contact parts on the
-- same map; before, each machine kept its own folder cache beside the store
-- (<store>.cache/part_maps/<fingerprint>.json, still read once and imported:
-- store::PartMapOfModel). Derived data like queue_scores: written once per model, no audit
-- row; copied and merged with the store and part of its content dump. It is derived from a
-- licensed model: it stays in the store, never in a repository.
CREATE TABLE part_maps (
  fingerprint    TEXT PRIMARY KEY CHECK (length(fingerprint) > 0),
  version        TEXT NOT NULL CHECK (length(version) > 0),   -- body::PartMap::version
  num_vertices   INTEGER NOT NULL CHECK (num_vertices > 0),
  part_of_vertex BLOB NOT NULL,                               -- one byte per vertex: its part id, 0..33
  CHECK (length(part_of_vertex) = num_vertices)
);
