-- Uploaded maps. Portable SQL (SQLite and PostgreSQL): TEXT and BIGINT only.
-- `id` is the hex SHA-256 (truncated) of the owner and the normalized map JSON,
-- so identical uploads by one owner collide on purpose (idempotent upload).
-- `owner` is a hash of the uploader's API key ('' when the service is open);
-- the key itself is never stored.
CREATE TABLE IF NOT EXISTS maps (
    id         TEXT PRIMARY KEY,
    owner      TEXT NOT NULL,
    name       TEXT NOT NULL,
    spec       TEXT NOT NULL,
    width      BIGINT NOT NULL,
    height     BIGINT NOT NULL,
    created_ms BIGINT NOT NULL
);

CREATE INDEX IF NOT EXISTS maps_owner_created ON maps (owner, created_ms, id);
